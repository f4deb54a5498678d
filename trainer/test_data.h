// Shared by the trainer's tests: small drawn training sets.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include "core/rng.h"
#include "trainer/cascade.h"
#include "trainer/drawn_markers.h"
#include "trainer/train.h"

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

// The small Haar cascade the trainer's tests train: `win` window, 250
// positives and 500 negatives per stage, seed 7, negatives mined at stride 2
// on a 1.25 pyramid.
inline CascadeParams smallParams(cv::Size win, HaarMode mode) {
  CascadeParams p;
  p.window = win;
  p.mode = mode;
  p.projmark.numPos = 250;
  p.projmark.numNeg = 500;
  p.projmark.seed = 7;
  p.projmark.negStride = 2;
  p.projmark.negScaleFactor = 1.25;
  return p;
}

// A fresh folder under the test output directory (trainer/NAME).
inline std::filesystem::path outDir(const std::string& name) {
  auto d = std::filesystem::path(PROJMARK_TEST_OUTPUT_DIR) / "trainer" / name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

struct DrawnDetection {
  TrainResult result;
  bool loaded = false;  // cv::CascadeClassifier loaded the written cascade
  DetectionScore total;
};

// The learning test for a feature type: `p` (20 x 20 window) trained
// on 440 drawn squares against 40 cluttered backgrounds, written to
// DIR/cascade.xml, loaded by cv::CascadeClassifier and run on 12 unseen
// scenes (3 squares each), scored with scoreDetections(minCover); the first
// two scenes' overlays (green: markers, red: detections) land in DIR.
inline DrawnDetection detectUnseenDrawnSquares(const CascadeParams& p,
                                               const std::filesystem::path& dir, double minCover) {
  const cv::Size win = p.window;
  auto pos = drawnPositives(DrawnShape::Square, win, 440, 11);
  auto bgs = drawnBackgrounds(DrawnShape::Square, {320, 240}, 40, 12);
  TrainOptions o;
  o.numStages = 14;
  DrawnDetection d;
  d.result = trainCascade(pos, bgs, p, o);
  writeCascade(dir / "cascade.xml", {p, d.result.stages});
  cv::CascadeClassifier det((dir / "cascade.xml").string());
  d.loaded = !det.empty();
  if (!d.loaded) return d;
  for (int k = 0; k < 12; ++k) {
    DrawnScene sc = drawScene(DrawnShape::Square, {320, 240}, 3, 14, 40, 13, k);
    std::vector<cv::Rect> found;
    det.detectMultiScale(sc.image, found, 1.1, 3, 0, win);
    const DetectionScore s = scoreDetections(sc.markers, found, minCover);
    d.total.truePositives += s.truePositives;
    d.total.falsePositives += s.falsePositives;
    d.total.falseNegatives += s.falseNegatives;
    if (k < 2) {
      cv::Mat overlay;
      cv::cvtColor(sc.image, overlay, cv::COLOR_GRAY2BGR);
      for (const cv::Rect& w : sc.windows) cv::rectangle(overlay, w, {0, 255, 0}, 1);
      for (const cv::Rect& f : found) cv::rectangle(overlay, f, {0, 0, 255}, 1);
      cv::imwrite((dir / ("scene" + std::to_string(k) + ".png")).string(), overlay);
    }
  }
  return d;
}

}  // namespace projmark::trainer::testing
