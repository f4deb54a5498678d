// COCO ground truth and COCO results (detections), read with errors that name
// the file and the JSON path.
//
// Ground truth (projmark's generator writes exactly this; any ordinary COCO
// instances file also reads):
//   images[]:      id, file_name (relative to the JSON's directory or to an
//                  image root), width, height, attributes {key: number|string}
//   annotations[]: id, image_id, category_id, bbox [x, y, w, h] (pixels, (0,0)
//                  the top-left corner of the top-left pixel), area, iscrowd,
//                  segmentation (optional: polygons, or a run-length mask
//                  {counts, size: [h, w]} with counts a list (uncompressed) or
//                  pycocotools' compressed string), attributes {exposure:
//                  underexposed|normal|overexposed|excluded, ...}
//   categories[]:  id, name
// Missing attributes.exposure means "normal". iscrowd = 1 is read as
// "excluded" (a region that counts neither way, as COCO's own evaluation does).
// Standard COCO fields projmark does not use (licenses, coco_url, ...) are
// accepted and ignored; any other unknown field is an error, so typos surface.
//
// Results: [{image_id, category_id, bbox, score}, ...].
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "eval/box.h"

namespace projmark {

class JsonDocument;

enum class MarkerExposure { Underexposed, Normal, Overexposed, Excluded };

// "underexposed", "normal", "overexposed", "excluded".
std::string_view markerExposureName(MarkerExposure c);
std::optional<MarkerExposure> parseMarkerExposure(std::string_view name);
// The three classes that count in the metrics, in the paper's order (Fig. 9).
inline constexpr MarkerExposure kScoredExposureClasses[] = {
    MarkerExposure::Underexposed, MarkerExposure::Normal, MarkerExposure::Overexposed};

// An image attribute: its text as written (numbers in shortest round-trip
// form) and, for numbers, the value (for numeric ordering in tables/plots).
struct AttributeValue {
  std::string text;
  std::optional<double> number;
  bool operator==(const AttributeValue& o) const { return text == o.text; }
};
// Numeric values before strings; numbers by value, strings by text.
bool operator<(const AttributeValue& a, const AttributeValue& b);

struct CocoCategory {
  std::int64_t id = 0;
  std::string name;
};

struct CocoImage {
  std::int64_t id = 0;
  std::string fileName;
  int width = 0;
  int height = 0;
  std::map<std::string, AttributeValue> attributes;
};

struct CocoAnnotation {
  std::int64_t id = 0;
  std::int64_t imageId = 0;
  std::int64_t categoryId = 0;
  Box bbox;
  MarkerExposure exposure = MarkerExposure::Normal;
  // Polygon segmentation [[x0, y0, x1, y1, ...], ...] if the file has one: the
  // true marker outline for feature extraction. Empty -> use the box.
  std::vector<std::vector<double>> polygons;
  // Run-length mask (COCO RLE, decoded to uncompressed counts): runs of 0 and
  // 1 alternating, starting with 0, over the pixels in column-major order;
  // rleSize = {height, width}. Empty counts -> no RLE.
  std::vector<std::uint32_t> rleCounts;
  std::array<int, 2> rleSize{0, 0};
};

// Decodes pycocotools' compressed RLE string (rleFrString: 6-bit characters
// offset by 48, 5 data bits + continuation, sign-extended, counts after the
// second delta-coded against the count two before). Throws
// std::invalid_argument on a malformed string.
std::vector<std::uint32_t> decodeCocoRleString(std::string_view s);

struct CocoDataset {
  std::filesystem::path file;       // the annotations JSON
  std::filesystem::path imageRoot;  // file_name is relative to this
  std::vector<CocoCategory> categories;
  std::vector<CocoImage> images;
  std::vector<CocoAnnotation> annotations;

  const CocoImage* findImage(std::int64_t id) const;
  // Annotations of one image, in file order.
  std::vector<const CocoAnnotation*> annotationsOf(std::int64_t imageId) const;
  std::filesystem::path imagePath(const CocoImage& image) const;

  // Rebuilds the id indexes; call after editing images/annotations by hand.
  void reindex();

 private:
  std::map<std::int64_t, std::size_t> imageIndex_;
  std::map<std::int64_t, std::vector<std::size_t>> annotationIndex_;
};

// Reads a COCO ground-truth file. `imageRoot` defaults to the file's directory.
CocoDataset readCoco(const std::filesystem::path& file,
                     const std::optional<std::filesystem::path>& imageRoot = std::nullopt);
CocoDataset parseCoco(const JsonDocument& doc, const std::filesystem::path& imageRoot);

struct Detection {
  std::int64_t imageId = 0;
  std::int64_t categoryId = 1;
  Box bbox;
  double score = 1.0;
};

// Reads COCO results. With `truth`, image and category ids must exist in it.
std::vector<Detection> readDetections(const std::filesystem::path& file,
                                      const CocoDataset* truth = nullptr);
std::vector<Detection> parseDetections(const JsonDocument& doc, const CocoDataset* truth = nullptr);
// COCO results JSON text (one detection per line, stable field order).
std::string detectionsToJson(const std::vector<Detection>& detections);

// Numbers as the tables print them: integers without a decimal point, others
// in shortest round-trip form.
std::string formatNumber(double v);

}  // namespace projmark
