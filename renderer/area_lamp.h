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
// hit by camera and BSDF-sampled rays, combined with the power heuristic. The
// lamp is a quad in the traced Embree scene (renderer/trace_scene.h), so it
// occludes from both sides; its back (the housing) is black and it does not
// reflect.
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

 private:
  Eigen::Vector3d centre_, u_, v_, n_;
  double area_, radiance_;
};

}  // namespace projmark
