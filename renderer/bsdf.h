// What every material provides to the integrator, in a local shading frame
// whose +z is the shading normal: eval f(wo, wi), sample wi ~ pdf, pdf(wi).
// Directions point away from the surface; wo.z() > 0 is guaranteed by the
// caller. Reflection only (sheet metal and paint are opaque).
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/math.h"

namespace projmark {

struct BsdfSample {
  Eigen::Vector3d wi{0, 0, 1};
  double weight = 0;  // f(wo, wi) cos(theta_i) / pdf
  double pdf = 0;     // solid angle
};

// What a path vertex's light samples and its BSDF sample share about the
// outgoing direction (local frame): every BSDF computes it once per vertex
// (view(wo)) and takes it in evalPdf() and sample(). Why: next-event
// estimation evaluates the BSDF once per projector and lamp, and the GGX
// terms of wo (a square root and a division) were computed again in each.
struct BsdfView {
  Eigen::Vector3d wo{0, 0, 1};
  double co = 1;       // wo.z()
  double ao = 0;       // GGX: A(co) = sqrt(a^2 + (1 - a^2) co^2) (renderer/microfacet.h)
  double invCoAo = 0;  // GGX: 1 / (co + ao), 0 when co <= 0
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
  // x along `tangent` projected onto the tangent plane (anisotropic
  // materials); the frame above where it is (nearly) parallel to the normal.
  ShadingFrame(const Eigen::Vector3d& normal, const Eigen::Vector3d& tangent)
      : ShadingFrame(normal) {
    const Eigen::Vector3d p = tangent - n * n.dot(tangent);
    const double len2 = p.squaredNorm();
    if (!(len2 > 1e-12 * tangent.squaredNorm())) return;
    s = p * (1.0 / std::sqrt(len2));
    t = n.cross(s);
  }
  Eigen::Vector3d toLocal(const Eigen::Vector3d& v) const { return {v.dot(s), v.dot(t), v.dot(n)}; }
  Eigen::Vector3d toWorld(const Eigen::Vector3d& v) const {
    return v.x() * s + v.y() * t + v.z() * n;
  }
};

// sin and cos of |x| <= pi/4 by their Taylor polynomials to x^9 and x^10:
// the remainders are below |x|^11 / 11! = 1.8e-9 and |x|^12 / 12! = 1.2e-10,
// far below float precision (the rays are cast in float), so this is exact
// for the renderer's purposes, unlike a cheap approximation; it costs a few
// multiply-adds where the libm call (sincosf) was ~3% of the integrator.
inline void sinCosQuarter(double x, double& s, double& c) {
  const double x2 = x * x;
  s = x * (1.0 + x2 * (-1.0 / 6 + x2 * (1.0 / 120 + x2 * (-1.0 / 5040 + x2 * (1.0 / 362880)))));
  c = 1.0 + x2 * (-0.5 +
                  x2 * (1.0 / 24 + x2 * (-1.0 / 720 + x2 * (1.0 / 40320 + x2 * (-1.0 / 3628800)))));
}

// Uniform point in the unit disc (Shirley-Chiu concentric map): returns
// (x, y). The angle is written as pi/4 (b/a) in the |a| > |b| wedges and as
// pi/2 - pi/4 (a/b) in the others, whose sin and cos swap, so that only
// angles in [-pi/4, pi/4] are needed.
// The wedge is chosen by selects, not a branch: the random point falls in
// either half at random, so a branch mispredicts half the time, and the
// renderer draws three disc points per camera sample (lens, projector
// aperture, visible normal). Same values as branching.
inline Eigen::Vector2d sampleUnitDisc(double u1, double u2) {
  const double a = 2.0 * u1 - 1.0, b = 2.0 * u2 - 1.0;
  if (a == 0 && b == 0) return {0, 0};
  const bool wide = a * a > b * b;  // |a| > |b|: the angle pi/4 (b/a)
  const double r = wide ? a : b, num = wide ? b : a;
  double s, c;
  sinCosQuarter((kPi / 4) * (num / r), s, c);
  // Otherwise pi/2 - pi/4 (a/b): cos(pi/2 - x) = sin x, sin(pi/2 - x) = cos x.
  const double x = wide ? c : s, y = wide ? s : c;
  return {r * x, r * y};
}

// Cosine-weighted hemisphere direction from two uniforms (Malley: the
// concentric disc point lifted onto the hemisphere).
inline Eigen::Vector3d sampleCosineHemisphere(double u1, double u2) {
  Eigen::Vector2d p = sampleUnitDisc(u1, u2);
  return {p.x(), p.y(), std::sqrt(std::max(0.0, 1.0 - p.squaredNorm()))};
}

}  // namespace projmark
