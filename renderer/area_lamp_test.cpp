// Rectangular lamps as geometry in the traced scene: seen directly by the
// camera, reflected by a specular plane with NEE + MIS as by BSDF sampling
// alone, their irradiance against the closed form, and shadows cast onto a
// floor by a part and by another lamp (lamps occlude).
#include "renderer/area_lamp.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/math.h"
#include "renderer/render.h"
#include "renderer/scene_geometry.h"
#include "renderer/test_scenes.h"
#include "renderer/trace_scene.h"

namespace projmark {
namespace {

using testing::lookAtTransform;
using testing::meshPart;
using testing::pinholeCamera;

AreaLamp lamp(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double w, double h,
              double radiance) {
  AreaLamp l;
  l.worldFromLamp = lookAtTransform(from, to);  // +z (emitting side) toward `to`
  l.widthM = w;
  l.heightM = h;
  l.radiance = radiance;
  return l;
}

double meanOf(const cv::Mat& m, const cv::Rect& r) {
  return cv::mean(m(r))[0];
}

TEST(AreaLampGeometry, CameraSeesTheLampsRadianceAndNotItsBack) {
  Scene s;
  s.dome.radiance = 0.1;
  Transform behind = Transform::Identity();
  behind.translation() = Eigen::Vector3d(0, 0, -0.5);
  s.parts.push_back(meshPart(makeRectangleMesh(2, 2), behind, LambertianMaterial{0.5}));
  s.lamps.push_back(lamp({0, 0, 0}, {0, 0, 1}, 0.4, 0.4, 3.0));
  // 10 deg across at 1 m: every pixel sees the lamp's front.
  s.camera = pinholeCamera({0, 0, 1}, {0, 0, 0}, 32, 32, 10);
  RenderSettings rs;
  rs.spp = 4;
  RenderResult r = render(s, rs);
  double lo, hi;
  cv::minMaxLoc(r.radiance, &lo, &hi);
  EXPECT_NEAR(lo, 3.0, 0.01 * 3.0);
  EXPECT_NEAR(hi, 3.0, 0.01 * 3.0);
  // The lamp hides the part: no part AOVs.
  EXPECT_TRUE(std::isinf(r.depth.at<float>(16, 16)));
  EXPECT_EQ(r.markerId.at<int>(16, 16), -1);

  // From between the lamp and the part, looking at the lamp's back (the
  // housing): black, and the dome behind it is hidden.
  s.camera = pinholeCamera({0, 0, -0.2}, {0, 0, 1}, 32, 32, 10);
  r = render(s, rs);
  cv::minMaxLoc(r.radiance, &lo, &hi);
  EXPECT_EQ(hi, 0.0);
}

// Per-pixel variance of a render from two seeds: E[(a - b)^2] = 2 var.
double varianceOfMean(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat d = a - b;
  double sum2 = cv::sum(d.mul(d))[0];
  double n = double(a.total());
  return sum2 / 2.0 / (n * n);  // variance of the image mean of one render
}

TEST(AreaLampGeometry, SpecularReflectionWithMisMatchesBsdfSamplingAlone) {
  // A GGX conductor reflects a small lamp into the camera; direct light only.
  // NEE + MIS (power heuristic) and BSDF sampling alone are both unbiased, so
  // their image means must agree within the Monte Carlo error: 4 standard
  // errors (estimated from two seeds of each), and at most 2%.
  for (double alpha : {0.05, 0.3}) {
    SCOPED_TRACE("roughness " + std::to_string(alpha));
    Scene s;
    s.parts.push_back(
        meshPart(makeRectangleMesh(2, 2), Transform::Identity(), ConductorMaterial{alpha, 0.9}));
    s.lamps.push_back(lamp({0, 0.3, 0.5}, {0, 0, 0}, 0.1, 0.1, 10.0));
    s.camera = pinholeCamera({0, -0.3, 0.5}, {0, 0, 0}, 48, 48, 20);  // the mirror image
    RenderSettings rs;
    rs.spp = 128;
    rs.maxDepth = 1;
    cv::Mat mis[2], ref[2];
    for (int k = 0; k < 2; ++k) {
      rs.seed = 10 + k;
      rs.lampNextEvent = true;
      mis[k] = render(s, rs).radiance;
      rs.lampNextEvent = false;
      ref[k] = render(s, rs).radiance;
    }
    const double mMis = 0.5 * (cv::mean(mis[0])[0] + cv::mean(mis[1])[0]);
    const double mRef = 0.5 * (cv::mean(ref[0])[0] + cv::mean(ref[1])[0]);
    const double se =
        std::sqrt(0.5 * varianceOfMean(mis[0], mis[1]) + 0.5 * varianceOfMean(ref[0], ref[1]));
    ASSERT_GT(mRef, 0.01);  // the highlight is in view
    EXPECT_LT(std::abs(mMis - mRef), 4 * se) << "mis " << mMis << " bsdf-only " << mRef;
    EXPECT_LT(std::abs(mMis - mRef), 0.02 * mRef) << "se " << se;
    // The highlight's peak is the lamp's radiance times about f0.
    double hi;
    cv::minMaxLoc(mis[0], nullptr, &hi);
    if (alpha < 0.1) {
      EXPECT_GT(hi, 0.5 * 0.9 * 10.0);
    }
  }
}

// Irradiance at a point on the axis of a parallel rectangle of half-sides
// (a, b) at height c with radiance L: four corner view factors (Howell's
// catalogue, C-11), E = pi L F.
double rectangleIrradiance(double a, double b, double c, double L) {
  const double A = a / c, B = b / c;
  const double sa = std::sqrt(1 + A * A), sb = std::sqrt(1 + B * B);
  const double F = (A / sa * std::atan(B / sa) + B / sb * std::atan(A / sb)) / (2 * kPi);
  return kPi * L * 4 * F;
}

// A 3 x 3 m Lambertian floor of albedo 0.5 under a 0.2 x 0.3 m lamp of
// radiance 20 at 1 m, seen from 0.85 m (64 x 64 px), and the floor radiance
// the closed form predicts at the origin.
constexpr double kFloorAlbedo = 0.5, kLampRadiance = 20.0;
Scene lampOverFloorScene() {
  Scene s;
  s.parts.push_back(
      meshPart(makeRectangleMesh(3, 3), Transform::Identity(), LambertianMaterial{kFloorAlbedo}));
  s.lamps.push_back(lamp({0, 0, 1.0}, {0, 0, 0}, 0.2, 0.3, kLampRadiance));
  s.camera = pinholeCamera({0, -0.6, 0.6}, {0, 0, 0}, 64, 64, 60);
  return s;
}
double lampOverFloorRadiance() {
  return kFloorAlbedo / kPi * rectangleIrradiance(0.1, 0.15, 1.0, kLampRadiance);
}

TEST(AreaLampGeometry, IrradianceMatchesTheClosedFormAndOccludersCastShadows) {
  const Scene s = lampOverFloorScene();
  RenderSettings rs;
  rs.spp = 64;
  rs.maxDepth = 1;                      // direct light: the umbra must be black
  const cv::Rect centre(30, 30, 4, 4);  // ~6 cm of floor around the origin

  RenderResult lit = render(s, rs);
  const double expected = lampOverFloorRadiance();
  EXPECT_NEAR(meanOf(lit.radiance, centre), expected, 0.01 * expected);

  // A part between the lamp and the floor (off the camera's line of sight).
  Scene withPart = s;
  Transform mid = Transform::Identity();
  mid.translation() = Eigen::Vector3d(0, 0, 0.5);
  withPart.parts.push_back(meshPart(makeRectangleMesh(0.4, 0.4), mid, LambertianMaterial{0.5}));
  RenderResult shadow = render(withPart, rs);
  EXPECT_LT(meanOf(shadow.radiance, centre), 1e-6 * expected);

  // A second lamp there, emitting upward: its back (the housing) shadows.
  Scene withLamp = s;
  withLamp.lamps.push_back(lamp({0, 0, 0.5}, {0, 0, 1}, 0.2, 0.2, 5.0));
  RenderResult lampShadow = render(withLamp, rs);
  EXPECT_LT(meanOf(lampShadow.radiance, centre), 1e-6 * expected);
  // Outside the penumbra (|x| > 0.3 m) the floor is lit as without it.
  const cv::Rect side(1, 30, 3, 4);  // x ~ -0.47 m
  EXPECT_NEAR(meanOf(lampShadow.radiance, side), meanOf(lit.radiance, side),
              0.02 * meanOf(lit.radiance, side));
}

// The same closed form with adaptive sampling (RenderSettings::adaptive):
// a sensor-like noise floor of 4% of the expected radiance, checked every 8
// samples, stops most pixels well before 64 samples (19.4 per pixel on
// average when written), and the centre still matches within 1% (the
// stopping rule's bias is far below that).
TEST(AreaLampGeometry, IrradianceStaysWithinOnePercentWithAdaptiveSampling) {
  const Scene s = lampOverFloorScene();
  const double expected = lampOverFloorRadiance();
  RenderSettings rs;
  rs.spp = 64;
  rs.maxDepth = 1;
  rs.adaptive.minSpp = 8;
  // Shot-noise-like: sigma(expected) = 4% of it, and a read-noise-like
  // floor (without it the black pixels beside the floor, sigma 0, never stop).
  rs.adaptive.varPerRadiance = 0.04 * 0.04 * expected;
  rs.adaptive.varConst = std::pow(0.005 * expected, 2);
  RenderResult r = render(s, rs);
  const cv::Rect centre(30, 30, 4, 4);
  EXPECT_NEAR(meanOf(r.radiance, centre), expected, 0.01 * expected);
  const std::uint64_t full = 64u * 64u * 64u;
  EXPECT_LT(r.stats.cameraSamples, full / 2);
  EXPECT_GT(r.stats.cameraSamples, 64u * 64u * 8u - 1);
}

// One-sample lamp selection (one NEE ray per vertex to a lamp picked by
// radiance x area / distance^2) is unbiased: three lamps of different
// strength over a glossy painted floor, one reflected into the camera, one
// facing away (never picked), with a bounce (MIS of BSDF hits on lamps
// against the selection pdf): the image means agree with NEE to every lamp
// within 4 standard errors and 2%, with 0.6x the lamp shadow rays at most
// (NEE to every lamp casts ~2 per vertex here: the third lamp faces away).
TEST(AreaLampGeometry, OneLampSelectionMatchesNeeToEveryLamp) {
  Scene s;
  s.dome.radiance = 0.05;
  s.parts.push_back(meshPart(makeRectangleMesh(2, 2), Transform::Identity(),
                             DiffuseSpecularMaterial{0.5, 0.5, 0.15, 0.9}));
  Transform wall = lookAtTransform({0, 0.6, 0.3}, {0, -1, 0.3}, Eigen::Vector3d::UnitZ());
  s.parts.push_back(meshPart(makeRectangleMesh(2, 0.6), wall, LambertianMaterial{0.6}));
  s.lamps.push_back(lamp({0, 0.3, 0.5}, {0, 0, 0}, 0.1, 0.1, 10.0));         // reflected
  s.lamps.push_back(lamp({0.6, -0.2, 0.8}, {0.6, -0.2, 0}, 0.3, 0.3, 2.0));  // broad
  s.lamps.push_back(lamp({-0.5, 0, 0.6}, {-0.5, 0, 2}, 0.2, 0.2, 50.0));     // faces away
  s.camera = pinholeCamera({0, -0.3, 0.5}, {0, 0.05, 0}, 48, 48, 40);
  RenderSettings rs;
  rs.spp = 64;
  rs.maxDepth = 2;
  cv::Mat img[2][2];
  std::uint64_t lampRays[2] = {0, 0};
  for (int mode = 0; mode < 2; ++mode) {
    rs.lampSampling = mode == 0 ? LampSampling::Every : LampSampling::OneByIntensity;
    for (int k = 0; k < 2; ++k) {
      rs.seed = 20 + k;
      RenderResult r = render(s, rs);
      img[mode][k] = r.radiance;
      for (const DepthRays& d : r.stats.byDepth) lampRays[mode] += d.lampShadow;
    }
  }
  const double mEvery = 0.5 * (cv::mean(img[0][0])[0] + cv::mean(img[0][1])[0]);
  const double mOne = 0.5 * (cv::mean(img[1][0])[0] + cv::mean(img[1][1])[0]);
  const double se = std::sqrt(0.5 * varianceOfMean(img[0][0], img[0][1]) +
                              0.5 * varianceOfMean(img[1][0], img[1][1]));
  ASSERT_GT(mEvery, 0.05);
  EXPECT_LT(std::abs(mOne - mEvery), 4 * se) << "one " << mOne << " every " << mEvery;
  EXPECT_LT(std::abs(mOne - mEvery), 0.02 * mEvery) << "se " << se;
  EXPECT_LT(double(lampRays[1]), 0.6 * double(lampRays[0]));  // two lamps light each point
  EXPECT_GT(lampRays[1], 0u);
}

// The traced scene is flat (parts and lamps in one BVH, part i = geometry i,
// lamp k = triangles 2k, 2k + 1) and keeps the parts alive on its own.
TEST(AreaLampGeometry, TraceSceneIsFlatAndOutlivesItsSceneGeometry) {
  Scene s;
  Transform floor = Transform::Identity();
  s.parts.push_back(meshPart(makeRectangleMesh(1, 1), floor, LambertianMaterial{0.5}));
  Transform side = Transform::Identity();
  side.translation() = Eigen::Vector3d(3, 0, 0);
  s.parts.push_back(meshPart(makeRectangleMesh(1, 1), side, LambertianMaterial{0.5}));
  s.lamps.push_back(lamp({0, 0, 1}, {0, 0, 2}, 0.2, 0.2, 1.0));
  s.lamps.push_back(lamp({3, 0, 1}, {3, 0, 2}, 0.2, 0.2, 1.0));
  auto geometry = std::make_unique<SceneGeometry>(s);
  auto traced = std::make_shared<const TraceScene>(geometry->sharedImpl(), s.lamps);
  geometry.reset();  // the generator frees its part while a benchmark still replays
  ASSERT_TRUE(traced->hasLamps());
  // Parts 0, 1 and the lamps are geometries 0, 1, 2 of the traced scene itself.
  for (unsigned id = 0; id < 3; ++id) ASSERT_NE(rtcGetGeometry(traced->embree(), id), nullptr);

  SurfaceHit hit;
  const Eigen::Vector3f down(0, 0, -1), up(0, 0, 1);
  // From between floor and lamp: down hits part 0 at 0.5, up lamp 0 at 0.5.
  ASSERT_TRUE(traced->intersect({0.3f, 0, 0.5f}, down, 0, kInfinity, hit));
  EXPECT_EQ(hit.lamp, -1);
  EXPECT_EQ(hit.part, 0u);
  EXPECT_NEAR(hit.t, 0.5f, 1e-5f);
  EXPECT_NEAR(hit.ng.z(), 1.0f, 1e-5f);
  ASSERT_TRUE(traced->intersect({0.05f, 0.05f, 0.5f}, up, 0, kInfinity, hit));
  EXPECT_EQ(hit.lamp, 0);
  EXPECT_NEAR(hit.t, 0.5f, 1e-5f);
  // Both triangles of lamp 1 map to lamp 1; its part is part 1.
  for (float off : {-0.08f, 0.08f}) {
    ASSERT_TRUE(traced->intersect({3.0f + off, off, 0.2f}, up, 0, kInfinity, hit));
    EXPECT_EQ(hit.lamp, 1);
  }
  ASSERT_TRUE(traced->intersect({3.0f, 0.3f, 0.2f}, down, 0, kInfinity, hit));
  EXPECT_EQ(hit.part, 1u);
  EXPECT_EQ(hit.lamp, -1);
  // Lamps occlude; beside them nothing does.
  EXPECT_TRUE(traced->occluded({0, 0, 0.5f}, up, 0, 10));
  EXPECT_FALSE(traced->occluded({0.5f, 0.5f, 0.5f}, up, 0, 10));
}

// SceneGeometry caches the traced scene by lamp geometry: a second render
// with the same lamps builds no BVH and gives the same bytes as a render on
// a fresh SceneGeometry (no cache); other lamps build again; a lamp's power
// is not part of the key; the cache holds kTraceSceneCacheSize lamp sets.
TEST(AreaLampGeometry, TraceSceneCacheBuildsOncePerLampSetWithTheSameBytes) {
  const Scene s = lampOverFloorScene();
  RenderSettings rs;
  rs.spp = 2;
  rs.threads = 2;
  SceneGeometry geometry(s);
  const RenderResult first = render(s, geometry, rs);
  EXPECT_EQ(first.stats.bvhBuilds, 1);
  const RenderResult again = render(s, geometry, rs);
  EXPECT_EQ(again.stats.bvhBuilds, 0);
  EXPECT_EQ(again.stats.bvhBuildSeconds, 0.0);
  const RenderResult fresh = render(s, rs);  // its own SceneGeometry: built
  EXPECT_EQ(fresh.stats.bvhBuilds, 1);
  for (const RenderResult* r : {&again, &fresh}) {
    ASSERT_EQ(cv::norm(r->radiance, first.radiance, cv::NORM_INF), 0.0);
    ASSERT_EQ(cv::norm(r->projectorLight, first.projectorLight, cv::NORM_INF), 0.0);
    ASSERT_EQ(cv::norm(r->depth, first.depth, cv::NORM_INF), 0.0);
    ASSERT_EQ(cv::norm(r->normal, first.normal, cv::NORM_INF), 0.0);
  }

  // Twice the power, same place: the cached BVH, twice the floor radiance.
  Scene brighter = s;
  brighter.lamps[0].radiance *= 2;
  const RenderResult b = render(brighter, geometry, rs);
  EXPECT_EQ(b.stats.bvhBuilds, 0);
  EXPECT_NEAR(cv::mean(b.radiance)[0], 2 * cv::mean(first.radiance)[0],
              1e-5 * cv::mean(first.radiance)[0]);

  // Moved lamps build; after kTraceSceneCacheSize other lamp sets an older
  // one is gone (bounded memory) and builds again.
  std::vector<Scene> moved;
  for (std::size_t k = 0; k <= SceneGeometry::kTraceSceneCacheSize; ++k) {
    Scene m = s;
    m.lamps[0].worldFromLamp.translation().x() += 0.05 * double(k + 1);
    moved.push_back(m);
  }
  const RenderResult m0 = render(moved[0], geometry, rs);
  EXPECT_EQ(m0.stats.bvhBuilds, 1);
  EXPECT_GT(cv::norm(m0.radiance, first.radiance, cv::NORM_INF), 0.0);
  EXPECT_EQ(render(moved[0], geometry, rs).stats.bvhBuilds, 0);
  EXPECT_EQ(render(s, geometry, rs).stats.bvhBuilds, 0);  // two sets cached
  for (std::size_t k = 1; k < moved.size(); ++k)
    EXPECT_EQ(render(moved[k], geometry, rs).stats.bvhBuilds, 1);
  // kTraceSceneCacheSize other sets since the original set's last use: evicted.
  const RenderResult rebuilt = render(s, geometry, rs);
  EXPECT_EQ(rebuilt.stats.bvhBuilds, 1);
  EXPECT_EQ(cv::norm(rebuilt.radiance, first.radiance, cv::NORM_INF), 0.0);
}

}  // namespace
}  // namespace projmark
