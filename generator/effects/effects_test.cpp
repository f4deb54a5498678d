#include "generator/effects/effects.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/json_reader.h"
#include "core/math.h"
#include "core/rng.h"
#include "renderer/render.h"
#include "renderer/scene_geometry.h"
#include "scenes/scene.h"

namespace projmark {
namespace {

const std::filesystem::path kSourceDir = PROJMARK_SOURCE_DIR;
const std::filesystem::path kOutputDir = PROJMARK_TEST_OUTPUT_DIR;

double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * kRadToDeg;
}

Eigen::Vector3d cameraAxis(const Scene& s) {
  return s.camera.worldFromCamera.linear().col(2);
}

// ---------------------------------------------------------------- parameters

TEST(Effects, PresetsFollowFig4) {
  const EffectSwitches minimal = effectPreset("minimal"), reduced = effectPreset("reduced"),
                       extended = effectPreset("extended"), full = effectPreset("full");
  for (const EffectSwitches* e : {&minimal, &reduced, &extended, &full}) {
    EXPECT_TRUE(e->intensity && e->blur && e->noise) << e->preset;
  }
  EXPECT_FALSE(minimal.perspective || minimal.overexposure || minimal.unevenIllumination ||
               minimal.pixelation || minimal.edgeDistortion);
  EXPECT_TRUE(reduced.perspective);
  EXPECT_FALSE(reduced.overexposure || reduced.unevenIllumination || reduced.pixelation ||
               reduced.edgeDistortion);
  EXPECT_TRUE(extended.perspective && extended.overexposure);
  EXPECT_FALSE(extended.unevenIllumination || extended.pixelation || extended.edgeDistortion);
  for (Effect e : kAllEffects)
    if (e != Effect::CameraDefects) {
      EXPECT_TRUE(full.enabled(e)) << effectName(e);
    }
  // Camera defects are not the paper's: in no preset.
  for (const EffectSwitches* e : {&minimal, &reduced, &extended, &full})
    EXPECT_FALSE(e->cameraDefects) << e->preset;
  EXPECT_THROW(effectPreset("maximal"), InputError);
}

TEST(Effects, ParseEffectsNameObjectAndErrors) {
  {
    auto doc = JsonDocument::parse(R"("reduced")", "spec.json");
    const EffectSwitches e = parseEffects(doc.root());
    EXPECT_EQ(e.preset, "reduced");
    EXPECT_TRUE(e.perspective);
    EXPECT_FALSE(e.overexposure);
  }
  {
    auto doc = JsonDocument::parse(
        R"({"preset": "extended", "noise": false, "pixelation": true,
            "ranges": {"tilt_deg": [0, 15], "exposure_ms": [250, 250]}})",
        "spec.json");
    const EffectSwitches e = parseEffects(doc.root());
    EXPECT_FALSE(e.noise);
    EXPECT_TRUE(e.pixelation);
    EXPECT_TRUE(e.overexposure);
    EXPECT_EQ(e.ranges.tiltDeg.max, 15);
    EXPECT_EQ(e.ranges.exposureMs.min, 250);
    // Round trip through toJson.
    auto again = JsonDocument::parse(e.toJson(), "again.json");
    const EffectSwitches f = parseEffects(again.root());
    for (Effect x : kAllEffects) EXPECT_EQ(f.enabled(x), e.enabled(x));
    EXPECT_EQ(f.ranges.tiltDeg.max, 15);
  }
  auto expectError = [](const std::string& text, const std::string& needle) {
    auto doc = JsonDocument::parse(text, "spec.json");
    try {
      parseEffects(doc.root());
      FAIL() << "no error for " << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("spec.json"), std::string::npos) << e.what();
    }
  };
  expectError(R"("maximal")", "minimal, reduced");
  expectError(R"({"preset": "maximal"})", "/preset");
  expectError(R"({"noize": false})", "noize");
  expectError(R"({"blur": 1})", "/blur");
  expectError(R"({"ranges": {"tilt_deg": [20, 10]}})", "/ranges/tilt_deg");
  expectError(R"({"ranges": {"tilt_deg": [0, 95]}})", "/ranges/tilt_deg");
  expectError(R"({"ranges": {"tilt": [0, 10]}})", "tilt");
  expectError(R"(3)", "preset name or an object");
}

TEST(Effects, CatalogMatchesDocs) {
  ASSERT_EQ(effectCatalog().size(), kEffectCount);
  for (std::size_t i = 0; i < kEffectCount; ++i) {
    EXPECT_EQ(effectCatalog()[i].effect, kAllEffects[i]);
    EXPECT_EQ(effectCatalog()[i].name, effectName(kAllEffects[i]));
    EXPECT_EQ(effectFromName(effectCatalog()[i].name), kAllEffects[i]);
  }
  std::ifstream in(kSourceDir / "docs" / "effects.md");
  ASSERT_TRUE(in) << "docs/effects.md missing";
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_NE(text.str().find(effectCatalogMarkdown()), std::string::npos)
      << "docs/effects.md is out of date; its table must be exactly:\n"
      << effectCatalogMarkdown();
  EXPECT_NE(text.str().find(effectParameterMarkdown()), std::string::npos)
      << "docs/effects.md is out of date; its parameter table must be exactly:\n"
      << effectParameterMarkdown();
}

TEST(Effects, SamplingKeepsOffEffectsAtTheirOffValues) {
  EffectSwitches full = effectPreset("full"), minimal = effectPreset("minimal");
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    Rng a{seed, 1}, b{seed, 1};
    const EffectValues on = sampleEffectValues(full, a), off = sampleEffectValues(minimal, b);
    ASSERT_TRUE(on.tiltDeg && on.projectorFillFactor && on.overexposureFactor);
    EXPECT_TRUE(full.ranges.tiltDeg.contains(*on.tiltDeg));
    EXPECT_TRUE(full.ranges.projectorFillFactor.contains(*on.projectorFillFactor));
    EXPECT_TRUE(full.ranges.overexposureFactor.contains(*on.overexposureFactor));
    // Off: every field unset, i.e. the scene keeps its value.
    EXPECT_FALSE(off.tiltDeg);
    EXPECT_FALSE(off.rollDeg);
    EXPECT_FALSE(off.overexposureFactor);
    EXPECT_FALSE(off.strayLightFraction);
    EXPECT_FALSE(off.projectorFillFactor);
    EXPECT_FALSE(off.lampPowerScale);
    EXPECT_FALSE(off.specularWeight);
    EXPECT_FALSE(off.roughness);
    EXPECT_FALSE(off.projectorLensBlurPx);
    // Effects on in both draw the same values (ablations compare like with like).
    ASSERT_TRUE(off.exposureMs && off.cameraFocusErrorMm);
    EXPECT_EQ(off.exposureMs, on.exposureMs);
    EXPECT_EQ(off.cameraFocusErrorMm, on.cameraFocusErrorMm);
  }
  // Intensity off: the nominal exposure and power, every time.
  EffectSwitches noIntensity = full;
  noIntensity.intensity = false;
  Rng rng{7};
  const EffectValues v = sampleEffectValues(noIntensity, rng);
  EXPECT_FALSE(v.exposureMs);  // keep the sensor's
  EXPECT_FALSE(v.projectorPowerScale);
}

// Switching camera defects on draws its parameters from a stream of its
// own: every other value and the caller's stream stay as they were, and a
// record without it has none of its keys (existing datasets keep their
// bytes). On, the draw goes into the sensor; off removes a scene sensor's
// own defects.
TEST(Effects, CameraDefectsDrawFromTheirOwnStream) {
  const EffectSwitches full = effectPreset("full");
  EffectSwitches defects = full;
  defects.cameraDefects = true;
  auto doc = JsonDocument::parse(R"({"preset": "full", "camera_defects": true})", "spec.json");
  EXPECT_TRUE(parseEffects(doc.root()).cameraDefects);
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    Rng a{seed, 3}, b{seed, 3};
    const EffectValues off = sampleEffectValues(full, a), on = sampleEffectValues(defects, b);
    EXPECT_EQ(a.nextU64(), b.nextU64()) << "the caller's stream moved";
    nlohmann::json jOff = nlohmann::json::parse(off.toJson()),
                   jOn = nlohmann::json::parse(on.toJson());
    for (const char* key : {"vignetting_exponent", "prnu_sigma", "dsnu_e_per_s",
                            "hot_pixel_fraction", "hot_pixel_dark_current_e_per_s"}) {
      EXPECT_FALSE(jOff.contains(key)) << key;
      ASSERT_TRUE(jOn.contains(key)) << key;
      jOn.erase(key);
    }
    EXPECT_EQ(jOn, jOff);
    ASSERT_TRUE(on.vignettingExponent && on.prnuSigma && on.dsnuEPerS && on.hotPixelFraction &&
                on.hotPixelDarkCurrentEPerS);
    EXPECT_TRUE(defects.ranges.vignettingExponent.contains(*on.vignettingExponent));
    EXPECT_TRUE(defects.ranges.prnuSigma.contains(*on.prnuSigma));
    EXPECT_TRUE(defects.ranges.dsnuEPerS.contains(*on.dsnuEPerS));
    EXPECT_TRUE(defects.ranges.hotPixelFraction.contains(*on.hotPixelFraction));
    EXPECT_TRUE(defects.ranges.hotPixelDarkCurrentEPerS.contains(*on.hotPixelDarkCurrentEPerS));
    if (seed == 0) {
      Scene scene;
      SensorParams sensor = sensorPreset("zeiss");
      applyEffects(defects, on, scene, sensor);
      EXPECT_TRUE(sensor.cos4Falloff);
      EXPECT_EQ(sensor.vignettingExponent, *on.vignettingExponent);
      EXPECT_EQ(sensor.prnuSigma, *on.prnuSigma);
      EXPECT_EQ(sensor.dsnuEPerS, *on.dsnuEPerS);
      EXPECT_EQ(sensor.hotPixelFraction, *on.hotPixelFraction);
      EXPECT_EQ(sensor.hotPixelDarkCurrentEPerS, *on.hotPixelDarkCurrentEPerS);
      // Off: the scene sensor's own defects are removed.
      applyEffects(full, off, scene, sensor);
      EXPECT_FALSE(sensor.hasVignetting() || sensor.hasFixedPattern());
    }
  }
}

TEST(Effects, NoiseOffGivesTheMean) {
  EffectSwitches e = effectPreset("minimal");
  e.noise = false;
  SensorParams p = sensorPreset("zeiss");
  p.width = p.height = 32;
  const SensorModel model(p);
  cv::Mat radiance(32, 32, CV_32FC1);
  cv::randu(radiance, 0, model.saturationRadiance() * 0.7);
  const cv::Mat a = model.expose(radiance, 1, sensorNoiseSwitches(e));
  const cv::Mat b = model.expose(radiance, 99, sensorNoiseSwitches(e));
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0);
  const cv::Mat mean =
      model.readOut(model.meanElectrons(radiance) + p.darkCurrentEPerS * p.exposureTimeS, 0,
                    SensorNoiseSwitches::none());
  EXPECT_EQ(cv::norm(a, mean, cv::NORM_INF), 0);
  e.noise = true;
  EXPECT_GT(cv::norm(model.expose(radiance, 1, sensorNoiseSwitches(e)),
                     model.expose(radiance, 99, sensorNoiseSwitches(e)), cv::NORM_L1),
            0);
}

Scene plateScene() {
  return loadScene(kSourceDir / "scenes" / "plate.json");
}

TEST(Effects, PerspectiveOffLooksAlongTheNormal) {
  Scene s = plateScene();
  const SceneGeometry geometry(s);
  SensorParams sensor = sensorPreset("zeiss");
  ASSERT_GT(angleDeg(cameraAxis(s), Eigen::Vector3d(0, 0, -1)), 10.0);  // oblique to start
  EffectSwitches e = effectPreset("full");
  e.perspective = false;
  Ray ray;
  ray.origin = s.camera.worldFromCamera.translation();
  ray.direction = cameraAxis(s);
  const Eigen::Vector3d target = geometry.intersect(ray)->position;
  const double distance = (target - ray.origin).norm();
  removeSwitchedOffEffects(e, s, sensor, &geometry);
  // The plate faces +z: the camera now looks along -z at the same point from
  // the same distance.
  EXPECT_LT(angleDeg(cameraAxis(s), Eigen::Vector3d(0, 0, -1)), 1e-6);
  ray.origin = s.camera.worldFromCamera.translation();
  ray.direction = cameraAxis(s);
  const auto hit = geometry.intersect(ray);
  ASSERT_TRUE(hit);
  EXPECT_LT((hit->position - target).norm(), 1e-6);  // Embree works in float
  EXPECT_NEAR((hit->position - ray.origin).norm(), distance, 1e-6);
}

TEST(Effects, TiltTurnsTheCameraAboutItsTarget) {
  Scene s = plateScene();
  const SceneGeometry geometry(s);
  SensorParams sensor = sensorPreset("zeiss");
  EffectSwitches e = effectPreset("full");
  e.perspective = false;
  removeSwitchedOffEffects(e, s, sensor, &geometry);  // straight on
  EffectValues v;
  v.tiltDeg = 25;
  v.rollDeg = 40;
  const Eigen::Vector3d before = s.camera.worldFromCamera.translation();
  applyEffectValues(v, s, sensor, &geometry);
  EXPECT_NEAR(angleDeg(cameraAxis(s), Eigen::Vector3d(0, 0, -1)), 25.0, 1e-9);
  Ray ray;
  ray.origin = s.camera.worldFromCamera.translation();
  ray.direction = cameraAxis(s);
  const auto hit = geometry.intersect(ray);
  ASSERT_TRUE(hit);
  EXPECT_LT(hit->position.norm(), 0.05);  // still looking at the plate centre region
  EXPECT_NEAR((ray.origin - hit->position).norm(), (before - hit->position).norm(), 1e-6);
  // Roll turned the image x axis out of the plate's x-y alignment.
  const Eigen::Vector3d x = s.camera.worldFromCamera.linear().col(0);
  EXPECT_GT(std::abs(x.y()), 0.3);
}

TEST(Effects, UnevenOffIsUniformAndDiffuse) {
  Scene s = plateScene();
  SensorParams sensor = sensorPreset("zeiss");
  ASSERT_FALSE(s.lamps.empty());
  ASSERT_NE(s.dome.gradient, 0);
  // Diffuse only: the diffuse albedo of the diffuse + specular plate.
  const double reflectance = 0.35;
  EffectSwitches e = effectPreset("full");
  e.unevenIllumination = false;
  e.perspective = true;  // no geometry needed
  removeSwitchedOffEffects(e, s, sensor);
  EXPECT_TRUE(s.lamps.empty());
  EXPECT_EQ(s.dome.gradient, 0);
  EXPECT_GT(s.dome.radiance, 0);  // ambient stays, uniform
  const auto* lambert = std::get_if<LambertianMaterial>(&s.parts[0].material);
  ASSERT_NE(lambert, nullptr);
  EXPECT_NEAR(lambert->albedo, reflectance, 1e-12);
}

TEST(Effects, EdgeDistortionOffBinarisesThePanel) {
  Scene s = plateScene();
  SensorParams sensor = sensorPreset("zeiss");
  const cv::Mat& panel = s.projectors[0].panel;
  auto greyPixels = [](const cv::Mat& m) { return cv::countNonZero((m > 1e-6) & (m < 1 - 1e-6)); };
  EffectValues v;
  v.projectorLensBlurPx = 1.0;
  Scene blurred = s;
  blurred.projectors[0].panel = panel.clone();
  applyEffectValues(v, blurred, sensor);
  EXPECT_GT(greyPixels(blurred.projectors[0].panel), greyPixels(panel));  // frayed edges
  EffectSwitches e = effectPreset("full");
  e.edgeDistortion = false;
  Scene sharp = s;
  sharp.projectors[0].panel = panel.clone();
  removeSwitchedOffEffects(e, sharp, sensor);
  EXPECT_EQ(greyPixels(sharp.projectors[0].panel), 0);
  // Same markers: the lit area changes by less than the anti-aliased rim.
  EXPECT_NEAR(cv::sum(sharp.projectors[0].panel)[0], cv::sum(panel)[0], 0.05 * cv::sum(panel)[0]);
}

// blurPanel filters only the box around the non-zero pixels; it must give
// the whole-panel blur's bytes: panels with marks in the middle, at every
// edge and corner, sparse and dense, sigmas of the effect's range and wider.
TEST(Effects, BlurPanelMatchesTheWholePanelBlurBitForBit) {
  Rng rng{0xB1u, 0x42u};
  auto sameBytes = [](const cv::Mat& a, const cv::Mat& b) {
    if (a.size() != b.size() || a.type() != b.type()) return false;
    for (int y = 0; y < a.rows; ++y)
      if (std::memcmp(a.ptr(y), b.ptr(y), a.cols * a.elemSize()) != 0) return false;
    return true;
  };
  for (int trial = 0; trial < 60; ++trial) {
    const int w = trial % 3 == 0 ? 1920 : 600 + static_cast<int>(rng.below(700));
    const int h = trial % 3 == 0 ? 1200 : 400 + static_cast<int>(rng.below(500));
    cv::Mat panel(h, w, CV_32FC1, cv::Scalar(0));
    const int marks = trial % 10 == 9 ? 0 : 1 + static_cast<int>(rng.below(14));
    for (int m = 0; m < marks; ++m) {
      // Every fourth trial puts its marks against the edges and corners.
      const bool edge = trial % 4 == 1;
      const int mw = 1 + static_cast<int>(rng.below(40)), mh = 1 + static_cast<int>(rng.below(40));
      int x = static_cast<int>(rng.below(w - mw)), y = static_cast<int>(rng.below(h - mh));
      if (edge) {
        x = rng.uniform() < 0.5 ? static_cast<int>(rng.below(3))
                                : w - mw - static_cast<int>(rng.below(3));
        y = rng.uniform() < 0.5 ? static_cast<int>(rng.below(3))
                                : h - mh - static_cast<int>(rng.below(3));
      }
      cv::Mat r = panel(cv::Rect(x, y, mw, mh));
      for (int j = 0; j < r.rows; ++j)
        for (int i = 0; i < r.cols; ++i) r.at<float>(j, i) = static_cast<float>(rng.uniform());
    }
    const double sigma = trial % 5 == 4 ? rng.uniform(2.0, 6.0) : rng.uniform(0.3, 1.5);
    cv::Mat whole;
    cv::GaussianBlur(panel, whole, cv::Size(), sigma, sigma, cv::BORDER_REPLICATE);
    cv::Mat mine = panel.clone();
    blurPanel(mine, sigma);
    EXPECT_TRUE(sameBytes(mine, whole))
        << "trial " << trial << ": " << w << "x" << h << ", " << marks << " marks, sigma " << sigma;
  }
  // A constant (lit) panel is blurred whole, as before.
  cv::Mat lit(1200, 1920, CV_32FC1, cv::Scalar(0.2)), whole;
  cv::GaussianBlur(lit, whole, cv::Size(), 0.7, 0.7, cv::BORDER_REPLICATE);
  blurPanel(lit, 0.7);
  EXPECT_TRUE(sameBytes(lit, whole));
}

TEST(Effects, SwitchesReachTheSceneAndSensor) {
  Scene s = plateScene();
  SensorParams sensor = sensorPreset("zeiss");
  sensor.fNumber = 4;  // the camera's f-number (8) wins
  EffectSwitches e = effectPreset("minimal");
  e.perspective = true;  // (tested above; avoids loading geometry)
  removeSwitchedOffEffects(e, s, sensor);
  EXPECT_EQ(sensor.fNumber, 8);
  EXPECT_FALSE(sensor.blooming);                   // overexposure off
  EXPECT_EQ(s.projectors[0].fillFactor, 1.0);      // pixelation off
  EXPECT_GT(s.projectors[0].contrastRatio, 1e12);  // no stray projector light
  EXPECT_EQ(effectMaxDepth(e, 4), 1);              // no interreflection
  EXPECT_EQ(effectMaxDepth(effectPreset("extended"), 4), 4);
  e.blur = false;
  removeSwitchedOffEffects(e, s, sensor);
  EXPECT_EQ(s.camera.fNumber, 0);
  EXPECT_EQ(s.projectors[0].apertureRadiusM, 0);
  EXPECT_EQ(sensor.fNumber, 8);  // exposure unchanged by the pinhole
}

TEST(Effects, OverexposureOffCapsExposureBelowFullWell) {
  SensorParams p = sensorPreset("zeiss");
  p.width = p.height = 16;
  cv::Mat radiance(16, 16, CV_32FC1, cv::Scalar(0.01));
  radiance(cv::Rect(4, 4, 4, 4)).setTo(50.0 * SensorModel(p).saturationRadiance());
  EffectSwitches off = effectPreset("reduced");
  SensorParams capped = p;
  capped.exposureTimeS = applyRadianceEffects(off, EffectValues{}, radiance, p).exposureTimeS;
  EXPECT_LT(capped.exposureTimeS, p.exposureTimeS / 50);
  const double peakElectrons = SensorModel(capped).meanElectrons(radiance).at<double>(5, 5) +
                               capped.darkCurrentEPerS * capped.exposureTimeS;
  EXPECT_NEAR(peakElectrons, 0.8 * p.fullWellE, 1e-6 * p.fullWellE);
  // A dim image is left alone.
  const RadianceAfterEffects dim =
      applyRadianceEffects(off, EffectValues{}, cv::Mat(16, 16, CV_32FC1, cv::Scalar(0.01)), p);
  EXPECT_EQ(dim.exposureTimeS, p.exposureTimeS);
  // Overexposure on: veiling glare raises the background, conserving energy.
  EffectValues v;
  v.strayLightFraction = 0.03;
  v.glareSigmaPx = 3;
  const RadianceAfterEffects on = applyRadianceEffects(effectPreset("extended"), v, radiance, p);
  const cv::Mat& glared = on.radiance;
  EXPECT_EQ(on.exposureTimeS, p.exposureTimeS);
  EXPECT_GT(glared.at<float>(5, 10), 2 * radiance.at<float>(5, 10));
  EXPECT_LT(glared.at<float>(5, 5), radiance.at<float>(5, 5));
  EXPECT_NEAR(cv::sum(glared)[0], cv::sum(radiance)[0], 1e-4 * cv::sum(radiance)[0]);
}

// -------------------------------------------------------------- small renders
//
// A close-up of the centre marker of scenes/plate.json: a 128 x 128 px camera
// with a 64 mm lens 570 mm in front of the plate sees 12 x 12 mm, so one
// projector pixel (0.38 mm on the plate) spans about 4 camera pixels and its
// grid is resolved.
Scene closeUpScene(double tiltFromNormalDeg = 4.0) {
  Scene s = plateScene();
  CameraModel& c = s.camera;
  const double pitchMm = 16.891 / 1632;
  c.width = c.height = 128;
  c.sensorWidthMm = c.sensorHeightMm = 128 * pitchMm;
  c.focalLengthMm = 64;
  c.focusDistanceM = 0.57;
  // Slightly off the projector axis (so the projector lens is not mirrored
  // straight into the camera), looking at the plate centre, image y down.
  const double a = tiltFromNormalDeg * kDegToRad;
  const Eigen::Vector3d position(0.57 * std::sin(a), 0, 0.57 * std::cos(a));
  const Eigen::Vector3d z = -position.normalized();
  const Eigen::Vector3d y(0, -1, 0);
  const Eigen::Vector3d x = y.cross(z).normalized();
  c.worldFromCamera.linear().col(0) = x;
  c.worldFromCamera.linear().col(1) = z.cross(x);
  c.worldFromCamera.linear().col(2) = z;
  c.worldFromCamera.translation() = position;
  return s;
}

struct Frame {
  Scene scene;
  SensorParams sensor;
  RenderResult render;
  cv::Mat radiance;  // after applyRadianceEffects
  cv::Mat dn;        // raw DN
};

Frame renderWithEffects(const EffectSwitches& e, const EffectValues& v, Scene scene,
                        std::uint64_t seed = 1, int spp = 8) {
  Frame f;
  f.scene = std::move(scene);
  f.sensor = sensorPreset("zeiss");
  f.sensor.width = f.scene.camera.width;
  f.sensor.height = f.scene.camera.height;
  const SceneGeometry geometry(f.scene);
  applyEffects(e, v, f.scene, f.sensor, &geometry);
  RenderSettings settings;
  settings.spp = spp;
  settings.seed = seed;
  settings.maxDepth = effectMaxDepth(e, 3);
  f.render = render(f.scene, geometry, settings);
  const RadianceAfterEffects after = applyRadianceEffects(e, v, f.render.radiance, f.sensor);
  f.radiance = after.radiance;
  f.sensor.exposureTimeS = after.exposureTimeS;
  f.dn = SensorModel(f.sensor).expose(f.radiance, seed, sensorNoiseSwitches(e));
  return f;
}

void writeFailureImage(const std::string& name, const Frame& f) {
  std::filesystem::create_directories(kOutputDir);
  SensorModel model(f.sensor);
  cv::imwrite((kOutputDir / (name + ".png")).string(), model.toOutput(f.dn));
}

// Peak of the amplitude spectrum at the projector grid frequency over the
// median amplitude (the noise floor), in the central 64 x 64 window.
double gridPeakRatio(const cv::Mat& dn, double periodPx) {
  cv::Mat window;
  dn(cv::Rect(32, 32, 64, 64)).convertTo(window, CV_32F);
  window -= cv::mean(window)[0];
  cv::Mat spectrum;
  cv::dft(window, spectrum, cv::DFT_COMPLEX_OUTPUT);
  std::vector<cv::Mat> planes;
  cv::split(spectrum, planes);
  cv::Mat amplitude;
  cv::magnitude(planes[0], planes[1], amplitude);
  const double k = 64.0 / periodPx;  // cycles per window
  double peak = 0;
  std::vector<float> all;
  for (int v = 0; v < 64; ++v)
    for (int u = 0; u < 64; ++u) {
      const double fu = u <= 32 ? u : u - 64, fv = v <= 32 ? v : v - 64;
      const double radius = std::hypot(fu, fv);
      if (radius < 1) continue;
      all.push_back(amplitude.at<float>(v, u));
      if (std::abs(radius - k) < 2.0) peak = std::max<double>(peak, amplitude.at<float>(v, u));
    }
  std::nth_element(all.begin(), all.begin() + all.size() / 2, all.end());
  return peak / all[all.size() / 2];
}

// One projector pixel on the plate over one camera pixel footprint.
double gridPeriodPx(const Scene& s) {
  const double projectorPixelM = 2 * std::tan(20 * kDegToRad) * 1.0 / 1920;
  const double cameraPixelM = 16.891 / 1632 * 0.57 / 64;
  return projectorPixelM / cameraPixelM;
}

double markerMean(const Frame& f, const cv::Mat& image) {
  cv::Mat d;
  image.convertTo(d, CV_64F);
  return cv::mean(d(cv::Rect(40, 40, 48, 48)))[0];
}

TEST(EffectsRender, PixelationOffHasNoGridFrequency) {
  EffectSwitches e = effectPreset("minimal");
  e.blur = false;  // a sharp image shows the grid best; pixelation alone decides
  EffectValues v;
  v.exposureMs = 25;  // underexposed: ~1/10 of the well
  const Scene scene = closeUpScene();
  const double period = gridPeriodPx(scene);
  ASSERT_GT(period, 3.0);
  const Frame off = renderWithEffects(e, v, scene);
  ASSERT_GE(off.render.markerId.at<int>(64, 64), 0) << "the close-up misses the marker";
  e.pixelation = true;
  v.projectorFillFactor = 0.6;
  const Frame on = renderWithEffects(e, v, scene);
  const double ratioOff = gridPeakRatio(off.dn, period), ratioOn = gridPeakRatio(on.dn, period);
  if (ratioOn < 10 || ratioOff > 5) {
    writeFailureImage("pixelation_on", on);
    writeFailureImage("pixelation_off", off);
  }
  EXPECT_GT(ratioOn, 10.0);
  EXPECT_LT(ratioOff, 5.0);
  // Same mean signal: the fill factor shapes the light, it does not dim it.
  EXPECT_NEAR(markerMean(on, on.dn), markerMean(off, off.dn), 0.05 * markerMean(off, off.dn));
}

TEST(EffectsRender, IntensityScalesMarkerSignal) {
  const EffectSwitches e = effectPreset("minimal");
  EffectValues v;
  v.exposureMs = 50;
  const Frame a = renderWithEffects(e, v, closeUpScene());
  v.projectorPowerScale = 2;
  const Frame b = renderWithEffects(e, v, closeUpScene());
  v.projectorPowerScale = 1;
  v.exposureMs = 100;
  const Frame c = renderWithEffects(e, v, closeUpScene());
  const double black = a.sensor.blackOffsetDn;
  const double sa = markerMean(a, a.dn) - black, sb = markerMean(b, b.dn) - black,
               sc = markerMean(c, c.dn) - black;
  EXPECT_NEAR(sb / sa, 2.0, 0.05);  // radiance is linear in projector power
  EXPECT_NEAR(sc / sa, 2.0, 0.05);  // charge is linear in exposure time
}

TEST(EffectsRender, BlurOffIsSharperWithSameSignal) {
  EffectSwitches e = effectPreset("minimal");
  EffectValues v;
  v.exposureMs = 100;
  // 150 mm behind the plate: a blur disc of ~0.2 mm on the sensor, 5 px of
  // this 4x coarser field.
  v.cameraFocusErrorMm = 150;
  Scene wide = closeUpScene();
  wide.camera.width = wide.camera.height = 96;
  wide.camera.sensorWidthMm = wide.camera.sensorHeightMm = 96 * 16.891 / 1632 * 4;  // 4x field
  wide.camera.focalLengthMm = 64;
  e.noise = false;
  const Frame blurred = renderWithEffects(e, v, wide);
  e.blur = false;
  const Frame sharp = renderWithEffects(e, v, wide);
  EXPECT_EQ(sharp.scene.camera.fNumber, 0);
  // Width of the marker's edge: pixels between 20% and 80% of the way from
  // the background to the marker level (robust to Monte Carlo noise, unlike
  // a maximum gradient).
  auto edgePixels = [](const cv::Mat& dn) {
    cv::Mat f;
    dn.convertTo(f, CV_32F);
    cv::Mat sorted = f.reshape(1, 1).clone();
    cv::sort(sorted, sorted, cv::SORT_ASCENDING);
    const float lo = sorted.at<float>(0, sorted.cols / 10),
                hi = sorted.at<float>(0, sorted.cols - 1 - sorted.cols / 100);
    return cv::countNonZero((f > lo + 0.2f * (hi - lo)) & (f < lo + 0.8f * (hi - lo)));
  };
  const int wBlurred = edgePixels(blurred.dn), wSharp = edgePixels(sharp.dn);
  if (!(1.5 * wSharp < wBlurred)) {
    writeFailureImage("blur_on", blurred);
    writeFailureImage("blur_off", sharp);
  }
  EXPECT_LT(1.5 * wSharp, wBlurred);
  // The pinhole keeps the exposure: total signal over the frame agrees.
  cv::Mat a, b;
  blurred.dn.convertTo(a, CV_64F);
  sharp.dn.convertTo(b, CV_64F);
  EXPECT_NEAR(cv::sum(b)[0], cv::sum(a)[0], 0.03 * cv::sum(a)[0]);
}

TEST(EffectsRender, OverexposureOffNeverSaturates) {
  EffectSwitches e = effectPreset("extended");
  EffectValues v;
  v.exposureMs = 400;
  v.overexposureFactor = 4;
  v.strayLightFraction = 0.02;
  v.glareSigmaPx = 12;
  const Frame on = renderWithEffects(e, v, closeUpScene(10));
  const double fullDn = on.sensor.fullWellE / on.sensor.gainEPerDn + on.sensor.blackOffsetDn;
  const int saturatedOn = cv::countNonZero(on.dn >= fullDn - 3);
  EXPECT_GT(saturatedOn, 1000);  // the marker fills the well
  e.overexposure = false;
  const Frame off = renderWithEffects(e, v, closeUpScene(10));
  double maxOff;
  cv::minMaxLoc(off.dn, nullptr, &maxOff);
  if (saturatedOn <= 1000 || maxOff >= fullDn - 3) {
    writeFailureImage("overexposure_on", on);
    writeFailureImage("overexposure_off", off);
  }
  EXPECT_LT(maxOff, 0.9 * fullDn);
  EXPECT_FALSE(off.sensor.blooming);
}

TEST(EffectsRender, MinimalHasNoTiltSaturationOrGridAndFullCanHaveAll) {
  const Scene scene = closeUpScene(12);  // the scene's camera is oblique
  const double period = gridPeriodPx(scene);
  for (std::uint64_t seed = 0; seed < 3; ++seed) {
    Rng rng{seed, 77};
    const EffectSwitches minimal = effectPreset("minimal");
    EffectValues v = sampleEffectValues(minimal, rng);
    v.exposureMs = 25;  // underexposed, where a grid would show
    const Frame f = renderWithEffects(minimal, v, scene, seed);
    // Minimal has no perspective: the camera was turned to the normal.
    EXPECT_LT(angleDeg(cameraAxis(f.scene), Eigen::Vector3d(0, 0, -1)), 1e-6);
    const double fullDn = f.sensor.fullWellE / f.sensor.gainEPerDn + f.sensor.blackOffsetDn;
    double maxDn;
    cv::minMaxLoc(f.dn, nullptr, &maxDn);
    EXPECT_LT(maxDn, fullDn);
    EXPECT_LT(gridPeakRatio(f.dn, period), 5.0);
    // Also at a long exposure: capped, never saturated.
    v.exposureMs = 400;
    const Frame g = renderWithEffects(minimal, v, scene, seed);
    cv::minMaxLoc(g.dn, nullptr, &maxDn);
    EXPECT_LT(maxDn, fullDn);
  }
  // Full: tilt, saturation and the grid all appear (in frames drawn to show them).
  const EffectSwitches full = effectPreset("full");
  Rng rng{5, 77};
  EffectValues v = sampleEffectValues(full, rng);
  v.tiltDeg = 20;
  v.rollDeg = 0;
  v.cameraFocusErrorMm = v.projectorFocusErrorMm = 0;
  v.projectorLensBlurPx = 0.3;
  v.projectorFillFactor = 0.55;
  v.exposureMs = 25;
  v.overexposureFactor = 1;
  const Frame under = renderWithEffects(full, v, scene);
  // The scene's 12 deg about the y axis, then 20 deg about the camera's x axis.
  const double combined = std::acos(std::cos(12 * kDegToRad) * std::cos(20 * kDegToRad));
  EXPECT_NEAR(angleDeg(cameraAxis(under.scene), Eigen::Vector3d(0, 0, -1)), combined * kRadToDeg,
              0.01);
  const double ratio = gridPeakRatio(under.dn, period);
  EXPECT_GT(ratio, 5.0);
  v.exposureMs = 400;
  v.overexposureFactor = 4;
  const Frame over = renderWithEffects(full, v, scene);
  const double fullDn = over.sensor.fullWellE / over.sensor.gainEPerDn + over.sensor.blackOffsetDn;
  EXPECT_GT(cv::countNonZero(over.dn >= fullDn - 3), 500);
  if (ratio <= 5.0) writeFailureImage("full_under", under);
}

// One marker under each preset, from the same draw of effect values: the
// picture in docs/presets.png (copied from test-output/presets.png). Each
// preset must change the image of the one before it.
TEST(EffectsRender, PresetsPicture) {
  Scene scene = closeUpScene(12);
  scene.camera.sensorWidthMm *= 2.5;  // ~30 mm field: the marker and its surroundings
  scene.camera.sensorHeightMm *= 2.5;
  std::vector<cv::Mat> tiles;
  cv::Mat previous;
  for (const std::string& name : effectPresetNames()) {
    const EffectSwitches e = effectPreset(name);
    Rng rng{2024, 1};
    EffectValues v = sampleEffectValues(e, rng);
    const Frame f = renderWithEffects(e, v, scene, 3, 16);
    cv::Mat tile = SensorModel(f.sensor).toOutput(f.dn);
    if (!previous.empty()) {
      EXPECT_GT(cv::norm(tile, previous, cv::NORM_L1), 0) << name;
    }
    previous = tile;
    cv::resize(tile, tile, cv::Size(), 2, 2, cv::INTER_NEAREST);
    cv::Mat labelled(tile.rows + 28, tile.cols, CV_8UC1, cv::Scalar(255));
    tile.copyTo(labelled(cv::Rect(0, 28, tile.cols, tile.rows)));
    cv::putText(labelled, name, cv::Point(8, 20), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0), 1,
                cv::LINE_AA);
    tiles.push_back(labelled);
  }
  cv::Mat montage;
  cv::hconcat(tiles, montage);
  std::filesystem::create_directories(kOutputDir);
  writeSensorPng(kOutputDir / "presets.png", montage);
}

TEST(EffectsRender, UnevenOffMakesNonProjectorLightUniform) {
  // The whole plate at 1/10 of plate.json's resolution: lamp, dome gradient
  // and highlights vary across it.
  Scene scene = plateScene();
  scene.camera.width = 163;
  scene.camera.height = 109;
  EffectSwitches e = effectPreset("full");
  e.perspective = false;
  Rng rng{11, 2};
  const EffectValues v = sampleEffectValues(e, rng);
  auto ambientVariation = [](const Frame& f) {
    cv::Mat ambient = f.render.radiance - f.render.projectorLight;
    cv::Mat smooth;
    cv::GaussianBlur(ambient, smooth, cv::Size(), 4);
    cv::Mat inner = smooth(cv::Rect(20, 20, smooth.cols - 40, smooth.rows - 40));
    cv::Scalar mean, sd;
    cv::meanStdDev(inner, mean, sd);
    return sd[0] / mean[0];
  };
  const Frame on = renderWithEffects(e, v, scene, 1, 8);
  e.unevenIllumination = false;
  const Frame off = renderWithEffects(e, v, scene, 1, 8);
  const double cvOn = ambientVariation(on), cvOff = ambientVariation(off);
  if (!(cvOff < 0.01 && cvOn > 0.05)) {
    writeFailureImage("uneven_on", on);
    writeFailureImage("uneven_off", off);
  }
  EXPECT_LT(cvOff, 0.01);  // a uniform dome on a Lambertian plate
  EXPECT_GT(cvOn, 0.05);
}

TEST(EffectsRender, EdgeDistortionWidensMarkerEdges) {
  Scene scene = closeUpScene();
  scene.camera.sensorWidthMm *= 2.5;
  scene.camera.sensorHeightMm *= 2.5;
  EffectSwitches e = effectPreset("minimal");
  e.blur = e.noise = false;  // only the edge effect shapes the edges
  EffectValues v;
  v.exposureMs = 100;
  const Frame off = renderWithEffects(e, v, scene, 1, 16);
  e.edgeDistortion = true;
  v.projectorLensBlurPx = 1.5;
  const Frame on = renderWithEffects(e, v, scene, 1, 16);
  auto edgePixels = [](const Frame& f) {
    cv::Mat r = f.radiance;
    double lo, hi;
    cv::minMaxLoc(r, &lo, &hi);
    return cv::countNonZero((r > lo + 0.2 * (hi - lo)) & (r < lo + 0.8 * (hi - lo)));
  };
  const int wOff = edgePixels(off), wOn = edgePixels(on);
  if (!(wOn > 1.5 * wOff)) {
    writeFailureImage("edge_on", on);
    writeFailureImage("edge_off", off);
  }
  EXPECT_GT(wOn, 1.5 * wOff);
}

// An unset value keeps the scene's: a draw with nothing set changes no field
// (the scene's own fill factor, roughness, specular weight, dome gradient,
// lamp radiance, focus, power and exposure stay), whatever the scene holds.
TEST(Effects, UnsetValuesKeepTheScenesValues) {
  Scene s = plateScene();
  s.projectors[0].fillFactor = 0.7;
  s.dome.gradient = 0.25;
  auto& mat = std::get<DiffuseSpecularMaterial>(s.parts[0].material);
  mat.roughness = 0.33;
  mat.specularWeight = 0.44;
  SensorParams sensor = sensorPreset("zeiss");
  const Scene before = s;
  const SensorParams sensorBefore = sensor;
  applyEffectValues(EffectValues{}, s, sensor);
  EXPECT_EQ(s.projectors[0].fillFactor, 0.7);
  EXPECT_EQ(s.dome.gradient, 0.25);
  const auto& after = std::get<DiffuseSpecularMaterial>(s.parts[0].material);
  EXPECT_EQ(after.roughness, 0.33);
  EXPECT_EQ(after.specularWeight, 0.44);
  ASSERT_EQ(s.lamps.size(), before.lamps.size());
  for (std::size_t i = 0; i < s.lamps.size(); ++i)
    EXPECT_EQ(s.lamps[i].radiance, before.lamps[i].radiance);
  EXPECT_EQ(s.camera.focusDistanceM, before.camera.focusDistanceM);
  EXPECT_EQ(s.projectors[0].focusDistanceM, before.projectors[0].focusDistanceM);
  EXPECT_EQ(s.projectors[0].powerW, before.projectors[0].powerW);
  EXPECT_TRUE(s.camera.worldFromCamera.isApprox(before.camera.worldFromCamera, 0));
  EXPECT_EQ(sensor.exposureTimeS, sensorBefore.exposureTimeS);
  EXPECT_EQ(cv::norm(s.projectors[0].panel, before.projectors[0].panel, cv::NORM_INF), 0);
  // A set value replaces (fill factor) or scales (power) as its table says;
  // pixelation on keeps the drawn fill factor, off removes the grid.
  EffectValues v;
  v.projectorFillFactor = 0.6;
  v.projectorPowerScale = 2;
  applyEffectValues(v, s, sensor);
  EXPECT_EQ(s.projectors[0].fillFactor, 0.6);
  EXPECT_EQ(s.projectors[0].powerW, 2 * before.projectors[0].powerW);
  EffectSwitches e = effectPreset("full");
  e.perspective = true;
  removeSwitchedOffEffects(e, s, sensor);
  EXPECT_EQ(s.projectors[0].fillFactor, 0.6);
  e.pixelation = false;
  removeSwitchedOffEffects(e, s, sensor);
  EXPECT_EQ(s.projectors[0].fillFactor, 1.0);
}

// Panels drawn after the effects (the frame recipe's order) get the same
// panel effects as a panel that was there from the start.
TEST(Effects, PanelEffectsAfterTheSceneEffectsGiveTheSameBytes) {
  for (bool edge : {true, false}) {
    const Scene s = plateScene();
    EffectSwitches e = effectPreset("full");
    e.edgeDistortion = edge;
    e.perspective = true;
    Rng rng{3, edge};
    const EffectValues v = sampleEffectValues(e, rng);
    Scene together = s;
    together.projectors[0].panel = s.projectors[0].panel.clone();
    SensorParams sensor = sensorPreset("zeiss");
    applyEffects(e, v, together, sensor);
    Scene later = s;
    later.projectors[0].panel = cv::Mat();
    SensorParams sensor2 = sensorPreset("zeiss");
    applyEffects(e, v, later, sensor2);
    later.projectors[0].panel = s.projectors[0].panel.clone();
    applyPanelEffects(e, v, later.projectors[0]);
    EXPECT_TRUE(cv::norm(together.projectors[0].panel, later.projectors[0].panel, cv::NORM_INF) ==
                    0 &&
                std::memcmp(together.projectors[0].panel.data, later.projectors[0].panel.data,
                            together.projectors[0].panel.total() * 4) == 0)
        << edge;
  }
}

}  // namespace
}  // namespace projmark
