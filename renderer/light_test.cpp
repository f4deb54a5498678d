// The lights through their common interface (renderer/light.h): a sample's
// pdf is the pdf of the ray along it, the pdf integrates to one over the
// sphere, and Monte Carlo irradiance from next-event samples (alone and
// MIS-combined with cosine-sampled rays) matches the closed forms.
#include "renderer/light.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "renderer/area_lamp.h"
#include "renderer/dome_light.h"
#include "renderer/projector.h"
#include "renderer/test_scenes.h"

namespace projmark {
namespace {

using testing::lookAtTransform;
using testing::uniformProjector;

constexpr double kInf = std::numeric_limits<double>::infinity();

AreaLamp lampAt(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double w, double h,
                double radiance) {
  AreaLamp l;
  l.worldFromLamp = lookAtTransform(from, to);
  l.widthM = w;
  l.heightM = h;
  l.radiance = radiance;
  return l;
}

// E at a point on the axis of a parallel rectangle of half-sides (a, b) at
// height c with radiance L (Howell's catalogue, C-11: four corner view
// factors, E = pi L F).
double rectangleIrradiance(double a, double b, double c, double L) {
  const double A = a / c, B = b / c;
  const double sa = std::sqrt(1 + A * A), sb = std::sqrt(1 + B * B);
  const double F = (A / sa * std::atan(B / sa) + B / sb * std::atan(A / sb)) / (2 * kPi);
  return kPi * L * 4 * F;
}

// A direction uniform over the sphere and one cosine-distributed about +z.
Eigen::Vector3d uniformSphere(double u1, double u2) {
  const double z = 1 - 2 * u1, r = std::sqrt(std::max(0.0, 1 - z * z)), phi = 2 * kPi * u2;
  return {r * std::cos(phi), r * std::sin(phi), z};
}
Eigen::Vector3d cosineAboutZ(double u1, double u2) {
  const double r = std::sqrt(u1), phi = 2 * kPi * u2;
  return {r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.0, 1 - u1))};
}

// For samples from x: pdf(arriving(sample)) equals pdf(intersect(ray along
// it)), and the emitted radiance is the same both ways.
template <Light L>
void expectSamplePdfIsTheRaysPdf(const L& light, const Eigen::Vector3d& x, int n) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int checked = 0;
  for (int i = 0; i < n; ++i) {
    const LightSample s = light.sample(x, u(rng), u(rng));
    const LightPoint lp = light.arriving(s, x);
    if (!(lp.value > 0)) continue;
    LightPoint hit;
    ASSERT_TRUE(light.intersect(x, s.wi, kInf, hit)) << "sample " << i;
    EXPECT_NEAR(light.pdf(lp, 1.0) / light.pdf(hit, 1.0), 1.0, 1e-9) << "sample " << i;
    EXPECT_NEAR(light.emitted(lp) / light.emitted(hit), 1.0, 1e-9) << "sample " << i;
    EXPECT_DOUBLE_EQ(light.pdf(lp, 0.25), 0.25 * light.pdf(lp, 1.0));
    ++checked;
  }
  EXPECT_GT(checked, n / 2);
}

TEST(Lights, SamplePdfIsThePdfOfTheRayAlongTheSample) {
  const AreaLampEmitter lamp(lampAt({0.1, 0, 1.0}, {0, 0, 0}, 0.2, 0.3, 20.0));
  expectSamplePdfIsTheRaysPdf(lamp, Eigen::Vector3d(0.05, 0.02, 0), 2000);
  // The lamp's pdf is the area density r^2 / (A cos_l).
  const LightSample s = lamp.sample(Eigen::Vector3d::Zero(), 0.3, 0.6);
  const LightPoint lp = lamp.arriving(s, Eigen::Vector3d::Zero());
  EXPECT_NEAR(lamp.pdf(lp, 1.0), s.dist2 / (0.06 * -s.wi.dot(lamp.normal())), 1e-12);

  ProjectorModel m =
      uniformProjector(lookAtTransform({0.0, 0.0, 1.0}, Eigen::Vector3d::Zero()), 1.0, 1.0, 0.05);
  const ProjectorLight projector(m);
  expectSamplePdfIsTheRaysPdf(projector, Eigen::Vector3d(0.1, -0.05, 0), 2000);

  DomeLight d;
  d.radiance = 2.0;
  d.gradient = 0.5;
  expectSamplePdfIsTheRaysPdf(DomeEmitter(d), Eigen::Vector3d::Zero(), 2000);
}

// Directions uniform over the sphere: E[pdf(d) 4 pi] over the rays that meet
// the light is the integral of its pdf, 1.
template <Light L>
double pdfIntegral(const L& light, const Eigen::Vector3d& x, int n) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    LightPoint hit;
    if (light.intersect(x, uniformSphere(u(rng), u(rng)), kInf, hit))
      sum += light.pdf(hit, 1.0) * 4 * kPi;
  }
  return sum / n;
}

TEST(Lights, PdfIntegratesToOneOverTheSphere) {
  const AreaLampEmitter lamp(lampAt({0, 0, 0.5}, {0, 0, 0}, 1.0, 0.8, 1.0));
  EXPECT_NEAR(pdfIntegral(lamp, Eigen::Vector3d(0.1, 0.1, 0), 400000), 1.0, 0.02);
  // A wide lens so that uniform directions meet it often.
  ProjectorModel m =
      uniformProjector(lookAtTransform({0.0, 0.0, 0.5}, Eigen::Vector3d::Zero()), 1.0, 1.0, 0.3);
  EXPECT_NEAR(pdfIntegral(ProjectorLight(m), Eigen::Vector3d::Zero(), 400000), 1.0, 0.02);
}

// Irradiance at x (normal n) from next-event samples through the interface:
// estimate() with f = 1 and, with pdfBsdf = 0, weight 1.
template <Light L>
double neeIrradiance(const L& light, const Eigen::Vector3d& x, const Eigen::Vector3d& n,
                     int samples) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double sum = 0;
  for (int i = 0; i < samples; ++i) {
    const LightSample s = light.sample(x, u(rng), u(rng));
    const double cosX = s.wi.dot(n);
    const LightPoint lp = light.arriving(s, x);
    if (cosX <= 0 || lp.value <= 0) continue;
    sum += light.estimate(lp, s, 1.0, cosX, 1.0, 0.0, 1.0);
  }
  return sum / samples;
}

TEST(Lights, MonteCarloIrradianceMatchesTheClosedForm) {
  const Eigen::Vector3d origin = Eigen::Vector3d::Zero(), up = Eigen::Vector3d::UnitZ();
  const AreaLampEmitter lamp(lampAt({0, 0, 1.0}, {0, 0, 0}, 0.2, 0.3, 20.0));
  const double lampE = rectangleIrradiance(0.1, 0.15, 1.0, 20.0);
  EXPECT_NEAR(neeIrradiance(lamp, origin, up, 20000) / lampE, 1.0, 0.005);

  // Dome L(d) = L0 (1 + g d.y): straight up E = L0 (pi + 2 pi g / 3),
  // sideways the gradient cancels: E = pi L0.
  DomeLight d;
  d.radiance = 2.0;
  d.gradient = 0.5;
  const DomeEmitter dome(d);
  EXPECT_NEAR(neeIrradiance(dome, origin, Eigen::Vector3d::UnitY(), 400000) /
                  (2.0 * (kPi + 2 * kPi * 0.5 / 3)),
              1.0, 0.01);
  EXPECT_NEAR(neeIrradiance(dome, origin, Eigen::Vector3d::UnitX(), 400000) / (2.0 * kPi), 1.0,
              0.01);

  // On the focus plane the lens-integrated irradiance is the pinhole's
  // I cos / r^2 (renderer/projector.h).
  const Eigen::Vector3d x(0.05, 0.03, 0);
  ProjectorModel thin =
      uniformProjector(lookAtTransform({0.0, 0.0, 1.0}, Eigen::Vector3d::Zero()), 1.0, 1.0, 0.02);
  ProjectorModel pinhole = thin;
  pinhole.apertureRadiusM = 0;
  const ProjectorLight lens(thin), point(pinhole);
  const LightSample s = point.sample(x, 0.5, 0.5);
  const double pinholeE = point.arriving(s, x).value * s.wi.dot(up) / s.dist2;
  EXPECT_NEAR(neeIrradiance(point, x, up, 1) / pinholeE, 1.0, 1e-12);
  EXPECT_NEAR(neeIrradiance(lens, x, up, 20000) / pinholeE, 1.0, 0.005);
}

// Next-event samples and cosine-sampled rays, each weighted by the power
// heuristic against the other's pdf, add up to the irradiance.
TEST(Lights, MisWeightedNextEventAndRaysAddUpToTheIrradiance) {
  const Eigen::Vector3d origin = Eigen::Vector3d::Zero(), up = Eigen::Vector3d::UnitZ();
  // Near and wide, so that both strategies carry weight.
  const AreaLampEmitter lamp(lampAt({0, 0, 0.3}, {0, 0, 0}, 0.8, 0.6, 5.0));
  const double expected = rectangleIrradiance(0.4, 0.3, 0.3, 5.0);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int n = 200000;
  double nee = 0, rays = 0;
  for (int i = 0; i < n; ++i) {
    const LightSample s = lamp.sample(origin, u(rng), u(rng));
    const double cosX = s.wi.dot(up);
    const LightPoint lp = lamp.arriving(s, origin);
    if (cosX > 0 && lp.value > 0) nee += lamp.estimate(lp, s, 1.0, cosX, 1.0, cosX / kPi, 1.0);
    const Eigen::Vector3d d = cosineAboutZ(u(rng), u(rng));
    LightPoint hit;
    if (lamp.intersect(origin, d, kInf, hit) && hit.value > 0) {
      const double pb = d.z() / kPi;
      rays += lamp.emitted(hit) * d.z() / pb * powerHeuristic(pb, lamp.pdf(hit, 1.0));
    }
  }
  nee /= n;
  rays /= n;
  EXPECT_GT(rays, 0.05 * expected);  // the rays' share is not negligible
  EXPECT_NEAR((nee + rays) / expected, 1.0, 0.01);
}

}  // namespace
}  // namespace projmark
