// Camera defects: the lens's relative illumination (natural cos^4 fall-off
// and vignetting) and the sensor's fixed pattern (PRNU, DSNU, hot pixels),
// renderer/sensor.h. Not one of the paper's effects: in no preset, on only
// when a spec switches it on ("camera_defects": true).
//
// clang-format off
// | key                            | unit | default         | allowed   | when set                                                  | off                        |
// |--------------------------------|------|-----------------|-----------|-----------------------------------------------------------|----------------------------|
// | vignetting_exponent            | 1    | [0, 2]          | [0, 16]   | cos^4 fall-off on, times cos^e of the chief-ray angle     | uniform illumination       |
// | prnu_sigma                     | 1    | [0.005, 0.01]   | [0, 0.5]  | rms of the per-pixel gain around 1                        | every pixel gain 1         |
// | dsnu_e_per_s                   | e-/s | [0, 5]          | [0, 1e4]  | rms of the per-pixel dark current around the sensor's     | one dark current           |
// | hot_pixel_fraction             | 1    | [0, 2e-4]       | [0, 0.01] | share of pixels with the hot dark current                 | no hot pixels              |
// | hot_pixel_dark_current_e_per_s | e-/s | [200, 2000]     | [0, 1e6]  | a hot pixel's dark current                                | -                          |
// clang-format on
// The pattern itself is the sensor's (fixed_pattern_seed, one per sensor of
// a dataset): the draws scale it, so every frame shows the same camera.
// Its draws come from their own stream (sampleEffectValues), and a record
// lists its keys only when it is on, so switching it on changes nothing
// else and leaving it off keeps every existing dataset's bytes.
#include "generator/effects/effect_table.h"

namespace projmark {
namespace {

void apply(const EffectValues& v, Scene&, SensorParams& sensor, const SceneGeometry*) {
  if (v.vignettingExponent) {
    sensor.cos4Falloff = true;
    sensor.vignettingExponent = *v.vignettingExponent;
  }
  if (v.prnuSigma) sensor.prnuSigma = *v.prnuSigma;
  if (v.dsnuEPerS) sensor.dsnuEPerS = *v.dsnuEPerS;
  if (v.hotPixelFraction) sensor.hotPixelFraction = *v.hotPixelFraction;
  if (v.hotPixelDarkCurrentEPerS) sensor.hotPixelDarkCurrentEPerS = *v.hotPixelDarkCurrentEPerS;
}

void remove(Scene&, SensorParams& sensor, const SceneGeometry*) {
  sensor.cos4Falloff = false;
  sensor.vignettingExponent = 0;
  sensor.prnuSigma = 0;
  sensor.dsnuEPerS = 0;
  sensor.hotPixelFraction = 0;
}

}  // namespace

const EffectDefinition& cameraDefectsEffect() {
  // clang-format off
  static const EffectDefinition def{
      Effect::CameraDefects, "camera_defects",
      {{"vignetting_exponent", "1", &EffectRanges::vignettingExponent,
        &EffectValues::vignettingExponent, 0, 16, false,
        "switches the cos^4 fall-off on and multiplies it by cos^e of the chief-ray angle"},
       {"prnu_sigma", "1", &EffectRanges::prnuSigma, &EffectValues::prnuSigma, 0, 0.5, false,
        "rms of the sensor's per-pixel gain around 1 (PRNU)"},
       {"dsnu_e_per_s", "e-/s", &EffectRanges::dsnuEPerS, &EffectValues::dsnuEPerS, 0, 1e4, false,
        "rms of the per-pixel dark current around the sensor's (DSNU)"},
       {"hot_pixel_fraction", "1", &EffectRanges::hotPixelFraction,
        &EffectValues::hotPixelFraction, 0, 0.01, false,
        "share of the sensor's pixels with the hot dark current"},
       {"hot_pixel_dark_current_e_per_s", "e-/s", &EffectRanges::hotPixelDarkCurrentEPerS,
        &EffectValues::hotPixelDarkCurrentEPerS, 0, 1e6, false,
        "dark current of a hot pixel"}},
      "in no preset",
      "uniform illumination, no fixed pattern (every pixel the same gain and dark current)",
      "the lens's cos^4 fall-off and vignetting darken the image corners; the sensor's "
      "fixed-pattern gain and dark-current non-uniformity and its hot pixels",
      "Sensor.VignettingIsCos4OfTheChiefRayAngle, Sensor.PrnuIsTheSensorsOwnPattern, "
      "Sensor.DarkFramesShowDsnuAndHotPixels, Effects.CameraDefectsDrawFromTheirOwnStream",
      apply, remove, true};
  // clang-format on
  return def;
}

}  // namespace projmark
