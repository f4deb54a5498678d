// Overexposure: saturation and blooming of bright markers, and the
// background's rise from interreflected and scattered projector light.
// Paper Fig. 4, from "extended" on.
//
// clang-format off
// | key                  | unit | default   | allowed    | when set                                        | off                                      |
// |----------------------|------|-----------|------------|-------------------------------------------------|------------------------------------------|
// | overexposure_factor  | x    | [1, 4]    | [1, 1e3]   | multiplies the exposure time                    | exposure capped below 80 % of full well  |
// | stray_light_fraction | 1    | [0, 0.03] | [0, 1]     | share of the image spread as veiling glare      | no veiling glare                         |
// | glare_sigma_px       | px   | [8, 40]   | [0.5, 1e3] | Gaussian width of the glare PSF (frame pixels)  | -                                        |
// clang-format on
// Off also removes blooming, interreflection (effectMaxDepth: direct light
// only) and the projector's black level (no stray projector light).
#include <algorithm>

#include <opencv2/imgproc.hpp>

#include "generator/effects/effect_table.h"
#include "scenes/scene.h"

namespace projmark {
namespace {

void apply(const EffectValues& v, Scene&, SensorParams& sensor, const SceneGeometry*) {
  if (v.overexposureFactor) sensor.exposureTimeS *= *v.overexposureFactor;
}

void remove(Scene& scene, SensorParams& sensor, const SceneGeometry*) {
  sensor.blooming = false;
  for (ProjectorModel& p : scene.projectors) p.contrastRatio = 1e15;  // black level ~0
}

}  // namespace

cv::Mat veilingGlare(const cv::Mat& radiance, double fraction, double sigmaPx) {
  // Light scattered inside the lens and by the part spreads a fraction of the
  // image over a wide PSF (energy-conserving up to the image border, where
  // the reflected border keeps it in the frame).
  cv::Mat spread;
  cv::GaussianBlur(radiance, spread, cv::Size(), sigmaPx, sigmaPx, cv::BORDER_REFLECT);
  return (1.0 - fraction) * radiance + fraction * spread;
}

double exposureBelowFullWell(const cv::Mat& radiance, const SensorParams& sensor) {
  double peak = 0;
  cv::Mat finite = radiance == radiance;  // excludes NaN
  cv::minMaxLoc(radiance, nullptr, &peak, nullptr, nullptr, finite);
  const double t = sensor.exposureTimeS;
  if (!(t > 0) || !(peak > 0)) return t;
  const double ratePerRadiance = SensorModel(sensor).electronsPerRadiance() / t;  // e-/s per L
  const double rate = peak * ratePerRadiance + sensor.darkCurrentEPerS;
  return std::min(t, 0.8 * sensor.fullWellE / rate);
}

const EffectDefinition& overexposureEffect() {
  // clang-format off
  static const EffectDefinition def{
      Effect::Overexposure, "overexposure",
      {{"overexposure_factor", "x", &EffectRanges::overexposureFactor,
        &EffectValues::overexposureFactor, 1, 1e3, false, "multiplies the exposure time"},
       {"stray_light_fraction", "1", &EffectRanges::strayLightFraction,
        &EffectValues::strayLightFraction, 0, 1, false,
        "share of the image spread over the frame as veiling glare"},
       {"glare_sigma_px", "px", &EffectRanges::glareSigmaPx, &EffectValues::glareSigmaPx, 0.5, 1e3,
        false, "Gaussian width of the glare PSF, frame pixels"}},
      "",
      "no blooming, exposure capped below the full well, no interreflection, no stray light",
      "saturation and blooming of bright markers and a background intensity rise from "
      "interreflected and scattered projector light",
      "EffectsRender.OverexposureOffNeverSaturates, Sensor.BloomingConservesCharge",
      apply, remove};
  // clang-format on
  return def;
}

}  // namespace projmark
