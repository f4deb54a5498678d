// Drawn (not rendered) marker data for tests and the benchmark, so the trainer
// can be checked without the renderer: bright filled squares, circles or
// crosses, like projected markers, with varied intensity, contrast, blur,
// noise and background, plus marker-free clutter backgrounds (gradients,
// lines, outlines, text-like strokes and markers of the *other* shapes) and
// full scenes with several markers at known places.
//
//   name          type    unit    default  meaning
//   shape         enum    -       Square   the marker to draw (Square, Circle, Cross)
//   fill          double  -       0.6      marker size / window size in a positive sample
//   noise sigma   double  DN      2..10    Gaussian noise, drawn per image
//   blur sigma    double  pixels  0..1.2   Gaussian blur, drawn per image
//
// Everything is a pure function of an Rng key: same seed, same pixels.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace projmark::trainer {

enum class DrawnShape { Square, Circle, Cross };

inline constexpr double kDrawnFill = 0.6;

// A window-sized CV_8UC1 sample with one marker filling ~kDrawnFill of it.
cv::Mat drawPositive(DrawnShape shape, cv::Size window, std::uint64_t seed, std::uint64_t index);

// A marker-free clutter image (no marker of `shape`; other shapes appear).
cv::Mat drawBackground(DrawnShape shape, cv::Size size, std::uint64_t seed, std::uint64_t index);

struct DrawnScene {
  cv::Mat image;
  std::vector<cv::Rect> markers;  // each marker's own bounding box
  std::vector<cv::Rect> windows;  // the detection window a perfect detector returns
};
DrawnScene drawScene(DrawnShape shape, cv::Size size, int markers, int minMarkerPx, int maxMarkerPx,
                     std::uint64_t seed, std::uint64_t index);

// Matches detections to markers one-to-one, in the spirit of the paper's
// Sect. 3.4: a detection is a true positive if it contains the whole marker
// (2 px tolerance) and the marker covers at least `minCover` of its area (a
// detection around several markers or mostly background is false).
struct DetectionScore {
  int truePositives = 0, falsePositives = 0, falseNegatives = 0;
  double recall() const {
    return truePositives + falseNegatives ? double(truePositives) / (truePositives + falseNegatives)
                                          : 0;
  }
  double precision() const {
    return truePositives + falsePositives ? double(truePositives) / (truePositives + falsePositives)
                                          : 0;
  }
};
DetectionScore scoreDetections(const std::vector<cv::Rect>& expected,
                               const std::vector<cv::Rect>& found, double minIou = 0.4);

}  // namespace projmark::trainer
