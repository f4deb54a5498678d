// Rectangular area lamp (ceiling light), one-sided, uniform radiance.
//
// | name     | type       | unit       | default    | meaning                              |
// |----------|------------|------------|------------|--------------------------------------|
// | pose     | pose       | m          | identity   | worldFromLamp; emits toward its +z   |
// | size_m   | [num, num] | m          | [0.5, 0.5] | width (x) and height (y)             |
// | radiance | number     | W/(m^2 sr) | 0          | emitted radiance                     |
// | power_w  | number     | W          | -          | alternative to radiance: L = P/(pi A)|
//
// Sampled by next-event estimation (uniform in area, pdf_w = r^2/(A cos)) and
// hit by BSDF-sampled rays (analytic ray-rectangle test), combined with the
// power heuristic. Lamps do not cast shadows onto parts (they are thin and
// usually far above them) and do not reflect.
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "scenes/scene.h"

namespace projmark {

class AreaLampEmitter {
 public:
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
  // Ray (o, d unit) against the emitting side; t along the ray if hit.
  bool intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double& t) const {
    double dn = d.dot(n_);
    if (dn >= 0) return false;  // back side or parallel
    t = (centre_ - o).dot(n_) / dn;
    if (!(t > 0)) return false;
    Eigen::Vector3d q = o + t * d - centre_;
    double a = q.dot(u_) / u_.squaredNorm(), b = q.dot(v_) / v_.squaredNorm();
    return std::abs(a) <= 0.5 && std::abs(b) <= 0.5;
  }

 private:
  Eigen::Vector3d centre_, u_, v_, n_;
  double area_, radiance_;
};

}  // namespace projmark
