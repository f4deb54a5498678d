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

// --stages N runs the cascade's first N stages: the second stage of the test
// file rejects every window and silences the cascade; cut to one stage it
// finds the squares as the one-stage file does.
TEST(Detector, StagesCutTheCascadeToItsFirstStages) {
  const std::filesystem::path two = kCascade.parent_path() / "center_surround_then_reject_24.xml";
  const cv::Mat image = squaresImage();  // one draw of its noise for every run

  const std::vector<Detection> one = CascadeDetector(kCascade, {}).detect(image, 1);
  ASSERT_FALSE(one.empty());
  CascadeDetector both(two, {});
  EXPECT_EQ(both.stages(), 2);
  EXPECT_EQ(both.fileStages(), 2);
  EXPECT_TRUE(both.detect(image, 1).empty());
  DetectorOptions o;
  o.stages = 1;
  CascadeDetector cut(two, o);
  EXPECT_EQ(cut.stages(), 1);
  EXPECT_EQ(cut.fileStages(), 2);
  const std::vector<Detection> d = cut.detect(image, 1);
  ASSERT_EQ(d.size(), one.size());
  for (std::size_t i = 0; i < d.size(); ++i) {
    EXPECT_EQ(d[i].bbox.x, one[i].bbox.x);
    EXPECT_EQ(d[i].bbox.w, one[i].bbox.w);
    EXPECT_EQ(d[i].score, one[i].score);
  }
  o.stages = 2;
  EXPECT_TRUE(CascadeDetector(two, o).detect(image, 1).empty());
  o.stages = 3;
  try {
    CascadeDetector(two, o);
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("center_surround_then_reject_24.xml"), std::string::npos) << what;
    EXPECT_NE(what.find("--stages"), std::string::npos) << what;
    EXPECT_NE(what.find("at most the cascade's 2 stages"), std::string::npos) << what;
  }
  o.stages = -1;
  EXPECT_THROW(CascadeDetector(two, o), InputError);
}

// --stretch: the gain maps the percentile to 255, within [1, 16]; a frame
// whose squares are too dim for the Haar detector's variance gate (window
// std <= 10) gives nothing, and the same frame stretched gives both squares.
TEST(Detector, StretchRaisesDimFramesAboveTheVarianceGate) {
  DetectorOptions o;
  o.stretchPercentile = 99.9;
  cv::Mat ramp(100, 100, CV_8U);
  for (int i = 0; i < 10000; ++i) ramp.at<unsigned char>(i / 100, i % 100) = i * 64 / 10000;
  // 99.9 % of the pixels are at or below 63: gain 255 / 63.
  const cv::Mat up = prepareForDetection(ramp, o);
  EXPECT_EQ(up.at<unsigned char>(99, 99), 255);
  EXPECT_EQ(up.at<unsigned char>(50, 0), cv::saturate_cast<unsigned char>(32 * 255.0 / 63));
  const cv::Mat bright(10, 10, CV_8U, cv::Scalar(255));
  EXPECT_EQ(cv::norm(prepareForDetection(bright, o), bright, cv::NORM_INF), 0);
  const cv::Mat black(10, 10, CV_8U, cv::Scalar(2));
  EXPECT_EQ(prepareForDetection(black, o).at<unsigned char>(0, 0), 32);  // capped at 16
  o.stretchPercentile = 0;
  EXPECT_EQ(cv::norm(prepareForDetection(ramp, o), ramp, cv::NORM_INF), 0);

  cv::Mat dim(240, 360, CV_8U, cv::Scalar(30));
  cv::rectangle(dim, cv::Rect(60, 80, 40, 40), cv::Scalar(46), cv::FILLED);
  cv::rectangle(dim, cv::Rect(230, 60, 30, 30), cv::Scalar(46), cv::FILLED);
  cv::Mat noise(dim.size(), CV_8U);
  cv::randn(noise, 0, 1);
  dim += noise;
  CascadeDetector plain(kCascade, {});
  EXPECT_TRUE(plain.detect(dim, 1).empty());
  DetectorOptions stretched;
  stretched.stretchPercentile = 99.9;
  CascadeDetector det(kCascade, stretched);
  std::vector<TruthMarker> truth = {{{60, 80, 40, 40}}, {{230, 60, 30, 30}}};
  const MatchResult r = matchImage(truth, det.detect(dim, 1), ContainmentRule{});
  EXPECT_EQ(r.tp, 2);
  EXPECT_EQ(r.fp, 0);
  stretched.stretchPercentile = 101;
  EXPECT_THROW(CascadeDetector(kCascade, stretched), InputError);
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
  // Text OpenCV 4.6's XML parser crashes on (fuzz_cascade_xml findings) is
  // refused before it: an exit-2 error, not a segmentation fault.
  const std::filesystem::path regressions =
      std::filesystem::path(PROJMARK_SOURCE_DIR) / "fuzz" / "regressions" / "cascade_xml";
  for (const char* name : {"carriage_returns_after_attribute.xml", "truncated_attribute.xml",
                           "nul_after_attribute.xml"}) {
    try {
      CascadeDetector det(regressions / name, {});
      FAIL() << name << ": no error";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("not an OpenCV XML file"), std::string::npos)
          << e.what();
    }
  }
}

}  // namespace
}  // namespace projmark
