#include "trainer/integral.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "core/rng.h"

namespace projmark::trainer {
namespace {

cv::Mat randomImage(int w, int h, std::uint64_t seed) {
  cv::Mat m(h, w, CV_8UC1);
  Rng rng{seed};
  for (int k = 0; k < w * h; ++k) m.data[k] = static_cast<unsigned char>(rng.below(256));
  return m;
}

TEST(Integral, MatchesBruteForceDefinitions) {
  for (auto [w, h] : {std::pair{7, 5}, std::pair{1, 1}, std::pair{13, 17}}) {
    cv::Mat img = randomImage(w, h, w * 100 + h);
    IntegralImages ii = computeIntegrals(img);
    for (int Y = 0; Y <= h; ++Y)
      for (int X = 0; X <= w; ++X) {
        long long s = 0, t = 0;
        double q = 0;
        for (int y = 0; y < h; ++y)
          for (int x = 0; x < w; ++x) {
            const int v = img.at<unsigned char>(y, x);
            if (x < X && y < Y) {
              s += v;
              q += double(v) * v;
            }
            if (y < Y && std::abs(x - X + 1) <= Y - y - 1) t += v;
          }
        ASSERT_EQ(ii.sum.at<int>(Y, X), s) << X << "," << Y;
        ASSERT_EQ(ii.sqsum.at<double>(Y, X), q) << X << "," << Y;
        ASSERT_EQ(ii.tilted.at<int>(Y, X), t) << X << "," << Y << " in " << w << "x" << h;
      }
  }
}

TEST(Integral, EqualsOpenCvIntegral) {
  cv::Mat img = randomImage(31, 24, 5);
  IntegralImages ii = computeIntegrals(img);
  cv::Mat s, q, t;
  cv::integral(img, s, q, t, CV_32S, CV_64F);
  EXPECT_EQ(cv::norm(s, ii.sum, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(q, ii.sqsum, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(t, ii.tilted, cv::NORM_INF), 0.0);
}

TEST(Integral, TiltedRectSumIsTheRotatedPixelSet) {
  // The tilted rectangle (x, y, w, h) covers the pixels with
  // x+y-2 < px+py <= x+y+2w-2 and x-y-2h <= px-py < x-y.
  cv::Mat img = randomImage(20, 20, 9);
  IntegralImages ii = computeIntegrals(img);
  for (int x = 3; x < 12; ++x)
    for (int y = 0; y < 6; ++y)
      for (int w = 1; w <= 4; ++w)
        for (int h = 1; h <= 3 && x - h >= 0; ++h) {
          if (x + w > 20 || y + w + h > 20) continue;
          long long brute = 0;
          for (int py = 0; py < 20; ++py)
            for (int px = 0; px < 20; ++px) {
              const int a = px + py, b = px - py;
              if (a > x + y - 2 && a <= x + y + 2 * w - 2 && b >= x - y - 2 * h && b < x - y)
                brute += img.at<unsigned char>(py, px);
            }
          ASSERT_EQ(tiltedRectSum(ii.tilted, x, y, w, h), brute)
              << x << " " << y << " " << w << " " << h;
        }
}

}  // namespace
}  // namespace projmark::trainer
