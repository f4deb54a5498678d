// Negative mining under the square's symmetries (--neg-transforms): the
// transforms are the dihedral group, mining an image under them is mining
// its eight transformed copies, and a training whose backgrounds run dry goes
// deeper with them.
#include "trainer/mining.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include <opencv2/core.hpp>

#include "core/atomic_file.h"
#include "core/rng.h"
#include "trainer/cascade.h"
#include "trainer/test_data.h"
#include "trainer/train.h"

namespace projmark::trainer {
namespace {

// An image with no symmetry: random grey levels.
cv::Mat asymmetric(int cols, int rows, std::uint64_t seed) {
  cv::Mat m(rows, cols, CV_8UC1);
  Rng rng({seed});
  for (int y = 0; y < rows; ++y)
    for (int x = 0; x < cols; ++x)
      m.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(rng.uniform() * 256);
  return m;
}

bool same(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && cv::countNonZero(a != b) == 0;
}

TEST(Mining, DihedralTransformsAreTheEightSymmetriesOfTheSquare) {
  const cv::Mat img = asymmetric(7, 5, 3);
  std::vector<cv::Mat> images;
  for (int t = 0; t < 8; ++t) {
    images.push_back(dihedralTransform(img, t));
    // Quarter turns and diagonal mirrors swap the sides.
    EXPECT_EQ(images[t].size(), t >= 4 ? cv::Size(5, 7) : cv::Size(7, 5)) << t;
  }
  for (int a = 0; a < 8; ++a)
    for (int b = a + 1; b < 8; ++b) EXPECT_FALSE(same(images[a], images[b])) << a << " " << b;
  // Pixel (x, y) of the 7 x 5 image lands where each symmetry says.
  const int x = 1, y = 3, w = 7, h = 5;
  const auto v = img.at<std::uint8_t>(y, x);
  EXPECT_EQ(images[1].at<std::uint8_t>(y, w - 1 - x), v);
  EXPECT_EQ(images[2].at<std::uint8_t>(h - 1 - y, w - 1 - x), v);
  EXPECT_EQ(images[3].at<std::uint8_t>(h - 1 - y, x), v);
  EXPECT_EQ(images[4].at<std::uint8_t>(x, y), v);
  EXPECT_EQ(images[5].at<std::uint8_t>(x, h - 1 - y), v);          // turned clockwise
  EXPECT_EQ(images[6].at<std::uint8_t>(w - 1 - x, y), v);          // counter-clockwise
  EXPECT_EQ(images[7].at<std::uint8_t>(w - 1 - x, h - 1 - y), v);  // the other diagonal
  // The first 1, 2 and 4 are closed under composition (subgroups), all 8 too.
  for (int n : {1, 2, 4, 8})
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b) {
        const cv::Mat ab = dihedralTransform(dihedralTransform(img, a), b);
        int found = -1;
        for (int c = 0; c < n; ++c)
          if (same(ab, images[c])) found = c;
        EXPECT_GE(found, 0) << "n " << n << ": " << a << " then " << b;
      }
  EXPECT_THROW(dihedralTransform(img, 8), std::invalid_argument);
}

// One pyramid level (a scale factor too large for a second one), so no
// resampling: mining an image under the eight transforms scans, finds flat
// and accepts exactly what mining its eight transformed copies does, and
// the identity alone is mining without transforms, window for window.
TEST(Mining, TransformsMineTheTransformedImages) {
  const auto bgs = testing::drawnBackgrounds(DrawnShape::Square, {61, 43}, 2);
  const cv::Size win(16, 16);
  const auto features = enumerateHaarFeatures(win, HaarMode::Basic);
  const std::vector<Stage> none;
  for (int n : {2, 4, 8}) {
    MinedNegatives all = mineNegatives(bgs, win, none, features, 100000, 4.0, 3, 5, 0, n);
    std::uint64_t scanned = 0, flat = 0, accepted = 0;
    for (int t = 0; t < n; ++t) {
      std::vector<cv::Mat> copies;
      for (const cv::Mat& b : bgs) copies.push_back(dihedralTransform(b, t));
      const MinedNegatives one = mineNegatives(copies, win, none, features, 0, 4.0, 3, 5, 0);
      scanned += one.scanned;
      flat += one.flat;
      accepted += one.accepted;
    }
    EXPECT_EQ(all.scanned, scanned) << n;
    EXPECT_EQ(all.flat, flat) << n;
    EXPECT_EQ(all.accepted, accepted) << n;
    EXPECT_EQ(all.windows.size(), accepted) << n;
  }
  const MinedNegatives plain = mineNegatives(bgs, win, none, features, 50, 1.25, 2, 5, 0);
  const MinedNegatives identity = mineNegatives(bgs, win, none, features, 50, 1.25, 2, 5, 0, 1);
  ASSERT_EQ(plain.windows.size(), identity.windows.size());
  for (std::size_t k = 0; k < plain.windows.size(); ++k)
    EXPECT_TRUE(same(plain.windows[k], identity.windows[k])) << k;
  EXPECT_THROW(mineNegatives(bgs, win, none, features, 50, 1.25, 2, 5, 0, 3),
               std::invalid_argument);
}

// Two backgrounds run dry after a few stages; mined under the eight
// symmetries they hold eight times the windows and the training goes on,
// and params.xml keeps the setting (a resume with another refuses).
TEST(Mining, TransformsLetATrainingThatRanOutGoDeeper) {
  CascadeParams p = testing::smallParams({16, 16}, HaarMode::All);
  const auto positives = testing::drawnPositives(DrawnShape::Square, {16, 16}, 270);
  const auto bgs = testing::drawnBackgrounds(DrawnShape::Square, {200, 150}, 2);
  TrainOptions o;
  o.numStages = 12;
  const TrainResult plain = trainCascade(positives, bgs, p, o);
  ASSERT_EQ(plain.reason, StopReason::OutOfNegatives) << plain.message;
  p.projmark.negTransforms = 8;
  const TrainResult eight = trainCascade(positives, bgs, p, o);
  std::printf("stages: %zu as they are, %zu under the 8 symmetries (%s)\n", plain.stages.size(),
              eight.stages.size(), eight.message.c_str());
  EXPECT_GT(eight.stages.size(), plain.stages.size());
  const std::string params = paramsXml(p);
  EXPECT_NE(params.find("<negTransforms>8</negTransforms>"), std::string::npos) << params;
  const std::filesystem::path file = testing::outDir("mining") / "params.xml";
  writeFileAtomic(file, params);
  EXPECT_EQ(readParams(file).projmark.negTransforms, 8);
  // projmark train refuses to resume a directory trained with another N.
  EXPECT_EQ(paramDifferences(readParams(file), p), std::vector<std::string>{});
  CascadeParams four = p;
  four.projmark.negTransforms = 4;
  EXPECT_EQ(paramDifferences(readParams(file), four), std::vector<std::string>{"--neg-transforms"});
  CascadeParams one = p;
  one.projmark.negTransforms = 1;
  EXPECT_EQ(paramsXml(one).find("negTransforms"), std::string::npos);
}

}  // namespace
}  // namespace projmark::trainer
