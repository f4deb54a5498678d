// The paper's modeled effects (Sect. 3.1.1, Fig. 4), each a switch with a
// parameter range, and the four presets:
//
//   minimal  = intensity, blur, noise
//   reduced  = minimal + perspective distortion
//   extended = reduced + overexposure
//   full     = extended + uneven illumination, pixelation, edge distortion
//
// A switched-off effect is absent from the image, not merely reduced
// (applyEffects below says how each one is removed). effectCatalog() is the
// documented list; docs/effects.md is kept in sync with it by a test.
//
// | JSON key              | type | default (preset) | meaning                               |
// |-----------------------|------|------------------|---------------------------------------|
// | preset                | str  | "full"           | minimal, reduced, extended or full    |
// | intensity             | bool | from preset      | vary projector power / exposure time  |
// | blur                  | bool | from preset      | camera and projector defocus          |
// | noise                 | bool | from preset      | shot, dark and read noise             |
// | perspective           | bool | from preset      | camera tilt 0-30 deg and pose         |
// | overexposure          | bool | from preset      | saturation, blooming, stray light     |
// | uneven_illumination   | bool | from preset      | lamps, ambient gradient, highlights   |
// | pixelation            | bool | from preset      | projector pixel grid (fill factor)    |
// | edge_distortion       | bool | from preset      | projector lens blur, roughness, AA    |
// | ranges                | obj  | see ValueRange   | {"tilt_deg": [0, 30], ...} overrides  |
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "renderer/sensor.h"

namespace projmark {

class JsonReader;
class Rng;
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

// Parameter ranges used when an effect is on. When it is off, the value is
// the "off" value documented in effectCatalog() (e.g. tilt 0, fill factor 1).
struct EffectRanges {
  // Intensity
  ValueRange exposureMs{100, 400};           // ms, paper: 100, 250, 400 ms
  ValueRange projectorPowerScale{0.5, 1.5};  // x nominal projector radiance
  // Blur (defocus): distance between focus plane and the part
  ValueRange cameraFocusErrorMm{0, 40};
  ValueRange projectorFocusErrorMm{0, 40};
  // Perspective distortion
  ValueRange tiltDeg{0, 30};  // camera tilt against the surface normal
  ValueRange inPlaneRotationDeg{0, 360};
  // Overexposure: exposure beyond the one that just fills the full well on
  // the marker, and projector light scattered into the background
  ValueRange overexposureFactor{1, 4};
  ValueRange strayLightFraction{0, 0.03};
  // Uneven illumination
  ValueRange lampPowerScale{0, 1};      // x nominal ceiling lamp power
  ValueRange ambientGradient{0, 0.8};   // relative top-bottom dome difference
  ValueRange specularWeight{0.1, 0.6};  // specular share of the metal material
  // Pixelation: fraction of a projector pixel that emits light
  ValueRange projectorFillFactor{0.55, 0.9};
  // Edge distortion
  ValueRange roughness{0.05, 0.4};         // GGX alpha of the sheet metal
  ValueRange projectorLensBlurPx{0, 1.5};  // projector lens PSF sigma, panel px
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
  // {"preset": "full", "intensity": true, ...} for sidecars and manifests.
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

// Removes every switched-off effect from a scene and sensor:
//   intensity off    -> nominal projector power and exposure (no variation)
//   blur off         -> pinhole camera and projector (aperture 0)
//   noise off        -> (sensor) the noise-free mean; see sensorNoiseSwitches
//   perspective off  -> camera looks straight at the part (tilt 0)
//   overexposure off -> no blooming, exposure capped so the brightest marker
//                       stays below the full well, no stray/interreflected
//                       projector light
//   uneven off       -> no area lamps, uniform dome, diffuse-only material
//   pixelation off   -> projector fill factor 1
//   edge dist. off   -> projector in focus, no panel anti-aliasing, low roughness
void applyEffects(const EffectSwitches& e, Scene& scene, SensorParams& sensor);

// The sensor noise switches an effect set implies (noise off -> none()).
SensorNoiseSwitches sensorNoiseSwitches(const EffectSwitches& e);

}  // namespace projmark
