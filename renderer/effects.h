// The paper's modeled effects (Sect. 3.1.1, Fig. 4), each a switch with a
// parameter range, and the four presets:
//
//   minimal  = intensity, blur, noise
//   reduced  = minimal + perspective distortion
//   extended = reduced + overexposure
//   full     = extended + uneven illumination, pixelation, edge distortion
//
// A switched-off effect is absent from the image, not merely reduced.
// effectCatalog() is the documented list (name, parameters, what "off"
// does, physics, the test that proves it); docs/effects.md holds the same
// table and a test keeps the two in sync.
//
// How an image is made with effects (each step a function below):
//   1. values = sampleEffectValues(switches, rng)  one draw of every parameter;
//                                                  switched-off effects get
//                                                  their "off" value
//   2. applyEffectValues(values, scene, sensor)    put the draw into a fresh
//                                                  copy of the scene
//   3. applyEffects(switches, scene, sensor)       remove what is switched off
//   4. settings.maxDepth = effectMaxDepth(switches, settings.maxDepth)
//   5. render(scene, settings)
//   6. radiance = applyRadianceEffects(switches, values, radiance, sensor)
//                                                  veiling glare; exposure cap
//   7. SensorModel(sensor).exposeToOutput(radiance, seed,
//                                         sensorNoiseSwitches(switches))
//
// JSON ("effects" in a scene or dataset spec): either a preset name, or
//
// | key                   | type | default          | meaning                               |
// |-----------------------|------|------------------|---------------------------------------|
// | preset                | str  | "full"           | minimal, reduced, extended or full    |
// | intensity             | bool | from preset      | vary projector power, exposure time   |
// | blur                  | bool | from preset      | camera and projector defocus          |
// | noise                 | bool | from preset      | shot, dark and read noise             |
// | perspective           | bool | from preset      | camera tilt and roll                  |
// | overexposure          | bool | from preset      | saturation, blooming, stray light     |
// | uneven_illumination   | bool | from preset      | lamps, ambient gradient, highlights   |
// | pixelation            | bool | from preset      | projector pixel grid (fill factor)    |
// | edge_distortion       | bool | from preset      | projector lens PSF, panel AA, rough.  |
// | ranges                | obj  | EffectRanges     | {"tilt_deg": [0, 15], ...} [min, max] |
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "renderer/sensor.h"

namespace projmark {

class JsonReader;
class Rng;
class SceneGeometry;
struct Scene;

enum class Effect {
  Intensity,
  Blur,
  Noise,
  Perspective,
  Overexposure,
  UnevenIllumination,
  Pixelation,
  EdgeDistortion
};
inline constexpr std::size_t kEffectCount = 8;
inline constexpr std::array<Effect, kEffectCount> kAllEffects = {
    Effect::Intensity,   Effect::Blur,          Effect::Noise,
    Effect::Perspective, Effect::Overexposure,  Effect::UnevenIllumination,
    Effect::Pixelation,  Effect::EdgeDistortion};

// "intensity", "blur", "noise", "perspective", "overexposure",
// "uneven_illumination", "pixelation", "edge_distortion".
const char* effectName(Effect e);
Effect effectFromName(const std::string& name);  // throws InputError

// A closed interval a generator draws uniformly from; min == max is a fixed value.
struct ValueRange {
  double min = 0;
  double max = 0;
  double sample(Rng& rng) const;
  bool contains(double v) const { return v >= min && v <= max; }
};

// Parameter ranges used when an effect is on (JSON key in brackets).
struct EffectRanges {
  // Intensity
  ValueRange exposureMs{100, 400};           // [exposure_ms] paper: 100, 250, 400 ms
  ValueRange projectorPowerScale{0.5, 1.5};  // [projector_power_scale] x nominal power
  // Blur: distance of the focus plane from where the scene focused it
  ValueRange cameraFocusErrorMm{0, 60};     // [camera_focus_error_mm]
  ValueRange projectorFocusErrorMm{0, 60};  // [projector_focus_error_mm]
  // Perspective distortion
  ValueRange tiltDeg{0, 30};              // [tilt_deg] camera tilt about its x axis
  ValueRange inPlaneRotationDeg{0, 360};  // [roll_deg] camera roll about its axis
  // Overexposure
  ValueRange overexposureFactor{1, 4};     // [overexposure_factor] x sampled exposure
  ValueRange strayLightFraction{0, 0.03};  // [stray_light_fraction] veiling glare share
  ValueRange glareSigmaPx{8, 40};          // [glare_sigma_px] glare PSF width
  // Uneven illumination
  ValueRange lampPowerScale{0.5, 2};    // [lamp_power_scale] x scene lamp radiance
  ValueRange ambientGradient{0, 0.8};   // [ambient_gradient] dome zenith/nadir gradient
  ValueRange specularWeight{0.1, 0.6};  // [specular_weight] of diffuse+specular parts
  // Pixelation
  ValueRange projectorFillFactor{0.55, 0.9};  // [projector_fill_factor]
  // Edge distortion
  ValueRange roughness{0.05, 0.4};           // [roughness] GGX alpha of the parts
  ValueRange projectorLensBlurPx{0.3, 1.5};  // [projector_lens_blur_px] PSF sigma, panel px
};

struct EffectSwitches {
  bool intensity = true;
  bool blur = true;
  bool noise = true;
  bool perspective = true;
  bool overexposure = true;
  bool unevenIllumination = true;
  bool pixelation = true;
  bool edgeDistortion = true;
  EffectRanges ranges;
  std::string preset = "full";  // the preset it started from (for metadata)

  bool enabled(Effect e) const;
  void set(Effect e, bool on);
  // {"preset": .., "intensity": true, .., "ranges": {..}}: parseEffects reads it back.
  std::string toJson() const;
};

// minimal | reduced | extended | full; throws InputError for anything else.
EffectSwitches effectPreset(const std::string& name);
const std::vector<std::string>& effectPresetNames();

// Either a preset name ("full") or an object {"preset": "reduced", "noise":
// false, "ranges": {"tilt_deg": [0, 15]}}; unknown fields are rejected.
EffectSwitches parseEffects(const JsonReader& r);

struct EffectInfo {
  Effect effect;
  std::string name;         // JSON key
  std::string parameters;   // parameters and ranges when on
  std::string offMeans;     // what switching it off does
  std::string description;  // one-line physical description
  std::string test;         // the test that proves it
};
const std::vector<EffectInfo>& effectCatalog();
// The Markdown table of docs/effects.md (tested to be in the file).
std::string effectCatalogMarkdown();

// One draw of every effect parameter for one image. Off effects hold their
// off value (listed with each field).
struct EffectValues {
  double exposureMs = 0;             // intensity; 0 = keep the sensor's exposure
  double projectorPowerScale = 1;    // intensity; off: 1
  double cameraFocusErrorMm = 0;     // blur; off: 0 (and pinhole, see applyEffects)
  double projectorFocusErrorMm = 0;  // blur; off: 0
  double tiltDeg = 0;                // perspective; off: 0
  double rollDeg = 0;                // perspective; off: 0
  double overexposureFactor = 1;     // overexposure; off: 1
  double strayLightFraction = 0;     // overexposure; off: 0
  double glareSigmaPx = 0;           // overexposure
  double lampPowerScale = 0;         // uneven; off: 0 (no lamps)
  double ambientGradient = 0;        // uneven; off: 0
  double specularWeight = 0;         // uneven; off: 0 (diffuse only)
  double projectorFillFactor = 1;    // pixelation; off: 1
  double roughness = 0;              // edge distortion; 0 = keep the parts' roughness
  double projectorLensBlurPx = 0;    // edge distortion; off: 0
  std::string toJson() const;
};
EffectValues sampleEffectValues(const EffectSwitches& e, Rng& rng);

// Puts a draw into a scene and sensor (call on a fresh copy: scales compound).
// Tilt and roll turn the camera about the point it looks at: the first part
// surface hit by its optical axis when `geometry` is given, else the point
// at its focus distance.
void applyEffectValues(const EffectValues& v, Scene& scene, SensorParams& sensor,
                       const SceneGeometry* geometry = nullptr);

// The projector lens PSF on a panel image (CV_32FC1, in place): the same
// bytes as cv::GaussianBlur(panel, panel, cv::Size(), sigmaPx, sigmaPx,
// cv::BORDER_REPLICATE) over the whole panel, but only the bounding box of
// the non-zero pixels, grown by the kernel's radius and widened to whole
// 64-pixel column blocks, is filtered: a panel is mostly black (markers on a
// 1920 x 1200 zero background) and the blur of an all-zero neighbourhood is
// exactly 0. sigmaPx <= 0 or an empty panel: nothing.
void blurPanel(cv::Mat& panel, double sigmaPx);

// Removes every switched-off effect from a scene and sensor. Also sets the
// sensor's f-number (brightness) from the camera's before blur off makes the
// camera a pinhole, so switching blur off changes sharpness only.
//   intensity off    -> nothing here (no variation: sampleEffectValues keeps
//                       the nominal power and exposure)
//   blur off         -> pinhole camera and projector (aperture 0)
//   noise off        -> nothing here; sensorNoiseSwitches() -> none()
//   perspective off  -> camera turned about the point it looks at until its
//                       axis is the surface normal there (tilt 0); needs the
//                       geometry (built here from the scene when null);
//                       unchanged if the axis hits no part
//   overexposure off -> no blooming; exposure capped by applyRadianceEffects;
//                       no interreflections (effectMaxDepth); projector
//                       black level 0 (no stray projector light)
//   uneven off       -> no area lamps, uniform dome, diffuse-only materials
//                       (Lambertian, albedo = the material's reflectance)
//   pixelation off   -> projector fill factor 1
//   edge dist. off   -> no projector lens PSF (applyEffectValues blurs the
//                       panel only when on), panel binarised (no
//                       anti-aliased edge pixels), parts keep the scene's
//                       roughness (no roughness variation)
void applyEffects(const EffectSwitches& e, Scene& scene, SensorParams& sensor,
                  const SceneGeometry* geometry = nullptr);

// Path depth for the renderer: 1 (direct light only, no interreflection)
// when overexposure is off, else `requested`.
int effectMaxDepth(const EffectSwitches& e, int requested);

// Post-render radiance effects and exposure: overexposure on -> veiling glare
// (a fraction of the image spread by a Gaussian PSF, energy conserving);
// overexposure off -> the exposure time is lowered, if needed, so that the
// brightest pixel's mean charge stays below 80% of the full well.
cv::Mat applyRadianceEffects(const EffectSwitches& e, const EffectValues& v,
                             const cv::Mat& radiance, SensorParams& sensor);

// The sensor noise switches an effect set implies (noise off -> none()).
SensorNoiseSwitches sensorNoiseSwitches(const EffectSwitches& e);

}  // namespace projmark
