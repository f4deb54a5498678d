#include "eval/coco.h"

#include <charconv>
#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>

#include "core/error.h"
#include "core/json_reader.h"

namespace projmark {

namespace {

// Standard COCO fields that projmark accepts and does not use.
void markStandardUnused(const JsonReader& r, std::initializer_list<const char*> keys) {
  for (const char* k : keys) r.markUsed(k);
}

AttributeValue readAttributeValue(const JsonReader& v) {
  const nlohmann::json& j = v.json();
  if (j.is_number()) {
    double d = j.get<double>();
    if (!std::isfinite(d)) v.fail("expected a finite number");
    return {formatNumber(d), d};
  }
  if (j.is_string()) return {j.get<std::string>(), std::nullopt};
  if (j.is_boolean()) return {j.get<bool>() ? "true" : "false", std::nullopt};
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
void readRle(const JsonReader& seg, const CocoImage* image, CocoAnnotation& ann) {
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
  seg.finish();
  ann.rleCounts = std::move(counts);
  ann.rleSize = {h, w};
}

std::vector<std::vector<double>> readPolygons(const JsonReader& a) {
  std::vector<std::vector<double>> polys;
  std::optional<JsonReader> seg = a.optionalMember("segmentation");
  if (!seg || !seg->isArray()) return polys;  // RLE objects: readRle
  for (std::size_t i = 0; i < seg->size(); ++i) {
    JsonReader p = (*seg)[i];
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

}  // namespace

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

std::string_view markerExposureName(MarkerExposure c) {
  switch (c) {
    case MarkerExposure::Underexposed:
      return "underexposed";
    case MarkerExposure::Normal:
      return "normal";
    case MarkerExposure::Overexposed:
      return "overexposed";
    case MarkerExposure::Excluded:
      return "excluded";
  }
  return "normal";
}

std::optional<MarkerExposure> parseMarkerExposure(std::string_view name) {
  for (MarkerExposure c : {MarkerExposure::Underexposed, MarkerExposure::Normal,
                           MarkerExposure::Overexposed, MarkerExposure::Excluded})
    if (markerExposureName(c) == name) return c;
  return std::nullopt;
}

bool operator<(const AttributeValue& a, const AttributeValue& b) {
  if (a.number && b.number) {
    if (*a.number != *b.number) return *a.number < *b.number;
    return a.text < b.text;
  }
  if (a.number.has_value() != b.number.has_value()) return a.number.has_value();
  return a.text < b.text;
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
  JsonReader root = doc.root();
  if (!root.isObject()) root.fail("expected a COCO object with images, annotations, categories");
  markStandardUnused(root, {"info", "licenses", "type"});

  std::set<std::int64_t> categoryIds;
  if (auto cats = root.optionalArray("categories")) {
    for (std::size_t i = 0; i < cats->size(); ++i) {
      JsonReader c = (*cats)[i];
      CocoCategory cat;
      cat.id = c.integer("id");
      cat.name = c.string("name", "category " + std::to_string(cat.id));
      markStandardUnused(c, {"supercategory", "keypoints", "skeleton"});
      c.finish();
      if (!categoryIds.insert(cat.id).second) c.failAt("id", "duplicate category id");
      d.categories.push_back(cat);
    }
  }

  JsonReader images = root.array("images");
  std::set<std::int64_t> imageIds;
  for (std::size_t i = 0; i < images.size(); ++i) {
    JsonReader im = images[i];
    CocoImage img;
    img.id = im.integer("id");
    img.fileName = im.string("file_name");
    img.width = static_cast<int>(im.integer("width", 0, {.min = 0, .max = 1 << 20}));
    img.height = static_cast<int>(im.integer("height", 0, {.min = 0, .max = 1 << 20}));
    if (auto attrs = im.optionalObject("attributes")) {
      for (const auto& [key, value] : attrs->json().items()) {
        img.attributes[key] = readAttributeValue(attrs->member(key));
      }
      attrs->finish();
    }
    markStandardUnused(im, {"license", "coco_url", "flickr_url", "date_captured"});
    im.finish();
    if (!imageIds.insert(img.id).second)
      im.failAt("id", "duplicate image id " + std::to_string(img.id));
    d.images.push_back(std::move(img));
  }

  JsonReader anns = root.array("annotations");
  std::set<std::int64_t> annIds;
  for (std::size_t i = 0; i < anns.size(); ++i) {
    JsonReader a = anns[i];
    CocoAnnotation ann;
    ann.id = a.integer("id", static_cast<std::int64_t>(i + 1));
    ann.imageId = a.integer("image_id");
    if (!imageIds.count(ann.imageId))
      a.failAt("image_id", "no image with id " + std::to_string(ann.imageId) + " in /images");
    ann.categoryId = a.integer("category_id", 1);
    if (!categoryIds.empty() && !categoryIds.count(ann.categoryId))
      a.failAt("category_id",
               "no category with id " + std::to_string(ann.categoryId) + " in /categories");
    ann.bbox = readBox(a, "bbox");
    a.number("area", 0.0,
             {.min = 0, .max = std::nullopt});  // informational; the box is authoritative
    bool crowd = a.integer("iscrowd", 0, {.min = 0, .max = 1}) == 1;
    if (crowd) ann.exposure = MarkerExposure::Excluded;
    if (auto attrs = a.optionalObject("attributes")) {
      if (attrs->has("exposure")) {
        std::string e =
            attrs->choice("exposure", {"underexposed", "normal", "overexposed", "excluded"});
        ann.exposure = crowd ? MarkerExposure::Excluded : *parseMarkerExposure(e);
      }
      // Other per-marker attributes are free-form metadata.
      for (const auto& item : attrs->json().items()) attrs->markUsed(item.key());
      attrs->finish();
    }
    ann.polygons = readPolygons(a);
    if (auto seg = a.optionalMember("segmentation"); seg && seg->isObject()) {
      const CocoImage* image = nullptr;
      for (const CocoImage& im : d.images)
        if (im.id == ann.imageId) image = &im;
      readRle(*seg, image, ann);
    } else if (seg && !seg->isArray())
      seg->fail("expected polygons [[x0, y0, ...], ...] or an RLE {counts, size}");
    markStandardUnused(a, {"keypoints", "num_keypoints", "score"});
    a.finish();
    if (!annIds.insert(ann.id).second)
      a.failAt("id", "duplicate annotation id " + std::to_string(ann.id));
    d.annotations.push_back(std::move(ann));
  }
  root.finish();
  d.reindex();
  return d;
}

std::vector<Detection> readDetections(const std::filesystem::path& file, const CocoDataset* truth) {
  return parseDetections(JsonDocument::load(file), truth);
}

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
    markStandardUnused(r, {"id", "area", "iscrowd", "segmentation"});
    r.finish();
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
