#include "renderer/distortion.h"

#include <vector>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

namespace projmark {
namespace {

std::vector<BrownConrady> coefficientSets() {
  return {
      {},                                      // identity
      {-0.12, 0.05, -0.01, 0.0, 0.0},          // barrel, radial only
      {0.08, -0.02, 0.004, 0.0, 0.0},          // pincushion
      {-0.25, 0.09, -0.015, 0.0012, -0.0008},  // strong wide angle + tangential
      {0.0, 0.0, 0.0, 0.003, 0.002},           // tangential only
  };
}

TEST(Distortion, MatchesOpenCvProjectPoints) {
  const double fx = 3500, fy = 3480, cx = 2447.5, cy = 1631.5;
  const cv::Matx33d camera(fx, 0, cx, 0, fy, cy, 0, 0, 1);
  std::vector<cv::Point3d> points;
  for (int i = -6; i <= 6; ++i)
    for (int j = -4; j <= 4; ++j) points.emplace_back(0.05 * i, 0.05 * j, 0.57 + 0.01 * (i + j));
  for (const BrownConrady& k : coefficientSets()) {
    const auto c = k.openCvCoefficients();
    std::vector<double> dist(c.begin(), c.end());
    std::vector<cv::Point2d> expected;
    cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), camera, dist, expected);
    for (std::size_t n = 0; n < points.size(); ++n) {
      const Eigen::Vector2d xy(points[n].x / points[n].z, points[n].y / points[n].z);
      const Eigen::Vector2d d = distortNormalized(xy, k);
      EXPECT_NEAR(fx * d.x() + cx, expected[n].x, 0.01) << "k1=" << k.k1 << " point " << n;
      EXPECT_NEAR(fy * d.y() + cy, expected[n].y, 0.01) << "k1=" << k.k1 << " point " << n;
    }
  }
}

TEST(Distortion, UndistortInvertsDistort) {
  for (const BrownConrady& k : coefficientSets()) {
    for (double x = -0.55; x <= 0.55; x += 0.05) {
      for (double y = -0.4; y <= 0.4; y += 0.05) {
        const Eigen::Vector2d ideal(x, y);
        const Eigen::Vector2d back = undistortNormalized(distortNormalized(ideal, k), k);
        EXPECT_LT((back - ideal).norm(), 1e-10) << "k1=" << k.k1 << " at " << x << "," << y;
      }
    }
  }
}

TEST(Distortion, JacobianMatchesFiniteDifferences) {
  const BrownConrady k{-0.25, 0.09, -0.015, 0.0012, -0.0008};
  const double h = 1e-6;
  for (const Eigen::Vector2d& xy : {Eigen::Vector2d(0.3, -0.2), Eigen::Vector2d(-0.45, 0.35)}) {
    const Eigen::Matrix2d j = distortJacobian(xy, k);
    for (int c = 0; c < 2; ++c) {
      Eigen::Vector2d step = Eigen::Vector2d::Zero();
      step[c] = h;
      const Eigen::Vector2d fd =
          (distortNormalized(xy + step, k) - distortNormalized(xy - step, k)) / (2 * h);
      EXPECT_NEAR(j(0, c), fd.x(), 1e-7);
      EXPECT_NEAR(j(1, c), fd.y(), 1e-7);
    }
  }
}

TEST(Distortion, IdentityIsIdentity) {
  const BrownConrady k;
  EXPECT_TRUE(k.isIdentity());
  const Eigen::Vector2d xy(0.3, -0.1);
  EXPECT_EQ(distortNormalized(xy, k), xy);
  EXPECT_FALSE((BrownConrady{0, 0, 0, 1e-4, 0}).isIdentity());
}

}  // namespace
}  // namespace projmark
