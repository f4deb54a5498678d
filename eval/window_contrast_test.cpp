// The window contrast measure: closed form on a crisp marker, and the claim
// it stands for, checked against OpenCV itself: a cascade that accepts every
// window it evaluates finds a marker exactly when markerWindowStd is above
// the 10-grey-level gate.
#include "eval/window_contrast.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <opencv2/objdetect.hpp>

#include "core/rng.h"

namespace projmark {
namespace {

TEST(WindowContrast, CrispSquareMarkerHasTheClosedFormStd) {
  // A 48-px square marker of contrast 40 on grey 30, window 2 x 48 = 96 px,
  // resized by 4 to 24 x 24: the marker covers 12 x 12 of the 22 x 22 inner
  // rectangle (bilinear samples at 4i + 1.5 never straddle its edges).
  cv::Mat img(200, 200, CV_8UC1, cv::Scalar(30));
  img(cv::Rect(76, 76, 48, 48)).setTo(70);
  const double f = 144.0 / 484.0;
  EXPECT_NEAR(markerWindowStd(img, {76, 76, 48, 48}, 2, {24, 24}), 40 * std::sqrt(f * (1 - f)),
              1e-9);
  // Offset-free: the same marker 100 grey levels higher.
  cv::Mat up = img + 100;
  EXPECT_NEAR(markerWindowStd(up, {76, 76, 48, 48}, 2, {24, 24}), 40 * std::sqrt(f * (1 - f)),
              1e-9);
  EXPECT_EQ(
      markerWindowStd(cv::Mat(50, 50, CV_8UC1, cv::Scalar(80)), {10, 10, 20, 20}, 2, {24, 24}),
      0.0);
  EXPECT_TRUE(std::isnan(markerWindowStd(img, {10, 10, 0, 0}, 2, {24, 24})));
  EXPECT_TRUE(std::isnan(markerWindowStd(img, {500, 500, 10, 10}, 2, {24, 24})));
}

// One stage, one stump whose both leaves exceed the stage threshold: every
// window the evaluator does not skip is a detection.
constexpr const char* kAcceptAll = R"(<?xml version="1.0"?>
<opencv_storage>
<cascade>
  <stageType>BOOST</stageType>
  <featureType>HAAR</featureType>
  <height>24</height>
  <width>24</width>
  <stageParams>
    <boostType>GAB</boostType>
    <minHitRate>0.995</minHitRate>
    <maxFalseAlarm>0.5</maxFalseAlarm>
    <weightTrimRate>0.95</weightTrimRate>
    <maxDepth>1</maxDepth>
    <maxWeakCount>1</maxWeakCount></stageParams>
  <featureParams>
    <maxCatCount>0</maxCatCount>
    <featSize>1</featSize>
    <mode>BASIC</mode></featureParams>
  <stageNum>1</stageNum>
  <stages>
    <_>
      <maxWeakCount>1</maxWeakCount>
      <stageThreshold>-1.</stageThreshold>
      <weakClassifiers>
        <_>
          <internalNodes>
            0 -1 0 0.</internalNodes>
          <leafValues>
            1. 1.</leafValues></_></weakClassifiers></_></stages>
  <features>
    <_>
      <rects>
        <_>
          0 0 24 12 -1.</_>
        <_>
          0 12 24 12 2.</_></rects></_></features></cascade>
</opencv_storage>
)";

TEST(WindowContrast, OpenCvsHaarDetectorSkipsExactlyTheWindowsAtOrBelowTheGate) {
  const std::filesystem::path xml =
      std::filesystem::path(PROJMARK_TEST_OUTPUT_DIR) / "window_contrast" / "accept_all.xml";
  std::filesystem::create_directories(xml.parent_path());
  std::ofstream(xml) << kAcceptAll;
  cv::CascadeClassifier cascade;
  ASSERT_TRUE(cascade.load(xml.string()));
  Rng rng(7);
  int below = 0, above = 0;
  // Disc markers of contrast 10..60 over grey 20..120 with sensor-like noise:
  // a 24 x 24 image is one window, the marker box its centre half.
  for (int trial = 0; trial < 400; ++trial) {
    const double contrast = rng.uniform(10, 60), base = rng.uniform(20, 120);
    const double noise = rng.uniform(0, 3);
    cv::Mat img(24, 24, CV_8UC1);
    for (int y = 0; y < 24; ++y)
      for (int x = 0; x < 24; ++x) {
        const double r = std::hypot(x + 0.5 - 12, y + 0.5 - 12);
        const double v = base + contrast * std::clamp(6.5 - r, 0.0, 1.0) + noise * rng.normal();
        img.at<unsigned char>(y, x) = cv::saturate_cast<unsigned char>(v);
      }
    const double sd = markerWindowStd(img, {6, 6, 12, 12}, 2, {24, 24});
    std::vector<cv::Rect> found;
    cascade.detectMultiScale(img, found, 1.1, 0, 0, {24, 24}, {24, 24});
    EXPECT_EQ(!found.empty(), sd > kHaarVarianceGate)
        << "std " << sd << " contrast " << contrast << " base " << base << " noise " << noise;
    ++(sd > kHaarVarianceGate ? above : below);
  }
  // Both sides of the gate were tried.
  EXPECT_GT(below, 50);
  EXPECT_GT(above, 50);
}

}  // namespace
}  // namespace projmark
