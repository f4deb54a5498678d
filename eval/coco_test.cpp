#include "eval/coco.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/json_reader.h"
#include "eval/feature_extraction.h"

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
  EXPECT_EQ(d.images[0].attributes.at("tilt_deg").text, "10");
  EXPECT_EQ(*d.images[0].attributes.at("tilt_deg").number, 10.0);
  EXPECT_EQ(d.images[0].attributes.at("exposure_ms").text, "12.5");
  EXPECT_EQ(d.images[0].attributes.at("sensor").text, "zeiss");
  EXPECT_FALSE(d.images[0].attributes.at("sensor").number);
  EXPECT_EQ(d.imagePath(d.images[0]), std::filesystem::path("/data/test/a.png"));
  auto anns = d.annotationsOf(7);
  ASSERT_EQ(anns.size(), 3u);
  EXPECT_EQ(anns[0]->exposure, MarkerExposure::Underexposed);
  EXPECT_EQ(anns[0]->bbox, (Box{1, 2, 3, 4}));
  EXPECT_EQ(anns[1]->exposure, MarkerExposure::Normal);  // missing -> normal
  ASSERT_EQ(anns[1]->polygons.size(), 1u);
  EXPECT_EQ(anns[1]->polygons[0].size(), 8u);
  EXPECT_EQ(anns[2]->exposure, MarkerExposure::Excluded);  // iscrowd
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

  e = errorOf(with("\"area\": 12,", "\"area\": 12, \"bogus\": 1,"));
  EXPECT_NE(e.find("/annotations/0/bogus"), std::string::npos) << e;

  e = errorOf(with("\"underexposed\"", "\"bright\""));
  EXPECT_NE(e.find("/annotations/0/attributes/exposure"), std::string::npos) << e;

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
  AttributeValue a{"5", 5.0}, b{"10", 10.0}, s{"door", {}};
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

TEST(CocoRle, CompressedAndUncompressedGiveTheSameColumnMajorMask) {
  for (const char* seg : {R"({"counts": "n02W1O", "size": [8, 9]})",
                          R"({"counts": [30, 2, 39, 1], "size": [8, 9]})"}) {
    CocoDataset d = parseCoco(JsonDocument::parse(rleSet(seg), "rle.json"), ".");
    const CocoAnnotation& a = d.annotations.at(0);
    EXPECT_EQ(a.rleCounts, (std::vector<std::uint32_t>{30, 2, 39, 1})) << seg;
    EXPECT_EQ(a.rleSize, (std::array<int, 2>{8, 9}));
    // Pixels 30, 31 (column 3, rows 6 and 7) and 71 (column 8, row 7).
    const cv::Mat m = markerMask(a, cv::Size(9, 8));
    EXPECT_EQ(cv::countNonZero(m), 3) << seg;
    EXPECT_EQ(m.at<std::uint8_t>(6, 3), 255);
    EXPECT_EQ(m.at<std::uint8_t>(7, 3), 255);
    EXPECT_EQ(m.at<std::uint8_t>(7, 8), 255);
    EXPECT_EQ(m.at<std::uint8_t>(5, 3), 0);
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
  EXPECT_NE(err(R"({"counts": [72], "size": [8, 9], "extra": 1})")
                .find("/annotations/0/segmentation/extra"),
            std::string::npos);
  EXPECT_NE(err(R"("x")").find("/annotations/0/segmentation"), std::string::npos);
}

}  // namespace
}  // namespace projmark
