// Uneven illumination: ceiling lamps, a graded ambient and specular
// highlights light the part unevenly. Paper Fig. 4, "full".
//
// clang-format off
// | key              | unit | default    | allowed  | when set                                         | off                              |
// |------------------|------|------------|----------|--------------------------------------------------|----------------------------------|
// | lamp_power_scale | x    | [0.5, 2]   | [0, 1e6] | multiplies every area lamp's radiance            | no area lamps                    |
// | ambient_gradient | 1    | [0, 0.8]   | [-1, 1]  | replaces the dome's zenith/nadir gradient        | uniform dome (gradient 0)        |
// | specular_weight  | 1    | [0.1, 0.6] | [0, 1]   | replaces the specular layer's weight (diffuse +  | diffuse only: Lambertian with    |
// |                  |      |            |          | specular parts)                                  | the material's diffuse albedo    |
// clang-format on
#include <algorithm>
#include <variant>

#include "generator/effects/effect_table.h"
#include "scenes/scene.h"

namespace projmark {
namespace {

void apply(const EffectValues& v, Scene& scene, SensorParams&, const SceneGeometry*) {
  if (v.lampPowerScale)
    for (AreaLamp& lamp : scene.lamps) lamp.radiance *= *v.lampPowerScale;
  if (v.ambientGradient) scene.dome.gradient = *v.ambientGradient;
  if (v.specularWeight)
    for (Part& part : scene.parts)
      if (auto* ds = std::get_if<DiffuseSpecularMaterial>(&part.material))
        ds->specularWeight = *v.specularWeight;
}

// The diffuse reflectance a material keeps without its specular part.
double diffuseReflectance(const Material& m) {
  return std::visit(
      [](const auto& mat) -> double {
        using T = std::decay_t<decltype(mat)>;
        if constexpr (std::is_same_v<T, LambertianMaterial>) {
          return mat.albedo;
        } else if constexpr (std::is_same_v<T, ConductorMaterial> ||
                             std::is_same_v<T, AnisotropicConductorMaterial>) {
          return mat.f0;
        } else if constexpr (std::is_same_v<T, GltfMaterialRef>) {
          return -1.0;  // textured: kept (its reflectance is per texel)
        } else {
          return mat.diffuseAlbedo;
        }
      },
      m);
}

void remove(Scene& scene, SensorParams&, const SceneGeometry*) {
  scene.lamps.clear();
  scene.dome.gradient = 0;
  for (Part& part : scene.parts)
    if (const double r = diffuseReflectance(part.material); r >= 0)
      part.material = LambertianMaterial{std::clamp(r, 0.0, 1.0)};
}

}  // namespace

const EffectDefinition& unevenIlluminationEffect() {
  // clang-format off
  static const EffectDefinition def{
      Effect::UnevenIllumination, "uneven_illumination",
      {{"lamp_power_scale", "x", &EffectRanges::lampPowerScale, &EffectValues::lampPowerScale, 0,
        1e6, false, "multiplies every area lamp's radiance"},
       {"ambient_gradient", "1", &EffectRanges::ambientGradient, &EffectValues::ambientGradient, -1,
        1, false, "replaces the dome's zenith/nadir gradient"},
       {"specular_weight", "1", &EffectRanges::specularWeight, &EffectValues::specularWeight, 0, 1,
        false, "replaces the specular weight of diffuse + specular materials"}},
      "",
      "no area lamps, uniform dome, diffuse-only materials",
      "ceiling lamps, a graded ambient and specular highlights light the part unevenly",
      "Effects.UnevenOffIsUniformAndDiffuse, EffectsRender.UnevenOffMakesNonProjectorLightUniform",
      apply, remove};
  // clang-format on
  return def;
}

}  // namespace projmark
