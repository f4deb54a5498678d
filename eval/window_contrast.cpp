#include "eval/window_contrast.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

namespace projmark {

double markerWindowStd(const cv::Mat& grey, const Box& marker, double context, cv::Size window) {
  CV_Assert(grey.type() == CV_8UC1 && window.width > 2 && window.height > 2);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double side = std::max(marker.w, marker.h);
  if (!(side > 0) || !(context > 0)) return nan;
  const double w = context * side, h = w * window.height / window.width;
  const double cx = marker.x + marker.w / 2, cy = marker.y + marker.h / 2;
  const cv::Rect r =
      cv::Rect(static_cast<int>(std::lround(cx - w / 2)), static_cast<int>(std::lround(cy - h / 2)),
               std::max(1, static_cast<int>(std::lround(w))),
               std::max(1, static_cast<int>(std::lround(h)))) &
      cv::Rect(0, 0, grey.cols, grey.rows);
  if (r.width < 1 || r.height < 1) return nan;
  cv::Mat scaled;
  cv::resize(grey(r), scaled, window, 0, 0, cv::INTER_LINEAR);
  // OpenCV's normalisation: sqrt(area * sqsum - sum^2) / area over the
  // inner rectangle, in integers as its integral images hold them.
  const cv::Mat inner = scaled(cv::Rect(1, 1, window.width - 2, window.height - 2));
  double sum = 0, sq = 0;
  for (int y = 0; y < inner.rows; ++y)
    for (int x = 0; x < inner.cols; ++x) {
      const double v = inner.at<unsigned char>(y, x);
      sum += v;
      sq += v * v;
    }
  const double area = static_cast<double>(inner.total());
  return std::sqrt(std::max(0.0, area * sq - sum * sum)) / area;
}

}  // namespace projmark
