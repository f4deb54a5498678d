#include "generator/centred_crops.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <tuple>

#include <opencv2/imgproc.hpp>

namespace projmark {

std::vector<CentredCrop> findCentredCrops(const cv::Mat& frame, const CentredCropParams& p) {
  if (frame.type() != CV_8UC1 && frame.type() != CV_16UC1)
    throw std::invalid_argument("findCentredCrops: expected an 8- or 16-bit grey image");
  if (p.count <= 0 || p.minSide < 2 || p.maxSide < p.minSide || p.ratio < 1) return {};
  // Grey levels on the 8-bit scale, so the variance gate is OpenCV's.
  cv::Mat grey;
  frame.convertTo(grey, CV_64F, frame.depth() == CV_16U ? 1.0 / 257.0 : 1.0);
  cv::Mat sum, sqsum;
  cv::integral(grey, sum, sqsum, CV_64F, CV_64F);
  auto boxSum = [](const cv::Mat& ii, int x0, int y0, int x1, int y1) {
    return ii.at<double>(y1, x1) - ii.at<double>(y0, x1) - ii.at<double>(y1, x0) +
           ii.at<double>(y0, x0);
  };
  constexpr double kMinVariance = 100;  // std 10 grey levels: OpenCV's gate

  std::vector<CentredCrop> spots;
  for (int d = p.minSide; d <= p.maxSide; d = std::max(d + 1, static_cast<int>(d * 1.19))) {
    const int half = d / 2;  // centre box [x - half, x - half + d)
    const int reach = d;     // window [x - d, x + d)
    const int cropSide = static_cast<int>(std::lround(p.ratio * d));
    const int cropHalf = cropSide / 2;
    const int margin = std::max(reach, cropHalf);
    const int step = std::max(1, d / 6);
    const double area = 4.0 * d * d, centreArea = double(d) * d;
    for (int y = margin; y + std::max(reach, cropSide - cropHalf) <= grey.rows; y += step)
      for (int x = margin; x + std::max(reach, cropSide - cropHalf) <= grey.cols; x += step) {
        const double ws = boxSum(sum, x - reach, y - reach, x + reach, y + reach);
        const double ws2 = boxSum(sqsum, x - reach, y - reach, x + reach, y + reach);
        const double mean = ws / area, var = ws2 / area - mean * mean;
        if (var <= kMinVariance) continue;
        const double cs = boxSum(sum, x - half, y - half, x - half + d, y - half + d);
        const double ring = (ws - cs) / (area - centreArea);
        const double score = (cs / centreArea - ring) / std::sqrt(var);
        if (score <= p.minScore) continue;
        spots.push_back(
            {cv::Rect(x - cropHalf, y - cropHalf, cropSide, cropSide), {x, y}, d, score});
      }
  }
  std::sort(spots.begin(), spots.end(), [](const CentredCrop& a, const CentredCrop& b) {
    return std::make_tuple(-a.score, a.side, a.centre.y, a.centre.x) <
           std::make_tuple(-b.score, b.side, b.centre.y, b.centre.x);
  });
  std::vector<CentredCrop> kept;
  for (const CentredCrop& a : spots) {
    const bool clash = std::any_of(kept.begin(), kept.end(), [&](const CentredCrop& b) {
      const int r = std::max(a.side, b.side);
      return std::abs(a.centre.x - b.centre.x) < r && std::abs(a.centre.y - b.centre.y) < r;
    });
    if (clash) continue;
    kept.push_back(a);
    if (static_cast<int>(kept.size()) >= p.count) break;
  }
  return kept;
}

}  // namespace projmark
