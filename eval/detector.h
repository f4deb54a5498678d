// Running a Haar/LBP cascade (cv::CascadeClassifier::detectMultiScale) on
// grey images. Parameters:
//   name           type    unit  default  meaning
//   scale_factor   double  -     1.1      image pyramid step (> 1)
//   min_neighbors  int     -     3        raw windows a detection must group
//   min_size       WxH     px    0x0      smallest window (0 = the cascade's)
//   max_size       WxH     px    0x0      largest window (0 = the image)
//   stretch        double  %     0        off (0), or: a linear gain on each image so
//                                         that this percentile of its grey levels
//                                         becomes 255 (gain in [1, 16]; never darkens)
//   stages         int     -     0        the cascade's first N stages only (0 = all):
//                                         a cascade cut to its depth N, as training
//                                         would have left it after N stages
// The stretch is not the paper's protocol (off by default). It is for
// studies of dim frames: cv::CascadeClassifier's Haar detector skips a window
// whose grey-level std is at most 10 (eval/window_contrast.h), so in an
// underexposed 8-bit frame a dim marker is seen by no Haar cascade until its
// contrast is raised; the features themselves are gain-invariant.
// The score of a detection is its neighbour count from detectMultiScale2
// (how many raw windows were grouped into it): the same detections as
// detectMultiScale, with a confidence that orders the matching. The level
// weights of detectMultiScale3 are not used because asking for them
// (outputRejectLevels) changes which windows are reported.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "core/coco.h"
#include "core/progress.h"
#include "eval/matching.h"
#include "eval/metrics.h"

namespace cv {
class CascadeClassifier;
}

namespace projmark {

struct DetectorOptions {
  double scaleFactor = 1.1;
  int minNeighbors = 3;
  cv::Size minSize;
  cv::Size maxSize;
  double stretchPercentile = 0;
  int stages = 0;
};

// The image the cascade sees: `grey` itself, or with stretchPercentile > 0
// the image times the gain described above (saturated at 255).
cv::Mat prepareForDetection(const cv::Mat& grey, const DetectorOptions& options);

class CascadeDetector {
 public:
  // Throws InputError naming the file if OpenCV cannot load it.
  CascadeDetector(const std::filesystem::path& cascadeXml, DetectorOptions options);
  ~CascadeDetector();
  CascadeDetector(CascadeDetector&&) noexcept;

  // `grey` is CV_8UC1. Detections sorted by score, then position.
  std::vector<Detection> detect(const cv::Mat& grey, std::int64_t imageId,
                                std::int64_t categoryId = 1);
  // The same on `seen`, an image prepareForDetection(grey, options())
  // already made (detect prepares and calls this).
  std::vector<Detection> detectPrepared(const cv::Mat& seen, std::int64_t imageId,
                                        std::int64_t categoryId = 1);
  cv::Size windowSize() const;
  // A Haar cascade (its evaluator has the variance gate of eval/window_contrast.h).
  bool isHaar() const;
  // The stages run (options().stages when set) and the file's own number.
  int stages() const { return stages_; }
  int fileStages() const { return fileStages_; }
  const DetectorOptions& options() const { return options_; }

 private:
  std::unique_ptr<cv::CascadeClassifier> cascade_;
  DetectorOptions options_;
  int stages_ = 0, fileStages_ = 0;
};

// Loads an image as 8-bit grey (16-bit images are scaled by 255/65535,
// colour converted with OpenCV's luma weights). Throws InputError naming the
// file if it cannot be read.
cv::Mat loadGrey8(const std::filesystem::path& file);

// Runs `detector` on every image of `dataset`; `onImage`, if given, sees
// each image as the cascade did (8-bit grey, after prepareForDetection), so
// that a caller measuring the images decodes them once.
using DetectedImageCallback = std::function<void(const CocoImage&, const cv::Mat& grey)>;
std::vector<Detection> detectDataset(CascadeDetector& detector, const CocoDataset& dataset,
                                     std::int64_t categoryId, const ProgressCallback& progress = {},
                                     const DetectedImageCallback& onImage = {});

// The cascade in `cascadeXml` cut to each depth 1 .. stages - 1 (its first
// K stages, DetectorOptions::stages), run on `dataset` with `options` and
// matched by `rule`: one detection pass per depth. The whole cascade's
// point is the caller's (it has run it already). `onDepth` sees each point
// as it is scored; `progress` each pass's images.
std::vector<DepthPoint> scoreShallowerDepths(
    const std::filesystem::path& cascadeXml, const DetectorOptions& options, int stages,
    const CocoDataset& dataset, std::int64_t categoryId, const MatchRule& rule,
    const std::function<void(const DepthPoint&)>& onDepth = {},
    const ProgressCallback& progress = {});

}  // namespace projmark
