#include "core/coco.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <set>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/json_reader.h"

namespace projmark {

namespace {

using Keys = std::initializer_list<std::string_view>;

bool listed(Keys keys, std::string_view k) {
  return std::find(keys.begin(), keys.end(), k) != keys.end();
}

// The fields a reader skips: standard COCO ones silently, any other once per
// file in CocoDataset::ignoredFields.
class IgnoredFields {
 public:
  explicit IgnoredFields(std::vector<std::string>& out) : out_(out) {}

  // Notes the members of object `r` that are neither `known` nor `standard`;
  // `pattern` is r's path with "*" for array indexes.
  void note(const JsonReader& r, const std::string& pattern, Keys known, Keys standard = {}) {
    for (const auto& item : r.json().items())
      if (!listed(known, item.key()) && !listed(standard, item.key()))
        add(pattern + "/" + item.key());
  }
  void add(const std::string& path) {
    if (seen_.insert(path).second) out_.push_back(path);
  }

 private:
  std::vector<std::string>& out_;
  std::set<std::string> seen_;
};

AttributeValue readAttributeValue(const JsonReader& v) {
  const nlohmann::json& j = v.json();
  if (j.is_number_float() && !std::isfinite(j.get<double>())) v.fail("expected a finite number");
  if (auto a = AttributeValue::fromJson(j)) return *a;
  v.fail("expected a number, a string or a boolean as an attribute value, got " + jsonTypeName(j));
}

Box readBox(const JsonReader& r, const std::string& key) {
  std::vector<double> b = r.numbers(key, 4);
  if (b[2] < 0 || b[3] < 0)
    r.failAt(key, "expected [x, y, w, h] with w >= 0 and h >= 0, got w = " + formatNumber(b[2]) +
                      ", h = " + formatNumber(b[3]));
  return {b[0], b[1], b[2], b[3]};
}

// A run-length mask {"counts": [..] | "...", "size": [h, w]}: the counts must
// cover exactly h * w pixels, and h, w must be the image's when it has them.
void readRle(const JsonReader& seg, const CocoImage* image, CocoAnnotation& ann,
             IgnoredFields& ignored) {
  std::vector<double> size = seg.numbers("size", 2, std::nullopt, {.min = 0, .max = 1e6});
  const int h = static_cast<int>(size[0]), w = static_cast<int>(size[1]);
  if (h != size[0] || w != size[1]) seg.failAt("size", "expected integers [height, width]");
  if (image && image->width > 0 && image->height > 0 && (w != image->width || h != image->height))
    seg.failAt("size", "expected the image's [height, width] = [" + std::to_string(image->height) +
                           ", " + std::to_string(image->width) + "], got [" + std::to_string(h) +
                           ", " + std::to_string(w) + "]");
  JsonReader c = seg.member("counts");
  std::vector<std::uint32_t> counts;
  if (c.isString()) {
    try {
      counts = decodeCocoRleString(c.asString());
    } catch (const std::invalid_argument& e) {
      c.fail(std::string("expected a compressed COCO RLE string: ") + e.what());
    }
  } else if (c.isArray()) {
    for (std::size_t i = 0; i < c.size(); ++i)
      counts.push_back(static_cast<std::uint32_t>(c[i].asNumber({.min = 0, .max = 4e9})));
  } else {
    c.fail("expected a list of run lengths or a compressed RLE string");
  }
  std::uint64_t total = 0;
  for (auto n : counts) total += n;
  if (total != static_cast<std::uint64_t>(h) * static_cast<std::uint64_t>(w))
    c.fail("expected run lengths summing to height * width = " +
           std::to_string(static_cast<std::uint64_t>(h) * w) + ", got " + std::to_string(total));
  ignored.note(seg, "/annotations/*/segmentation", {"counts", "size"});
  ann.rleCounts = std::move(counts);
  ann.rleSize = {h, w};
}

std::vector<std::vector<double>> readPolygons(const JsonReader& seg) {
  std::vector<std::vector<double>> polys;
  for (std::size_t i = 0; i < seg.size(); ++i) {
    JsonReader p = seg[i];
    if (!p.isArray()) p.fail("expected a polygon [x0, y0, x1, y1, ...]");
    if (p.size() % 2 != 0 || p.size() < 6)
      p.fail("expected a polygon with an even number (>= 6) of coordinates, got " +
             std::to_string(p.size()));
    std::vector<double> poly;
    for (std::size_t k = 0; k < p.size(); ++k) poly.push_back(p[k].asNumber());
    polys.push_back(std::move(poly));
  }
  return polys;
}

// info is informational: its string fields are kept, anything else skipped.
CocoInfo readInfo(const JsonReader& root) {
  CocoInfo info;
  auto i = root.optionalMember("info");
  if (!i || !i->isObject()) return info;
  auto text = [&](const char* key) {
    auto it = i->json().find(key);
    return it != i->json().end() && it->is_string() ? it->get<std::string>() : std::string();
  };
  info.description = text("description");
  info.version = text("version");
  info.contributor = text("contributor");
  return info;
}

CocoImage readImage(const JsonReader& im, IgnoredFields& ignored) {
  CocoImage img;
  img.id = im.integer("id");
  img.fileName = im.string("file_name");
  img.width = static_cast<int>(im.integer("width", 0, {.min = 0, .max = 1 << 20}));
  img.height = static_cast<int>(im.integer("height", 0, {.min = 0, .max = 1 << 20}));
  if (auto attrs = im.optionalObject("attributes"))
    for (const auto& item : attrs->json().items())
      img.attributes[item.key()] = readAttributeValue(attrs->member(item.key()));
  // Other tools' per-image metadata: scalars become attributes (`attributes`
  // wins a name both have); objects, arrays and null stay ignored.
  const Keys known = {"id", "file_name", "width", "height", "attributes"};
  const Keys standard = {"license", "coco_url", "flickr_url", "date_captured"};
  for (const auto& item : im.json().items()) {
    if (listed(known, item.key()) || listed(standard, item.key())) continue;
    auto v = AttributeValue::fromJson(item.value());
    if (v && !img.attributes.count(item.key()))
      img.topLevelAttributes[item.key()] = *v;
    else
      ignored.add("/images/*/" + item.key());
  }
  return img;
}

CocoAnnotation readAnnotation(const JsonReader& a, std::size_t index, const CocoDataset& d,
                              const std::set<std::int64_t>& categoryIds, IgnoredFields& ignored) {
  CocoAnnotation ann;
  ann.id = a.integer("id", static_cast<std::int64_t>(index + 1));
  ann.imageId = a.integer("image_id");
  const CocoImage* image = d.findImage(ann.imageId);
  if (!image)
    a.failAt("image_id", "no image with id " + std::to_string(ann.imageId) + " in /images");
  ann.categoryId = a.integer("category_id", 1);
  if (!categoryIds.empty() && !categoryIds.count(ann.categoryId))
    a.failAt("category_id",
             "no category with id " + std::to_string(ann.categoryId) + " in /categories");
  ann.bbox = readBox(a, "bbox");
  ann.area = a.number("area", ann.bbox.area(), {.min = 0});
  ann.crowd = a.integer("iscrowd", 0, {.min = 0, .max = 1}) == 1;
  if (auto attrs = a.optionalObject("attributes")) {
    for (const auto& item : attrs->json().items()) {
      if (item.key() == "exposure") {
        const std::string name = attrs->string("exposure");
        ann.exposure = parseExposureClass(name, attrs->file(), attrs->path() + "/exposure");
      } else if (auto v = AttributeValue::fromJson(item.value())) {
        ann.attributes[item.key()] = *v;
      } else {
        ignored.add("/annotations/*/attributes/" + item.key());  // free-form, not a scalar
      }
    }
  }
  if (ann.crowd) ann.exposure = ExposureClass::Excluded;
  if (auto seg = a.optionalMember("segmentation")) {
    if (seg->isArray())
      ann.polygons = readPolygons(*seg);
    else if (seg->isObject())
      readRle(*seg, image, ann, ignored);
    else
      seg->fail("expected polygons [[x0, y0, ...], ...] or an RLE {counts, size}");
  }
  ignored.note(
      a, "/annotations/*",
      {"id", "image_id", "category_id", "bbox", "area", "iscrowd", "attributes", "segmentation"},
      {"keypoints", "num_keypoints", "score"});
  return ann;
}

nlohmann::json attributesJson(const Attributes& attributes) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [key, v] : attributes)
    std::visit([&j, &key = key](const auto& x) { j[key] = x; }, v.value());
  return j;
}

}  // namespace

AttributeValue::AttributeValue(Value v) : value_(std::move(v)) {
  if (const auto* i = std::get_if<std::int64_t>(&value_))
    text_ = formatNumber(static_cast<double>(*i));
  else if (const auto* d = std::get_if<double>(&value_))
    text_ = formatNumber(*d);
  else if (const auto* s = std::get_if<std::string>(&value_))
    text_ = *s;
  else
    text_ = std::get<bool>(value_) ? "true" : "false";
}

std::optional<AttributeValue> AttributeValue::fromJson(const nlohmann::json& j) {
  if (j.is_number_unsigned() && j.get<std::uint64_t>() > std::uint64_t(INT64_MAX))
    return AttributeValue(j.get<double>());
  if (j.is_number_integer()) return AttributeValue(j.get<std::int64_t>());
  if (j.is_number_float()) return AttributeValue(j.get<double>());
  if (j.is_string()) return AttributeValue(j.get<std::string>());
  if (j.is_boolean()) return AttributeValue(j.get<bool>());
  return std::nullopt;
}

std::optional<double> AttributeValue::number() const {
  if (const auto* i = std::get_if<std::int64_t>(&value_)) return static_cast<double>(*i);
  if (const auto* d = std::get_if<double>(&value_)) return *d;
  return std::nullopt;
}

bool operator<(const AttributeValue& a, const AttributeValue& b) {
  const auto x = a.number(), y = b.number();
  if (x && y) {
    if (*x != *y) return *x < *y;
    return a.text() < b.text();
  }
  if (x.has_value() != y.has_value()) return x.has_value();
  return a.text() < b.text();
}

std::vector<std::uint32_t> decodeCocoRleString(std::string_view s) {
  std::vector<std::int64_t> counts;
  std::size_t p = 0;
  while (p < s.size()) {
    std::int64_t x = 0;
    int k = 0;
    bool more = true;
    while (more) {
      if (p >= s.size()) throw std::invalid_argument("the last count is cut off");
      const int ch = static_cast<unsigned char>(s[p]);
      if (ch < 48 || ch > 48 + 63)
        throw std::invalid_argument("character " + std::to_string(p) + " is out of range");
      const int c = ch - 48;
      if (k >= 12) throw std::invalid_argument("a count is longer than 60 bits");
      x |= static_cast<std::int64_t>(c & 0x1f) << (5 * k);
      more = (c & 0x20) != 0;
      ++p;
      ++k;
      if (!more && (c & 0x10)) x |= static_cast<std::int64_t>(-1) * (std::int64_t{1} << (5 * k));
    }
    if (counts.size() > 2) x += counts[counts.size() - 2];
    if (x < 0 || x > 0xffffffffll)
      throw std::invalid_argument("count " + std::to_string(counts.size()) +
                                  " is negative or too large");
    counts.push_back(x);
  }
  return std::vector<std::uint32_t>(counts.begin(), counts.end());
}

std::string formatNumber(double v) {
  if (std::isfinite(v) && std::floor(v) == v && std::abs(v) < 1e15) {
    return std::to_string(static_cast<long long>(v));
  }
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

const AttributeValue* CocoImage::attribute(const std::string& key) const {
  if (auto it = attributes.find(key); it != attributes.end()) return &it->second;
  if (auto it = topLevelAttributes.find(key); it != topLevelAttributes.end()) return &it->second;
  return nullptr;
}

const CocoImage* CocoDataset::findImage(std::int64_t id) const {
  auto it = imageIndex_.find(id);
  return it == imageIndex_.end() ? nullptr : &images[it->second];
}

std::vector<const CocoAnnotation*> CocoDataset::annotationsOf(std::int64_t imageId) const {
  std::vector<const CocoAnnotation*> out;
  auto it = annotationIndex_.find(imageId);
  if (it != annotationIndex_.end())
    for (std::size_t i : it->second) out.push_back(&annotations[i]);
  return out;
}

std::filesystem::path CocoDataset::imagePath(const CocoImage& image) const {
  std::filesystem::path p(image.fileName);
  return p.is_absolute() ? p : imageRoot / p;
}

void CocoDataset::reindex() {
  imageIndex_.clear();
  annotationIndex_.clear();
  for (std::size_t i = 0; i < images.size(); ++i) imageIndex_[images[i].id] = i;
  for (std::size_t i = 0; i < annotations.size(); ++i)
    annotationIndex_[annotations[i].imageId].push_back(i);
}

CocoDataset readCoco(const std::filesystem::path& file,
                     const std::optional<std::filesystem::path>& imageRoot) {
  JsonDocument doc = JsonDocument::load(file);
  std::filesystem::path root = imageRoot ? *imageRoot : file.parent_path();
  if (root.empty()) root = ".";
  CocoDataset d = parseCoco(doc, root);
  d.file = file;
  return d;
}

CocoDataset parseCoco(const JsonDocument& doc, const std::filesystem::path& imageRoot) {
  CocoDataset d;
  d.file = doc.name();
  d.imageRoot = imageRoot;
  IgnoredFields ignored(d.ignoredFields);
  JsonReader root = doc.root();
  if (!root.isObject()) root.fail("expected a COCO object with images, annotations, categories");
  d.info = readInfo(root);

  std::set<std::int64_t> categoryIds;
  if (auto cats = root.optionalArray("categories")) {
    for (std::size_t i = 0; i < cats->size(); ++i) {
      JsonReader c = (*cats)[i];
      CocoCategory cat;
      cat.id = c.integer("id");
      cat.name = c.string("name", "category " + std::to_string(cat.id));
      ignored.note(c, "/categories/*", {"id", "name"}, {"supercategory", "keypoints", "skeleton"});
      if (!categoryIds.insert(cat.id).second) c.failAt("id", "duplicate category id");
      d.categories.push_back(cat);
    }
  }

  JsonReader images = root.array("images");
  std::set<std::int64_t> imageIds;
  for (std::size_t i = 0; i < images.size(); ++i) {
    CocoImage img = readImage(images[i], ignored);
    if (!imageIds.insert(img.id).second)
      images[i].failAt("id", "duplicate image id " + std::to_string(img.id));
    d.images.push_back(std::move(img));
  }
  d.reindex();  // readAnnotation looks images up

  JsonReader anns = root.array("annotations");
  std::set<std::int64_t> annIds;
  for (std::size_t i = 0; i < anns.size(); ++i) {
    CocoAnnotation ann = readAnnotation(anns[i], i, d, categoryIds, ignored);
    if (!annIds.insert(ann.id).second)
      anns[i].failAt("id", "duplicate annotation id " + std::to_string(ann.id));
    d.annotations.push_back(std::move(ann));
  }
  ignored.note(root, "", {"info", "categories", "images", "annotations"}, {"licenses", "type"});
  d.reindex();
  return d;
}

std::string cocoJson(const CocoDataset& d, CocoGeometry geometry) {
  auto number = [&](double v) -> nlohmann::json {
    if (geometry == CocoGeometry::Reals) return v;
    if (v != std::floor(v) || std::abs(v) > 9e15)
      throw std::logic_error("cocoJson: " + formatNumber(v) + " is not an integer box or area");
    return static_cast<std::int64_t>(v);
  };
  nlohmann::json info = nlohmann::json::object();
  if (!d.info.description.empty()) info["description"] = d.info.description;
  if (!d.info.version.empty()) info["version"] = d.info.version;
  if (!d.info.contributor.empty()) info["contributor"] = d.info.contributor;
  nlohmann::json categories = nlohmann::json::array();
  for (const CocoCategory& c : d.categories) categories.push_back({{"id", c.id}, {"name", c.name}});
  nlohmann::json images = nlohmann::json::array();
  for (const CocoImage& im : d.images)
    images.push_back({{"id", im.id},
                      {"file_name", im.fileName},
                      {"width", im.width},
                      {"height", im.height},
                      {"attributes", attributesJson(im.attributes)}});
  nlohmann::json annotations = nlohmann::json::array();
  for (const CocoAnnotation& a : d.annotations) {
    nlohmann::json attrs = attributesJson(a.attributes);
    attrs["exposure"] = exposureClassName(a.exposure);
    nlohmann::json j = {
        {"id", a.id},
        {"image_id", a.imageId},
        {"category_id", a.categoryId},
        {"bbox", {number(a.bbox.x), number(a.bbox.y), number(a.bbox.w), number(a.bbox.h)}},
        {"area", number(a.area)},
        {"iscrowd", a.crowd ? 1 : 0},
        {"attributes", attrs}};
    if (!a.rleCounts.empty())
      j["segmentation"] = {{"counts", a.rleCounts}, {"size", {a.rleSize[0], a.rleSize[1]}}};
    else if (!a.polygons.empty())
      j["segmentation"] = a.polygons;
    annotations.push_back(std::move(j));
  }
  nlohmann::json coco = {
      {"categories", categories}, {"images", images}, {"annotations", annotations}};
  if (!info.empty()) coco["info"] = info;
  return coco.dump(2) + "\n";
}

void writeCoco(const std::filesystem::path& path, const CocoDataset& d, CocoGeometry geometry) {
  writeFileAtomic(path, cocoJson(d, geometry));
}

std::vector<Detection> readDetections(const std::filesystem::path& file, const CocoDataset* truth) {
  return parseDetections(JsonDocument::load(file), truth);
}

// Results from other tools may carry more per detection (pycocotools' loadRes
// ignores it too); the four fields read here must be right.
std::vector<Detection> parseDetections(const JsonDocument& doc, const CocoDataset* truth) {
  JsonReader root = doc.root();
  if (!root.isArray())
    root.fail("expected a COCO results array [{image_id, category_id, bbox, score}, ...], got " +
              jsonTypeName(root.json()));
  std::set<std::int64_t> categoryIds;
  if (truth)
    for (const CocoCategory& c : truth->categories) categoryIds.insert(c.id);
  std::vector<Detection> out;
  out.reserve(root.size());
  for (std::size_t i = 0; i < root.size(); ++i) {
    JsonReader r = root[i];
    Detection det;
    det.imageId = r.integer("image_id");
    if (truth && !truth->findImage(det.imageId))
      r.failAt("image_id",
               "no image with id " + std::to_string(det.imageId) + " in " + truth->file.string());
    det.categoryId = r.integer("category_id", 1);
    if (!categoryIds.empty() && !categoryIds.count(det.categoryId))
      r.failAt("category_id", "no category with id " + std::to_string(det.categoryId) + " in " +
                                  truth->file.string());
    det.bbox = readBox(r, "bbox");
    det.score = r.number("score", 1.0);
    out.push_back(det);
  }
  return out;
}

std::string detectionsToJson(const std::vector<Detection>& detections) {
  std::ostringstream s;
  s << "[";
  for (std::size_t i = 0; i < detections.size(); ++i) {
    const Detection& d = detections[i];
    s << (i ? ",\n " : "\n ") << "{\"image_id\": " << d.imageId
      << ", \"category_id\": " << d.categoryId << ", \"bbox\": [" << formatNumber(d.bbox.x) << ", "
      << formatNumber(d.bbox.y) << ", " << formatNumber(d.bbox.w) << ", " << formatNumber(d.bbox.h)
      << "], \"score\": " << formatNumber(d.score) << "}";
  }
  s << (detections.empty() ? "]\n" : "\n]\n");
  return s.str();
}

}  // namespace projmark
