#include "generator/centred_crops.h"

#include <gtest/gtest.h>

#include <cstdlib>

#include <opencv2/imgproc.hpp>

namespace projmark {
namespace {

// A dim, noisy frame with an edge between two grey levels, a flat bright
// region and three bright squares of known sides.
cv::Mat testFrame() {
  cv::Mat f(240, 320, CV_8UC1, cv::Scalar(40));
  cv::RNG rng(7);
  cv::Mat noise(f.size(), CV_8UC1);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 6);
  f += noise;
  f(cv::Rect(0, 200, 320, 40)) += cv::Scalar(90);            // an edge along the bottom
  cv::rectangle(f, {30, 30, 12, 12}, cv::Scalar(220), -1);   // side 12, centre (36, 36)
  cv::rectangle(f, {150, 60, 20, 20}, cv::Scalar(200), -1);  // side 20, centre (160, 70)
  cv::rectangle(f, {240, 120, 8, 8}, cv::Scalar(160), -1);   // side 8, centre (244, 124)
  return f;
}

TEST(CentredCrops, FindsTheBrightSquaresCentredAtThePositivesFraming) {
  CentredCropParams p;
  p.count = 3;
  const auto crops = findCentredCrops(testFrame(), p);
  ASSERT_EQ(crops.size(), 3u);
  struct Want {
    cv::Point centre;
    int side;
  };
  for (const Want& w : {Want{{36, 36}, 12}, Want{{160, 70}, 20}, Want{{244, 124}, 8}}) {
    bool found = false;
    for (const CentredCrop& c : crops) {
      if (std::abs(c.centre.x - w.centre.x) > 2 || std::abs(c.centre.y - w.centre.y) > 2) continue;
      found = true;
      // The spot's side is the square's within the 1.19 steps of the sides
      // tried; the crop is twice it, centred on the spot.
      EXPECT_NEAR(c.side, w.side, 0.2 * w.side) << "square at " << w.centre;
      EXPECT_EQ(c.crop.width, 2 * c.side);
      EXPECT_EQ(c.crop.height, c.crop.width);
      EXPECT_LE(std::abs(c.crop.x + c.crop.width / 2 - c.centre.x), 1);
      EXPECT_GT(c.score, 1.0);
    }
    EXPECT_TRUE(found) << "no crop centred on the square at " << w.centre;
  }
  for (std::size_t i = 1; i < crops.size(); ++i) EXPECT_GE(crops[i - 1].score, crops[i].score);
}

TEST(CentredCrops, TakesEachSpotOnceKeepsCropsInsideAndHonoursTheCount) {
  CentredCropParams p;
  p.count = 50;
  const cv::Mat f = testFrame();
  const auto crops = findCentredCrops(f, p);
  ASSERT_GE(crops.size(), 3u);
  EXPECT_LE(crops.size(), 50u);
  const cv::Rect inside(0, 0, f.cols, f.rows);
  for (std::size_t i = 0; i < crops.size(); ++i) {
    EXPECT_EQ(crops[i].crop & inside, crops[i].crop);
    EXPECT_GT(crops[i].score, p.minScore);
    for (std::size_t j = 0; j < i; ++j) {
      const int r = std::max(crops[i].side, crops[j].side);
      EXPECT_FALSE(std::abs(crops[i].centre.x - crops[j].centre.x) < r &&
                   std::abs(crops[i].centre.y - crops[j].centre.y) < r)
          << "crops " << j << " and " << i << " hold the same spot";
    }
  }
  p.count = 2;
  const auto two = findCentredCrops(f, p);
  ASSERT_EQ(two.size(), 2u);
  EXPECT_EQ(two[0].crop, crops[0].crop);
  EXPECT_EQ(two[1].crop, crops[1].crop);
}

// OpenCV's Haar detector never evaluates a window of standard deviation
// <= 10 grey levels, so such spots are not negatives worth taking; the same
// frame on the 16-bit scale gives the same crops.
TEST(CentredCrops, SkipsLowContrastWindowsAndReadsSixteenBitFrames) {
  CentredCropParams p;
  p.count = 10;
  cv::Mat faint(200, 200, CV_8UC1, cv::Scalar(100));
  cv::rectangle(faint, {90, 90, 16, 16}, cv::Scalar(115), -1);  // std of its window ~6.5
  EXPECT_TRUE(findCentredCrops(faint, p).empty());
  EXPECT_TRUE(findCentredCrops(cv::Mat(200, 200, CV_8UC1, cv::Scalar(0)), p).empty());
  cv::rectangle(faint, {90, 90, 16, 16}, cv::Scalar(160), -1);
  EXPECT_EQ(findCentredCrops(faint, p).size(), 1u);

  const cv::Mat f8 = testFrame();
  cv::Mat f16;
  f8.convertTo(f16, CV_16U, 257);
  const auto a = findCentredCrops(f8, p), b = findCentredCrops(f16, p);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].crop, b[i].crop);
    EXPECT_NEAR(a[i].score, b[i].score, 1e-9);
  }
  p.count = 0;
  EXPECT_TRUE(findCentredCrops(f8, p).empty());
  EXPECT_THROW(findCentredCrops(cv::Mat(10, 10, CV_32FC1), p), std::invalid_argument);
}

}  // namespace
}  // namespace projmark
