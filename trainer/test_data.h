// Shared by the trainer's tests: small drawn training sets.
#pragma once

#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "core/rng.h"
#include "trainer/drawn_markers.h"

namespace projmark::trainer::testing {

inline std::vector<cv::Mat> drawnPositives(DrawnShape shape, cv::Size win, int n,
                                           std::uint64_t seed = 1) {
  std::vector<cv::Mat> out;
  for (int i = 0; i < n; ++i) out.push_back(drawPositive(shape, win, seed, i));
  return out;
}

inline std::vector<cv::Mat> drawnBackgrounds(DrawnShape shape, cv::Size size, int n,
                                             std::uint64_t seed = 2) {
  std::vector<cv::Mat> out;
  for (int i = 0; i < n; ++i) out.push_back(drawBackground(shape, size, seed, i));
  return out;
}

// Random window-sized crops of backgrounds (negatives for a single stage).
inline std::vector<cv::Mat> randomCrops(const std::vector<cv::Mat>& bgs, cv::Size win, int n,
                                        std::uint64_t seed = 3) {
  std::vector<cv::Mat> out;
  Rng rng{seed};
  while (static_cast<int>(out.size()) < n) {
    const cv::Mat& b = bgs[rng.below(bgs.size())];
    const int s = win.width + static_cast<int>(rng.below(3 * win.width));
    const int x = static_cast<int>(rng.below(b.cols - s)),
              y = static_cast<int>(rng.below(b.rows - s));
    cv::Mat c;
    cv::resize(b(cv::Rect(x, y, s, s * win.height / win.width)), c, win, 0, 0, cv::INTER_AREA);
    out.push_back(c);
  }
  return out;
}

}  // namespace projmark::trainer::testing
