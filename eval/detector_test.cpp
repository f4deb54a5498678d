#include "eval/detector.h"

#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "eval/matching.h"

namespace projmark {
namespace {

const std::filesystem::path kCascade =
    std::filesystem::path(PROJMARK_SOURCE_DIR) / "eval/testdata/center_surround_24.xml";

cv::Mat squaresImage() {
  cv::Mat img(240, 360, CV_8U, cv::Scalar(30));
  cv::rectangle(img, cv::Rect(60, 80, 40, 40), cv::Scalar(220), cv::FILLED);
  cv::rectangle(img, cv::Rect(230, 60, 30, 30), cv::Scalar(200), cv::FILLED);
  cv::Mat noise(img.size(), CV_8U);
  cv::randn(noise, 0, 3);
  return img + noise;
}

TEST(Detector, RealCascadeFindsTheSquaresAndOnlyThem) {
  CascadeDetector det(kCascade, {});
  EXPECT_EQ(det.windowSize(), cv::Size(24, 24));
  std::vector<Detection> d = det.detect(squaresImage(), 5, 1);
  ASSERT_FALSE(d.empty());
  for (const Detection& x : d) {
    EXPECT_EQ(x.imageId, 5);
    EXPECT_GE(x.score, 3);  // neighbour count, at least min_neighbors
  }
  std::vector<TruthMarker> truth = {{{60, 80, 40, 40}}, {{230, 60, 30, 30}}};
  MatchResult r = matchImage(truth, d, ContainmentRule{});
  EXPECT_EQ(r.tp, 2) << d.size() << " detections";
  EXPECT_EQ(r.fp, 0);
  // The matched windows frame the markers at about the 2:1 ratio.
  for (int m = 0; m < 2; ++m) {
    const Box& b = d[r.markerMatchedBy[m]].bbox;
    EXPECT_GT(b.w, 1.4 * truth[m].box.w);
    EXPECT_LT(b.w, 3.0 * truth[m].box.w);
  }
}

TEST(Detector, FlatImageGivesNoDetections) {
  CascadeDetector det(kCascade, {});
  cv::Mat flat(200, 200, CV_8U, cv::Scalar(128));
  EXPECT_TRUE(det.detect(flat, 1).empty());
}

TEST(Detector, OptionsAreHonoured) {
  DetectorOptions o;
  o.minSize = {150, 150};  // larger than any window around the squares
  CascadeDetector det(kCascade, o);
  EXPECT_TRUE(det.detect(squaresImage(), 1).empty());
  o = {};
  o.minNeighbors = 1000;
  CascadeDetector strict(kCascade, o);
  EXPECT_TRUE(strict.detect(squaresImage(), 1).empty());
}

TEST(Detector, BadCascadeFileIsInputErrorNamingIt) {
  std::filesystem::path bad = std::filesystem::path(PROJMARK_TEST_OUTPUT_DIR) / "not_a_cascade.xml";
  std::filesystem::create_directories(bad.parent_path());
  { std::ofstream(bad) << "<opencv_storage><x>1</x></opencv_storage>\n"; }
  try {
    CascadeDetector det(bad, {});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not_a_cascade.xml"), std::string::npos) << e.what();
  }
  EXPECT_THROW(CascadeDetector("/nonexistent/c.xml", {}), InputError);
  EXPECT_THROW(loadGrey8("/nonexistent/i.png"), InputError);
}

}  // namespace
}  // namespace projmark
