#include "eval/feature_extraction.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "core/atomic_file.h"
#include "core/json_reader.h"
#include "core/math.h"
#include "eval/detector.h"
#include "eval/matching.h"

namespace projmark {
namespace {

// Uneven illumination, the case predetection is for: the left third of the
// frame is dark (40), the rest a ramp up to a bright reflection (250); a dim
// square marker (+25) sits in the dark part. Global parameters follow the
// bright majority of the frame and lose the marker; local ones find it.
cv::Mat unevenFrame(const cv::Rect& marker) {
  cv::Mat img(300, 600, CV_8U);
  for (int x = 0; x < img.cols; ++x) {
    double v = x < 200 ? 40.0 : 40.0 + 210.0 * (x - 200) / 399.0;
    img.col(x).setTo(cv::Scalar(v));
  }
  img(marker) += cv::Scalar(25);
  cv::Mat noise(img.size(), CV_8U);
  cv::theRNG().state = 12345;
  cv::randn(noise, 0, 2);
  cv::Mat noisy;
  cv::add(img, noise, noisy);
  return noisy;
}

TEST(FeatureExtraction, LocalBeatsGlobalUnderUnevenIllumination) {
  cv::Rect marker(80, 120, 30, 30);
  cv::Mat grey = unevenFrame(marker);
  cv::Rect roi(65, 105, 60, 60);  // a 2:1 proposal around the marker
  cv::Mat mask = cv::Mat::zeros(grey.size(), CV_8U);
  mask(marker).setTo(255);
  GlobalFeatureMaps global = computeGlobalFeatureMaps(grey);
  std::array<double, 4> iou = extractFeatures(grey, global, roi, mask);
  EXPECT_GT(iou[0], 0.9) << "otsu local";
  EXPECT_LT(iou[1], 0.3) << "otsu global";
  EXPECT_GT(iou[2], 0.8) << "canny local";
  EXPECT_LT(iou[3], 0.3) << "canny global";
  if (testing::Test::HasFailure()) {
    cv::imwrite(std::string(PROJMARK_TEST_OUTPUT_DIR) + "/eval_feature_frame.png", grey);
    for (FeatureMethod m : kFeatureMethods)
      cv::imwrite(std::string(PROJMARK_TEST_OUTPUT_DIR) + "/eval_feature_" +
                      std::string(featureMethodName(m)) + ".png",
                  extractRegion(grey, global, roi, m));
  }
}

TEST(FeatureExtraction, EvenIlluminationBothWork) {
  cv::Mat grey(200, 200, CV_8U, cv::Scalar(40));
  cv::Rect marker(80, 80, 30, 30);
  grey(marker).setTo(200);
  cv::Mat mask = grey > 100;
  GlobalFeatureMaps global = computeGlobalFeatureMaps(grey);
  std::array<double, 4> iou = extractFeatures(grey, global, {65, 65, 60, 60}, mask);
  for (std::size_t k = 0; k < 4; ++k)
    EXPECT_GT(iou[k], 0.85) << featureMethodName(kFeatureMethods[k]);
  EXPECT_DOUBLE_EQ(iou[0], 1.0);  // a clean step: Otsu recovers the exact square
}

TEST(FeatureExtraction, MaskFromPolygonOrBox) {
  CocoAnnotation a;
  a.bbox = {10, 20, 5, 4};
  cv::Mat m = markerMask(a, {40, 40});
  EXPECT_EQ(cv::countNonZero(m), 20);
  EXPECT_EQ(m.at<uchar>(20, 10), 255);
  EXPECT_EQ(m.at<uchar>(19, 10), 0);
  a.polygons = {{10, 10, 20, 10, 20, 20, 10, 20}};  // a 10x10 square of pixel corners
  m = markerMask(a, {40, 40});
  EXPECT_NEAR(cv::countNonZero(m), 100, 21);
  EXPECT_EQ(m.at<uchar>(15, 15), 255);
  EXPECT_EQ(m.at<uchar>(25, 25), 0);
}

TEST(FeatureExtraction, TableAveragesPerExposureClass) {
  FeatureTable t;
  cv::Mat grey(100, 100, CV_8U, cv::Scalar(40));
  grey(cv::Rect(40, 40, 20, 20)).setTo(220);
  CocoImage image;
  CocoAnnotation a;
  a.bbox = {40, 40, 20, 20};
  a.exposure = ExposureClass::Overexposed;
  ImageEvaluation ev;
  ev.image = &image;
  ev.annotations = {&a};
  ev.truth = {{a.bbox, a.exposure}};
  ev.proposals = {{0, 1, {30, 30, 40, 40}, 1}, {0, 1, {0, 0, 10, 10}, 1}};
  ev.match.proposals = {{ProposalOutcome::TruePositive, 0}, {ProposalOutcome::Background, -1}};
  ev.match.markerMatchedBy = {0};
  addFeatureExtraction(t, grey, ev);
  EXPECT_EQ(t.overall.regions, 1);
  EXPECT_EQ(t.byExposure.at(ExposureClass::Overexposed).regions, 1);
  EXPECT_EQ(t.byExposure.at(ExposureClass::Normal).regions, 0);
  EXPECT_DOUBLE_EQ(t.overall.meanIou(FeatureMethod::OtsuLocal), 1.0);
  std::string csv = featureTableToCsv(t);
  EXPECT_NE(csv.find("overexposed,1,1,"), std::string::npos) << csv;
  EXPECT_NE(csv.find("normal,0,,,,"), std::string::npos) << csv;
}

// COCO RLE (uncompressed) of a CV_8U mask: column-major runs of 0 and 1,
// starting with 0, written the way pycocotools' uncompressed form is.
std::string rleCountsJson(const cv::Mat& mask) {
  std::vector<long> runs;
  bool value = false;
  long run = 0;
  for (int x = 0; x < mask.cols; ++x)
    for (int y = 0; y < mask.rows; ++y) {
      bool v = mask.at<std::uint8_t>(y, x) != 0;
      if (v != value) {
        runs.push_back(run);
        run = 0;
        value = v;
      }
      ++run;
    }
  runs.push_back(run);
  std::string s = "[";
  for (std::size_t i = 0; i < runs.size(); ++i) {
    if (i) s += ',';
    s += std::to_string(runs[i]);
  }
  return s + "]";
}

// A hand-made COCO set on disk: one frame with a bright filled circle (r = 20)
// on a dark part, its box, and (optionally) its true mask as RLE. A 2:1
// proposal around it is a true positive; feature extraction must score the
// extracted region against the mask, not the box: Otsu recovers the circle
// (IoU ~ 1 against the mask) while the box fallback caps it at the circle's
// fill of its box, pi/4.
TEST(FeatureExtraction, CocoCircleIsScoredAgainstItsRleMaskWithTheBoxAsFallback) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(PROJMARK_TEST_OUTPUT_DIR) / "eval_feature_circle_coco";
  fs::create_directories(dir);
  cv::Mat grey(160, 200, CV_8U, cv::Scalar(30));
  cv::Mat mask = cv::Mat::zeros(grey.size(), CV_8U);
  cv::circle(mask, {100, 80}, 20, cv::Scalar(255), cv::FILLED, cv::LINE_8);
  grey.setTo(cv::Scalar(210), mask);
  cv::Rect box = cv::boundingRect(mask);
  std::vector<std::uint8_t> png;
  cv::imencode(".png", grey, png);
  writeFileAtomic(dir / "frame.png", std::string(png.begin(), png.end()));

  auto cocoJson = [&](bool withMask) {
    std::string seg = withMask ? R"(, "segmentation": {"counts": )" + rleCountsJson(mask) +
                                     R"(, "size": [160, 200]})"
                               : std::string();
    return R"({"images": [{"id": 1, "file_name": "frame.png", "width": 200, "height": 160}],
               "annotations": [{"id": 1, "image_id": 1, "category_id": 1, "bbox": [)" +
           std::to_string(box.x) + "," + std::to_string(box.y) + "," + std::to_string(box.width) +
           "," + std::to_string(box.height) + "]" + seg +
           R"(}], "categories": [{"id": 1, "name": "circle"}]})";
  };
  writeFileAtomic(dir / "with_mask.json", cocoJson(true));
  writeFileAtomic(dir / "box_only.json", cocoJson(false));

  std::vector<Detection> proposals = {{1, 1, {60, 40, 80, 80}, 1.0}};
  auto table = [&](const fs::path& file) {
    CocoDataset d = readCoco(file);
    std::vector<ImageEvaluation> evals = matchDataset(d, proposals, ContainmentRule{});
    EXPECT_EQ(evals.size(), 1u);
    FeatureTable t;
    for (const ImageEvaluation& ev : evals)
      addFeatureExtraction(t, loadGrey8(d.imagePath(*ev.image)), ev);
    return std::pair(t, d);
  };

  auto [withMask, maskSet] = table(dir / "with_mask.json");
  // The mask read back from the file is the drawn circle, pixel for pixel.
  cv::Mat diff;
  cv::bitwise_xor(markerMask(maskSet.annotations.at(0), grey.size()), mask, diff);
  EXPECT_EQ(cv::countNonZero(diff), 0);
  ASSERT_EQ(withMask.overall.regions, 1);
  EXPECT_GT(withMask.overall.meanIou(FeatureMethod::OtsuLocal), 0.98);
  EXPECT_GT(withMask.overall.meanIou(FeatureMethod::OtsuGlobal), 0.98);
  EXPECT_GT(withMask.overall.meanIou(FeatureMethod::CannyLocal), 0.9);

  auto [boxOnly, boxSet] = table(dir / "box_only.json");
  ASSERT_EQ(boxOnly.overall.regions, 1);
  const double circleFill = cv::countNonZero(mask) / double(box.area());  // ~ pi/4
  EXPECT_NEAR(circleFill, kPi / 4, 0.05);  // 41x41 pixel box of a r = 20 disc
  EXPECT_NEAR(boxOnly.overall.meanIou(FeatureMethod::OtsuLocal), circleFill, 0.02);
  EXPECT_NEAR(boxOnly.overall.meanIou(FeatureMethod::OtsuGlobal), circleFill, 0.02);
}

std::string rleSetJson(const std::string& segmentation) {
  return R"({"images": [{"id": 1, "file_name": "a.png", "width": 9, "height": 8}],
             "annotations": [{"id": 1, "image_id": 1, "bbox": [3, 6, 6, 2],
                              "segmentation": )" +
         segmentation + "}]}";
}

TEST(FeatureExtraction, CompressedAndUncompressedRleGiveTheSameColumnMajorMask) {
  for (const char* seg : {R"({"counts": "n02W1O", "size": [8, 9]})",
                          R"({"counts": [30, 2, 39, 1], "size": [8, 9]})"}) {
    CocoDataset d = parseCoco(JsonDocument::parse(rleSetJson(seg), "rle.json"), ".");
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

}  // namespace
}  // namespace projmark
