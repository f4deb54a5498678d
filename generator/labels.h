// Labels from the render: a box per marker from the markerId AOV and an
// exposure class from the AOVs and the sensor image, by the rules of
// docs/labels.md (paper Sect. 3.1.3). Pure functions on images, so the rules
// are unit-tested with synthetic inputs as well as on rendered frames.
//
// | threshold (LabelThresholds) | default | meaning                                              |
// |-----------------------------|---------|------------------------------------------------------|
// | minPixels                   | 9       | fewer marker pixels: excluded (nothing to extract)   |
// | borderMarginPx              | 0       | box within this many px of the border: excluded      |
// | reflectionRatio             | 1.0     | non-projector / projector radiance in the marker at  |
// |                             |         | or above this: excluded (strong reflection)          |
// | clippedSurroundFraction     | 0.5     | saturated ring pixels at or above, with a saturated  |
// |                             |         | marker (saturatedMarkerFraction) whose signal is     |
// |                             |         | below minSignalFraction: excluded (clipped into its  |
// |                             |         | surround: nothing in the image shows it)             |
// | ringInnerFraction           | 0.2     | ring starts this x box side outside the mask (>= 2px)|
// | ringWidthFraction           | 0.3     | ring width x box side (>= 3 px)                      |
// | ringProjectorFraction       | 0.15    | ring projector light / marker projector light at or  |
// |                             |         | above this: overexposed (background lit up)          |
// | saturatedMarkerFraction     | 0.25    | saturated marker pixels at or above: overexposed     |
// | saturatedRingFraction       | 0.02    | saturated (bloomed) ring pixels at or above: overexp.|
// | gridZ                       | 4       | grid contrast / its standard error at or above, and  |
// | gridContrast                | 0.03    | grid contrast at or above: underexposed (grid seen)  |
// | minSignalFraction           | 0.05    | marker minus ring DN below this x DN range: under-   |
// |                             |         | exposed (too dark to show its shape)                 |
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/exposure_class.h"

namespace projmark {

struct MarkerRegion {
  int id = -1;
  cv::Rect box;    // tight box of the marker's pixels; x, y = top-left pixel edge
  int pixels = 0;  // number of pixels with this id
};

// Every marker id >= 0 present in `markerId` (CV_32SC1), sorted by id.
std::vector<MarkerRegion> markerRegions(const cv::Mat& markerId);

struct LabelThresholds {
  int minPixels = 9;
  int borderMarginPx = 0;
  double reflectionRatio = 1.0;
  double clippedSurroundFraction = 0.5;
  double ringInnerFraction = 0.2;
  double ringWidthFraction = 0.3;
  double ringProjectorFraction = 0.15;
  double saturatedMarkerFraction = 0.25;
  double saturatedRingFraction = 0.02;
  double gridZ = 4.0;
  double gridContrast = 0.03;
  double minSignalFraction = 0.05;
};

// What the rules look at, all the same size.
struct LabelInputs {
  cv::Mat dn;               // CV_16UC1 raw sensor DN
  cv::Mat radiance;         // CV_32FC1, total
  cv::Mat projectorLight;   // CV_32FC1, the projector's share of radiance
  cv::Mat markerId;         // CV_32SC1, -1 = none
  cv::Mat projectorPx;      // CV_32FC2 panel coordinates (NaN off-panel); may be empty
  double blackDn = 0;       // DN of zero charge (black offset)
  double saturationDn = 0;  // DN at and above which a pixel counts as saturated
  double fillFactor = 1;    // projector fill factor (lit area fraction of a panel pixel)
};

// The measurements behind a class (written into the label records so a
// surprising label can be checked).
struct ExposureEvidence {
  int pixels = 0;
  bool touchesBorder = false;
  double reflectionRatio = 0;     // mean non-projector / mean projector radiance in the marker
  double ringProjectorRatio = 0;  // mean ring / mean marker projector light
  double saturatedMarker = 0;     // fraction of marker pixels saturated
  double saturatedRing = 0;       // fraction of ring pixels saturated
  double gridContrast = 0;        // (core - gap) / (core - black) DN inside the marker
  double gridZ = 0;               // that difference over its standard error
  double signalFraction = 0;      // (marker - ring) mean DN / (saturation - black)
  // The grid fields come from a re-render of the marker at the full sensor
  // resolution (validation/test frames at resolution_scale < 1).
  bool gridMeasuredAtSensorResolution = false;
};

ExposureEvidence measureMarker(const LabelInputs& in, const MarkerRegion& region,
                               const LabelThresholds& t = {});
// Rules in priority order: excluded, overexposed, underexposed, normal.
ExposureClass classifyExposure(const ExposureEvidence& e, const LabelThresholds& t = {});
// Whether class c comes from a rule before the grid rule (excluded,
// overexposed), which reads none of the grid evidence: a new grid
// measurement cannot change it.
constexpr bool classPrecedesGridRule(ExposureClass c) {
  return c == ExposureClass::Excluded || c == ExposureClass::Overexposed;
}

struct MarkerLabel {
  MarkerRegion region;
  ExposureClass exposure = ExposureClass::Normal;
  ExposureEvidence evidence;
};

// Boxes and classes of every marker in the frame, sorted by id.
std::vector<MarkerLabel> labelMarkers(const LabelInputs& in, const LabelThresholds& t = {});

// The marker's true mask as COCO run-length counts (uncompressed): column-
// major runs of 0 and 1 over the whole markerId image, starting with a run of
// 0 (possibly empty), summing to rows x cols. A pixel belongs to the mask when
// the markerId AOV holds `id` there (the marker lights it directly).
std::vector<std::uint32_t> markerRleCounts(const cv::Mat& markerId, int id);

// The positive crop around a marker box: centred on the box, side
// primitiveToBackground x the longer box side, shaped like `sampleSize`.
cv::Rect positiveCropRect(const cv::Rect& box, double primitiveToBackground, cv::Size sampleSize);

}  // namespace projmark
