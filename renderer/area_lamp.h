// Rectangular area lamp (ceiling light), one-sided, uniform radiance.
//
// clang-format off
// | name     | type       | unit       | default    | meaning                              |
// |----------|------------|------------|------------|--------------------------------------|
// | pose     | pose       | m          | identity   | worldFromLamp; emits toward its +z   |
// | size_m   | [num, num] | m          | [0.5, 0.5] | width (x) and height (y)             |
// | radiance | number     | W/(m^2 sr) | 0          | emitted radiance                     |
// | power_w  | number     | W          | -          | alternative to radiance: L = P/(pi A)|
// clang-format on
//
// A Light (renderer/light.h): sampled uniformly in area by next-event
// estimation (solid-angle pdf r^2 / (A cos_l)) and met by camera and
// BSDF-sampled rays, combined with the power heuristic. The lamp is a quad in
// the traced Embree scene (renderer/trace_scene.h), so it occludes from both
// sides; its back (the housing) is black and it does not reflect.
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Core>

#include "renderer/light.h"
#include "scenes/scene.h"

namespace projmark {

class AreaLampEmitter {
 public:
  static constexpr LightKind kKind = LightKind::Lamp;

  explicit AreaLampEmitter(const AreaLamp& l)
      : centre_(l.worldFromLamp.translation()),
        u_(l.worldFromLamp.linear().col(0) * l.widthM),
        v_(l.worldFromLamp.linear().col(1) * l.heightM),
        n_(l.worldFromLamp.linear().col(2)),
        area_(l.widthM * l.heightM),
        radiance_(l.radiance) {}

  double radiance() const { return radiance_; }
  double area() const { return area_; }
  const Eigen::Vector3d& normal() const { return n_; }
  // Point for uniforms (s, t) in [0,1)^2.
  Eigen::Vector3d point(double s, double t) const {
    return centre_ + (s - 0.5) * u_ + (t - 0.5) * v_;
  }

  bool sampledByNextEvent() const { return radiance_ > 0; }
  bool reachableByRays() const { return radiance_ > 0; }

  LightSample sample(const Eigen::Vector3d& xo, double u1, double u2) const {
    return towardPoint(point(u1, u2), xo);
  }
  LightPoint arriving(const LightSample& s, const Eigen::Vector3d&) const {
    return along(s.wi, s.dist, s.dist2);
  }
  // L f cos / p_l times the power heuristic's p_l^2 / (p_l^2 + pb^2), with
  // p_l = pick r^2 / (A cos_l): p_l / (p_l^2 + pb^2) = t s / (t^2 + (pb s)^2)
  // with t = pick r^2, s = A cos_l.
  double estimate(const LightPoint& lp, const LightSample& s, double beta, double cosSurface,
                  double f, double pdfBsdf, double pick) const {
    const double t = pick * s.dist2, sArea = area_ * lp.cosLight, pbs = pdfBsdf * sArea;
    const double wOverPl = t * sArea / (t * t + pbs * pbs);
    return beta * radiance_ * f * cosSurface * wOverPl;
  }

  // The quad, from either side (the back emits nothing).
  bool intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double tMax,
                 LightPoint& out) const {
    const double dn = d.dot(n_);
    if (dn == 0) return false;
    const double t = (centre_ - o).dot(n_) / dn;
    if (!(t > 0 && t < tMax)) return false;
    const Eigen::Vector3d q = o + t * d - centre_;
    if (std::abs(q.dot(u_)) > 0.5 * u_.squaredNorm() ||
        std::abs(q.dot(v_)) > 0.5 * v_.squaredNorm())
      return false;
    out = hitAt(d, t);
    return true;
  }
  // A ray along d (unit) that met the lamp at distance t (the integrator's
  // come from the traced scene).
  LightPoint hitAt(const Eigen::Vector3d& d, double t) const { return along(d, t, t * t); }
  double emitted(const LightPoint& lp) const { return lp.value; }
  double pdf(const LightPoint& lp, double pick) const {
    return pick * lp.dist * lp.dist / (area_ * lp.cosLight);
  }

  // One-sample selection's weight from surface point x (normal ng): radiance
  // x area over the squared distance to the centre (clamped at the area, so
  // that a point next to the lamp does not take all); 0 only where the lamp
  // cannot light x at all (x behind its emitting plane, or every corner
  // below x's tangent plane), so the selection stays unbiased.
  double selectionWeight(const Eigen::Vector3d& x, const Eigen::Vector3d& ng) const {
    if (!(radiance_ > 0)) return 0;
    const Eigen::Vector3d c = point(0.5, 0.5);
    if ((x - c).dot(n_) <= 0) return 0;
    bool above = false;
    for (double s : {0.0, 1.0})
      for (double t : {0.0, 1.0}) above = above || (point(s, t) - x).dot(ng) > 0;
    if (!above) return 0;
    return radiance_ * area_ / std::max((c - x).squaredNorm(), area_);
  }

 private:
  // Light travelling along -d (d from the point toward the lamp), d unit.
  LightPoint along(const Eigen::Vector3d& d, double dist, double dist2) const {
    LightPoint lp;
    lp.dist = dist;
    lp.dist2 = dist2;
    lp.cosLight = -d.dot(n_);
    lp.value = lp.cosLight > 0 ? radiance_ : 0.0;
    return lp;
  }

  Eigen::Vector3d centre_, u_, v_, n_;
  double area_, radiance_;
};
static_assert(Light<AreaLampEmitter>);

}  // namespace projmark
