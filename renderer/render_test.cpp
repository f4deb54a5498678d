// Physics of the integrator as physics: white furnace, fill-factor dark
// fraction, defocus against thin-lens geometry, determinism across thread
// counts. Failing images are written to PROJMARK_TEST_OUTPUT_DIR.
#include "renderer/render.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <vector>

#include "core/error.h"
#include "core/math.h"
#include "renderer/image_output.h"
#include "renderer/microfacet.h"
#include "renderer/microfacet_anisotropic.h"
#include "renderer/ray_observer.h"
#include "renderer/scene_geometry.h"
#include "renderer/test_scenes.h"

namespace projmark {
namespace {

using testing::lookAtTransform;
using testing::meshPart;
using testing::pinholeCamera;
using testing::uniformProjector;

void writeFailure(const std::string& name, const cv::Mat& radiance) {
  std::filesystem::path dir = PROJMARK_TEST_OUTPUT_DIR;
  writePng(dir / (name + ".png"), previewImage(radiance));
  RenderResult r;
  r.radiance = radiance;
  r.projectorLight = radiance;
  r.markerId = cv::Mat(radiance.size(), CV_32SC1, cv::Scalar(-1));
  r.projectorPx = cv::Mat(radiance.size(), CV_32FC2, cv::Scalar::all(0));
  r.depth = cv::Mat(radiance.size(), CV_32FC1, cv::Scalar(0));
  r.normal = cv::Mat(radiance.size(), CV_32FC3, cv::Scalar::all(0));
  writeRenderExr(dir / (name + ".exr"), r);
}

TEST(WhiteFurnace, LambertianSphereInUniformDomeReturnsDomeRadiance) {
  for (double albedo : {1.0, 0.5}) {
    Scene s;
    s.dome.radiance = 2.5;
    s.parts.push_back(
        meshPart(makeSphereMesh(0.5, 96, 192), Transform::Identity(), LambertianMaterial{albedo}));
    s.camera = pinholeCamera({0.3, 0.4, 2.0}, {0, 0, 0}, 48, 48, 25);
    RenderSettings rs;
    rs.spp = 16;
    rs.maxDepth = 4;
    RenderResult r = render(s, rs);
    double sum = 0, worst = 0;
    int n = 0, off = 0;
    for (int y = 0; y < r.radiance.rows; ++y) {
      for (int x = 0; x < r.radiance.cols; ++x) {
        // Pixels whose 3x3 neighbourhood is all sphere: silhouette pixels mix
        // sphere and dome.
        bool interior = y > 0 && x > 0 && y + 1 < r.radiance.rows && x + 1 < r.radiance.cols;
        for (int dy = -1; interior && dy <= 1; ++dy)
          for (int dx = -1; interior && dx <= 1; ++dx)
            interior = std::isfinite(r.depth.at<float>(y + dy, x + dx));
        if (!interior) continue;
        double v = r.radiance.at<float>(y, x) / s.dome.radiance;
        sum += v;
        // One sample lost (1/spp low): its cosine-sampled direction about
        // the interpolated normal fell below the facet (geometric) plane, and
        // the path ends there. The normals of this 96 x 192 sphere differ
        // from the facets' by up to ~1 deg, so a sample is lost with
        // probability ~1e-4: 1-3 of ~2000 pixels x 16 samples.
        if (std::abs(v - albedo * (1.0 - 1.0 / rs.spp)) < 1e-4 * albedo) {
          ++off;
          continue;
        }
        worst = std::max(worst, std::abs(v - albedo));
        ++n;
      }
    }
    ASSERT_GT(n, 500);
    double mean = sum / (n + off);  // every interior pixel, lost samples too
    EXPECT_NEAR(mean, albedo, 0.01 * albedo) << "albedo " << albedo;
    // A convex sphere: every path escapes after one bounce, so each pixel
    // (not only the mean) carries albedo x dome radiance, but for the rare
    // pixel with one sample lost below its facet (at most 0.5% of pixels).
    EXPECT_LT(worst, 0.02 * albedo + 1e-6) << "albedo " << albedo;
    EXPECT_LE(off, n / 200) << "albedo " << albedo;
    if (HasFailure()) writeFailure("white_furnace", r.radiance);
  }
}

TEST(WhiteFurnace, RoughConductorReturnsItsDirectionalAlbedo) {
  // A GGX conductor with F0 = 1 in a uniform dome returns its single-
  // scattering directional albedo (energy lost to multiple scattering between
  // microfacets is not modelled): compare the render at normal incidence with
  // a direct quadrature of f cos over the hemisphere.
  for (double alpha : {0.05, 0.3}) {
    GgxLobe lobe(alpha, 1.0);
    const Eigen::Vector3d wo(0, 0, 1);
    const int nt = 2000, np = 64;
    double albedo = 0;
    for (int i = 0; i < nt; ++i) {
      double th = (i + 0.5) / nt * 0.5 * kPi;
      for (int j = 0; j < np; ++j) {
        double ph = (j + 0.5) / np * 2 * kPi;
        Eigen::Vector3d wi(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
        albedo +=
            lobe.eval(wo, wi) * std::cos(th) * std::sin(th) * (0.5 * kPi / nt) * (2 * kPi / np);
      }
    }
    Scene s;
    s.dome.radiance = 1.0;
    s.parts.push_back(meshPart(makeSphereMesh(0.5, 96, 192), Transform::Identity(),
                               ConductorMaterial{alpha, 1.0}));
    s.camera = pinholeCamera({0, 0, 2.0}, {0, 0, 0}, 33, 33, 1);  // the sphere's centre only
    RenderSettings rs;
    rs.spp = 64;
    RenderResult r = render(s, rs);
    double v = cv::mean(r.radiance)[0];
    EXPECT_NEAR(v / albedo, 1.0, 0.01) << "alpha " << alpha << ": quadrature albedo " << albedo;
    if (alpha == 0.05) {
      EXPECT_GT(albedo, 0.98);
    }
  }
}

// Oriented-roughness white furnace: a flat anisotropic conductor (F0 = 1)
// under a uniform dome, seen at 75 deg, returns its single-scattering
// directional albedo for the view in its tangent frame (a direct
// quadrature), which depends on the tangent's direction; with equal alphas
// it is the isotropic conductor's.
TEST(WhiteFurnace, AnisotropicConductorReturnsItsOrientedAlbedo) {
  const double th = radians(75.0), ph = radians(20.0);
  const Eigen::Vector3d view(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph),
                             std::cos(th));  // towards the camera, world
  auto quadrature = [](auto eval, const Eigen::Vector3d& wo) {
    const int nt = 1500, np = 256;
    double a = 0;
    for (int i = 0; i < nt; ++i) {
      const double t = (i + 0.5) / nt * 0.5 * kPi;
      for (int j = 0; j < np; ++j) {
        const double p = (j + 0.5) / np * 2 * kPi;
        const Eigen::Vector3d wi(std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t));
        a += eval(wo, wi) * std::cos(t) * std::sin(t) * (0.5 * kPi / nt) * (2 * kPi / np);
      }
    }
    return a;
  };
  auto renderPlate = [&](const Material& m) {
    Scene s;
    s.dome.radiance = 1.0;
    s.parts.push_back(meshPart(makeRectangleMesh(4, 4), Transform::Identity(), m));
    s.camera = pinholeCamera(2.0 * view, {0, 0, 0}, 16, 16, 1);
    RenderSettings rs;
    rs.spp = 256;
    return cv::mean(render(s, rs).radiance)[0];
  };
  const double ax = 0.03, ay = 0.7;
  const AnisoGgxLobe lobe(ax, ay, 1.0);
  auto eval = [&](const Eigen::Vector3d& wo, const Eigen::Vector3d& wi) {
    return lobe.eval(wo, wi);
  };
  // Tangent +x: the view's local coordinates are its world ones; tangent +y:
  // s = y, t = n x s = -x.
  const double alongX = quadrature(eval, view);
  const double alongY = quadrature(eval, Eigen::Vector3d(view.y(), -view.x(), view.z()));
  ASSERT_GT(std::abs(alongX - alongY), 0.02) << "the orientation must matter in this view";
  const double rx = renderPlate(AnisotropicConductorMaterial{ax, ay, 1.0, {1, 0, 0}});
  const double ry = renderPlate(AnisotropicConductorMaterial{ax, ay, 1.0, {0, 1, 0}});
  EXPECT_NEAR(rx / alongX, 1.0, 0.01) << "quadrature " << alongX;
  EXPECT_NEAR(ry / alongY, 1.0, 0.01) << "quadrature " << alongY;
  EXPECT_LE(rx, 1.0);
  EXPECT_LE(ry, 1.0);
  const double iso = renderPlate(ConductorMaterial{0.2, 1.0});
  const double anisoEqual = renderPlate(AnisotropicConductorMaterial{0.2, 0.2, 1.0, {1, 1, 0}});
  EXPECT_NEAR(anisoEqual / iso, 1.0, 0.01);
}

// Zoomed camera on a plane lit by a white panel with fill factor 0.8: the
// fraction of dark (grid) pixels is 1 - 0.8.
TEST(FillFactor, DarkFractionOfThePixelGridIsOneMinusFillFactor) {
  const double ff = 0.8;
  Scene s;
  s.parts.push_back(
      meshPart(makeRectangleMesh(4, 4), Transform::Identity(), LambertianMaterial{0.7}));
  Eigen::Vector3d pos(0, 0, 1.0);
  s.projectors.push_back(uniformProjector(lookAtTransform(pos, {0, 0, 0}), 1.0, ff, 0.0));
  const ProjectorModel& p = s.projectors[0];
  // One panel pixel at 1 m is 1 / focalPx metres; show exactly 9 of them
  // across 128 camera pixels (14.2 camera px per panel pixel, not a whole
  // number, so the grid lines fall at every sub-pixel phase).
  double panelPixelM = 1.0 / p.focalPx();
  double widthM = 9 * panelPixelM;
  double hfov = 2.0 * std::atan(0.5 * widthM / 1.0) * 180.0 / kPi;
  s.camera =
      pinholeCamera(pos + Eigen::Vector3d(0.0005, 0.0003, 0), {0.0005, 0.0003, 0}, 128, 128, hfov);
  RenderSettings rs;
  rs.spp = 16;
  rs.maxDepth = 1;
  RenderResult r = render(s, rs);
  // The lit level: the median of the pixels above half the maximum (most of
  // them lie wholly inside a lit square).
  double maxV = 0;
  cv::minMaxLoc(r.radiance, nullptr, &maxV);
  std::vector<float> lit;
  int dark = 0;
  for (auto it = r.radiance.begin<float>(); it != r.radiance.end<float>(); ++it) {
    if (*it >= 0.5 * maxV)
      lit.push_back(*it);
    else
      ++dark;
  }
  std::nth_element(lit.begin(), lit.begin() + lit.size() / 2, lit.end());
  double litLevel = lit[lit.size() / 2];
  // (1) Energy: the window holds exactly 9 x 9 panel periods, so its mean over
  // the lit level is the lit area fraction. Pixel anti-aliasing (16 jittered
  // samples) keeps the mean unbiased; the residual is the Monte Carlo noise
  // of the edge pixels (~0.2% here) and the tilt-free perspective (< 1e-4).
  double byMean = 1.0 - cv::mean(r.radiance)[0] / litLevel;
  EXPECT_NEAR(byMean, 1.0 - ff, 0.005);
  // (2) Counting dark pixels (< half the maximum): the grid lines are
  // (1 - sqrt(0.8)) x 14.2 = 1.5 camera px wide, so a pixel is counted dark
  // when the line covers more than half of it; per line that miscounts by at
  // most ~0.5 px of its 1.5 px (both edges), i.e. up to ~0.03 in area.
  double byCount = double(dark) / r.radiance.total();
  EXPECT_NEAR(byCount, 1.0 - ff, 0.03);
  if (HasFailure()) writeFailure("fill_factor", r.radiance);
}

// Line-spread variance of a projected vertical edge on a plane at distance D
// with the projector focused at z_f: a disc of radius R |D - z_f| / z_f,
// whose line spread has variance rho^2 / 4, added to the in-focus spread.
double edgeSpreadVariance(double apertureRadius, std::string* failName, cv::Mat* image) {
  const double D = 1.0, zf = 0.8;
  Scene s;
  s.parts.push_back(
      meshPart(makeRectangleMesh(4, 4), Transform::Identity(), LambertianMaterial{0.8}));
  Eigen::Vector3d pos(0, 0, D);
  ProjectorModel p = uniformProjector(lookAtTransform(pos, {0, 0, 0}), 0.0, 1.0, apertureRadius);
  p.focusDistanceM = zf;
  p.contrastRatio = 1e9;
  // Left half white: the edge is the vertical line through the optical axis.
  p.panel(cv::Rect(0, 0, p.panelWidth / 2, p.panelHeight)).setTo(1.0);
  s.projectors.push_back(p);
  const double widthM = 0.012;  // 12 mm across 120 px: 0.1 mm per camera pixel
  double hfov = 2.0 * std::atan(0.5 * widthM / D) * 180.0 / kPi;
  s.camera = pinholeCamera(pos, {0, 0, 0}, 120, 24, hfov);
  RenderSettings rs;
  rs.spp = 64;
  rs.maxDepth = 1;
  RenderResult r = render(s, rs);
  *image = r.radiance;
  // Edge spread function: column means; line spread: its derivative.
  std::vector<double> esf(r.radiance.cols, 0);
  for (int x = 0; x < r.radiance.cols; ++x) {
    for (int y = 0; y < r.radiance.rows; ++y) esf[x] += r.radiance.at<float>(y, x);
    esf[x] /= r.radiance.rows;
  }
  double m0 = 0, m1 = 0, m2 = 0, px = widthM / r.radiance.cols;
  for (int x = 0; x + 1 < r.radiance.cols; ++x) {
    double lsf = esf[x] - esf[x + 1];  // bright on the left (camera x right = world -x? sign-free)
    double pos = (x + 1) * px;
    m0 += lsf;
    m1 += lsf * pos;
    m2 += lsf * pos * pos;
  }
  if (std::abs(m0) < 1e-12) return -1;
  double mean = m1 / m0;
  return m2 / m0 - mean * mean;
}

TEST(Defocus, EdgeWidthGrowsWithApertureAsThinLensGeometryPredicts) {
  const double D = 1.0, zf = 0.8;
  std::string name;
  cv::Mat img;
  double base = edgeSpreadVariance(0.0, &name, &img);
  ASSERT_GE(base, 0);
  for (double R : {0.004, 0.008, 0.012}) {
    double v = edgeSpreadVariance(R, &name, &img);
    double rho = R * std::abs(D - zf) / zf;
    double expected = rho * rho / 4.0;
    EXPECT_NEAR((v - base) / expected, 1.0, 0.08)
        << "aperture " << R << ": spread variance " << v << " (in focus " << base
        << "), expected increase " << expected;
    if (HasFailure()) writeFailure("defocus_R" + std::to_string(int(R * 1000)), img);
  }
}

Scene determinismScene() {
  Scene s;
  s.dome.radiance = 0.05;
  s.dome.gradient = 0.5;
  Transform tilt = Transform::Identity();
  tilt.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()).toRotationMatrix();
  s.parts.push_back(
      meshPart(makeRectangleMesh(1, 1), tilt, DiffuseSpecularMaterial{0.4, 0.4, 0.2, 0.8}));
  Transform ball = Transform::Identity();
  ball.translation() = Eigen::Vector3d(0.1, 0.05, 0.08);
  s.parts.push_back(meshPart(makeSphereMesh(0.06, 24, 48), ball, ConductorMaterial{0.2, 0.6}));
  ProjectorModel p = uniformProjector(lookAtTransform({0, 0.2, 1.0}, {0, 0, 0}), 0.2, 0.8, 0.01);
  for (int i = 0; i < 20; ++i) p.panel(cv::Rect(100 + 80 * i, 500, 30, 30)).setTo(1.0);
  s.projectors.push_back(p);
  AreaLamp lamp;
  lamp.worldFromLamp = lookAtTransform({0, 1.0, 0.3}, {0, 0, 0});
  lamp.radiance = 5;
  s.lamps.push_back(lamp);
  s.camera = pinholeCamera({0.3, 0.1, 0.6}, {0, 0, 0}, 64, 40, 50);
  s.camera.fNumber = 4;
  s.camera.focusDistanceM = 0.65;
  s.camera.focalLengthMm = 30;
  return s;
}

// Russian roulette keeps the estimate unbiased where paths are long: the
// inside of a Lambertian sphere (albedo rho) with a cap of area fraction f
// cut away, under a uniform dome L. Every point inside a sphere sees any
// region of it with the form factor (region area) / (sphere area), so the
// dome reaches each wall point through the opening with irradiance pi L f
// and the wall radiance is uniform: with light bounced at most N times
// (maxDepth N), L_wall = rho L f sum_{k<N} (rho (1 - f))^k. The camera looks
// through the opening at the wall.
TEST(RussianRoulette, SphericalCavityMatchesTheClosedFormWithFewerRays) {
  const double rho = 0.8, domeL = 1.5;
  const int rings = 96, segments = 192, cutRings = 32;  // cap to 60 deg from the pole
  TriangleMesh full = makeSphereMesh(0.5, rings, segments);
  TriangleMesh cavity = full;
  cavity.indices.clear();
  double removed = 0, total = 0;
  // Triangles are emitted ring by ring (renderer/mesh.cpp): ring i holds
  // the triangles whose first vertex lies on latitude ring i.
  for (std::size_t t = 0; t < full.triangleCount(); ++t) {
    const std::uint32_t* v = &full.indices[3 * t];
    const Eigen::Vector3f &a = full.positions[v[0]], &b = full.positions[v[1]],
                          &c = full.positions[v[2]];
    const double area = 0.5 * double((b - a).cross(c - a).norm());
    total += area;
    const int ring = int(std::min({v[0], v[1], v[2]}) / std::uint32_t(segments + 1));
    if (ring < cutRings) {
      removed += area;
      continue;
    }
    cavity.indices.insert(cavity.indices.end(), {v[0], v[1], v[2]});
  }
  const double f = removed / total;  // the opening's share (~0.25)
  ASSERT_NEAR(f, 0.25, 0.01);
  Scene s;
  s.dome.radiance = domeL;
  // The sphere's pole (+y) turned to +z, toward the camera.
  Transform pose(Eigen::AngleAxisd(0.5 * kPi, Eigen::Vector3d::UnitX()));
  s.parts.push_back(meshPart(cavity, pose, LambertianMaterial{rho}));
  // 18 deg across from 2 m: every pixel looks through the opening (radius
  // 0.43 m at z = 0.25) at the far wall.
  s.camera = pinholeCamera({0, 0, 2.0}, {0, 0, 0}, 64, 64, 18);
  RenderSettings rs;
  rs.spp = 64;
  rs.maxDepth = 8;
  double sum = 0, q = 1;
  for (int k = 0; k < rs.maxDepth; ++k, q *= rho * (1 - f)) sum += q;
  const double expected = rho * domeL * f * sum;
  std::uint64_t rays[2] = {0, 0};
  for (bool rr : {false, true}) {
    rs.russianRoulette = rr;
    RenderResult r = render(s, rs);
    ASSERT_TRUE(std::isfinite(r.depth.at<float>(0, 0)));
    ASSERT_TRUE(std::isfinite(r.depth.at<float>(63, 63)));
    cv::Scalar mean, sd;
    cv::meanStdDev(r.radiance, mean, sd);
    const double stderrMean = sd[0] / std::sqrt(double(r.radiance.total()));
    EXPECT_NEAR(mean[0], expected, 0.01 * expected)
        << "roulette " << rr << ", standard error " << stderrMean;
    EXPECT_LT(stderrMean, 0.004 * expected) << "roulette " << rr;
    rays[rr] = r.stats.intersectRays + r.stats.shadowRays;
    std::printf(
        "cavity, roulette %d: mean %.5f (closed form %.5f, standard error %.5f), %llu rays\n",
        int(rr), mean[0], expected, stderrMean, (unsigned long long)rays[rr]);
    if (rr) {
      EXPECT_GT(r.stats.rouletteStops, 0u);
    } else {
      EXPECT_EQ(r.stats.rouletteStops, 0u);
    }
    if (HasFailure()) writeFailure(rr ? "cavity_roulette" : "cavity", r.radiance);
  }
  // Long paths (rho (1 - f) = 0.6 per bounce) are where roulette saves rays.
  EXPECT_LT(double(rays[1]), 0.8 * double(rays[0]));
}

bool sameBytes(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() &&
         std::memcmp(a.data, b.data, a.total() * a.elemSize()) == 0;
}

// Every image of two results, byte for byte (projectorPx holds NaNs: bytes,
// not values).
void expectSameImages(const RenderResult& a, const RenderResult& b) {
  EXPECT_TRUE(sameBytes(a.radiance, b.radiance));
  EXPECT_TRUE(sameBytes(a.projectorLight, b.projectorLight));
  EXPECT_TRUE(sameBytes(a.markerId, b.markerId));
  EXPECT_TRUE(sameBytes(a.projectorPx, b.projectorPx));
  EXPECT_TRUE(sameBytes(a.depth, b.depth));
  EXPECT_TRUE(sameBytes(a.normal, b.normal));
}

TEST(Determinism, SameSeedSameBytesOnOneAndTwoThreads) {
  Scene s = determinismScene();
  RenderSettings rs;
  rs.spp = 4;
  rs.seed = 42;
  rs.threads = 1;
  RenderResult a = render(s, rs);
  rs.threads = 2;
  RenderResult b = render(s, rs);
  expectSameImages(a, b);
  EXPECT_GT(cv::sum(a.radiance)[0], 0);
  rs.seed = 43;
  RenderResult c = render(s, rs);
  EXPECT_FALSE(sameBytes(a.radiance, c.radiance));
  rs.seed = 42;
  rs.imageIndex = 1;
  RenderResult d = render(s, rs);
  EXPECT_FALSE(sameBytes(a.radiance, d.radiance));
}

// An observer sees every render's ray counts and, when it asks, the rays of
// every n-th pixel; the images are the same bytes with it as without.
class CountingObserver final : public RayObserver {
 public:
  explicit CountingObserver(int stride) : stride_(stride) {}
  int recordStride() override { return stride_; }
  void rendered(const RenderStats& stats, RayLog&& log) override {
    ++renders;
    rays += stats.intersectRays + stats.shadowRays;
    for (const auto& t : log.perTile) recorded += t.size();
    hasScene = log.scene != nullptr;
  }
  int renders = 0;
  std::uint64_t rays = 0, recorded = 0;
  bool hasScene = false;

 private:
  int stride_;
};

TEST(Determinism, RayObserverSeesTheRaysAndChangesNoByte) {
  Scene s = determinismScene();
  RenderSettings rs;
  rs.spp = 4;
  rs.seed = 42;
  const RenderResult plain = render(s, rs);
  CountingObserver all(1), none(0);
  rs.observer = &all;
  const RenderResult seen = render(s, rs);
  expectSameImages(plain, seen);
  EXPECT_EQ(all.renders, 1);
  EXPECT_EQ(all.rays, seen.stats.intersectRays + seen.stats.shadowRays);
  EXPECT_EQ(all.recorded, all.rays);  // stride 1: every pixel's rays
  EXPECT_TRUE(all.hasScene);
  rs.observer = &none;
  const RenderResult counted = render(s, rs);
  expectSameImages(plain, counted);
  EXPECT_EQ(none.rays, all.rays);
  EXPECT_EQ(none.recorded, 0u);
}

TEST(Determinism, RenderIntoReusesItsBuffersAndGivesRendersBytes) {
  Scene s = determinismScene();
  SceneGeometry geometry(s);
  RenderSettings rs;
  rs.spp = 2;
  rs.seed = 7;
  RenderResult reused;
  renderInto(s, geometry, rs, reused);
  const uchar* radiance = reused.radiance.data;
  const uchar* depth = reused.depth.data;
  rs.seed = 8;
  renderInto(s, geometry, rs, reused);
  EXPECT_EQ(reused.radiance.data, radiance);
  EXPECT_EQ(reused.depth.data, depth);
  RenderResult fresh = render(s, geometry, rs);
  expectSameImages(reused, fresh);
  EXPECT_EQ(reused.stats.intersectRays, fresh.stats.intersectRays);
}

// RenderSettings::blackLevelRayRate: Russian roulette on the projector rays
// that carry only its black level. A Lambertian plane under a projector
// whose panel is white on the left half and 0 on the right, with a black
// level of 1/50 so that the right half is well above zero.
Scene blackLevelScene() {
  Scene s;
  s.parts.push_back(
      meshPart(makeRectangleMesh(4, 4), Transform::Identity(), LambertianMaterial{0.7}));
  Eigen::Vector3d pos(0, 0, 1.0);
  ProjectorModel p = uniformProjector(lookAtTransform(pos, {0, 0, 0}), 0.0, 1.0, 0.005);
  p.contrastRatio = 50;
  p.panel(cv::Rect(0, 0, p.panelWidth / 2, p.panelHeight)).setTo(1.0);
  s.projectors.push_back(p);
  s.camera = pinholeCamera(pos + Eigen::Vector3d(0.05, 0, 0), {0, 0, 0}, 96, 32, 6);
  return s;
}

TEST(BlackLevelRoulette, UnbiasedOnTheBlackLevelAndNoChangeWhereThePanelIsLit) {
  const Scene s = blackLevelScene();
  RenderSettings rs;
  rs.spp = 64;
  rs.maxDepth = 1;
  rs.seed = 7;
  const RenderResult all = render(s, rs);
  rs.blackLevelRayRate = 0.125;
  const RenderResult rr = render(s, rs);
  EXPECT_EQ(all.stats.blackLevelSkipped, 0u);
  // Every black-level candidate is traced or skipped; nothing else changes.
  EXPECT_EQ(rr.stats.byDepth[0].projectorShadow + rr.stats.blackLevelSkipped,
            all.stats.byDepth[0].projectorShadow);
  // Find the panel's edge in the image: the columns whose every pixel is
  // lit above the black level are left of it (x < edge).
  const cv::Mat& a = all.radiance;
  const cv::Mat& b = rr.radiance;
  const double white = a.at<float>(a.rows / 2, 0);
  int edge = 0;
  while (edge < a.cols && a.at<float>(a.rows / 2, edge) > 0.5 * white) ++edge;
  ASSERT_GT(edge, 20);
  ASSERT_LT(edge, a.cols - 20);
  // Lit pixels (a few columns from the edge, where defocus and the pixel
  // footprint end) draw no roulette number: the same bytes.
  const cv::Rect lit(0, 0, edge - 4, a.rows), black(edge + 4, 0, a.cols - edge - 4, a.rows);
  EXPECT_TRUE(sameBytes(a(lit).clone(), b(lit).clone()));
  // Black-level pixels: the same mean within 4 standard errors of the
  // per-pixel differences, and about 7/8 of their rays skipped.
  double sumA = 0, sumD = 0, sumD2 = 0;
  for (int y = black.y; y < black.y + black.height; ++y)
    for (int x = black.x; x < black.x + black.width; ++x) {
      const double d = double(b.at<float>(y, x)) - a.at<float>(y, x);
      sumA += a.at<float>(y, x);
      sumD += d;
      sumD2 += d * d;
    }
  const double n = double(black.area());
  const double meanA = sumA / n, meanD = sumD / n;
  const double se = std::sqrt(std::max(0.0, sumD2 / n - meanD * meanD) / (n - 1));
  EXPECT_GT(meanA, 0.005 * white);  // the black level is 1/50 of white
  EXPECT_GT(se, 0);                 // the roulette does add noise there
  EXPECT_LT(std::abs(meanD), 4 * se) << "black-level mean " << meanA << ", difference " << meanD;
  const double candidates = double(all.stats.byDepth[0].projectorShadow);
  const double skipped = double(rr.stats.blackLevelSkipped);
  // The black columns hold most of the candidates; 7/8 of theirs go.
  EXPECT_GT(skipped, 0.875 * candidates * (black.width - 8.0) / a.cols);
  EXPECT_LT(skipped, 0.875 * candidates * (a.cols - edge + 4.0) / a.cols);
  if (HasFailure()) {
    writeFailure("black_level_all", a);
    writeFailure("black_level_roulette", b);
  }
  rs.blackLevelRayRate = 0;
  EXPECT_THROW(render(s, rs), InputError);
  rs.blackLevelRayRate = 1.5;
  EXPECT_THROW(render(s, rs), InputError);
}

// Adaptive sampling keeps sample k's random stream and the sample-order
// sum: a pixel that never stops has the fixed-spp bytes (here no sensor
// noise, sigma = 0: no pixel may stop), and one that stops at minSpp has
// the bytes of the spp = minSpp render (here a huge noise floor).
TEST(AdaptiveSampling, NeverMetCriterionGivesTheFixedSppBytes) {
  Scene s = determinismScene();
  RenderSettings rs;
  rs.spp = 16;
  rs.seed = 5;
  RenderResult fixed = render(s, rs);
  rs.adaptive.minSpp = 4;  // checked after 4, 8 and 12 samples
  RenderResult adaptive = render(s, rs);
  expectSameImages(fixed, adaptive);
  EXPECT_EQ(adaptive.stats.cameraSamples, 64u * 40u * 16u);
  EXPECT_EQ(adaptive.stats.cameraSamples, fixed.stats.cameraSamples);
  EXPECT_EQ(adaptive.stats.intersectRays, fixed.stats.intersectRays);
  EXPECT_EQ(adaptive.stats.shadowRays, fixed.stats.shadowRays);
}

TEST(AdaptiveSampling, HugeNoiseFloorStopsEveryPixelAtMinSpp) {
  Scene s = determinismScene();
  RenderSettings rs;
  rs.spp = 4;
  rs.seed = 5;
  RenderResult four = render(s, rs);
  rs.spp = 16;
  rs.adaptive.minSpp = 4;
  rs.adaptive.varConst = 1e30;
  RenderResult adaptive = render(s, rs);
  expectSameImages(four, adaptive);
  EXPECT_EQ(adaptive.stats.cameraSamples, 64u * 40u * 4u);
  EXPECT_EQ(adaptive.stats.intersectRays, four.stats.intersectRays);
  // Shot-noise-like floor alone (varPerRadiance) stops them too.
  rs.adaptive.varConst = 0;
  rs.adaptive.varPerRadiance = 1e30;
  RenderResult shot = render(s, rs);
  EXPECT_TRUE(sameBytes(shot.radiance, four.radiance));
  EXPECT_EQ(shot.stats.cameraSamples, 64u * 40u * 4u);
}

// A floor at which some pixels stop early and others run to spp: the same
// bytes and sample counts on 1 and 2 threads.
TEST(AdaptiveSampling, OneAndTwoThreadsGiveTheSameBytes) {
  Scene s = determinismScene();
  RenderSettings rs;
  rs.spp = 16;
  rs.seed = 9;
  rs.adaptive.minSpp = 4;
  rs.adaptive.varPerRadiance = 0.02;
  rs.threads = 1;
  RenderResult a = render(s, rs);
  rs.threads = 2;
  RenderResult b = render(s, rs);
  expectSameImages(a, b);
  EXPECT_EQ(a.stats.cameraSamples, b.stats.cameraSamples);
  EXPECT_EQ(a.stats.intersectRays, b.stats.intersectRays);
  const std::uint64_t full = 64u * 40u * 16u;
  EXPECT_LT(a.stats.cameraSamples, full * 9 / 10) << "too few pixels stopped early";
  EXPECT_GT(a.stats.cameraSamples, full * 3 / 10) << "too many pixels stopped at minSpp";
}

TEST(AdaptiveSampling, BadSettingsAreInputErrors) {
  Scene s = determinismScene();
  RenderSettings rs;
  rs.spp = 4;
  rs.adaptive.minSpp = -1;
  EXPECT_THROW(render(s, rs), InputError);
  rs.adaptive.minSpp = 4;
  rs.adaptive.varConst = -1;
  EXPECT_THROW(render(s, rs), InputError);
  rs.adaptive.varConst = 0;
  rs.adaptive.tolerance = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(render(s, rs), InputError);
}

// AdaptiveSampling::markerTolerance / markerSpp: with a noise floor that
// stops every other pixel at minSpp, marker pixels (markerId >= 0) held to a
// tolerance they cannot meet run on to markerSpp, so each has the bytes of
// the markerSpp render and the rest those of the minSpp render; the AOVs do
// not change. Per pixel and per 4 x 4 block (a block holding a marker
// pixel is a marker block), on 1 and 2 threads.
TEST(AdaptiveSampling, MarkerPixelsRunToMarkerSppAgainstTheirOwnTolerance) {
  Scene s = determinismScene();
  ProjectorModel& p = s.projectors[0];
  p.markerIds = cv::Mat(p.panel.size(), CV_32SC1, cv::Scalar(-1));
  for (int i = 0; i < 20; ++i) p.markerIds(cv::Rect(100 + 80 * i, 500, 30, 30)).setTo(i);
  RenderSettings rs;
  rs.seed = 13;
  rs.spp = 32;
  const RenderResult many = render(s, rs);
  rs.spp = 4;
  const RenderResult four = render(s, rs);
  const cv::Mat marker = many.markerId >= 0;
  const int markers = cv::countNonZero(marker);
  ASSERT_GE(markers, 8);
  ASSERT_LT(markers, 64 * 40 / 4);
  for (AdaptiveCriterion criterion :
       {AdaptiveCriterion::SampleVariance, AdaptiveCriterion::NetHalves}) {
    rs.spp = 8;
    rs.adaptive.minSpp = 4;
    rs.adaptive.criterion = criterion;
    rs.adaptive.varConst = 1e30;          // every pixel meets tolerance 0.5 at once
    rs.adaptive.markerTolerance = 1e-30;  // no marker pixel with any variance meets this
    rs.adaptive.markerSpp = 32;
    const bool blocks = criterion == AdaptiveCriterion::NetHalves;
    for (int threads : {1, 2}) {
      rs.threads = threads;
      const RenderResult r = render(s, rs);
      int wrong = 0;
      for (int y = 0; y < 40; ++y)
        for (int x = 0; x < 64; ++x) {
          bool inMarkerBlock = marker.at<std::uint8_t>(y, x) != 0;
          if (blocks) {
            const cv::Rect b(x / 4 * 4, y / 4 * 4, 4, 4);
            inMarkerBlock = cv::countNonZero(marker(b & cv::Rect(0, 0, 64, 40))) > 0;
          }
          const RenderResult& ref = inMarkerBlock ? many : four;
          wrong += r.radiance.at<float>(y, x) != ref.radiance.at<float>(y, x);
        }
      EXPECT_EQ(wrong, 0) << (blocks ? "blocks, " : "pixels, ") << threads << " threads";
      EXPECT_TRUE(sameBytes(r.markerId, many.markerId));
      EXPECT_TRUE(sameBytes(r.depth, many.depth));
      EXPECT_GT(r.stats.cameraSamples, 64u * 40u * 4u + std::uint64_t(markers) * 20u);
      if (HasFailure()) writeFailure("marker_spp", r.radiance);
    }
  }
  // Off (0, 0): the bytes of the plain adaptive render.
  rs.adaptive.criterion = AdaptiveCriterion::SampleVariance;
  rs.adaptive.markerTolerance = 0;
  rs.adaptive.markerSpp = 0;
  RenderResult off = render(s, rs);
  EXPECT_TRUE(sameBytes(off.radiance, four.radiance));
  rs.adaptive.markerSpp = -1;
  EXPECT_THROW(render(s, rs), InputError);
  rs.adaptive.markerSpp = 0;
  rs.adaptive.markerTolerance = -1;
  EXPECT_THROW(render(s, rs), InputError);
}

// RenderSettings::sampleCap: a pixel with cap v > 0 has the bytes of the
// spp = min(v, spp) render, a pixel with cap 0 those of the spp render, and
// the camera samples add up pixel by pixel (determinismScene's 64 x 40).
TEST(SampleCap, CappedPixelsHaveTheBytesOfTheirCapsRender) {
  Scene s = determinismScene();
  RenderSettings rs;
  rs.seed = 11;
  rs.spp = 16;
  const RenderResult full = render(s, rs);
  rs.spp = 8;
  const RenderResult eight = render(s, rs);
  rs.spp = 4;
  const RenderResult four = render(s, rs);
  rs.spp = 16;
  cv::Mat cap(40, 64, CV_8UC1, cv::Scalar(0));
  cap(cv::Rect(0, 0, 20, 40)).setTo(4);
  cap(cv::Rect(20, 0, 10, 40)).setTo(8);
  cap(cv::Rect(30, 0, 5, 40)).setTo(255);  // above spp: spp
  rs.sampleCap = cap;
  std::uint64_t expected = 0;
  for (int threads : {1, 2}) {
    rs.threads = threads;
    const RenderResult r = render(s, rs);
    expected = 0;
    int wrong = 0;
    for (int y = 0; y < 40; ++y)
      for (int x = 0; x < 64; ++x) {
        const int c = cap.at<std::uint8_t>(y, x);
        const RenderResult& ref = c == 4 ? four : c == 8 ? eight : full;
        expected += c == 4 ? 4 : c == 8 ? 8 : 16;
        wrong += r.radiance.at<float>(y, x) != ref.radiance.at<float>(y, x) ||
                 r.projectorLight.at<float>(y, x) != ref.projectorLight.at<float>(y, x);
      }
    EXPECT_EQ(wrong, 0) << threads << " threads";
    EXPECT_EQ(r.stats.cameraSamples, expected) << threads << " threads";
    EXPECT_TRUE(sameBytes(r.markerId, full.markerId));  // AOVs do not depend on the samples
    EXPECT_TRUE(sameBytes(r.depth, full.depth));
  }
  EXPECT_LT(expected, full.stats.cameraSamples);
}

// With AdaptiveCriterion::NetHalves the 4 x 4 blocks share the largest cap
// of their pixels: one uncapped pixel gives its whole block spp samples.
TEST(SampleCap, NetHalvesBlockTakesTheLargestCapOfItsPixels) {
  Scene s = determinismScene();
  RenderSettings rs;
  rs.seed = 12;
  rs.spp = 16;
  const RenderResult full = render(s, rs);
  rs.spp = 4;
  const RenderResult four = render(s, rs);
  rs.spp = 16;
  rs.adaptive.minSpp = 8;  // sigma = 0: no block stops on its error
  rs.adaptive.criterion = AdaptiveCriterion::NetHalves;
  rs.sampleCap = cv::Mat(40, 64, CV_8UC1, cv::Scalar(4));
  rs.sampleCap.at<std::uint8_t>(5, 6) = 0;  // block (4..7, 4..7)
  const RenderResult r = render(s, rs);
  int wrong = 0;
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 64; ++x) {
      const bool block = x >= 4 && x < 8 && y >= 4 && y < 8;
      wrong += r.radiance.at<float>(y, x) != (block ? full : four).radiance.at<float>(y, x);
    }
  EXPECT_EQ(wrong, 0);
  EXPECT_EQ(r.stats.cameraSamples, (64u * 40u - 16u) * 4u + 16u * 16u);
}

TEST(SampleCap, WrongSizeOrTypeIsAnInputError) {
  Scene s = determinismScene();
  RenderSettings rs;
  rs.spp = 4;
  rs.sampleCap = cv::Mat(40, 63, CV_8UC1, cv::Scalar(1));
  EXPECT_THROW(render(s, rs), InputError);
  rs.sampleCap = cv::Mat(40, 64, CV_32SC1, cv::Scalar(1));
  EXPECT_THROW(render(s, rs), InputError);
  rs.sampleCap = cv::Mat(40, 64, CV_8UC1, cv::Scalar(1));
  EXPECT_NO_THROW(render(s, rs));
}

TEST(Aovs, MarkerIdDepthAndProjectorPixelOfThePrimaryHit) {
  Scene s;
  s.parts.push_back(
      meshPart(makeRectangleMesh(4, 4), Transform::Identity(), LambertianMaterial{0.5}));
  Eigen::Vector3d pos(0, 0, 1.0);
  ProjectorModel p = uniformProjector(lookAtTransform(pos, {0, 0, 0}), 0.0, 1.0, 0.0);
  // Marker 7 covers the panel's centre region.
  p.panel(cv::Rect(900, 550, 120, 100)).setTo(1.0);
  p.markerIds(cv::Rect(900, 550, 120, 100)).setTo(7);
  s.projectors.push_back(p);
  s.camera = pinholeCamera(pos, {0, 0, 0}, 41, 41, 10);  // pixel (20, 20) on the axis
  RenderSettings rs;
  rs.spp = 2;
  RenderResult r = render(s, rs);
  EXPECT_EQ(r.markerId.at<int>(20, 20), 7);
  EXPECT_EQ(r.markerId.at<int>(0, 0), -1);
  EXPECT_NEAR(r.depth.at<float>(20, 20), 1.0, 1e-4);
  cv::Vec2f uv = r.projectorPx.at<cv::Vec2f>(20, 20);
  EXPECT_NEAR(uv[0], 960, 2.0);
  EXPECT_NEAR(uv[1], 600, 2.0);
  cv::Vec3f n = r.normal.at<cv::Vec3f>(20, 20);
  EXPECT_NEAR(n[2], 1.0, 1e-5);
  EXPECT_GT(r.radiance.at<float>(20, 20), 100 * r.radiance.at<float>(0, 0));
}

// RenderSettings::aovs off: the radiance and projectorLight bytes of the
// render with AOVs, no AOV ray traced or counted, and every AOV image at
// its documented "no hit" value, also in a reused result whose AOVs had
// hits (renderInto must overwrite them).
TEST(Aovs, OffKeepsTheRadianceBytesAndFillsTheNoHitValues) {
  // determinismScene: a tilted plate, a sphere, a lamp, a dome and a panel
  // with lit squares and a marker id map, so the AOVs have hits and ids.
  Scene s = determinismScene();
  s.projectors[0].markerIds(cv::Rect(0, 400, 1920, 300)).setTo(3);
  SceneGeometry geometry(s);
  for (int threads : {1, 2}) {
    RenderSettings rs;
    rs.spp = 4;
    rs.seed = 9;
    rs.threads = threads;
    RenderResult reused;
    renderInto(s, geometry, rs, reused);
    const RenderResult on = render(s, geometry, rs);
    const std::uint64_t pixels = on.radiance.total();
    // The AOVs of the render with them are not all "no hit".
    double lo, hi;
    cv::minMaxLoc(on.markerId, &lo, &hi);
    ASSERT_EQ(hi, 3) << "no marker id in the test scene's AOV";
    ASSERT_LT(cv::countNonZero(on.depth == std::numeric_limits<float>::infinity()), int(pixels));
    ASSERT_GE(on.stats.aovRays, pixels);

    rs.aovs = false;
    renderInto(s, geometry, rs, reused);
    const RenderResult& off = reused;
    EXPECT_TRUE(sameBytes(off.radiance, on.radiance)) << threads;
    EXPECT_TRUE(sameBytes(off.projectorLight, on.projectorLight)) << threads;
    EXPECT_EQ(cv::countNonZero(off.markerId != -1), 0);
    std::vector<cv::Mat> uv;
    cv::split(off.projectorPx, uv);
    for (const cv::Mat& c : uv) EXPECT_EQ(cv::countNonZero(c == c), 0) << "a non-NaN panel px";
    EXPECT_EQ(cv::countNonZero(off.depth != std::numeric_limits<float>::infinity()), 0);
    EXPECT_EQ(cv::countNonZero(off.normal.reshape(1) != 0), 0);
    EXPECT_EQ(off.stats.aovRays, 0u);
    // The rays saved are exactly the AOV rays: one chief ray per pixel,
    // the rest projector visibility rays.
    EXPECT_EQ(off.stats.intersectRays, on.stats.intersectRays - pixels);
    EXPECT_EQ(off.stats.shadowRays, on.stats.shadowRays - (on.stats.aovRays - pixels));
    EXPECT_EQ(off.stats.cameraSamples, on.stats.cameraSamples);
    // And a fresh result: the same bytes as the reused one.
    const RenderResult fresh = render(s, geometry, rs);
    expectSameImages(fresh, reused);
  }
}

}  // namespace
}  // namespace projmark
