#include "core/math.h"

#include <cmath>

#include <gtest/gtest.h>

namespace projmark {
namespace {

void expectRightHandedOrthonormal(const Eigen::Matrix3d& m) {
  EXPECT_LT((m.transpose() * m - Eigen::Matrix3d::Identity()).norm(), 1e-12) << m;
  EXPECT_NEAR(m.determinant(), 1.0, 1e-12) << m;
  // x cross y = z: the camera convention (x right, y down, z forward).
  EXPECT_LT((m.col(0).cross(m.col(1)) - m.col(2)).norm(), 1e-12) << m;
}

TEST(Math, AngleUnits) {
  EXPECT_EQ(radians(180.0), kPi);
  EXPECT_EQ(degrees(kPi), 180.0);
  EXPECT_DOUBLE_EQ(radians(90.0), kPi / 2);
  EXPECT_DOUBLE_EQ(degrees(radians(37.5)), 37.5);
  EXPECT_DOUBLE_EQ(kPi * kInvPi, 1.0);
  EXPECT_DOUBLE_EQ(std::cos(kPi), -1.0);
}

TEST(Math, LookAtPointsZAlongForwardAndYDown) {
  const Eigen::Vector3d forward(0.3, -0.2, -1.5), up(0, 1, 0);
  auto m = worldFromLookAt(forward, up);
  ASSERT_TRUE(m);
  expectRightHandedOrthonormal(*m);
  // The frame's +z is the viewing direction: forward maps to (0, 0, |forward|).
  const Eigen::Vector3d inFrame = m->transpose() * forward;
  EXPECT_NEAR(inFrame.x(), 0, 1e-12);
  EXPECT_NEAR(inFrame.y(), 0, 1e-12);
  EXPECT_NEAR(inFrame.z(), forward.norm(), 1e-12);
  // y points down: against `up`, and x is horizontal (orthogonal to up).
  EXPECT_LT(m->col(1).dot(up), 0);
  EXPECT_NEAR(m->col(0).dot(up), 0, 1e-12);
}

TEST(Math, LookAtDownTheZAxisIsTheCameraConvention) {
  // Looking down world -z with world +y up: x = (0, 0, -1) x (0, 1, 0) = (1, 0, 0)
  // (world +x on the right), y = z x x = (0, -1, 0) (down).
  auto m = worldFromLookAt(Eigen::Vector3d(0, 0, -2), Eigen::Vector3d(0, 1, 0));
  ASSERT_TRUE(m);
  EXPECT_LT((m->col(0) - Eigen::Vector3d(1, 0, 0)).norm(), 1e-15);
  EXPECT_LT((m->col(1) - Eigen::Vector3d(0, -1, 0)).norm(), 1e-15);
  EXPECT_LT((m->col(2) - Eigen::Vector3d(0, 0, -1)).norm(), 1e-15);
}

TEST(Math, LookAtRefusesDegenerateDirections) {
  EXPECT_FALSE(worldFromLookAt(Eigen::Vector3d(0, 2, 0), Eigen::Vector3d(0, 1, 0)));
  EXPECT_FALSE(worldFromLookAt(Eigen::Vector3d(0, -1, 0), Eigen::Vector3d(0, 1, 0)));
  EXPECT_FALSE(worldFromLookAt(Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 1, 0)));
}

TEST(Math, ForwardFrameKeepsTheRightHintInItsXzPlane) {
  const Eigen::Vector3d forward(0.1, 0.4, -1.0), hint(1, 0.2, 0.3);
  Eigen::Matrix3d m = worldFromForward(forward, hint);
  expectRightHandedOrthonormal(m);
  EXPECT_LT((m.col(2) - forward.normalized()).norm(), 1e-12);
  EXPECT_GT(m.col(0).dot(hint), 0);
  EXPECT_NEAR(m.col(1).dot(hint), 0, 1e-12);  // the hint lies in the x-z plane
}

TEST(Math, ForwardFrameWithAParallelHintIsStillAFrame) {
  const Eigen::Vector3d forward(0, 0, 3);
  Eigen::Matrix3d m = worldFromForward(forward, Eigen::Vector3d(0, 0, -1));
  expectRightHandedOrthonormal(m);
  EXPECT_LT((m.col(2) - Eigen::Vector3d(0, 0, 1)).norm(), 1e-15);
}

TEST(Math, BothRecipesAgreeWhenTheHintIsTheLookAtsRight) {
  const Eigen::Vector3d forward(-0.5, 0.25, 1.0), up(0, 1, 0);
  auto a = worldFromLookAt(forward, up);
  ASSERT_TRUE(a);
  Eigen::Matrix3d b = worldFromForward(forward, a->col(0));
  EXPECT_LT((*a - b).norm(), 1e-12);
}

}  // namespace
}  // namespace projmark
