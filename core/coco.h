// COCO ground truth and COCO results (detections): the typed records, the
// reader and the writer side by side, so that what the generator writes and
// what eval reads cannot drift apart.
//
// Ground truth (the generator writes exactly these fields):
//   info:          description, version, contributor (strings; informational)
//   images[]:      id, file_name (relative to the JSON's directory or to an
//                  image root), width, height, attributes {key: number|string|
//                  boolean}
// Other tools put per-image metadata beside the standard fields instead
// ({"id": 1, ..., "lamp_highlight_in_view": true, "exposure_ms": 250}): the
// reader keeps such top-level scalars in CocoImage::topLevelAttributes, and
// CocoImage::attribute() finds them when `attributes` has no entry of that
// name, so eval's per-attribute tables use both. The writer writes only
// `attributes` (projmark's own files never have the top-level kind).
//   annotations[]: id, image_id, category_id, bbox [x, y, w, h] (pixels, (0,0)
//                  the top-left corner of the top-left pixel), area, iscrowd,
//                  segmentation (optional: polygons, or a run-length mask
//                  {counts, size: [h, w]} with counts a list (uncompressed) or
//                  pycocotools' compressed string), attributes {exposure:
//                  underexposed|normal|overexposed|excluded, other scalars}
//   categories[]:  id, name
// Missing attributes.exposure means "normal". iscrowd = 1 is read as
// "excluded" (a region that counts neither way, as COCO's own evaluation does).
//
// COCO is an interchange format: as pycocotools does, the reader ignores
// fields it does not know, at every level, and lists the non-standard ones in
// CocoDataset::ignoredFields (for a warning; per-image top-level scalars are
// read as attributes, above, and not listed). Fields it does know must have
// the right type, and required ones must be there: errors name the file, the
// JSON path and what was expected (InputError).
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
#include <variant>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "core/box.h"
#include "core/exposure_class.h"

namespace projmark {

class JsonDocument;

// An attribute value with its JSON type (an integer stays an integer, 40.0 a
// real), so that writing what was read gives the same text.
class AttributeValue {
 public:
  using Value = std::variant<std::int64_t, double, std::string, bool>;

  AttributeValue() : AttributeValue(std::string()) {}
  AttributeValue(Value v);
  // nullopt for values that are not scalars (objects, arrays, null).
  static std::optional<AttributeValue> fromJson(const nlohmann::json& j);

  const Value& value() const { return value_; }
  // As tables print it: numbers in shortest round-trip form (formatNumber),
  // booleans as true/false.
  const std::string& text() const { return text_; }
  // The value of a number (for numeric ordering in tables and plots).
  std::optional<double> number() const;

  // Values are the same when they print the same (10 and 10.0 are one group).
  bool operator==(const AttributeValue& o) const { return text_ == o.text_; }

 private:
  Value value_;
  std::string text_;
};
// Numeric values before strings; numbers by value, strings by text.
bool operator<(const AttributeValue& a, const AttributeValue& b);

using Attributes = std::map<std::string, AttributeValue>;

struct CocoInfo {
  std::string description, version, contributor;  // empty: not written
};

struct CocoCategory {
  std::int64_t id = 0;
  std::string name;
};

struct CocoImage {
  std::int64_t id = 0;
  std::string fileName;
  int width = 0;
  int height = 0;
  Attributes attributes;  // not written when empty
  // Scalar fields beside the standard ones (numbers, strings, booleans) that
  // `attributes` does not also name; read, not written.
  Attributes topLevelAttributes;

  // `attributes[key]`, else `topLevelAttributes[key]`, else nullptr.
  const AttributeValue* attribute(const std::string& key) const;
};

struct CocoAnnotation {
  std::int64_t id = 0;
  std::int64_t imageId = 0;
  std::int64_t categoryId = 1;
  Box bbox;
  double area = 0;  // as the file says (informational; the box is authoritative)
  bool crowd = false;
  ExposureClass exposure = ExposureClass::Normal;  // attributes.exposure
  Attributes attributes;                           // the others (marker_id, ...)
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
  CocoInfo info;
  std::vector<CocoCategory> categories;
  std::vector<CocoImage> images;
  std::vector<CocoAnnotation> annotations;
  // Fields the reader skipped that are not standard COCO ones, as JSON paths
  // with "*" for the array index ("/images/*/lamp_highlight_in_view"), each
  // once, in the order first met.
  std::vector<std::string> ignoredFields;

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

// How the writer spells boxes and areas: as integers (boxes on the pixel
// grid, areas counting pixels: the generator's frame sets) or as real numbers
// (boxes scaled into crops: its positives file).
enum class CocoGeometry { Integers, Reals };

// COCO ground-truth JSON text: keys sorted, two-space indent, a final newline.
// Every annotation carries attributes.exposure; info fields, image attributes
// and segmentations only when present.
std::string cocoJson(const CocoDataset& d, CocoGeometry geometry);
// cocoJson, written atomically (core/atomic_file.h).
void writeCoco(const std::filesystem::path& path, const CocoDataset& d, CocoGeometry geometry);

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
