// The paper's modeled effects (Sect. 3.1.1, Fig. 4), each a switch with a
// parameter range, and the four presets:
//
//   minimal  = intensity, blur, noise
//   reduced  = minimal + perspective distortion
//   extended = reduced + overexposure
//   full     = extended + uneven illumination, pixelation, edge distortion
//
// Camera defects (vignetting, fixed-pattern noise, hot pixels) are not the
// paper's: in no preset, on only when a spec asks for them.
//
// One effect, one file (generator/effects/<name>.cpp): each opens with the
// table of its parameters (JSON key, unit, default range, allowed interval,
// what a value does, what "off" does) and holds the code that puts a drawn
// value into a scene and the code that removes the effect. The catalogue
// (effectCatalog, docs/effects.md), the JSON keys and the draw order all come
// from those tables (effect_table.h).
//
// A switched-off effect is absent from the image, not merely reduced.
//
// Every EffectValues field is optional: unset means "keep the scene's value"
// (switched-off effects leave their fields unset; removing the effect is
// removeSwitchedOffEffects' job), set means the effect replaces or scales
// the scene's value as its table says.
//
// How an image is made with effects:
//   1. values = sampleEffectValues(switches, rng)   one draw of every parameter
//   2. applyEffects(switches, values, scene, sensor, geometry)
//        = applyEffectValues + removeSwitchedOffEffects, panels included;
//      a caller that draws markers into the panels afterwards (the
//      generator's frame recipe) calls applyPanelEffects on them then
//   3. settings.maxDepth = effectMaxDepth(switches, settings.maxDepth)
//   4. render(scene, settings)
//   5. {radiance, exposure} = applyRadianceEffects(switches, values, radiance, sensor)
//   6. SensorModel(sensor with that exposure).expose(radiance, seed,
//        sensorNoiseSwitches(switches), sensorImageGeometry(camera, window origin))
//
// JSON ("effects" in a scene or dataset spec): either a preset name, or
//
// | key                   | type | default          | meaning                               |
// |-----------------------|------|------------------|---------------------------------------|
// | preset                | str  | "full"           | minimal, reduced, extended or full    |
// | intensity ... edge_distortion | bool | from preset | one switch per effect            |
// | camera_defects        | bool | false            | in no preset                          |
// | ranges                | obj  | the tables       | {"tilt_deg": [0, 15], ...} [min, max] |
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "renderer/sensor.h"

namespace projmark {

class JsonReader;
class Rng;
class SceneGeometry;
struct ProjectorModel;
struct Scene;

enum class Effect {
  Intensity,
  Blur,
  Noise,
  Perspective,
  Overexposure,
  UnevenIllumination,
  Pixelation,
  EdgeDistortion,
  CameraDefects
};
inline constexpr std::size_t kEffectCount = 9;
inline constexpr std::array<Effect, kEffectCount> kAllEffects = {
    Effect::Intensity,   Effect::Blur,           Effect::Noise,
    Effect::Perspective, Effect::Overexposure,   Effect::UnevenIllumination,
    Effect::Pixelation,  Effect::EdgeDistortion, Effect::CameraDefects};

// "intensity", "blur", "noise", "perspective", "overexposure",
// "uneven_illumination", "pixelation", "edge_distortion", "camera_defects".
const char* effectName(Effect e);
Effect effectFromName(const std::string& name);  // throws InputError

// A closed interval a generator draws uniformly from; min == max is a fixed value.
struct ValueRange {
  double min = 0;
  double max = 0;
  double sample(Rng& rng) const;
  bool contains(double v) const { return v >= min && v <= max; }
};

// Parameter ranges used when an effect is on; the JSON keys, units and
// allowed intervals are in each effect's table.
struct EffectRanges {
  ValueRange exposureMs{100, 400};                 // intensity
  ValueRange projectorPowerScale{0.5, 1.5};        // intensity
  ValueRange cameraFocusErrorMm{0, 60};            // blur
  ValueRange projectorFocusErrorMm{0, 60};         // blur
  ValueRange tiltDeg{0, 30};                       // perspective
  ValueRange inPlaneRotationDeg{0, 360};           // perspective
  ValueRange overexposureFactor{1, 4};             // overexposure
  ValueRange strayLightFraction{0, 0.03};          // overexposure
  ValueRange glareSigmaPx{8, 40};                  // overexposure
  ValueRange lampPowerScale{0.5, 2};               // uneven illumination
  ValueRange ambientGradient{0, 0.8};              // uneven illumination
  ValueRange specularWeight{0.1, 0.6};             // uneven illumination
  ValueRange projectorFillFactor{0.55, 0.9};       // pixelation
  ValueRange roughness{0.05, 0.4};                 // edge distortion
  ValueRange projectorLensBlurPx{0.3, 1.5};        // edge distortion
  ValueRange vignettingExponent{0, 2};             // camera defects
  ValueRange prnuSigma{0.005, 0.01};               // camera defects
  ValueRange dsnuEPerS{0, 5};                      // camera defects
  ValueRange hotPixelFraction{0, 2e-4};            // camera defects
  ValueRange hotPixelDarkCurrentEPerS{200, 2000};  // camera defects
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
  bool cameraDefects = false;  // in no preset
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
// The Markdown tables of docs/effects.md (tested to be in the file): the
// catalogue (one row per effect) and the parameters (one row per JSON key).
std::string effectCatalogMarkdown();
std::string effectParameterMarkdown();

// One draw of every effect parameter for one image. Unset: keep the scene's
// value (every field of a switched-off effect).
struct EffectValues {
  std::optional<double> exposureMs;                // intensity: replaces the exposure time
  std::optional<double> projectorPowerScale;       // intensity: x projector power
  std::optional<double> cameraFocusErrorMm;        // blur: + camera focus distance
  std::optional<double> projectorFocusErrorMm;     // blur: + projector focus distance
  std::optional<double> tiltDeg;                   // perspective: camera tilt about its target
  std::optional<double> rollDeg;                   // perspective: camera roll about its axis
  std::optional<double> overexposureFactor;        // overexposure: x exposure time
  std::optional<double> strayLightFraction;        // overexposure: veiling glare share
  std::optional<double> glareSigmaPx;              // overexposure: glare PSF width
  std::optional<double> lampPowerScale;            // uneven: x lamp radiance
  std::optional<double> ambientGradient;           // uneven: replaces the dome gradient
  std::optional<double> specularWeight;            // uneven: replaces the specular weight
  std::optional<double> projectorFillFactor;       // pixelation: replaces the fill factor
  std::optional<double> roughness;                 // edge distortion: replaces the roughness
  std::optional<double> projectorLensBlurPx;       // edge distortion: panel PSF sigma
  std::optional<double> vignettingExponent;        // camera defects: cos^4 x cos^e fall-off
  std::optional<double> prnuSigma;                 // camera defects: replaces the PRNU
  std::optional<double> dsnuEPerS;                 // camera defects: replaces the DSNU
  std::optional<double> hotPixelFraction;          // camera defects: replaces the hot share
  std::optional<double> hotPixelDarkCurrentEPerS;  // camera defects: hot dark current
  // Every key in table order, null for an unset field; an effect in no
  // preset (camera defects) lists its keys only when they are set.
  std::string toJson() const;
};
// The paper's effects draw from `rng`; an effect in no preset draws from its
// own stream, keyed by rng's next value (rng does not advance for it), so
// switching it on changes no other draw.
EffectValues sampleEffectValues(const EffectSwitches& e, Rng& rng);

// Puts a draw into a scene and sensor (call on a fresh copy: scales
// compound). Tilt and roll turn the camera about the point it looks at: the
// first part surface hit by its optical axis when `geometry` is given, else
// the point at its focus distance. Panels get the lens PSF.
void applyEffectValues(const EffectValues& v, Scene& scene, SensorParams& sensor,
                       const SceneGeometry* geometry = nullptr);

// Removes every switched-off effect from a scene and sensor (each effect's
// table says what "off" does). Also sets the sensor's f-number (brightness)
// from the camera's before blur off makes the camera a pinhole, so switching
// blur off changes sharpness only. Perspective off needs the geometry (built
// here from the scene when null).
void removeSwitchedOffEffects(const EffectSwitches& e, Scene& scene, SensorParams& sensor,
                              const SceneGeometry* geometry = nullptr);

// applyEffectValues, then removeSwitchedOffEffects: the one call that puts
// a frame's effects into its scene and sensor.
void applyEffects(const EffectSwitches& e, const EffectValues& v, Scene& scene,
                  SensorParams& sensor, const SceneGeometry* geometry = nullptr);

// The effects on a projector's panel image alone (edge distortion: the lens
// PSF when on, a binary panel when off), for panels drawn after
// applyEffects saw them empty. Same result as applyEffects on that panel.
void applyPanelEffects(const EffectSwitches& e, const EffectValues& v, ProjectorModel& projector);

// The projector lens PSF on a panel image (CV_32FC1, in place): the same
// bytes as cv::GaussianBlur(panel, panel, cv::Size(), sigmaPx, sigmaPx,
// cv::BORDER_REPLICATE) over the whole panel, but only the bounding box of
// the non-zero pixels, grown by the kernel's radius and widened to whole
// 64-pixel column blocks, is filtered: a panel is mostly black (markers on a
// 1920 x 1200 zero background) and the blur of an all-zero neighbourhood is
// exactly 0. sigmaPx <= 0 or an empty panel: nothing.
void blurPanel(cv::Mat& panel, double sigmaPx);

// Path depth for the renderer: 1 (direct light only, no interreflection)
// when overexposure is off, else `requested`.
int effectMaxDepth(const EffectSwitches& e, int requested);

// Post-render radiance effects and the exposure they imply: overexposure on
// -> veiling glare (a fraction of the image spread by a Gaussian PSF,
// energy conserving), exposure as given; overexposure off -> no glare, the
// exposure time lowered, if needed, so that the brightest pixel's mean
// charge stays below 80% of the full well.
struct RadianceAfterEffects {
  cv::Mat radiance;          // CV_32FC1, a new image
  double exposureTimeS = 0;  // what to expose it for
};
RadianceAfterEffects applyRadianceEffects(const EffectSwitches& e, const EffectValues& v,
                                          const cv::Mat& radiance, const SensorParams& sensor);

// The sensor noise switches an effect set implies (noise off -> none()).
SensorNoiseSwitches sensorNoiseSwitches(const EffectSwitches& e);

}  // namespace projmark
