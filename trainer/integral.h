// Integral images as cv::integral defines them (and as cv::CascadeClassifier
// uses them at detection time), for an 8-bit image of W x H pixels, each
// (H+1) x (W+1):
//   sum(X, Y)    = sum of I(x, y) for x < X, y < Y
//   sqsum(X, Y)  = sum of I(x, y)^2 for x < X, y < Y
//   tilted(X, Y) = sum of I(x, y) for y < Y, |x - X + 1| <= Y - y - 1
//                  (a 45-degree triangle with its apex at pixel (X-1, Y-1),
//                  widening upwards; Lienhart & Maydt 2002).
#pragma once

#include <cstdint>

#include <opencv2/core.hpp>

namespace projmark::trainer {

struct IntegralImages {
  cv::Mat sum;     // CV_32SC1
  cv::Mat sqsum;   // CV_64FC1
  cv::Mat tilted;  // CV_32SC1
};

// Computes all three for a CV_8UC1 image. Our own implementation (recurrences
// over a padded table for the tilted one); tested against brute force and
// against cv::integral.
IntegralImages computeIntegrals(const cv::Mat& image);

// Sum of the upright rectangle (x, y, w, h) from a sum table.
inline std::int64_t rectSum(const cv::Mat& sum, int x, int y, int w, int h) {
  return static_cast<std::int64_t>(sum.at<int>(y, x)) - sum.at<int>(y, x + w) -
         sum.at<int>(y + h, x) + sum.at<int>(y + h, x + w);
}

// Sum of the tilted rectangle (x, y, w, h) from a tilted table: the 45-degree
// rectangle whose top corner is at (x, y), extending w pixels down-right and h
// pixels down-left.
inline std::int64_t tiltedRectSum(const cv::Mat& t, int x, int y, int w, int h) {
  return static_cast<std::int64_t>(t.at<int>(y, x)) - t.at<int>(y + h, x - h) -
         t.at<int>(y + w, x + w) + t.at<int>(y + w + h, x + w - h);
}

}  // namespace projmark::trainer
