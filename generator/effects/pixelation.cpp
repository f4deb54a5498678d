// Pixelation: the projector's pixel grid (the dark gaps between its panel
// pixels) shows inside markers at low exposure. Paper Fig. 4, "full".
//
// clang-format off
// | key                   | unit | default     | allowed   | when set                                   | off                                 |
// |-----------------------|------|-------------|-----------|--------------------------------------------|-------------------------------------|
// | projector_fill_factor | 1    | [0.55, 0.9] | [1e-3, 1] | replaces every projector's fill factor     | fill factor 1 (no grid)             |
// clang-format on
#include "generator/effects/effect_table.h"
#include "scenes/scene.h"

namespace projmark {
namespace {

void apply(const EffectValues& v, Scene& scene, SensorParams&, const SceneGeometry*) {
  if (v.projectorFillFactor)
    for (ProjectorModel& p : scene.projectors) p.fillFactor = *v.projectorFillFactor;
}

void remove(Scene& scene, SensorParams&, const SceneGeometry*) {
  for (ProjectorModel& p : scene.projectors) p.fillFactor = 1.0;
}

}  // namespace

const EffectDefinition& pixelationEffect() {
  // clang-format off
  static const EffectDefinition def{
      Effect::Pixelation, "pixelation",
      {{"projector_fill_factor", "1", &EffectRanges::projectorFillFactor,
        &EffectValues::projectorFillFactor, 1e-3, 1, false,
        "replaces every projector's fill factor (lit share of a panel pixel)"}},
      "",
      "projector fill factor 1 (no dark grid between panel pixels)",
      "the projector's pixel grid shows inside markers at low exposure",
      "EffectsRender.PixelationOffHasNoGridFrequency",
      apply, remove};
  // clang-format on
  return def;
}

}  // namespace projmark
