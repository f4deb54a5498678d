// Recall, precision and F1 from matched images: overall, per exposure class of
// the labeled markers, and per value of every image attribute (tilt_deg,
// exposure_ms, part, sensor, ...: CocoImage::attribute, so also other tools'
// top-level per-image scalars). Pure functions of in-memory data.
//
// Per exposure class only recall is defined: TP and FN belong to a marker and
// so to its class, but a false positive on the background has no marker and
// no class. The per-class rows therefore carry TP, FN and recall, with
// precision and F1 left undefined (null in JSON, empty in CSV, "–" in
// Markdown); the false positives are broken down by kind instead (duplicate,
// several markers, partial marker, background). Per image attribute every
// proposal belongs to one image and so to one value: those rows carry TP, FP,
// FN, recall, precision and F1, and each attribute's rows sum to the total.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/coco.h"
#include "eval/matching.h"
#include "eval/window_contrast.h"

namespace projmark {

struct Counts {
  std::int64_t tp = 0, fp = 0, fn = 0, ignored = 0;
  // Undefined (nullopt) when the denominator is zero.
  std::optional<double> recall() const;
  std::optional<double> precision() const;
  std::optional<double> f1() const;
  Counts& operator+=(const Counts& o);
  bool operator==(const Counts&) const = default;
};

// The overall counts of a cascade cut to its first `stages` stages
// (`projmark eval --depth-curve`): how recall falls and precision rises with
// its stages, the curve a training's stop rule picks a point on.
struct DepthPoint {
  int stages = 0;
  Counts counts;
};

struct FalsePositiveKinds {
  std::int64_t duplicate = 0, several = 0, partial = 0, background = 0;
  std::int64_t total() const { return duplicate + several + partial + background; }
};

struct GroupRow {
  AttributeValue value;
  std::int64_t images = 0;
  Counts counts;
};

struct AttributeBreakdown {
  std::string key;
  std::vector<GroupRow> rows;  // ordered by value (numbers numerically)
};

// Images lacking an attribute other images have are grouped under this value.
inline constexpr const char* kMissingAttribute = "(none)";

// Recall by the marker's size in the image: its box's longer side in pixels,
// in the bins [kMarkerSizeEdgesPx[i], kMarkerSizeEdgesPx[i + 1]) (the last
// open-ended). A cascade cannot find a marker smaller than its window holds
// one at the smallest scan (24 px window, 2:1 context: 12 px), and near that
// size few scan positions and scales see it, so detectMultiScale's neighbour
// grouping drops it: this table shows how much of a recall is that.
inline constexpr double kMarkerSizeEdgesPx[] = {0, 8, 12, 16, 24, 32, 48, 64, 96, 128};

struct SizeRow {
  double minPx = 0;
  double maxPx = 0;  // +inf for the last bin
  Counts counts;     // tp and fn only, as per exposure class
};

// "12-16" for [12, 16), "128+" for the open last bin.
std::string markerSizeLabel(const SizeRow& r);

// Recall by window contrast (eval/window_contrast.h): the bins of
// kWindowStdEdges that hold a scored marker whose window was measured.
struct ContrastRow {
  double minStd = 0;
  double maxStd = 0;  // +inf for the last bin
  Counts counts;      // tp and fn only
  // At or below kHaarVarianceGate: the Haar detector skips such windows.
  bool gated() const;
};
// "0-5" for [0, 5], "5-10" for (5, 10], "50+" for the open last bin.
std::string windowStdLabel(const ContrastRow& r);

struct Metrics {
  std::int64_t images = 0;
  std::int64_t excludedMarkers = 0;
  Counts overall;
  FalsePositiveKinds falsePositives;
  // Underexposed, normal, overexposed: tp and fn only (see above).
  std::map<ExposureClass, Counts> byExposure;
  // Scored (not excluded) markers by size, the bins that hold any, ascending.
  std::vector<SizeRow> byMarkerSize;
  // Scored markers with a measured window, by its std; empty if none.
  std::vector<ContrastRow> byWindowContrast;
  std::vector<AttributeBreakdown> byAttribute;  // sorted by key
};

// One image after matching: its markers, proposals, and the match.
struct ImageEvaluation {
  const CocoImage* image = nullptr;
  std::vector<const CocoAnnotation*> annotations;  // parallel to truth
  std::vector<TruthMarker> truth;
  std::vector<Detection> proposals;
  MatchResult match;
};

// Matches every image of `truth` with its detections. Markers and proposals
// are matched within their category only. Images without detections still
// count (all their markers are FN); detections are assigned by image_id.
std::vector<ImageEvaluation> matchDataset(const CocoDataset& truth,
                                          const std::vector<Detection>& detections,
                                          const MatchRule& rule);

Metrics accumulate(const std::vector<ImageEvaluation>& images);

}  // namespace projmark
