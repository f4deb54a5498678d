#include "core/coco.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/json_reader.h"

namespace projmark {
namespace {

const char* kGood = R"({
  "info": {"description": "hand-made"}, "licenses": [],
  "categories": [{"id": 1, "name": "square", "supercategory": "marker"}],
  "images": [{"id": 7, "file_name": "test/a.png", "width": 64, "height": 48,
              "attributes": {"tilt_deg": 10, "sensor": "zeiss", "exposure_ms": 12.5}}],
  "annotations": [
    {"id": 1, "image_id": 7, "category_id": 1, "bbox": [1, 2, 3, 4], "area": 12, "iscrowd": 0,
     "attributes": {"exposure": "underexposed", "marker_id": 3}},
    {"id": 2, "image_id": 7, "category_id": 1, "bbox": [10, 10, 5, 5], "iscrowd": 0,
     "segmentation": [[10, 10, 15, 10, 15, 15, 10, 15]]},
    {"id": 3, "image_id": 7, "category_id": 1, "bbox": [20, 20, 5, 5], "iscrowd": 1}]
})";

std::string errorOf(const std::string& text, bool detections = false) {
  try {
    JsonDocument doc = JsonDocument::parse(text, "gt.json");
    if (detections) {
      CocoDataset truth = parseCoco(JsonDocument::parse(kGood, "truth.json"), ".");
      parseDetections(doc, &truth);
    } else {
      parseCoco(doc, ".");
    }
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Coco, ReadsTheContract) {
  CocoDataset d = parseCoco(JsonDocument::parse(kGood, "gt.json"), "/data");
  ASSERT_EQ(d.images.size(), 1u);
  EXPECT_EQ(d.images[0].attributes.at("tilt_deg").text(), "10");
  EXPECT_EQ(*d.images[0].attributes.at("tilt_deg").number(), 10.0);
  EXPECT_EQ(d.images[0].attributes.at("exposure_ms").text(), "12.5");
  EXPECT_EQ(d.images[0].attributes.at("sensor").text(), "zeiss");
  EXPECT_FALSE(d.images[0].attributes.at("sensor").number());
  EXPECT_EQ(d.imagePath(d.images[0]), std::filesystem::path("/data/test/a.png"));
  auto anns = d.annotationsOf(7);
  ASSERT_EQ(anns.size(), 3u);
  EXPECT_EQ(anns[0]->exposure, ExposureClass::Underexposed);
  EXPECT_EQ(anns[0]->bbox, (Box{1, 2, 3, 4}));
  EXPECT_EQ(anns[1]->exposure, ExposureClass::Normal);  // missing -> normal
  ASSERT_EQ(anns[1]->polygons.size(), 1u);
  EXPECT_EQ(anns[1]->polygons[0].size(), 8u);
  EXPECT_EQ(anns[2]->exposure, ExposureClass::Excluded);  // iscrowd
  EXPECT_TRUE(anns[2]->crowd);
  EXPECT_EQ(anns[0]->attributes.at("marker_id").text(), "3");
  EXPECT_EQ(anns[0]->area, 12);
  EXPECT_EQ(anns[1]->area, 25);  // missing: the box's
  EXPECT_EQ(d.info.description, "hand-made");
  EXPECT_TRUE(d.ignoredFields.empty());  // info, licenses, supercategory are standard
}

TEST(Coco, ErrorsNameTheFileAndTheJsonPath) {
  std::string good = kGood;
  auto with = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  std::string e = errorOf(with("\"bbox\": [1, 2, 3, 4]", "\"bbox\": [1, 2, 3]"));
  EXPECT_NE(e.find("gt.json"), std::string::npos) << e;
  EXPECT_NE(e.find("/annotations/0/bbox"), std::string::npos) << e;

  e = errorOf(with("\"bbox\": [1, 2, 3, 4]", "\"bbxo\": [1, 2, 3, 4]"));
  EXPECT_NE(e.find("/annotations/0/bbox"), std::string::npos) << e;  // bbox now missing

  e = errorOf(with("\"area\": 12,", "\"area\": \"12\","));
  EXPECT_NE(e.find("gt.json: /annotations/0/area"), std::string::npos) << e;

  e = errorOf(with("\"file_name\": \"test/a.png\", ", ""));
  EXPECT_NE(e.find("gt.json: /images/0/file_name"), std::string::npos) << e;

  e = errorOf(with("\"underexposed\"", "3"));
  EXPECT_NE(e.find("/annotations/0/attributes/exposure"), std::string::npos) << e;

  e = errorOf(with("\"iscrowd\": 1", "\"iscrowd\": true"));
  EXPECT_NE(e.find("/annotations/2/iscrowd"), std::string::npos) << e;

  e = errorOf(with("\"underexposed\"", "\"bright\""));
  EXPECT_NE(e.find("gt.json: /annotations/0/attributes/exposure: unknown exposure class "
                   "\"bright\"; expected one of underexposed, normal, overexposed, excluded"),
            std::string::npos)
      << e;

  e = errorOf(with("\"image_id\": 7, \"category_id\": 1, \"bbox\": [10",
                   "\"image_id\": 8, \"category_id\": 1, \"bbox\": [10"));
  EXPECT_NE(e.find("/annotations/1/image_id"), std::string::npos) << e;

  e = errorOf(with("\"bbox\": [20, 20, 5, 5]", "\"bbox\": [20, 20, -5, 5]"));
  EXPECT_NE(e.find("/annotations/2/bbox"), std::string::npos) << e;

  e = errorOf(with("\"tilt_deg\": 10", "\"tilt_deg\": [10]"));
  EXPECT_NE(e.find("/images/0/attributes/tilt_deg"), std::string::npos) << e;

  e = errorOf(with("\"images\"", "\"imgs\""));
  EXPECT_NE(e.find("gt.json"), std::string::npos) << e;

  e = errorOf("{\"images\": [}");
  EXPECT_NE(e.find("gt.json"), std::string::npos) << e;
  EXPECT_NE(e.find("line 1"), std::string::npos) << e;
}

TEST(Coco, DetectionErrorsNameTheFileAndTheJsonPath) {
  std::string e = errorOf(R"([{"image_id": 7, "bbox": [1, 2, 3, 4], "score": "high"}])", true);
  EXPECT_NE(e.find("gt.json: /0/score"), std::string::npos) << e;
  e = errorOf(R"([{"image_id": 7, "bbox": [1, 2, 3, 4]}, {"image_id": 9, "bbox": [1, 2, 3, 4]}])",
              true);
  EXPECT_NE(e.find("gt.json: /1/image_id"), std::string::npos) << e;
  e = errorOf(R"({"image_id": 7})", true);
  EXPECT_NE(e.find("expected a COCO results array"), std::string::npos) << e;
}

TEST(Coco, DetectionsRoundTrip) {
  std::vector<Detection> d = {{7, 1, {1.5, 2, 30, 40}, 12}, {7, 1, {0, 0, 24, 24}, 3.25}};
  std::vector<Detection> back = parseDetections(JsonDocument::parse(detectionsToJson(d), "r.json"));
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].bbox, d[0].bbox);
  EXPECT_EQ(back[1].score, 3.25);
  EXPECT_EQ(detectionsToJson({}), "[]\n");
}

TEST(Coco, AttributeValuesSortNumbersNumerically) {
  AttributeValue a(std::int64_t{5}), b(10.0), s(std::string("door"));
  EXPECT_TRUE(a < b);
  EXPECT_FALSE(b < a);
  EXPECT_TRUE(b < s);
}

}  // namespace
}  // namespace projmark

namespace projmark {
namespace {

// Hand-encoded with pycocotools' rleToString rule: counts [30, 2, 39, 1] ->
// '30' = 0b11110 has the sign bit set, so it takes a continuation char
// ("n0"); '2'; 39 = 7 + 32 * 1 ("W1"); the fourth is delta-coded against the
// second, 1 - 2 = -1 ("O").
TEST(CocoRle, DecodesCompressedStrings) {
  EXPECT_EQ(decodeCocoRleString("n02W1O"), (std::vector<std::uint32_t>{30, 2, 39, 1}));
  EXPECT_EQ(decodeCocoRleString("23111"), (std::vector<std::uint32_t>{2, 3, 1, 4, 2}));
  EXPECT_TRUE(decodeCocoRleString("").empty());
  EXPECT_THROW(decodeCocoRleString("n"), std::invalid_argument);    // continuation, then nothing
  EXPECT_THROW(decodeCocoRleString("2 3"), std::invalid_argument);  // ' ' < '0'
}

std::string rleSet(const std::string& segmentation) {
  return R"({"images": [{"id": 1, "file_name": "a.png", "width": 9, "height": 8}],
             "annotations": [{"id": 1, "image_id": 1, "bbox": [3, 6, 6, 2],
                              "segmentation": )" +
         segmentation + "}]}";
}

TEST(CocoRle, CompressedAndUncompressedReadAlike) {
  for (const char* seg : {R"({"counts": "n02W1O", "size": [8, 9]})",
                          R"({"counts": [30, 2, 39, 1], "size": [8, 9]})"}) {
    CocoDataset d = parseCoco(JsonDocument::parse(rleSet(seg), "rle.json"), ".");
    const CocoAnnotation& a = d.annotations.at(0);
    EXPECT_EQ(a.rleCounts, (std::vector<std::uint32_t>{30, 2, 39, 1})) << seg;
    EXPECT_EQ(a.rleSize, (std::array<int, 2>{8, 9}));
  }
}

TEST(CocoRle, BadRleNamesTheField) {
  auto err = [](const std::string& seg) {
    try {
      parseCoco(JsonDocument::parse(rleSet(seg), "rle.json"), ".");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(err(R"({"counts": [30, 2, 39], "size": [8, 9]})")
                .find("rle.json: /annotations/0/segmentation/counts: expected run lengths summing "
                      "to height * width = 72, got 71"),
            std::string::npos);
  EXPECT_NE(err(R"({"counts": [30, 2, 39, 1], "size": [9, 8]})")
                .find("/annotations/0/segmentation/size: expected the image's [height, width] = "
                      "[8, 9]"),
            std::string::npos);
  EXPECT_NE(err(R"({"counts": "n", "size": [8, 9]})")
                .find("/annotations/0/segmentation/counts: expected a compressed COCO RLE string"),
            std::string::npos);
  EXPECT_NE(err(R"({"counts": [72], "size": "8x9"})").find("/annotations/0/segmentation/size"),
            std::string::npos);
  EXPECT_NE(err(R"("x")").find("/annotations/0/segmentation"), std::string::npos);
}

}  // namespace
}  // namespace projmark

namespace projmark {
namespace {

// Shaped like the files other tools write: per-image metadata beside the
// standard fields, per-annotation extras, a crowd region, a compressed RLE
// and COCO's own top-level info and licenses.
const char* kForeign = R"({
  "info": {"year": 2024, "version": 1.0, "description": "from another tool"},
  "licenses": [{"id": 1, "name": "CC-BY"}],
  "categories": [{"id": 3, "name": "marker", "supercategory": "target", "color": "red"}],
  "images": [
    {"id": 11, "file_name": "a.png", "width": 9, "height": 8, "license": 1,
     "lamp_highlight_in_view": true, "capture": {"iso": 100},
     "attributes": {"tilt_deg": 20}},
    {"id": 12, "file_name": "b.png", "width": 9, "height": 8, "lamp_highlight_in_view": false}],
  "annotations": [
    {"id": 1, "image_id": 11, "category_id": 3, "bbox": [3.5, 6, 6, 2], "area": 3,
     "bbox_unclipped": [3.5, 6, 8, 2], "iscrowd": 0,
     "segmentation": {"counts": "n02W1O", "size": [8, 9], "origin": "rle tool"},
     "attributes": {"occluded": false, "track": {"id": 4}}},
    {"id": 2, "image_id": 12, "category_id": 3, "bbox": [0, 0, 4, 4], "area": 16, "iscrowd": 1,
     "bbox_unclipped": [-1, 0, 5, 4]}],
  "videos": []
})";

TEST(Coco, ForeignFileWithExtraFieldsReads) {
  CocoDataset d = parseCoco(JsonDocument::parse(kForeign, "foreign.json"), ".");
  ASSERT_EQ(d.images.size(), 2u);
  ASSERT_EQ(d.annotations.size(), 2u);
  EXPECT_EQ(d.images[0].attributes.at("tilt_deg").text(), "20");
  EXPECT_EQ(d.annotations[0].bbox, (Box{3.5, 6, 6, 2}));
  EXPECT_EQ(d.annotations[0].rleCounts, (std::vector<std::uint32_t>{30, 2, 39, 1}));
  EXPECT_EQ(d.annotations[0].exposure, ExposureClass::Normal);
  EXPECT_EQ(d.annotations[0].attributes.at("occluded").text(), "false");
  EXPECT_EQ(d.annotations[1].exposure, ExposureClass::Excluded);  // iscrowd 1
  EXPECT_EQ(d.info.description, "from another tool");
  EXPECT_EQ(d.info.version, "");  // not a string: informational, skipped
  // Top-level per-image scalars are attributes; the standard "license" is not.
  EXPECT_EQ(d.images[0].topLevelAttributes.at("lamp_highlight_in_view").text(), "true");
  EXPECT_EQ(d.images[1].topLevelAttributes.at("lamp_highlight_in_view").text(), "false");
  EXPECT_EQ(d.images[0].topLevelAttributes.count("license"), 0u);
  EXPECT_EQ(d.images[0].attribute("lamp_highlight_in_view")->text(), "true");
  EXPECT_EQ(d.images[0].attribute("tilt_deg")->text(), "20");
  EXPECT_EQ(d.images[1].attribute("tilt_deg"), nullptr);
  EXPECT_EQ(d.ignoredFields,
            (std::vector<std::string>{
                "/categories/*/color", "/images/*/capture", "/annotations/*/attributes/track",
                "/annotations/*/segmentation/origin", "/annotations/*/bbox_unclipped", "/videos"}));
}

// Per-image metadata as other tools write it: numbers, strings and booleans
// beside the standard fields are attributes with their JSON types; an
// `attributes` entry of the same name wins (the top-level one is then
// ignored, and listed); objects, arrays and null are ignored.
TEST(Coco, TopLevelImageScalarsAreAttributes) {
  const char* text = R"({
    "images": [
      {"id": 1, "file_name": "a.png", "width": 4, "height": 4, "exposure_ms": 250,
       "gain_db": 1.5, "sensor": "cam2", "lamp_highlight_in_view": true,
       "tilt_deg": 5, "attributes": {"tilt_deg": 10}, "roi": [0, 0, 2, 2], "note": null,
       "date_captured": "2024-01-01", "coco_url": "http://x/a.png"},
      {"id": 2, "file_name": "b.png", "width": 4, "height": 4, "exposure_ms": 100.0}],
    "annotations": []})";
  CocoDataset d = parseCoco(JsonDocument::parse(text, "meta.json"), ".");
  const CocoImage& a = d.images.at(0);
  EXPECT_EQ(a.topLevelAttributes.at("exposure_ms").value(),
            AttributeValue::Value(std::int64_t{250}));
  EXPECT_EQ(a.topLevelAttributes.at("gain_db").value(), AttributeValue::Value(1.5));
  EXPECT_EQ(a.topLevelAttributes.at("sensor").value(), AttributeValue::Value(std::string("cam2")));
  EXPECT_EQ(a.topLevelAttributes.at("lamp_highlight_in_view").value(), AttributeValue::Value(true));
  EXPECT_EQ(a.topLevelAttributes.size(), 4u);  // not tilt_deg, roi, note, date_captured, coco_url
  EXPECT_EQ(a.attribute("tilt_deg")->text(), "10");
  EXPECT_EQ(d.images.at(1).attribute("exposure_ms")->value(), AttributeValue::Value(100.0));
  EXPECT_EQ(d.ignoredFields,
            (std::vector<std::string>{"/images/*/note", "/images/*/roi", "/images/*/tilt_deg"}));
  // The writer keeps projmark's layout: only `attributes`.
  const std::string out = cocoJson(d, CocoGeometry::Integers);
  EXPECT_EQ(out.find("exposure_ms"), std::string::npos) << out;
  EXPECT_NE(out.find("\"tilt_deg\": 10"), std::string::npos) << out;
}

// Segmentations as other tools write them, read into the typed record: a
// polygon list (two parts), an uncompressed RLE and a compressed one of the
// same mask, and a crowd region with a compressed RLE. The mask is 3 x 4
// (h x w) with pixels 5, 6 and 8..11 set in column-major order ((row, col) =
// (2, 1), (0, 2), (2, 2) and column 3): runs [5, 2, 1, 4], 12 pixels, which
// pycocotools' rleToString encodes as "5212" (each run < 16, no sign bit; the
// fourth is written as 4 - 2 = 2 against the second).
TEST(Coco, ForeignSegmentationsAndCrowdsRead) {
  const char* text = R"({
    "images": [{"id": 1, "file_name": "a.png", "width": 4, "height": 3}],
    "annotations": [
      {"id": 1, "image_id": 1, "bbox": [1, 0, 2, 3],
       "segmentation": [[1, 1, 2, 1, 2, 3, 1, 3], [2, 0, 3, 0, 3, 1]]},
      {"id": 2, "image_id": 1, "bbox": [1, 0, 3, 3], "iscrowd": 0,
       "segmentation": {"counts": [5, 2, 1, 4], "size": [3, 4]}},
      {"id": 3, "image_id": 1, "bbox": [1, 0, 3, 3],
       "segmentation": {"counts": "5212", "size": [3, 4]}},
      {"id": 4, "image_id": 1, "bbox": [0, 0, 4, 3], "iscrowd": 1, "area": 12,
       "segmentation": {"counts": "0<", "size": [3, 4]}}]})";
  CocoDataset d = parseCoco(JsonDocument::parse(text, "seg.json"), ".");
  ASSERT_EQ(d.annotations.size(), 4u);
  EXPECT_EQ(d.annotations[0].polygons,
            (std::vector<std::vector<double>>{{1, 1, 2, 1, 2, 3, 1, 3}, {2, 0, 3, 0, 3, 1}}));
  EXPECT_EQ(d.annotations[1].rleCounts, (std::vector<std::uint32_t>{5, 2, 1, 4}));
  EXPECT_EQ(d.annotations[2].rleCounts, d.annotations[1].rleCounts);
  EXPECT_EQ(d.annotations[2].rleSize, (std::array<int, 2>{3, 4}));
  EXPECT_FALSE(d.annotations[2].crowd);
  // "0<": a 0-run of 0, then '<' = 12 (a crowd covering all 12 pixels).
  EXPECT_EQ(d.annotations[3].rleCounts, (std::vector<std::uint32_t>{0, 12}));
  EXPECT_TRUE(d.annotations[3].crowd);
  EXPECT_EQ(d.annotations[3].exposure, ExposureClass::Excluded);
  EXPECT_TRUE(d.ignoredFields.empty());
}

TEST(Coco, ForeignFileStillNeedsRequiredFieldsOfTheRightType) {
  const std::string foreign = kForeign;
  auto without = [&](const std::string& from, const std::string& to) {
    std::string s = foreign;
    s.replace(s.find(from), from.size(), to);
    try {
      parseCoco(JsonDocument::parse(s, "foreign.json"), ".");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  std::string e = without("\"bbox\": [0, 0, 4, 4], ", "");
  EXPECT_NE(e.find("foreign.json: /annotations/1/bbox"), std::string::npos) << e;
  e = without("\"id\": 12, ", "\"id\": \"12\", ");
  EXPECT_NE(e.find("foreign.json: /images/1/id"), std::string::npos) << e;
  e = without("\"image_id\": 12", "\"image_id\": 13");
  EXPECT_NE(e.find("foreign.json: /annotations/1/image_id: no image with id 13"), std::string::npos)
      << e;
  e = without("\"attributes\": {\"tilt_deg\": 20}", "\"attributes\": [20]");
  EXPECT_NE(e.find("foreign.json: /images/0/attributes"), std::string::npos) << e;
}

CocoDataset smallSet() {
  CocoDataset d;
  d.info = {"demo validation set", "0.1.0", "projmark generate"};
  d.categories = {{1, "square"}};
  CocoImage im;
  im.id = 1;
  im.fileName = "images/v000000.png";
  im.width = 64;
  im.height = 48;
  im.attributes["exposure_ms"] = AttributeValue(40.0);  // a real that looks like an integer
  im.attributes["pose"] = AttributeValue(std::int64_t{3});
  im.attributes["sensor"] = AttributeValue(std::string("zeiss"));
  d.images.push_back(im);
  CocoAnnotation a;
  a.id = 1;
  a.imageId = 1;
  a.bbox = {10, 12, 3, 2};
  a.area = 5;
  a.exposure = ExposureClass::Overexposed;
  a.attributes["marker_id"] = AttributeValue(std::int64_t{7});
  a.attributes["rotation_deg"] = AttributeValue(12.5);
  a.rleCounts = {500, 5, 2567};
  a.rleSize = {48, 64};
  d.annotations.push_back(a);
  CocoAnnotation b = a;
  b.id = 2;
  b.rleCounts.clear();
  b.rleSize = {0, 0};
  b.polygons = {{10, 12, 13, 12, 13, 14}};
  b.crowd = true;
  b.exposure = ExposureClass::Excluded;
  d.annotations.push_back(b);
  d.reindex();
  return d;
}

// The generator's layout, byte for byte: keys sorted, two-space indent,
// integers without a point, reals with one.
TEST(Coco, WriterSpellsTheGeneratorsLayout) {
  const std::string text = cocoJson(smallSet(), CocoGeometry::Integers);
  EXPECT_EQ(text.rfind("{\n  \"annotations\": [\n    {\n      \"area\": 5,\n", 0), 0u) << text;
  EXPECT_NE(text.find("\"exposure_ms\": 40.0,"), std::string::npos) << text;
  EXPECT_NE(text.find("\"pose\": 3,"), std::string::npos) << text;
  EXPECT_NE(text.find("\"bbox\": [\n        10,\n        12,"), std::string::npos) << text;
  EXPECT_NE(text.find("\"exposure\": \"overexposed\""), std::string::npos) << text;
  EXPECT_NE(text.find("\"iscrowd\": 1"), std::string::npos) << text;
  EXPECT_NE(text.find("\"contributor\": \"projmark generate\""), std::string::npos) << text;
  EXPECT_EQ(text.back(), '\n');
  const std::string reals = cocoJson(smallSet(), CocoGeometry::Reals);
  EXPECT_NE(reals.find("\"bbox\": [\n        10.0,\n        12.0,"), std::string::npos);
  EXPECT_NE(reals.find("\"area\": 5.0"), std::string::npos);
  CocoDataset half = smallSet();
  half.annotations[0].bbox.x = 10.5;
  EXPECT_THROW(cocoJson(half, CocoGeometry::Integers), std::logic_error);
  EXPECT_NE(cocoJson(half, CocoGeometry::Reals).find("10.5"), std::string::npos);
}

TEST(Coco, WriteThenReadThenWriteIsTheSame) {
  for (CocoGeometry g : {CocoGeometry::Integers, CocoGeometry::Reals}) {
    const std::string text = cocoJson(smallSet(), g);
    CocoDataset back = parseCoco(JsonDocument::parse(text, "rt.json"), ".");
    EXPECT_TRUE(back.ignoredFields.empty());
    EXPECT_EQ(cocoJson(back, g), text);
    ASSERT_EQ(back.annotations.size(), 2u);
    const CocoDataset orig = smallSet();
    for (std::size_t i = 0; i < 2; ++i) {
      const CocoAnnotation &x = back.annotations[i], &y = orig.annotations[i];
      EXPECT_EQ(x.bbox, y.bbox);
      EXPECT_EQ(x.area, y.area);
      EXPECT_EQ(x.exposure, y.exposure);
      EXPECT_EQ(x.crowd, y.crowd);
      EXPECT_EQ(x.rleCounts, y.rleCounts);
      EXPECT_EQ(x.polygons, y.polygons);
      EXPECT_EQ(x.attributes.at("rotation_deg").value(), y.attributes.at("rotation_deg").value());
    }
    EXPECT_EQ(back.images.at(0).attributes.at("exposure_ms").value(), AttributeValue::Value(40.0));
    EXPECT_EQ(back.info.contributor, "projmark generate");
  }
}

TEST(Coco, ForeignFileWrittenAgainKeepsWhatProjmarkReads) {
  CocoDataset d = parseCoco(JsonDocument::parse(kForeign, "foreign.json"), ".");
  const std::string text = cocoJson(d, CocoGeometry::Reals);
  EXPECT_EQ(text.find("bbox_unclipped"), std::string::npos);
  CocoDataset back = parseCoco(JsonDocument::parse(text, "again.json"), ".");
  EXPECT_EQ(cocoJson(back, CocoGeometry::Reals), text);
  EXPECT_EQ(back.annotations.at(1).exposure, ExposureClass::Excluded);
}

}  // namespace
}  // namespace projmark
