#include "trainer/haar_features.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/rng.h"

namespace projmark::trainer {
namespace {

TEST(HaarFeatures, CountsEqualOpenCv) {
  // opencv_traincascade's numbers for 24x24 (DESIGN.md reference figures).
  EXPECT_EQ(enumerateHaarFeatures({24, 24}, HaarMode::Basic).size(), 162336u);
  EXPECT_EQ(enumerateHaarFeatures({24, 24}, HaarMode::All).size(), 261600u);
  // CORE lies between; and counts grow with the window.
  const auto core = enumerateHaarFeatures({24, 24}, HaarMode::Core).size();
  EXPECT_GT(core, 162336u);
  EXPECT_LT(core, 261600u);
  EXPECT_LT(enumerateHaarFeatures({20, 20}, HaarMode::Basic).size(), 162336u);
}

TEST(HaarFeatures, CountsFollowTheClosedForm) {
  // Upright features of a kind with a base cell of a x b pixels tiled
  // (kx, ky) times: sum over dx, dy of (W - kx*dx + 1)(H - ky*dy + 1).
  auto kind = [](int W, int H, int kx, int ky) {
    long long n = 0;
    for (int dx = 1; kx * dx <= W; ++dx)
      for (int dy = 1; ky * dy <= H; ++dy) n += (W - kx * dx + 1LL) * (H - ky * dy + 1LL);
    return n;
  };
  for (auto [W, H] : {std::pair{16, 16}, std::pair{20, 12}, std::pair{24, 24}}) {
    long long basic = kind(W, H, 2, 1) + kind(W, H, 1, 2) + kind(W, H, 3, 1) + kind(W, H, 1, 3) +
                      kind(W, H, 2, 2);
    long long core = basic + kind(W, H, 4, 1) + kind(W, H, 1, 4) + kind(W, H, 3, 3);
    EXPECT_EQ(static_cast<long long>(enumerateHaarFeatures({W, H}, HaarMode::Basic).size()), basic);
    EXPECT_EQ(static_cast<long long>(enumerateHaarFeatures({W, H}, HaarMode::Core).size()), core);
  }
}

TEST(HaarFeatures, EveryValueEqualsBruteForcePixelSums) {
  const cv::Size win(12, 10);
  cv::Mat img(win, CV_8UC1);
  Rng rng{42};
  for (int k = 0; k < win.area(); ++k) img.data[k] = static_cast<unsigned char>(rng.below(256));
  IntegralImages ii = computeIntegrals(img);
  auto feats = enumerateHaarFeatures(win, HaarMode::All);
  int tilted = 0;
  for (const HaarFeature& f : feats) {
    double brute = 0;
    for (int k = 0; k < f.count; ++k) {
      const HaarRect& r = f.rects[k];
      long long s = 0;
      for (int py = 0; py < win.height; ++py)
        for (int px = 0; px < win.width; ++px) {
          bool in;
          if (!f.tilted) {
            in = px >= r.x && px < r.x + r.w && py >= r.y && py < r.y + r.h;
          } else {
            const int a = px + py, b = px - py;
            in = a > r.x + r.y - 2 && a <= r.x + r.y + 2 * r.w - 2 && b >= r.x - r.y - 2 * r.h &&
                 b < r.x - r.y;
          }
          if (in) s += img.at<unsigned char>(py, px);
        }
      brute += r.weight * static_cast<double>(s);
    }
    tilted += f.tilted;
    ASSERT_NEAR(haarRawValue(f, ii), brute, 1e-6 * std::max(1.0, std::abs(brute)));
  }
  EXPECT_GT(tilted, 0);
}

TEST(HaarFeatures, TiltedFeaturesStayInsideTheWindow) {
  // A tilted rectangle's pixels lie inside the window (so values at the border
  // of an image never read outside it).
  const cv::Size win(16, 16);
  for (const HaarFeature& f : enumerateHaarFeatures(win, HaarMode::All)) {
    if (!f.tilted) continue;
    for (int k = 0; k < f.count; ++k) {
      const HaarRect& r = f.rects[k];
      ASSERT_GE(r.x - r.h, 0);
      ASSERT_LE(r.x + r.w, win.width);
      ASSERT_LE(r.y + r.w + r.h, win.height);
    }
  }
}

TEST(HaarFeatures, WindowNormIsTheDetectorsInnerStdDev) {
  const cv::Size win(10, 8);
  cv::Mat img(win, CV_8UC1);
  Rng rng{3};
  for (int k = 0; k < win.area(); ++k) img.data[k] = static_cast<unsigned char>(rng.below(256));
  WindowNorm n = windowNorm(computeIntegrals(img), win);
  // Brute force over the window shrunk by one pixel on each side.
  double s = 0, q = 0, area = (win.width - 2) * (win.height - 2);
  for (int y = 1; y < win.height - 1; ++y)
    for (int x = 1; x < win.width - 1; ++x) {
      double v = img.at<unsigned char>(y, x);
      s += v;
      q += v * v;
    }
  EXPECT_NEAR(n.factor, 1.0 / std::sqrt(area * q - s * s), 1e-9);
  EXPECT_TRUE(n.passes);
  // A flat window (std deviation <= 10) is rejected as the detector does.
  cv::Mat flat(win, CV_8UC1, cv::Scalar(100));
  for (int x = 0; x < win.width; x += 2) flat.at<unsigned char>(3, x) = 110;
  EXPECT_FALSE(windowNorm(computeIntegrals(flat), win).passes);
}

}  // namespace
}  // namespace projmark::trainer
