// Training windows for one cascade stage: positives re-filtered through the
// cascade trained so far, negatives mined from background images, and the
// in-plane rotation augmentation of positives.
//
// Negative mining (mineNegatives) parameters:
//   name         type    unit     default  meaning
//   scaleFactor  double  -        1.1      ratio between pyramid levels of a background
//   stride       int     pixels   1        step of the sliding window on each level
//   count        int     windows  numNeg   how many accepted windows to return
//   transforms   int     -        1        each background also mined mirrored and turned
//                                          (dihedralTransform): 1, 2, 4 or 8 images
// Every window of every level is evaluated with the current cascade in place
// (integral images of the level, the detector's variance check first); among
// the accepted windows the `count` with the smallest hash key
// hashKey(seed, stage, image, level, y, x) are returned: a uniform random
// sample, the same on any thread count. The acceptance ratio is accepted /
// scanned windows, counting only windows that pass the detector's variance
// check (as traincascade, whose ratio has no such check, would see them): the
// false alarm rate of the cascade itself on the backgrounds.
#pragma once

#include <cstdint>
#include <deque>
#include <vector>

#include <opencv2/core.hpp>

#include "trainer/background_reader.h"
#include "trainer/boost.h"
#include "trainer/haar_features.h"
#include "trainer/lbp_features.h"

namespace projmark::trainer {

struct MinedNegatives {
  std::vector<cv::Mat> windows;  // CV_8UC1 of the window size
  std::uint64_t scanned = 0;     // windows the detector evaluates (variance check passed)
  std::uint64_t accepted = 0;    // of which the cascade accepted
  std::uint64_t flat = 0;        // windows the detector skips (std deviation <= 10)
  double acceptanceRatio() const {
    return scanned ? static_cast<double>(accepted) / static_cast<double>(scanned) : 0.0;
  }
};

MinedNegatives mineNegatives(const std::vector<cv::Mat>& backgrounds, cv::Size window,
                             const std::vector<Stage>& stages,
                             const std::vector<HaarFeature>& features, int count,
                             double scaleFactor, int stride, std::uint64_t seed, int stageIndex,
                             int transforms = 1);
// The same for an LBP cascade (no window is flat for the LBP detector).
MinedNegatives mineNegatives(const std::vector<cv::Mat>& backgrounds, cv::Size window,
                             const std::vector<Stage>& stages,
                             const std::vector<LbpFeature>& features, int count, double scaleFactor,
                             int stride, std::uint64_t seed, int stageIndex, int transforms = 1);

// The eight symmetries of the square applied to an image (the dihedral group
// D4), numbered so that the first 1, 2 and 4 are subgroups: 0 identity,
// 1 mirrored left-right, 2 turned by 180 degrees, 3 mirrored top-bottom,
// 4 mirrored about the main diagonal (transposed), 5 turned 90 degrees
// clockwise, 6 turned 90 degrees counter-clockwise, 7 mirrored about the
// other diagonal. Why negatives may be mined so (--neg-transforms): squares,
// circles and crosses are closed under these symmetries, so a frame without
// one stays without one (a coded ring mirrored is a ring with another code,
// and the generator's negatives never show a coded ring for a coded
// dataset); a camera on a robot sees the part at any roll. The 8 images give
// 8 times the windows of one rendered frame, for hard-negative mining at
// depth.
cv::Mat dihedralTransform(const cv::Mat& img, int transform);

// opencv_traincascade's negatives (--neg-sampling traincascade): the windows
// of its background reader (BackgroundWindowReader, Sequential: sqrt(2)
// pyramid levels resized with INTER_LINEAR_EXACT, half-window grid, the
// offset moving after each pass over the list) in order, taking each one the
// cascade so far accepts until `count` are taken. The stream continues from
// stage to stage, as traincascade's reader does within one run. Every window
// is evaluated, low-variance ones too (normalised by WindowNorm::sampleFactor,
// as traincascade normalises a sample: its reader has no variance check), and
// every one counts in the acceptance ratio; `flat` stays 0. With a StreamStop
// ratio, a take stops before the next window once (accepted + 1) / scanned <=
// ratio, traincascade's test in fillPassedSamples. Windows are evaluated in
// place on their level's integral images, in parallel blocks, and taken in
// stream order, so the result does not depend on the thread count.
struct StreamStop {
  double ratio = 0;  // 0: off
  // Counts of earlier takes for the same stage (a bootstrapping round
  // continues the stage's take), included in the test.
  std::uint64_t acceptedBefore = 0, scannedBefore = 0;
};
class SequentialNegatives {
 public:
  SequentialNegatives(const std::vector<cv::Mat>& backgrounds, cv::Size window);
  // Stops early (fewer than `count`) when `maxScanned` windows were scanned,
  // when `stop` says so, or when every window of every offset was seen once
  // without one accepted.
  MinedNegatives take(const std::vector<Stage>& stages, const std::vector<HaarFeature>& features,
                      int count, std::uint64_t maxScanned, const StreamStop& stop = {});
  MinedNegatives take(const std::vector<Stage>& stages, const std::vector<LbpFeature>& features,
                      int count, std::uint64_t maxScanned, const StreamStop& stop = {});
  // The caller appended images to the `backgrounds` vector this stream was
  // made with (hard-negative bootstrapping): the reader takes them at the end
  // of its current pass over the list, and a stream that had refused every
  // window there was runs again.
  void backgroundsAdded();

 private:
  template <class MakeLevel>
  MinedNegatives takeWith(const MakeLevel& makeLevel, int count, std::uint64_t maxScanned,
                          const StreamStop& stop);
  struct Item {
    cv::Mat level;  // shares the pyramid level's pixels
    cv::Point at;
  };
  static std::uint64_t cycleOf(const std::vector<cv::Mat>& backgrounds, cv::Size window);
  const std::vector<cv::Mat>& backgrounds_;
  BackgroundWindowReader reader_;
  cv::Size window_;
  std::uint64_t cycle_ = 0;   // windows in all w*h passes of the list
  std::deque<Item> pending_;  // read ahead by the last block, not yet consumed
  bool exhausted_ = false;
};

// Indices of the first `count` samples of `pool` (in order) that pass the
// detector's variance check and every stage; `consumed` = how many samples
// were looked at to find them. skipFlat false (--neg-sampling traincascade)
// drops the variance check, as traincascade does.
struct PickedPositives {
  std::vector<int> indices;
  int consumed = 0;
};
PickedPositives pickPositives(const std::vector<cv::Mat>& pool, const std::vector<Stage>& stages,
                              const std::vector<HaarFeature>& features, int count,
                              bool skipFlat = true);
PickedPositives pickPositives(const std::vector<cv::Mat>& pool, const std::vector<Stage>& stages,
                              const std::vector<LbpFeature>& features, int count);

// Each sample followed by `copies` rotations about its centre by angles
// uniform in [-maxDeg, maxDeg] (keyed by seed and sample index; borders
// reflected). maxDeg <= 0 returns the samples unchanged.
std::vector<cv::Mat> augmentWithRotations(const std::vector<cv::Mat>& samples, double maxDeg,
                                          int copies, std::uint64_t seed);

}  // namespace projmark::trainer
