// Blur: defocus of the camera and projector lenses (thin-lens circle of
// confusion). Paper Fig. 4, every preset.
//
// clang-format off
// | key                      | unit | default | allowed  | when set                                         | off                        |
// |--------------------------|------|---------|----------|--------------------------------------------------|----------------------------|
// | camera_focus_error_mm    | mm   | [0, 60] | [0, 1e4] | +/- drawn: moves the camera's focus plane        | pinhole camera (aperture 0)|
// | projector_focus_error_mm | mm   | [0, 60] | [0, 1e4] | +/- drawn: moves every projector's focus plane   | pinhole projector lens     |
// clang-format on
// A focus plane never comes closer than 1 cm. Off keeps the exposure: the
// sensor's f-number is taken from the camera before it becomes a pinhole
// (removeSwitchedOffEffects).
#include <algorithm>

#include "generator/effects/effect_table.h"
#include "scenes/scene.h"

namespace projmark {
namespace {

void apply(const EffectValues& v, Scene& scene, SensorParams&, const SceneGeometry*) {
  if (v.cameraFocusErrorMm)
    scene.camera.focusDistanceM =
        std::max(0.01, scene.camera.focusDistanceM + *v.cameraFocusErrorMm * 1e-3);
  if (v.projectorFocusErrorMm)
    for (ProjectorModel& p : scene.projectors)
      p.focusDistanceM = std::max(0.01, p.focusDistanceM + *v.projectorFocusErrorMm * 1e-3);
}

void remove(Scene& scene, SensorParams&, const SceneGeometry*) {
  scene.camera.fNumber = 0;
  for (ProjectorModel& p : scene.projectors) p.apertureRadiusM = 0;
}

}  // namespace

const EffectDefinition& blurEffect() {
  // clang-format off
  static const EffectDefinition def{
      Effect::Blur, "blur",
      {{"camera_focus_error_mm", "mm", &EffectRanges::cameraFocusErrorMm,
        &EffectValues::cameraFocusErrorMm, 0, 1e4, true, "moves the camera's focus plane by +/- the draw"},
       {"projector_focus_error_mm", "mm", &EffectRanges::projectorFocusErrorMm,
        &EffectValues::projectorFocusErrorMm, 0, 1e4, true,
        "moves every projector's focus plane by +/- the draw"}},
      "",
      "pinhole camera and projector (aperture 0), same exposure",
      "defocus of the camera and projector lenses blurs the marker (thin-lens circle of confusion)",
      "EffectsRender.BlurOffIsSharperWithSameSignal",
      apply, remove};
  // clang-format on
  return def;
}

}  // namespace projmark
