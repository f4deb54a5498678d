// Haar-like features exactly as opencv_traincascade enumerates them for a
// detection window (order included, so feature indices mean the same):
//
//   mode   features                                              24x24 count
//   BASIC  x2, y2, x3, y3 edge/line features and the x2_y2        162,336
//          diagonal (Viola & Jones)
//   CORE   BASIC + x4, y4 lines and the 3x3 centre-surround
//   ALL    CORE + the 45-degree tilted x2, y2, x3, y3, x4, y4     261,600
//          (Lienhart & Maydt)
//
// A feature is up to three weighted rectangles; its value on a window is
//   (sum_k weight_k * rectSum_k) * varianceNormFactor
// with varianceNormFactor = 1 / sqrt(area * sqsum - sum^2) over the window
// shrunk by one pixel on each side, computed in the same precision as
// cv::CascadeClassifier's HaarEvaluator, so that a threshold learned here means
// the same at detection time. Windows whose grey-level standard deviation is
// not above 10 are rejected by the detector before any stage runs
// (HaarEvaluator::setWindow); windowPassesVarianceCheck() reproduces that.
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "core/enum_names.h"
#include "trainer/integral.h"

namespace projmark::trainer {

enum class HaarMode { Basic, Core, All };

inline constexpr EnumNames<HaarMode, 3> kHaarModeNames{
    "Haar mode", {{{HaarMode::Basic, "BASIC"}, {HaarMode::Core, "CORE"}, {HaarMode::All, "ALL"}}}};
inline std::string_view haarModeName(HaarMode m) {
  return kHaarModeNames.name(m);
}
// InputError naming `file` and `path` for another name.
inline HaarMode parseHaarMode(std::string_view s, std::string_view file = {},
                              std::string_view path = {}) {
  return kHaarModeNames.parse(s, file, path);
}

struct HaarRect {
  int x = 0, y = 0, w = 0, h = 0;
  float weight = 0;
};

struct HaarFeature {
  std::array<HaarRect, 3> rects{};
  int count = 0;  // 2 or 3 rectangles in use
  bool tilted = false;
};

std::vector<HaarFeature> enumerateHaarFeatures(cv::Size window, HaarMode mode);

// Raw weighted rectangle sum of `f` for the window whose top-left corner is at
// (x0, y0) of the integral tables (float arithmetic as the detector does it).
float haarRawValue(const HaarFeature& f, const IntegralImages& ii, int x0 = 0, int y0 = 0);

// The detector's normalisation of the window at (x0, y0) of size `window`:
// returns 1/sqrt(area*sqsum - sum^2) over the inner rectangle (1, 1, w-2, h-2)
// as a float, and `passes` = whether the detector would evaluate the window at
// all (std deviation above 10 grey levels). `sampleFactor` is traincascade's
// normalisation of a training sample: the same 1/sqrt, but 0 for a window
// whose inner rectangle is constant (traincascade's feature values are 0 then).
struct WindowNorm {
  float factor = 1.f;
  float sampleFactor = 0.f;
  bool passes = false;
};
WindowNorm windowNorm(const IntegralImages& ii, cv::Size window, int x0 = 0, int y0 = 0);
// The same from pointers at the window's top-left corner of a sum and a
// squared-sum table sharing the row stride (in elements).
WindowNorm windowNormAt(const int* sum, const double* sqsum, int stride, cv::Size window);

// A feature compiled to flat offsets into integral tables of a given row
// stride (in ints), for evaluating many windows fast.
struct CompiledFeature {
  std::array<int, 12> ofs{};  // p0..p3 per rectangle
  std::array<float, 3> weight{};
  bool tilted = false;
  int count = 0;
  float eval(const int* sum, const int* tilted_) const {
    const int* p = tilted ? tilted_ : sum;
    float r = weight[0] * static_cast<float>(p[ofs[0]] - p[ofs[1]] - p[ofs[2]] + p[ofs[3]]) +
              weight[1] * static_cast<float>(p[ofs[4]] - p[ofs[5]] - p[ofs[6]] + p[ofs[7]]);
    if (count > 2)
      r += weight[2] * static_cast<float>(p[ofs[8]] - p[ofs[9]] - p[ofs[10]] + p[ofs[11]]);
    return r;
  }
};
CompiledFeature compileFeature(const HaarFeature& f, int stride);

}  // namespace projmark::trainer
