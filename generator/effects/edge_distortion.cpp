// Edge distortion: the projector lens' PSF, anti-aliased panel edges and the
// surface's roughness fray marker edges. Paper Fig. 4, "full".
//
// clang-format off
// | key                    | unit     | default     | allowed   | when set                                     | off                                   |
// |------------------------|----------|-------------|-----------|----------------------------------------------|---------------------------------------|
// | roughness              | GGX alpha| [0.05, 0.4] | [1e-3, 1] | replaces the parts' roughness                | the scene's roughness                 |
// | projector_lens_blur_px | panel px | [0.3, 1.5]  | [0, 100]  | Gaussian PSF of the projector lens on panels | no PSF; panels binarised (no grey,    |
// |                        |          |             |           |                                              | anti-aliased edge pixels)             |
// clang-format on
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <variant>

#include <opencv2/imgproc.hpp>

#include "generator/effects/effect_table.h"
#include "scenes/scene.h"

namespace projmark {
namespace {

void apply(const EffectValues& v, Scene& scene, SensorParams&, const SceneGeometry*) {
  if (v.projectorLensBlurPx)
    for (ProjectorModel& p : scene.projectors) blurPanel(p.panel, *v.projectorLensBlurPx);
  if (v.roughness) {
    for (Part& part : scene.parts) {
      if (auto* c = std::get_if<ConductorMaterial>(&part.material)) c->roughness = *v.roughness;
      if (auto* ds = std::get_if<DiffuseSpecularMaterial>(&part.material))
        ds->roughness = *v.roughness;
    }
  }
}

void remove(Scene& scene, SensorParams&, const SceneGeometry*) {
  for (ProjectorModel& p : scene.projectors) binarisePanel(p.panel);
}

}  // namespace

// Each panel pixel fully on (the panel's maximum) or off.
void binarisePanel(cv::Mat& panel) {
  if (panel.empty()) return;
  double maxValue = 0;
  cv::minMaxLoc(panel, nullptr, &maxValue);
  cv::Mat on = panel >= 0.5 * maxValue;
  cv::Mat binary(panel.size(), CV_32FC1, cv::Scalar(0.0));
  binary.setTo(maxValue, on);
  panel = binary;
}

void blurPanel(cv::Mat& panel, double sigmaPx) {
  if (!(sigmaPx > 0) || panel.empty()) return;
  CV_Assert(panel.type() == CV_32FC1);
  // Rows and columns holding a non-zero bit pattern (-0.0 counts: harmless,
  // it only widens the box). An OR over a row's words is a cheap test.
  int x0 = panel.cols, x1 = -1, y0 = panel.rows, y1 = -1;
  for (int y = 0; y < panel.rows; ++y) {
    const auto* row = reinterpret_cast<const std::uint32_t*>(panel.ptr<float>(y));
    std::uint32_t any = 0;
    for (int x = 0; x < panel.cols; ++x) any |= row[x];
    if (!any) continue;
    y0 = std::min(y0, y);
    y1 = y;
    int a = 0, b = panel.cols - 1;
    while (!row[a]) ++a;
    while (!row[b]) --b;
    x0 = std::min(x0, a);
    x1 = std::max(x1, b);
  }
  if (y1 < 0) return;  // all zero: the blur is zero
  // OpenCV's kernel for a float image has ksize = round(8 sigma + 1) | 1,
  // so a radius <= 4 sigma + 1; one more pixel of margin for safety.
  const int r = static_cast<int>(std::ceil(4 * sigmaPx)) + 2;
  // Whole 64-pixel column blocks from the panel's left edge: OpenCV's row
  // filter runs SIMD lanes over the ROI and a scalar loop over a ROI's ragged
  // end, which may round differently (FMA); with the ROI's width a multiple
  // of 64 (or reaching the panel's right edge, as the full blur does) every
  // pixel takes the path it takes in a whole-panel blur.
  constexpr int kBlock = 64;
  const int left = std::max(0, x0 - r) / kBlock * kBlock;
  int right = std::min(panel.cols, (x1 + r + 1 + kBlock - 1) / kBlock * kBlock);
  if (panel.cols - right < kBlock) right = panel.cols;
  const int top = std::max(0, y0 - r), bottom = std::min(panel.rows, y1 + r + 1);
  if (left == 0 && top == 0 && right == panel.cols && bottom == panel.rows) {
    cv::GaussianBlur(panel, panel, cv::Size(), sigmaPx, sigmaPx, cv::BORDER_REPLICATE);
    return;
  }
  // A ROI filter reads its neighbours outside the ROI from the whole panel
  // (not BORDER_ISOLATED), so it sees exactly what the whole-panel blur sees;
  // the result goes through a separate image, the source stays intact.
  const cv::Rect roi(left, top, right - left, bottom - top);
  cv::Mat blurred;
  cv::GaussianBlur(panel(roi), blurred, cv::Size(), sigmaPx, sigmaPx, cv::BORDER_REPLICATE);
  blurred.copyTo(panel(roi));
}

const EffectDefinition& edgeDistortionEffect() {
  // clang-format off
  static const EffectDefinition def{
      Effect::EdgeDistortion, "edge_distortion",
      {{"roughness", "GGX alpha", &EffectRanges::roughness, &EffectValues::roughness, 1e-3, 1,
        false, "replaces the parts' roughness"},
       {"projector_lens_blur_px", "panel px", &EffectRanges::projectorLensBlurPx,
        &EffectValues::projectorLensBlurPx, 0, 100, false,
        "Gaussian PSF sigma of the projector lens, applied to the panels"}},
      "panel anti-aliasing",
      "no projector lens PSF, binary panel (no anti-aliased edges), scene roughness",
      "the projector's lens PSF, anti-aliased panel edges and surface roughness fray marker edges",
      "Effects.EdgeDistortionOffBinarisesThePanel, EffectsRender.EdgeDistortionWidensMarkerEdges",
      apply, remove};
  // clang-format on
  return def;
}

}  // namespace projmark
