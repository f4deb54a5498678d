// Ambient dome: light arriving from every direction at infinity.
//
// clang-format off
// | name     | type   | unit       | default | meaning                                     |
// |----------|--------|------------|---------|---------------------------------------------|
// | radiance | number | W/(m^2 sr) | 0       | radiance at the horizon                     |
// | gradient | number | -          | 0       | [-1, 1]: L(d) = radiance max(0, 1 + g d.y), |
// |          |        |            |         | d the world direction toward the sky (+Y up)|
// clang-format on
//
// A Light (renderer/light.h) met by every ray that leaves the scene. The
// integrator does not sample it by next-event estimation: it is smooth and
// surrounds everything, so BSDF sampling alone has low variance. sample()
// (uniform over the sphere) serves estimates through the interface (tests).
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Core>

#include "renderer/bsdf.h"
#include "renderer/light.h"
#include "scenes/scene.h"

namespace projmark {

class DomeEmitter {
 public:
  static constexpr LightKind kKind = LightKind::Dome;

  explicit DomeEmitter(const DomeLight& d) : radiance_(d.radiance), gradient_(d.gradient) {}
  // `dir` unit, pointing away from the scene.
  double radiance(const Eigen::Vector3d& dir) const {
    return radiance_ * std::max(0.0, 1.0 + gradient_ * dir.y());
  }
  bool active() const { return radiance_ > 0; }

  bool sampledByNextEvent() const { return false; }
  bool reachableByRays() const { return active(); }

  LightSample sample(const Eigen::Vector3d& xo, double u1, double u2) const {
    const double z = 1.0 - 2.0 * u1, r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = 2.0 * kPi * u2;
    LightSample s;
    s.wi = {r * std::cos(phi), r * std::sin(phi), z};
    s.a = xo + s.wi;
    s.dist = s.dist2 = std::numeric_limits<double>::infinity();
    return s;
  }
  LightPoint arriving(const LightSample& s, const Eigen::Vector3d&) const { return along(s.wi); }
  double estimate(const LightPoint& lp, const LightSample&, double beta, double cosSurface,
                  double f, double pdfBsdf, double pick) const {
    const double pl = pick / (4.0 * kPi);
    return beta * lp.value * f * cosSurface * pl / (pl * pl + pdfBsdf * pdfBsdf);
  }
  // Every ray that meets nothing else: tMax = +inf.
  bool intersect(const Eigen::Vector3d&, const Eigen::Vector3d& d, double tMax,
                 LightPoint& out) const {
    if (tMax != std::numeric_limits<double>::infinity()) return false;
    out = along(d);
    return true;
  }
  double emitted(const LightPoint& lp) const { return lp.value; }
  double pdf(const LightPoint&, double pick) const { return pick / (4.0 * kPi); }

 private:
  LightPoint along(const Eigen::Vector3d& d) const {
    LightPoint lp;
    lp.dist = lp.dist2 = std::numeric_limits<double>::infinity();
    lp.cosLight = 1;
    lp.value = radiance(d);
    return lp;
  }

  double radiance_, gradient_;
};
static_assert(Light<DomeEmitter>);

}  // namespace projmark
