// Effect switches, presets, the documented catalog, sampling of effect
// parameters and their application to a scene, a sensor and a radiance image.
#include "renderer/effects.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/json_reader.h"
#include "core/rng.h"
#include "renderer/scene_geometry.h"
#include "scenes/scene.h"

namespace projmark {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

struct RangeField {
  const char* key;
  ValueRange EffectRanges::*member;
  double lowest;  // physically allowed interval of the parameter
  double highest;
};

const std::vector<RangeField>& rangeFields() {
  static const std::vector<RangeField> fields = {
      {"exposure_ms", &EffectRanges::exposureMs, 1e-3, 1e6},
      {"projector_power_scale", &EffectRanges::projectorPowerScale, 0, 1e6},
      {"camera_focus_error_mm", &EffectRanges::cameraFocusErrorMm, 0, 1e4},
      {"projector_focus_error_mm", &EffectRanges::projectorFocusErrorMm, 0, 1e4},
      {"tilt_deg", &EffectRanges::tiltDeg, 0, 80},
      {"roll_deg", &EffectRanges::inPlaneRotationDeg, -360, 360},
      {"overexposure_factor", &EffectRanges::overexposureFactor, 1, 1e3},
      {"stray_light_fraction", &EffectRanges::strayLightFraction, 0, 1},
      {"glare_sigma_px", &EffectRanges::glareSigmaPx, 0.5, 1e3},
      {"lamp_power_scale", &EffectRanges::lampPowerScale, 0, 1e6},
      {"ambient_gradient", &EffectRanges::ambientGradient, -1, 1},
      {"specular_weight", &EffectRanges::specularWeight, 0, 1},
      {"projector_fill_factor", &EffectRanges::projectorFillFactor, 1e-3, 1},
      {"roughness", &EffectRanges::roughness, 1e-3, 1},
      {"projector_lens_blur_px", &EffectRanges::projectorLensBlurPx, 0, 100},
  };
  return fields;
}

// Turns the camera about the world point `pivot` by `rotation` (world frame).
void rotateCameraAbout(CameraModel& camera, const Eigen::Vector3d& pivot,
                       const Eigen::Matrix3d& rotation) {
  Transform turn = Transform::Identity();
  turn.linear() = rotation;
  turn.translation() = pivot - rotation * pivot;
  camera.worldFromCamera = turn * camera.worldFromCamera;
}

struct LookPoint {
  Eigen::Vector3d position;
  std::optional<Eigen::Vector3d> normal;  // facing the camera, if a surface was hit
};

LookPoint cameraLookPoint(const CameraModel& camera, const SceneGeometry* geometry) {
  const Eigen::Vector3d origin = camera.worldFromCamera.translation();
  const Eigen::Vector3d axis = camera.worldFromCamera.linear().col(2).normalized();
  if (geometry) {
    Ray ray;
    ray.origin = origin;
    ray.direction = axis;
    if (auto hit = geometry->intersect(ray)) return {hit->position, hit->shadingNormal};
  }
  return {origin + camera.focusDistanceM * axis, std::nullopt};
}

double materialReflectance(const Material& m) {
  return std::visit(
      [](const auto& mat) -> double {
        using T = std::decay_t<decltype(mat)>;
        if constexpr (std::is_same_v<T, LambertianMaterial>) {
          return mat.albedo;
        } else if constexpr (std::is_same_v<T, ConductorMaterial>) {
          return mat.f0;
        } else {
          return (1.0 - mat.specularWeight) * mat.diffuseAlbedo + mat.specularWeight * mat.f0;
        }
      },
      m);
}

}  // namespace

const char* effectName(Effect e) {
  switch (e) {
    case Effect::Intensity:
      return "intensity";
    case Effect::Blur:
      return "blur";
    case Effect::Noise:
      return "noise";
    case Effect::Perspective:
      return "perspective";
    case Effect::Overexposure:
      return "overexposure";
    case Effect::UnevenIllumination:
      return "uneven_illumination";
    case Effect::Pixelation:
      return "pixelation";
    case Effect::EdgeDistortion:
      return "edge_distortion";
  }
  return "?";
}

Effect effectFromName(const std::string& name) {
  for (Effect e : kAllEffects)
    if (name == effectName(e)) return e;
  throwInputError("", "", "unknown effect \"" + name + "\"");
}

double ValueRange::sample(Rng& rng) const {
  return min == max ? min : rng.uniform(min, max);
}

bool EffectSwitches::enabled(Effect e) const {
  switch (e) {
    case Effect::Intensity:
      return intensity;
    case Effect::Blur:
      return blur;
    case Effect::Noise:
      return noise;
    case Effect::Perspective:
      return perspective;
    case Effect::Overexposure:
      return overexposure;
    case Effect::UnevenIllumination:
      return unevenIllumination;
    case Effect::Pixelation:
      return pixelation;
    case Effect::EdgeDistortion:
      return edgeDistortion;
  }
  return false;
}

void EffectSwitches::set(Effect e, bool on) {
  switch (e) {
    case Effect::Intensity:
      intensity = on;
      break;
    case Effect::Blur:
      blur = on;
      break;
    case Effect::Noise:
      noise = on;
      break;
    case Effect::Perspective:
      perspective = on;
      break;
    case Effect::Overexposure:
      overexposure = on;
      break;
    case Effect::UnevenIllumination:
      unevenIllumination = on;
      break;
    case Effect::Pixelation:
      pixelation = on;
      break;
    case Effect::EdgeDistortion:
      edgeDistortion = on;
      break;
  }
}

std::string EffectSwitches::toJson() const {
  nlohmann::ordered_json j;
  j["preset"] = preset;
  for (Effect e : kAllEffects) j[effectName(e)] = enabled(e);
  nlohmann::ordered_json r;
  for (const RangeField& f : rangeFields())
    r[f.key] = {(ranges.*f.member).min, (ranges.*f.member).max};
  j["ranges"] = r;
  return j.dump();
}

EffectSwitches effectPreset(const std::string& name) {
  // The paper's Fig. 4: each preset adds effects to the one before it.
  const std::vector<std::string>& names = effectPresetNames();
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end())
    throwInputError(
        "", "",
        "unknown effect preset \"" + name + "\" (expected minimal, reduced, extended or full)");
  const int level = static_cast<int>(it - names.begin());
  EffectSwitches e;
  e.preset = name;
  e.intensity = e.blur = e.noise = true;
  e.perspective = level >= 1;
  e.overexposure = level >= 2;
  e.unevenIllumination = e.pixelation = e.edgeDistortion = level >= 3;
  return e;
}

const std::vector<std::string>& effectPresetNames() {
  static const std::vector<std::string> names = {"minimal", "reduced", "extended", "full"};
  return names;
}

EffectSwitches parseEffects(const JsonReader& r) {
  if (r.isString()) {
    const std::string name = r.asString();
    const auto& names = effectPresetNames();
    if (std::find(names.begin(), names.end(), name) == names.end())
      r.fail("expected one of minimal, reduced, extended, full (got \"" + name + "\")");
    return effectPreset(name);
  }
  if (!r.isObject()) r.fail("expected a preset name or an object, got " + jsonTypeName(r.json()));
  EffectSwitches e = effectPreset(r.choice("preset", effectPresetNames(), std::string("full")));
  for (Effect effect : kAllEffects) e.set(effect, r.boolean(effectName(effect), e.enabled(effect)));
  if (auto ranges = r.optionalObject("ranges")) {
    for (const RangeField& f : rangeFields()) {
      if (!ranges->has(f.key)) continue;
      ValueRange& range = e.ranges.*f.member;
      const std::vector<double> v =
          ranges->numbers(f.key, 2, std::nullopt, {.min = f.lowest, .max = f.highest});
      if (v[0] > v[1]) ranges->failAt(f.key, "expected [min, max] with min <= max");
      range = {v[0], v[1]};
    }
    ranges->finish();
  }
  r.finish();
  return e;
}

const std::vector<EffectInfo>& effectCatalog() {
  static const std::vector<EffectInfo> catalog = {
      {Effect::Intensity, "intensity", "exposure_ms 100-400, projector_power_scale 0.5-1.5",
       "nominal exposure and projector power",
       "the marker's brightness varies with projector power and exposure time (camera equation)",
       "EffectsRender.IntensityScalesMarkerSignal"},
      {Effect::Blur, "blur", "camera_focus_error_mm 0-60, projector_focus_error_mm 0-60",
       "pinhole camera and projector (aperture 0), same exposure",
       "defocus of the camera and projector lenses blurs the marker (thin-lens circle of "
       "confusion)",
       "EffectsRender.BlurOffIsSharperWithSameSignal"},
      {Effect::Noise, "noise", "the sensor's shot, dark and read noise",
       "the noise-free mean: repeated exposures are identical",
       "photon shot noise, dark current and read noise of the sensor (photon transfer)",
       "Effects.NoiseOffGivesTheMean, Sensor.PhotonTransfer*"},
      {Effect::Perspective, "perspective", "tilt_deg 0-30, roll_deg 0-360",
       "camera axis along the surface normal (tilt 0), no roll",
       "the camera views the surface obliquely, so markers are foreshortened",
       "Effects.PerspectiveOffLooksAlongTheNormal, Effects.TiltTurnsTheCameraAboutItsTarget"},
      {Effect::Overexposure, "overexposure",
       "overexposure_factor 1-4, stray_light_fraction 0-0.03, glare_sigma_px 8-40",
       "no blooming, exposure capped below the full well, no interreflection, no stray light",
       "saturation and blooming of bright markers and a background intensity rise from "
       "interreflected and scattered projector light",
       "EffectsRender.OverexposureOffNeverSaturates, Sensor.BloomingConservesCharge"},
      {Effect::UnevenIllumination, "uneven_illumination",
       "lamp_power_scale 0.5-2, ambient_gradient 0-0.8, specular_weight 0.1-0.6",
       "no area lamps, uniform dome, diffuse-only materials",
       "ceiling lamps, a graded ambient and specular highlights light the part unevenly",
       "Effects.UnevenOffIsUniformAndDiffuse, "
       "EffectsRender.UnevenOffMakesNonProjectorLightUniform"},
      {Effect::Pixelation, "pixelation", "projector_fill_factor 0.55-0.9",
       "projector fill factor 1 (no dark grid between panel pixels)",
       "the projector's pixel grid shows inside markers at low exposure",
       "EffectsRender.PixelationOffHasNoGridFrequency"},
      {Effect::EdgeDistortion, "edge_distortion",
       "projector_lens_blur_px 0.3-1.5, roughness 0.05-0.4, panel anti-aliasing",
       "no projector lens PSF, binary panel (no anti-aliased edges), scene roughness",
       "the projector's lens PSF, anti-aliased panel edges and surface roughness fray marker "
       "edges",
       "Effects.EdgeDistortionOffBinarisesThePanel, EffectsRender.EdgeDistortionWidensMarkerEdges"},
  };
  return catalog;
}

std::string effectCatalogMarkdown() {
  std::ostringstream md;
  md << "| effect | parameters when on | off means | physics | proved by |\n";
  md << "|---|---|---|---|---|\n";
  for (const EffectInfo& i : effectCatalog())
    md << "| " << i.name << " | " << i.parameters << " | " << i.offMeans << " | " << i.description
       << " | " << i.test << " |\n";
  return md.str();
}

std::string EffectValues::toJson() const {
  nlohmann::ordered_json j = {{"exposure_ms", exposureMs},
                              {"projector_power_scale", projectorPowerScale},
                              {"camera_focus_error_mm", cameraFocusErrorMm},
                              {"projector_focus_error_mm", projectorFocusErrorMm},
                              {"tilt_deg", tiltDeg},
                              {"roll_deg", rollDeg},
                              {"overexposure_factor", overexposureFactor},
                              {"stray_light_fraction", strayLightFraction},
                              {"glare_sigma_px", glareSigmaPx},
                              {"lamp_power_scale", lampPowerScale},
                              {"ambient_gradient", ambientGradient},
                              {"specular_weight", specularWeight},
                              {"projector_fill_factor", projectorFillFactor},
                              {"roughness", roughness},
                              {"projector_lens_blur_px", projectorLensBlurPx}};
  return j.dump();
}

EffectValues sampleEffectValues(const EffectSwitches& e, Rng& rng) {
  const EffectRanges& r = e.ranges;
  EffectValues v;
  // Every range is drawn whether or not its effect is on, so that switching
  // one effect off leaves the draws of the others unchanged (ablations compare
  // like with like).
  auto draw = [&](const ValueRange& range) { return range.sample(rng); };
  auto sign = [&] { return rng.uniform() < 0.5 ? -1.0 : 1.0; };
  const double exposure = draw(r.exposureMs), power = draw(r.projectorPowerScale);
  const double camFocus = draw(r.cameraFocusErrorMm) * sign();
  const double projFocus = draw(r.projectorFocusErrorMm) * sign();
  const double tilt = draw(r.tiltDeg), roll = draw(r.inPlaneRotationDeg);
  const double over = draw(r.overexposureFactor), stray = draw(r.strayLightFraction),
               glare = draw(r.glareSigmaPx);
  const double lamps = draw(r.lampPowerScale), gradient = draw(r.ambientGradient),
               specular = draw(r.specularWeight);
  const double fill = draw(r.projectorFillFactor);
  const double rough = draw(r.roughness), lensBlur = draw(r.projectorLensBlurPx);
  if (e.intensity) {
    v.exposureMs = exposure;
    v.projectorPowerScale = power;
  }
  if (e.blur) {
    v.cameraFocusErrorMm = camFocus;
    v.projectorFocusErrorMm = projFocus;
  }
  if (e.perspective) {
    v.tiltDeg = tilt;
    v.rollDeg = roll;
  }
  if (e.overexposure) {
    v.overexposureFactor = over;
    v.strayLightFraction = stray;
    v.glareSigmaPx = glare;
  }
  if (e.unevenIllumination) {
    v.lampPowerScale = lamps;
    v.ambientGradient = gradient;
    v.specularWeight = specular;
  }
  if (e.pixelation) v.projectorFillFactor = fill;
  if (e.edgeDistortion) {
    v.roughness = rough;
    v.projectorLensBlurPx = lensBlur;
  }
  return v;
}

void blurPanel(cv::Mat& panel, double sigmaPx) {
  if (!(sigmaPx > 0) || panel.empty()) return;
  CV_Assert(panel.type() == CV_32FC1);
  // Rows and columns holding a non-zero bit pattern (-0.0 counts: harmless,
  // it only widens the box). An OR over a row's words is a cheap test.
  int x0 = panel.cols, x1 = -1, y0 = panel.rows, y1 = -1;
  for (int y = 0; y < panel.rows; ++y) {
    const auto* row = reinterpret_cast<const std::uint32_t*>(panel.ptr<float>(y));
    std::uint32_t any = 0;
    for (int x = 0; x < panel.cols; ++x) any |= row[x];
    if (!any) continue;
    y0 = std::min(y0, y);
    y1 = y;
    int a = 0, b = panel.cols - 1;
    while (!row[a]) ++a;
    while (!row[b]) --b;
    x0 = std::min(x0, a);
    x1 = std::max(x1, b);
  }
  if (y1 < 0) return;  // all zero: the blur is zero
  // OpenCV's kernel for a float image has ksize = round(8 sigma + 1) | 1,
  // so a radius <= 4 sigma + 1; one more pixel of margin for safety.
  const int r = static_cast<int>(std::ceil(4 * sigmaPx)) + 2;
  // Whole 64-pixel column blocks from the panel's left edge: OpenCV's row
  // filter runs SIMD lanes over the ROI and a scalar loop over a ROI's ragged
  // end, which may round differently (FMA); with the ROI's width a multiple
  // of 64 (or reaching the panel's right edge, as the full blur does) every
  // pixel takes the path it takes in a whole-panel blur.
  constexpr int kBlock = 64;
  const int left = std::max(0, x0 - r) / kBlock * kBlock;
  int right = std::min(panel.cols, (x1 + r + 1 + kBlock - 1) / kBlock * kBlock);
  if (panel.cols - right < kBlock) right = panel.cols;
  const int top = std::max(0, y0 - r), bottom = std::min(panel.rows, y1 + r + 1);
  if (left == 0 && top == 0 && right == panel.cols && bottom == panel.rows) {
    cv::GaussianBlur(panel, panel, cv::Size(), sigmaPx, sigmaPx, cv::BORDER_REPLICATE);
    return;
  }
  // A ROI filter reads its neighbours outside the ROI from the whole panel
  // (not BORDER_ISOLATED), so it sees exactly what the whole-panel blur sees;
  // the result goes through a separate image, the source stays intact.
  const cv::Rect roi(left, top, right - left, bottom - top);
  cv::Mat blurred;
  cv::GaussianBlur(panel(roi), blurred, cv::Size(), sigmaPx, sigmaPx, cv::BORDER_REPLICATE);
  blurred.copyTo(panel(roi));
}

void applyEffectValues(const EffectValues& v, Scene& scene, SensorParams& sensor,
                       const SceneGeometry* geometry) {
  // Intensity and overexposure: exposure time and projector power.
  if (v.exposureMs > 0) sensor.exposureTimeS = v.exposureMs * 1e-3;
  sensor.exposureTimeS *= v.overexposureFactor;
  // Blur: move the focus planes (never closer than 1 cm).
  CameraModel& cam = scene.camera;
  cam.focusDistanceM = std::max(0.01, cam.focusDistanceM + v.cameraFocusErrorMm * 1e-3);
  for (ProjectorModel& p : scene.projectors) {
    p.powerW *= v.projectorPowerScale;
    p.focusDistanceM = std::max(0.01, p.focusDistanceM + v.projectorFocusErrorMm * 1e-3);
    p.fillFactor = v.projectorFillFactor;
    blurPanel(p.panel, v.projectorLensBlurPx);
  }
  // Perspective: roll about the optical axis, then tilt about the camera's
  // x axis, both through the point the camera looks at.
  if (v.tiltDeg != 0 || v.rollDeg != 0) {
    const Eigen::Vector3d pivot = cameraLookPoint(cam, geometry).position;
    const Eigen::Vector3d axis = cam.worldFromCamera.linear().col(2).normalized();
    rotateCameraAbout(cam, pivot,
                      Eigen::AngleAxisd(v.rollDeg * kDegToRad, axis).toRotationMatrix());
    const Eigen::Vector3d xAxis = cam.worldFromCamera.linear().col(0).normalized();
    rotateCameraAbout(cam, pivot,
                      Eigen::AngleAxisd(v.tiltDeg * kDegToRad, xAxis).toRotationMatrix());
  }
  // Uneven illumination.
  for (AreaLamp& lamp : scene.lamps) lamp.radiance *= v.lampPowerScale;
  scene.dome.gradient = v.ambientGradient;
  for (Part& part : scene.parts) {
    if (auto* ds = std::get_if<DiffuseSpecularMaterial>(&part.material))
      ds->specularWeight = v.specularWeight;
    // Edge distortion: the roughness of the sheet metal.
    if (v.roughness > 0) {
      if (auto* c = std::get_if<ConductorMaterial>(&part.material)) c->roughness = v.roughness;
      if (auto* ds = std::get_if<DiffuseSpecularMaterial>(&part.material))
        ds->roughness = v.roughness;
    }
  }
}

void applyEffects(const EffectSwitches& e, Scene& scene, SensorParams& sensor,
                  const SceneGeometry* geometry) {
  CameraModel& cam = scene.camera;
  // The camera's f-number sets the exposure, so that a pinhole (blur off)
  // renders as bright as the lens it replaces.
  if (cam.fNumber > 0) sensor.fNumber = cam.fNumber;
  if (!e.blur) {
    cam.fNumber = 0;
    for (ProjectorModel& p : scene.projectors) p.apertureRadiusM = 0;
  }
  if (!e.perspective) {
    std::optional<SceneGeometry> built;
    if (!geometry) geometry = &built.emplace(scene);
    const LookPoint look = cameraLookPoint(cam, geometry);
    if (look.normal) {
      const Eigen::Vector3d axis = cam.worldFromCamera.linear().col(2).normalized();
      const Eigen::Matrix3d turn =
          Eigen::Quaterniond::FromTwoVectors(axis, -*look.normal).toRotationMatrix();
      rotateCameraAbout(cam, look.position, turn);
    }
  }
  if (!e.overexposure) {
    sensor.blooming = false;
    for (ProjectorModel& p : scene.projectors) p.contrastRatio = 1e15;  // black level ~0
  }
  if (!e.unevenIllumination) {
    scene.lamps.clear();
    scene.dome.gradient = 0;
    for (Part& part : scene.parts)
      part.material = LambertianMaterial{std::clamp(materialReflectance(part.material), 0.0, 1.0)};
  }
  if (!e.pixelation)
    for (ProjectorModel& p : scene.projectors) p.fillFactor = 1.0;
  if (!e.edgeDistortion) {
    // Each panel pixel fully on or off: no grey anti-aliased edge pixels.
    for (ProjectorModel& p : scene.projectors) {
      if (p.panel.empty()) continue;
      double maxValue = 0;
      cv::minMaxLoc(p.panel, nullptr, &maxValue);
      cv::Mat on = p.panel >= 0.5 * maxValue;
      cv::Mat binary(p.panel.size(), CV_32FC1, cv::Scalar(0.0));
      binary.setTo(maxValue, on);
      p.panel = binary;
    }
  }
}

int effectMaxDepth(const EffectSwitches& e, int requested) {
  return e.overexposure ? requested : std::min(requested, 1);
}

cv::Mat applyRadianceEffects(const EffectSwitches& e, const EffectValues& v,
                             const cv::Mat& radiance, SensorParams& sensor) {
  CV_Assert(radiance.type() == CV_32FC1);
  cv::Mat out = radiance.clone();
  if (e.overexposure && v.strayLightFraction > 0 && v.glareSigmaPx > 0) {
    // Veiling glare: light scattered inside the lens and by the part spreads
    // a fraction of the image over a wide PSF (energy-conserving up to the
    // image border, where the reflected border keeps it in the frame).
    cv::Mat spread;
    cv::GaussianBlur(out, spread, cv::Size(), v.glareSigmaPx, v.glareSigmaPx, cv::BORDER_REFLECT);
    out = (1.0 - v.strayLightFraction) * out + v.strayLightFraction * spread;
  }
  if (!e.overexposure) {
    double peak = 0;
    cv::Mat finite = out == out;  // excludes NaN
    cv::minMaxLoc(out, nullptr, &peak, nullptr, nullptr, finite);
    const SensorModel model(sensor);
    const double t = sensor.exposureTimeS;
    if (t > 0 && peak > 0) {
      const double ratePerRadiance = model.electronsPerRadiance() / t;  // e-/s per unit L
      const double rate = peak * ratePerRadiance + sensor.darkCurrentEPerS;
      const double limit = 0.8 * sensor.fullWellE / rate;
      sensor.exposureTimeS = std::min(t, limit);
    }
  }
  return out;
}

SensorNoiseSwitches sensorNoiseSwitches(const EffectSwitches& e) {
  return e.noise ? SensorNoiseSwitches{} : SensorNoiseSwitches::none();
}

}  // namespace projmark
