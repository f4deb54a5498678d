// What every material provides to the integrator, in a local shading frame
// whose +z is the shading normal: eval f(wo, wi), sample wi ~ pdf, pdf(wi).
// Directions point away from the surface; wo.z() > 0 is guaranteed by the
// caller. Reflection only (sheet metal and paint are opaque).
#pragma once

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace projmark {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kInvPi = 1.0 / std::numbers::pi;

struct BsdfSample {
  Eigen::Vector3d wi{0, 0, 1};
  double weight = 0;  // f(wo, wi) cos(theta_i) / pdf
  double pdf = 0;     // solid angle
};

// Orthonormal basis around a unit normal (Duff et al. 2017, branchless).
struct ShadingFrame {
  Eigen::Vector3d s, t, n;
  explicit ShadingFrame(const Eigen::Vector3d& normal) : n(normal) {
    double sign = std::copysign(1.0, n.z());
    double a = -1.0 / (sign + n.z());
    double b = n.x() * n.y() * a;
    s = {1.0 + sign * n.x() * n.x() * a, sign * b, -sign * n.x()};
    t = {b, sign + n.y() * n.y() * a, -n.y()};
  }
  Eigen::Vector3d toLocal(const Eigen::Vector3d& v) const { return {v.dot(s), v.dot(t), v.dot(n)}; }
  Eigen::Vector3d toWorld(const Eigen::Vector3d& v) const {
    return v.x() * s + v.y() * t + v.z() * n;
  }
};

// Cosine and sine of an angle in single precision: the sample directions only
// need float accuracy (the rays are cast in float), and sincosf costs about a
// third of the double-precision call in the integrator's hot loop.
inline void sinCos(double phi, double& s, double& c) {
  float fs = std::sin(float(phi)), fc = std::cos(float(phi));
  s = fs;
  c = fc;
}

// Uniform point in the unit disc (concentric map): returns (x, y).
inline Eigen::Vector2d sampleUnitDisc(double u1, double u2) {
  double a = 2.0 * u1 - 1.0, b = 2.0 * u2 - 1.0;
  double r, phi;
  if (a == 0 && b == 0) return {0, 0};
  if (a * a > b * b) {
    r = a;
    phi = (kPi / 4) * (b / a);
  } else {
    r = b;
    phi = kPi / 2 - (kPi / 4) * (a / b);
  }
  double s, c;
  sinCos(phi, s, c);
  return {r * c, r * s};
}

// Cosine-weighted hemisphere direction from two uniforms (Malley: the
// concentric disc point lifted onto the hemisphere).
inline Eigen::Vector3d sampleCosineHemisphere(double u1, double u2) {
  Eigen::Vector2d p = sampleUnitDisc(u1, u2);
  return {p.x(), p.y(), std::sqrt(std::max(0.0, 1.0 - p.squaredNorm()))};
}

}  // namespace projmark
