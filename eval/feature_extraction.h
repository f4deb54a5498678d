// Feature extraction after predetection (paper Fig. 11, quantified as its
// Sect. 5 proposes): extract the marker region with Otsu thresholding and with
// Canny edges, once with parameters computed locally in the proposed region
// (ROI) and once globally on the whole image, and score each extracted region
// by its IoU with the true marker.
//
//   method        local (in the ROI)                 global (whole image)
//   Otsu          threshold from the ROI histogram   threshold from the image
//   Canny         hi = Otsu level of the ROI,        hi = Otsu level of the
//                 lo = hi / 2, edges of the ROI      image, lo = hi / 2
// Otsu-derived Canny thresholds are the "adaptive Canny" here: they follow the
// contrast of the region the parameters come from, which is what local versus
// global is about. Both variants are read out inside the same ROI: the
// extracted region is the largest outer contour of the foreground (Otsu) or of
// the edge map after a 3x3 closing (Canny), filled. IoU is taken against the
// true marker mask over the whole image.
//
// The true mask comes from the COCO RLE mask or polygon segmentation if present, else
// from the box (a filled square marker is its box; for circles or crosses
// the box overstates the marker, which lowers every method's IoU alike).
// The generator can hand exact masks to extractFeatures() directly.
#pragma once

#include <array>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/coco.h"
#include "core/enum_names.h"
#include "eval/metrics.h"

namespace projmark {

enum class FeatureMethod { OtsuLocal, OtsuGlobal, CannyLocal, CannyGlobal };
inline constexpr std::array<FeatureMethod, 4> kFeatureMethods = {
    FeatureMethod::OtsuLocal, FeatureMethod::OtsuGlobal, FeatureMethod::CannyLocal,
    FeatureMethod::CannyGlobal};
inline constexpr EnumNames<FeatureMethod, 4> kFeatureMethodNames{
    "feature method",
    {{{FeatureMethod::OtsuLocal, "otsu_local"},
      {FeatureMethod::OtsuGlobal, "otsu_global"},
      {FeatureMethod::CannyLocal, "canny_local"},
      {FeatureMethod::CannyGlobal, "canny_global"}}}};
inline std::string_view featureMethodName(FeatureMethod m) {
  return kFeatureMethodNames.name(m);
}

// Global parameters computed once per image (they do not depend on the ROI).
struct GlobalFeatureMaps {
  cv::Mat otsuBinary;  // CV_8U 0/255, whole image
  cv::Mat cannyEdges;  // CV_8U 0/255, whole image
};
GlobalFeatureMaps computeGlobalFeatureMaps(const cv::Mat& grey);

// The region extracted by `method` inside `roi` (CV_8U 0/255, ROI-sized).
cv::Mat extractRegion(const cv::Mat& grey, const GlobalFeatureMaps& global, const cv::Rect& roi,
                      FeatureMethod method);

// IoU of each method's region in `roi` with `trueMask` (image-sized, CV_8U,
// nonzero = marker).
std::array<double, 4> extractFeatures(const cv::Mat& grey, const GlobalFeatureMaps& global,
                                      const cv::Rect& roi, const cv::Mat& trueMask);

// The true marker mask of an annotation (RLE, else polygons, else box), image-sized.
cv::Mat markerMask(const CocoAnnotation& a, cv::Size imageSize);

struct FeatureRow {
  std::int64_t regions = 0;
  std::array<double, 4> iouSum{};
  double meanIou(FeatureMethod m) const;
};

struct FeatureTable {
  std::map<ExposureClass, FeatureRow> byExposure;  // the scored classes
  FeatureRow overall;
};

// Adds the TP proposals of one image: each proposal's ROI and its marker.
void addFeatureExtraction(FeatureTable& table, const cv::Mat& grey, const ImageEvaluation& ev);

std::string featureTableToCsv(const FeatureTable& t);
std::string featureTableToMarkdown(const FeatureTable& t);
// DIR/feature_extraction.{csv,md,json}
void writeFeatureTables(const std::filesystem::path& dir, const FeatureTable& t);

}  // namespace projmark
