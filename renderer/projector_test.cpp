// The projector's irradiance on a Lambertian plane against the closed form
// E = P t f^2 cos(theta_x) / (W H cos^3(theta_a) r^2) (renderer/projector.h):
// inverse-square and cosine law with the panel value, contrast and power.
#include "renderer/projector.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>

#include "core/math.h"
#include "core/rng.h"
#include "renderer/projection.h"
#include "renderer/render.h"
#include "renderer/test_scenes.h"

namespace projmark {
namespace {

using testing::lookAtTransform;
using testing::meshPart;
using testing::pinholeCamera;
using testing::uniformProjector;

struct Case {
  double distance;        // projector to plane centre, m
  double tiltDeg;         // plane rotation about Y
  Eigen::Vector2d panel;  // panel point the camera looks at
  double aperture;        // projector lens radius, m
};

double meanCentre(const cv::Mat& m, int half) {
  double s = 0;
  int n = 0;
  for (int y = m.rows / 2 - half; y < m.rows / 2 + half; ++y)
    for (int x = m.cols / 2 - half; x < m.cols / 2 + half; ++x, ++n) s += m.at<float>(y, x);
  return s / n;
}

TEST(ProjectorIrradiance, InverseSquareAndCosineLawWithinOnePercent) {
  const double albedo = 0.8, value = 0.7, contrast = 1000, power = 2.0;
  const std::vector<Case> cases = {
      {0.5, 0, {960, 600}, 0},  {1.0, 0, {960, 600}, 0},     {2.0, 0, {960, 600}, 0},
      {1.0, 30, {960, 600}, 0}, {1.0, 60, {960, 600}, 0},    {0.7, 45, {1500, 250}, 0},
      {1.0, 0, {300, 1000}, 0}, {1.0, 0, {960, 600}, 0.005}, {1.5, 20, {1200, 700}, 0.01},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE("distance " + std::to_string(c.distance) + " tilt " + std::to_string(c.tiltDeg) +
                 " panel (" + std::to_string(c.panel.x()) + ", " + std::to_string(c.panel.y()) +
                 ") aperture " + std::to_string(c.aperture));
    Scene s;
    Transform plane = Transform::Identity();
    plane.linear() =
        Eigen::AngleAxisd(c.tiltDeg * kPi / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
    s.parts.push_back(meshPart(makeRectangleMesh(8, 8), plane, LambertianMaterial{albedo}));
    Eigen::Vector3d pos(0, 0, c.distance);
    ProjectorModel proj =
        uniformProjector(lookAtTransform(pos, Eigen::Vector3d::Zero()), value, 1.0, c.aperture);
    proj.contrastRatio = contrast;
    proj.powerW = power;
    proj.focusDistanceM = c.distance;
    // The plane point seen through panel point c.panel.
    Ray ray = panelRay(proj, c.panel);
    Eigen::Vector3d n = plane.linear().col(2);
    double t = (plane.translation() - ray.origin).dot(n) / ray.direction.dot(n);
    Eigen::Vector3d q = ray.origin + t * ray.direction;
    s.projectors.push_back(proj);
    s.camera = pinholeCamera(pos, q, 16, 16, 0.2);

    RenderSettings rs;
    rs.spp = 16;
    rs.maxDepth = 1;
    RenderResult r = render(s, rs);

    double tr = 1.0 / contrast + (1.0 - 1.0 / contrast) * value;
    double f = proj.focalPx();
    Eigen::Vector3d toLens = pos - q;
    double dist = toLens.norm();
    double cosX = n.dot(toLens) / dist;
    double cosA = proj.worldFromProjector.linear().col(2).dot(-toLens) / dist;
    double e = power * tr * f * f / (1920.0 * 1200.0) * cosX / (std::pow(cosA, 3) * dist * dist);
    double expected = albedo / kPi * e;
    double got = meanCentre(r.radiance, 4);
    EXPECT_NEAR(got / expected, 1.0, 0.01) << "expected " << expected << " got " << got;
    // All of it came from the projector.
    EXPECT_NEAR(meanCentre(r.projectorLight, 4) / got, 1.0, 1e-6);
  }
}

TEST(ProjectorIrradiance, FullWhitePanelEmitsItsPower) {
  // Integrate E over a large plane facing the projector: the flux that lands
  // is the projector power (the panel's whole frustum hits the plane).
  ProjectorModel p = uniformProjector(Transform::Identity(), 1.0, 1.0, 0.0);
  p.contrastRatio = 1e9;
  p.powerW = 3.0;
  p.horizontalFovDeg = 50;
  p.panelWidth = 64;
  p.panelHeight = 40;
  p.clearPanel();
  p.panel.setTo(1.0);
  ProjectorLight light(p);
  // Plane z = 1, sampled on a fine grid over the panel's footprint.
  double f = p.focalPx();
  double xMax = 0.5 * p.panelWidth / f, yMax = 0.5 * p.panelHeight / f;
  int n = 2000;
  double flux = 0, dx = 2 * xMax / n, dy = 2 * yMax / n;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      Eigen::Vector3d x(-xMax + (i + 0.5) * dx, -yMax + (j + 0.5) * dy, 1.0);
      auto e = light.emission(Eigen::Vector3d::Zero(), x);
      double r2 = x.squaredNorm(), cosX = 1.0 / std::sqrt(r2);
      flux += e.intensity * cosX / r2 * dx * dy;
    }
  }
  EXPECT_NEAR(flux / p.powerW, 1.0, 0.005);
}

TEST(ProjectorIrradiance, GridBetweenPixelsIsDarkAndBlackLevelFollowsContrast) {
  ProjectorModel p = uniformProjector(Transform::Identity(), 0.0, 0.64, 0.0);
  p.contrastRatio = 500;
  ProjectorLight light(p);
  // Lit square of side 0.8 px centred in each pixel.
  EXPECT_NEAR(light.panelTransmission({10.5, 20.5}), (1.0 / 500) / 0.64, 1e-12);
  EXPECT_NEAR(light.panelTransmission({10.89, 20.5}), (1.0 / 500) / 0.64, 1e-12);
  EXPECT_EQ(light.panelTransmission({10.95, 20.5}), 0.0);
  EXPECT_EQ(light.panelTransmission({10.5, 20.05}), 0.0);
  EXPECT_EQ(light.panelTransmission({-0.5, 20.5}), 0.0);
  EXPECT_EQ(light.panelTransmission({1920.5, 20.5}), 0.0);
  // Averaged over a pixel the grid only redistributes light: the mean
  // transmission is the panel value's t, whatever the fill factor.
  int n = 1000;
  double sum = 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
      sum += light.panelTransmission({7 + (i + 0.5) / n, 3 + (j + 0.5) / n});
  EXPECT_NEAR(sum / (double(n) * n), 1.0 / 500, 1e-5);
}

// The footprint-averaged panel (RenderSettings::projectorFootprint) against
// the point-sampled panel at 2^17 samples per pixel: the same image within
// 1 % on flat, tilted and curved surfaces, in and out of the projector's
// focus, at fill factors 0.3 to 1. A camera pixel spans ~1.5 projector
// pixels (the datasets' scale), seen from 20 degrees off the projector's
// axis; the panel holds random black, white and grey pixels.
struct FootprintCase {
  const char* name;
  enum { Flat, Tilted, Sphere } surface;
  double fill, aperture, focus;
};

Scene footprintScene(const FootprintCase& c) {
  Scene s;
  const Eigen::Vector3d projPos(0, 0, 1.0);
  Eigen::Vector3d target(0, 0, 0);
  if (c.surface == FootprintCase::Sphere) {
    const double radius = 0.05;
    s.parts.push_back(
        meshPart(makeSphereMesh(radius, 256, 512), Transform::Identity(), LambertianMaterial{0.8}));
    // 30 degrees around the sphere from the projector's view.
    target = radius * Eigen::Vector3d(std::sin(0.5), 0.1, std::cos(0.5)).normalized();
  } else {
    Transform plane = Transform::Identity();
    if (c.surface == FootprintCase::Tilted)
      plane.linear() =
          Eigen::AngleAxisd(50 * kPi / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
    s.parts.push_back(meshPart(makeRectangleMesh(2, 2), plane, LambertianMaterial{0.8}));
  }
  ProjectorModel proj =
      uniformProjector(lookAtTransform(projPos, Eigen::Vector3d::Zero()), 1.0, c.fill, c.aperture);
  proj.focusDistanceM = c.focus;
  proj.contrastRatio = 100;
  Rng rng({11, std::uint64_t(c.fill * 1000)});
  for (int y = 0; y < proj.panelHeight; ++y)
    for (int x = 0; x < proj.panelWidth; ++x) {
      const double u = rng.uniform();
      proj.panel.at<float>(y, x) = u < 1.0 / 3 ? 0.0f : u < 2.0 / 3 ? 1.0f : float(rng.uniform());
    }
  s.projectors.push_back(proj);
  // 1.5 projector pixels (0.38 mm each at 1 m) per camera pixel, 4 x 4 (the reference's 2^17-2^19
  // samples per pixel are the cost).
  const Eigen::Vector3d camPos = target + Eigen::Vector3d(0.34, 0.05, 0.94);
  const double width = 4 * 1.5 * 2 * std::tan(20 * kPi / 180) / 1920 * (projPos - target).norm();
  s.camera = pinholeCamera(camPos, target, 4, 4,
                           2 * std::atan(0.5 * width / (camPos - target).norm()) * 180 / kPi);
  return s;
}

void writeComparison(const std::string& name, const cv::Mat& ref, const cv::Mat& got) {
  const std::filesystem::path dir = std::filesystem::path(PROJMARK_TEST_OUTPUT_DIR) / "renderer";
  std::filesystem::create_directories(dir);
  double mx;
  cv::minMaxLoc(ref, nullptr, &mx);
  cv::Mat diff = 10 * cv::abs(got - ref) + 0, row;
  cv::hconcat(std::vector<cv::Mat>{ref, got, diff}, row);
  cv::Mat out;
  row.convertTo(out, CV_8U, 255.0 / std::max(mx, 1e-12));
  cv::resize(out, out, {}, 16, 16, cv::INTER_NEAREST);
  cv::imwrite((dir / ("footprint_" + name + ".png")).string(), out);
}

TEST(ProjectorFootprint, MatchesThePointSampledPanelWithinOnePercent) {
  const FootprintCase cases[] = {
      {"flat_ff0.3_pinhole", FootprintCase::Flat, 0.3, 0, 1.0},
      {"flat_ff1_pinhole", FootprintCase::Flat, 1.0, 0, 1.0},
      {"tilted_ff0.6_focused", FootprintCase::Tilted, 0.6, 0.003, 1.0},
      {"tilted_ff0.6_defocused", FootprintCase::Tilted, 0.6, 0.003, 0.8},
      {"sphere_ff0.3_pinhole", FootprintCase::Sphere, 0.3, 0, 1.0},
      {"sphere_ff0.85_defocused", FootprintCase::Sphere, 0.85, 0.003, 0.8},
  };
  for (const FootprintCase& c : cases) {
    SCOPED_TRACE(c.name);
    const Scene s = footprintScene(c);
    RenderSettings rs;
    rs.maxDepth = 1;
    rs.aovs = false;
    rs.projectorFootprint = false;
    // 2^17 samples, 2^19 through a defocusing aperture (whose four
    // dimensions of pixel and lens converge slower): renders of the most
    // one render may take (core/limits.h), averaged.
    rs.spp = 1 << 16;
    const int renders = c.aperture > 0 ? 8 : 2;
    RenderResult ref = render(s, rs);
    for (int k = 1; k < renders; ++k) {
      rs.seed = std::uint64_t(k);
      ref.radiance += render(s, rs).radiance;
    }
    ref.radiance *= 1.0 / renders;
    rs.projectorFootprint = true;
    rs.seed = 0;
    rs.spp = c.aperture > 0 ? 4096 : 256;
    const RenderResult got = render(s, rs);
    EXPECT_EQ(got.stats.footprintPointed, 0u);
    EXPECT_GT(got.stats.footprintSamples, 0u);
    const double mean = cv::mean(ref.radiance)[0];
    ASSERT_GT(mean, 0);
    double worst = 0;
    for (int y = 0; y < ref.radiance.rows; ++y)
      for (int x = 0; x < ref.radiance.cols; ++x) {
        const double r = ref.radiance.at<float>(y, x), g = got.radiance.at<float>(y, x);
        worst = std::max(worst, std::abs(g - r) / std::max(r, mean));
      }
    EXPECT_LT(worst, 0.01);
    EXPECT_NEAR(cv::mean(got.radiance)[0] / mean, 1.0, 0.002);
    if (HasFailure()) writeComparison(c.name, ref.radiance, got.radiance);
    std::printf("%s: worst pixel %.4f of max(pixel, mean)\n", c.name, worst);
  }
}

// The footprint estimate with K aperture points (ProjectorLight lensPoints,
// renderer/projector.h) against the sampled point alone, at one surface
// point x at z = 0.8 m whose defocus disc on the panel has radius `discPx`,
// over n x n stratified sampled lens points: both estimators' means and
// the spread of single estimates (the Monte Carlo noise of one sample).
struct ApertureStats {
  double mean1 = 0, meanK = 0, sd1 = 0, sdK = 0, seK = 0;
};
ApertureStats apertureStats(ProjectorModel& m, double discPx, const Eigen::Vector2d& at, int n) {
  const double z = 0.8;
  // r = focal R |1 / z_f - 1 / z|.
  m.focusDistanceM = 1.0 / (1.0 / z - discPx / (m.focalPx() * m.apertureRadiusM));
  const ProjectorLight one(m, 1), many(m, 16);
  const double f = m.focalPx();
  const Eigen::Vector3d x((at.x() - m.cxPx()) / f * z, (at.y() - m.cyPx()) / f * z, z);
  PixelFootprint fp;
  const double px = z / f;  // one panel pixel at z, m: a 1.4 x 1.3 px footprint, sheared
  fp.dpdx = px * Eigen::Vector3d(1.4, 0.35, 0.3);
  fp.dpdy = px * Eigen::Vector3d(-0.25, 1.3, -0.2);
  fp.offset = {0.2, -0.1};
  ApertureStats st;
  // The reference: the sampled point alone on an n x n stratified grid
  // (its estimate is continuous in the lens point: converged to ~1e-4).
  double sq1 = 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector2d d = sampleUnitDisc((i + 0.5) / n, (j + 0.5) / n);
      bool pointed = false;
      const double e1 =
          one.emissionOverFootprint(one.lensPoint(d.x(), d.y()), x, fp, &pointed).intensity;
      EXPECT_FALSE(pointed);
      st.mean1 += e1, sq1 += e1 * e1;
    }
  const double nn = double(n) * n;
  st.mean1 /= nn;
  st.sd1 = std::sqrt(std::max(0.0, sq1 / nn - st.mean1 * st.mean1));
  // K points at independent uniform lens points (the renderer's are
  // scrambled Sobol' points).
  Rng rng({17, std::uint64_t(discPx * 1000), std::uint64_t(at.x() * 100)});
  double sqK = 0;
  const int samples = 2048;
  for (int k = 0; k < samples; ++k) {
    const Eigen::Vector2d d = sampleUnitDisc(rng.uniform(), rng.uniform());
    bool pointed = false;
    const double eK =
        many.emissionOverFootprint(many.lensPoint(d.x(), d.y()), x, fp, &pointed).intensity;
    EXPECT_FALSE(pointed);
    st.meanK += eK, sqK += eK * eK;
  }
  st.meanK /= samples;
  st.sdK = std::sqrt(std::max(0.0, sqK / samples - st.meanK * st.meanK));
  st.seK = st.sdK / std::sqrt(double(samples));
  return st;
}

TEST(ProjectorDefocus, AperturePointsKeepTheMeanAndCutTheLensNoise) {
  for (int kind = 0; kind < 3; ++kind) {
    ProjectorModel m = uniformProjector(Transform::Identity(), 1.0, 0.6, 0.003);
    m.contrastRatio = 100;
    Rng rng({11, 600});
    for (int y = 0; y < m.panelHeight; ++y)
      for (int x = 0; x < m.panelWidth; ++x) {
        float v = 1.0f;
        if (kind == 1) {
          const double u = rng.uniform();
          v = u < 1.0 / 3 ? 0.0f : u < 2.0 / 3 ? 1.0f : float(rng.uniform());
        } else if (kind == 2) {
          v = ((x / 26) + (y / 26)) % 2 ? 1.0f : 0.0f;
        }
        m.panel.at<float>(y, x) = v;
      }
    for (double r : {0.5, 1.0, 2.0, 3.0}) {
      double worst = 0, worstZ = 0, noise1 = 0, noiseK = 0;
      for (int k = 0; k < 8; ++k) {
        const Eigen::Vector2d at(936 + 1.37 * k, 624 + 0.53 * k);
        const ApertureStats st = apertureStats(m, r, at, 128);
        worst = std::max(worst, std::abs(st.meanK / st.mean1 - 1));
        worstZ = std::max(worstZ, std::abs(st.meanK - st.mean1) / std::max(st.seK, 1e-300));
        noise1 += st.sd1 * st.sd1, noiseK += st.sdK * st.sdK;
      }
      const double ratio = std::sqrt(noiseK / noise1);
      SCOPED_TRACE("panel " + std::to_string(kind) + " disc " + std::to_string(r) + " px");
      // 96 comparisons of unbiased estimates: |z| < 4.5 (measured <= 2.6).
      EXPECT_LT(worstZ, 4.5);
      EXPECT_LT(worst, 0.04);
      // A uniform panel takes one point (renderer/projector.h): the same
      // spread (measured 0.996-1.002). Elsewhere measured 0.41 (random),
      // 0.57 (squares) at 0.5 px (2 points), 0.07-0.19 from 1 px on (6-15
      // points).
      if (kind == 0)
        EXPECT_NEAR(ratio, 1.0, 0.05);
      else
        EXPECT_LT(ratio, r < 1 ? 0.75 : 0.3);
      std::printf("panel %d, disc %.1f px: worst mean %.4f (z %.2f), noise K / 1 point %.3f\n",
                  kind, r, worst, worstZ, ratio);
    }
  }
}

// Pinhole projectors and in-focus points (disc under 1 / sqrt(2 pi) px)
// take the sampled point alone: the bytes of lensPoints = 1. A panel of
// constant transmission (fill factor 1) keeps its value at any defocus.
TEST(ProjectorDefocus, OnePointInFocusAndConstantPanelExact) {
  PixelFootprint fp;
  fp.dpdx = {0.0004, 0.0001, 0.0001};
  fp.dpdy = {-0.0001, 0.0005, 0.0};
  fp.offset = {0.3, -0.2};
  for (double aperture : {0.0, 0.003}) {
    ProjectorModel m = uniformProjector(Transform::Identity(), 1.0, 0.6, aperture);
    Rng rng({5});
    for (int y = 0; y < m.panelHeight; ++y)
      for (int x = 0; x < m.panelWidth; ++x) m.panel.at<float>(y, x) = float(rng.uniform());
    m.focusDistanceM = 0.8;
    const ProjectorLight one(m, 1), many(m, 16);
    for (int k = 0; k < 50; ++k) {
      const Eigen::Vector2d d = sampleUnitDisc(rng.uniform(), rng.uniform());
      // z 0.79-0.81: r <= 0.1 px.
      const Eigen::Vector3d x(0.1 * rng.uniform() - 0.05, 0.1 * rng.uniform() - 0.05,
                              0.79 + 0.02 * rng.uniform());
      const auto e1 = one.emissionOverFootprint(one.lensPoint(d.x(), d.y()), x, fp);
      const auto eK = many.emissionOverFootprint(many.lensPoint(d.x(), d.y()), x, fp);
      EXPECT_EQ(e1.intensity, eK.intensity);
      EXPECT_EQ(e1.blackOnly, eK.blackOnly);
    }
  }
  ProjectorModel m = uniformProjector(Transform::Identity(), 0.6, 1.0, 0.005);
  m.focusDistanceM = 0.5;
  const ProjectorLight light(m, 16);
  const double v = m.panel.at<float>(0, 0);  // 0.6 as stored
  Rng rng({6});
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector2d d = sampleUnitDisc(rng.uniform(), rng.uniform());
    const Eigen::Vector3d a = light.lensPoint(d.x(), d.y());
    // z 0.7-0.9: discs of 3-6 px, 16 points.
    const Eigen::Vector3d x(0.1 * rng.uniform() - 0.05, 0.1 * rng.uniform() - 0.05,
                            0.7 + 0.2 * rng.uniform());
    const auto e = light.emissionOverFootprint(a, x, fp);
    // The transmission is the panel's; only the chief ray's cos^3 differs
    // from the pinhole at the sampled point's chief ray.
    const Eigen::Vector3d ax = x - a;
    const double toFocus = (1.0 - a.z() / m.focusDistanceM) / ax.z();
    const double dx = a.x() / m.focusDistanceM + ax.x() * toFocus;
    const double dy = a.y() / m.focusDistanceM + ax.y() * toFocus;
    const double q = 1 + dx * dx + dy * dy;
    const double f = m.focalPx();
    const double expected = m.powerW / (1920.0 * 1200.0) *
                            (1.0 / m.contrastRatio + (1.0 - 1.0 / m.contrastRatio) * v) * f * f *
                            q * std::sqrt(q);
    EXPECT_NEAR(e.intensity / expected, 1.0, 1e-12);
  }
}

// Rendered: a plate under 26-px squares (a binary checkerboard, fill factor
// 0.85) from a projector 1 m away focused at 0.9 m (defocus disc 1.5 panel
// px, 14 aperture points), seen by a pinhole camera at 1.5 projector pixels
// per camera pixel. Two renders with different seeds at 16 spp give the
// Monte Carlo noise per pixel; with 16 aperture points it is measured at
// 0.36 of the sampled point's (the squares' uniform insides take one
// point; 0.22 with aperture points everywhere), and both images agree in
// the mean.
TEST(ProjectorDefocus, RenderedNoiseOnADefocusedPlateDrops) {
  Scene s;
  s.parts.push_back(
      meshPart(makeRectangleMesh(2, 2), Transform::Identity(), LambertianMaterial{0.8}));
  ProjectorModel proj = uniformProjector(
      lookAtTransform(Eigen::Vector3d(0, 0, 1.0), Eigen::Vector3d::Zero()), 1.0, 0.85, 0.005);
  proj.focusDistanceM = 0.9;
  for (int y = 0; y < proj.panelHeight; ++y)
    for (int x = 0; x < proj.panelWidth; ++x)
      proj.panel.at<float>(y, x) = ((x + 7) / 26 + (y + 3) / 26) % 2 ? 1.0f : 0.0f;
  s.projectors.push_back(proj);
  const Eigen::Vector3d target(0.002, 0.001, 0), camPos = target + Eigen::Vector3d(0.3, 0.05, 0.9);
  const int n = 32;
  const double width = n * 1.5 * 2 * std::tan(20 * kPi / 180) / 1920 * 1.0;
  s.camera = pinholeCamera(camPos, target, n, n,
                           2 * std::atan(0.5 * width / (camPos - target).norm()) * 180 / kPi);
  double noise[2], mean[2];
  for (int v = 0; v < 2; ++v) {
    RenderSettings rs;
    rs.maxDepth = 1;
    rs.aovs = false;
    rs.spp = 16;
    rs.projectorLensPoints = v == 0 ? 1 : 16;
    rs.seed = 1;
    const cv::Mat a = render(s, rs).radiance;
    rs.seed = 2;
    const cv::Mat b = render(s, rs).radiance;
    const cv::Mat d = a - b;
    mean[v] = 0.5 * (cv::mean(a)[0] + cv::mean(b)[0]);
    noise[v] = std::sqrt(cv::mean(d.mul(d))[0] / 2) / mean[v];
  }
  std::printf("relative noise at 16 spp: 1 aperture point %.4f, 16 points %.4f (ratio %.3f)\n",
              noise[0], noise[1], noise[1] / noise[0]);
  EXPECT_GT(noise[0], 0.01);  // the case has lens noise to remove
  EXPECT_LT(noise[1] / noise[0], 0.45);
  // Both unbiased: the means agree within their noise (1024 pixels).
  EXPECT_NEAR(mean[1] / mean[0], 1.0, 3 * noise[0] / std::sqrt(double(n * n)) + 1e-3);
}

}  // namespace
}  // namespace projmark
