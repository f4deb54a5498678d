// A marker's window contrast: the grey-level standard deviation of the
// detector window that frames it the way the cascade was trained to see it.
// cv::CascadeClassifier's Haar evaluator skips every window whose standard
// deviation is not above 10 grey levels before its first stage
// (HaarEvaluator::setWindow returns false), so a dim marker on a dark
// surround, or a saturated marker on saturated metal, is never seen by any
// Haar cascade at that scale, however it was trained. `projmark eval` bins
// recall by this value so that such misses are told apart from the
// cascade's own.
//
// | name    | type   | unit | default | meaning                                          |
// |---------|--------|------|---------|--------------------------------------------------|
// | context | double | -    | 2       | window side / the marker box's longer side (the  |
// |         |        |      |         | dataset spec's primitive_to_background)          |
// | window  | WxH    | px   | -       | the cascade's window (its XML's width x height)  |
//
// The window is centred on the marker box, context x its longer side wide
// (its height follows the cascade's aspect), clipped to the image, resized
// to the cascade's window with bilinear interpolation as detectMultiScale's
// pyramid does, and measured over the window shrunk by one pixel on each
// side, OpenCV's normalisation rectangle. The detector scans a grid of
// positions and scales near this one; the value describes the marker, it is
// not the decision of one particular scan window.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "core/box.h"

namespace projmark {

// Grey levels (8-bit); a window whose standard deviation is at most this is skipped.
inline constexpr double kHaarVarianceGate = 10;

// Recall bins of the window's standard deviation, grey levels: (edge[i],
// edge[i + 1]], the first [0, 5], the last open-ended. 10 is an edge, so the
// bins at or below it hold exactly the markers the gate skips.
inline constexpr double kWindowStdEdges[] = {0, 5, 10, 15, 20, 30, 50};

// `grey` is CV_8UC1. NaN if the marker box is empty or off the image.
double markerWindowStd(const cv::Mat& grey, const Box& marker, double context, cv::Size window);

}  // namespace projmark
