// Ambient dome: light arriving from every direction at infinity.
//
// | name     | type   | unit       | default | meaning                                     |
// |----------|--------|------------|---------|---------------------------------------------|
// | radiance | number | W/(m^2 sr) | 0       | radiance at the horizon                     |
// | gradient | number | -          | 0       | [-1, 1]: L(d) = radiance max(0, 1 + g d.y), |
// |          |        |            |         | d the world direction toward the sky (+Y up)|
//
// Reached by BSDF-sampled rays that leave the scene (no light sampling: it is
// smooth and surrounds everything, so BSDF sampling has low variance).
#pragma once

#include <algorithm>

#include <Eigen/Core>

#include "scenes/scene.h"

namespace projmark {

class DomeEmitter {
 public:
  explicit DomeEmitter(const DomeLight& d) : radiance_(d.radiance), gradient_(d.gradient) {}
  // `dir` unit, pointing away from the scene.
  double radiance(const Eigen::Vector3d& dir) const {
    return radiance_ * std::max(0.0, 1.0 + gradient_ * dir.y());
  }
  bool active() const { return radiance_ > 0; }

 private:
  double radiance_, gradient_;
};

}  // namespace projmark
