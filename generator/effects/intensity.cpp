// Intensity: the marker's brightness varies with the projector's power and
// the camera's exposure time (camera equation). Paper Fig. 4, every preset.
//
// clang-format off
// | key                   | unit | default    | allowed    | when set                           | off                      |
// |-----------------------|------|------------|------------|------------------------------------|--------------------------|
// | exposure_ms           | ms   | [100, 400] | [1e-3, 1e6]| replaces the sensor's exposure time| the sensor's exposure    |
// | projector_power_scale | x    | [0.5, 1.5] | [0, 1e6]   | multiplies every projector's power | nominal projector power  |
// clang-format on
#include "generator/effects/effect_table.h"
#include "scenes/scene.h"

namespace projmark {
namespace {

void apply(const EffectValues& v, Scene& scene, SensorParams& sensor, const SceneGeometry*) {
  if (v.exposureMs) sensor.exposureTimeS = *v.exposureMs * 1e-3;
  if (v.projectorPowerScale)
    for (ProjectorModel& p : scene.projectors) p.powerW *= *v.projectorPowerScale;
}

// Nothing to remove: without variation the scene keeps its nominal power and
// the sensor its exposure.
void remove(Scene&, SensorParams&, const SceneGeometry*) {}

}  // namespace

const EffectDefinition& intensityEffect() {
  // clang-format off
  static const EffectDefinition def{
      Effect::Intensity, "intensity",
      {{"exposure_ms", "ms", &EffectRanges::exposureMs, &EffectValues::exposureMs, 1e-3, 1e6, false,
        "replaces the sensor's exposure time"},
       {"projector_power_scale", "x", &EffectRanges::projectorPowerScale,
        &EffectValues::projectorPowerScale, 0, 1e6, false, "multiplies every projector's power"}},
      "",
      "nominal exposure and projector power",
      "the marker's brightness varies with projector power and exposure time (camera equation)",
      "EffectsRender.IntensityScalesMarkerSignal",
      apply, remove};
  // clang-format on
  return def;
}

}  // namespace projmark
