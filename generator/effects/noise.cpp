// Noise: photon shot noise, dark current and read noise of the sensor
// (photon transfer, renderer/sensor.h). Paper Fig. 4, every preset.
//
// No parameters: the sensor's own noise model sets its size. Off: the
// noise-free mean (sensorNoiseSwitches -> SensorNoiseSwitches::none()), so
// repeated exposures are identical.
#include "generator/effects/effect_table.h"

namespace projmark {
namespace {

void apply(const EffectValues&, Scene&, SensorParams&, const SceneGeometry*) {}
// The sensor is switched at exposure (sensorNoiseSwitches), not in the scene.
void remove(Scene&, SensorParams&, const SceneGeometry*) {}

}  // namespace

const EffectDefinition& noiseEffect() {
  static const EffectDefinition def{
      Effect::Noise,
      "noise",
      {},
      "the sensor's shot, dark and read noise",
      "the noise-free mean: repeated exposures are identical",
      "photon shot noise, dark current and read noise of the sensor (photon transfer)",
      "Effects.NoiseOffGivesTheMean, Sensor.PhotonTransfer*",
      apply,
      remove};
  return def;
}

}  // namespace projmark
