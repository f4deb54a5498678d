// Shared mathematical terms: pi, angle units, and the two recipes that build
// a camera-style frame (columns x right, y down, z forward: OpenCV's camera
// convention, right-handed) from a viewing direction.
//
// Frames are named destination-from-source (scenes/scene.h): the matrix
// returned maps frame coordinates to world coordinates, so its columns are
// the frame's axes written in world coordinates.
#pragma once

#include <numbers>
#include <optional>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace projmark {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kInvPi = 1.0 / std::numbers::pi;
inline constexpr double kDegToRad = std::numbers::pi / 180.0;
inline constexpr double kRadToDeg = 180.0 / std::numbers::pi;

constexpr double radians(double degrees) {
  return degrees * kDegToRad;
}
constexpr double degrees(double radians) {
  return radians * kRadToDeg;
}

// Looking along `forward` with `up` pointing (roughly) up in the world: the
// frame's x is forward x up (right, since y points down), y = z x x. nullopt
// if `forward` is zero or parallel to `up`.
inline std::optional<Eigen::Matrix3d> worldFromLookAt(const Eigen::Vector3d& forward,
                                                      const Eigen::Vector3d& up) {
  const Eigen::Vector3d z = forward.normalized();
  Eigen::Vector3d x = z.cross(up);
  if (x.norm() < 1e-9) return std::nullopt;
  x.normalize();
  Eigen::Matrix3d m;
  m.col(0) = x;
  m.col(1) = z.cross(x);
  m.col(2) = z;
  return m;
}

// Looking along `forward` with x as close to `rightHint` as an orthonormal
// frame allows (the hint made orthogonal to forward); any x orthogonal to
// forward if the hint is parallel to it.
inline Eigen::Matrix3d worldFromForward(const Eigen::Vector3d& forward,
                                        const Eigen::Vector3d& rightHint) {
  const Eigen::Vector3d z = forward.normalized();
  Eigen::Vector3d x = rightHint - rightHint.dot(z) * z;
  if (x.norm() < 1e-9) x = z.unitOrthogonal();
  x.normalize();
  Eigen::Matrix3d m;
  m.col(0) = x;
  m.col(1) = z.cross(x);
  m.col(2) = z;
  return m;
}

}  // namespace projmark
