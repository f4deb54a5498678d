#include "renderer/distortion.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include <Eigen/LU>

#include "core/json_reader.h"

namespace projmark {

BrownConrady BrownConrady::fromJson(const JsonReader& r) {
  BrownConrady k;
  k.k1 = r.number("k1", 0.0);
  k.k2 = r.number("k2", 0.0);
  k.k3 = r.number("k3", 0.0);
  k.p1 = r.number("p1", 0.0);
  k.p2 = r.number("p2", 0.0);
  r.finish();
  return k;
}

Eigen::Vector2d distortNormalized(const Eigen::Vector2d& xy, const BrownConrady& k) {
  const double x = xy.x(), y = xy.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k.k1 + r2 * (k.k2 + r2 * k.k3));
  return {x * radial + 2.0 * k.p1 * x * y + k.p2 * (r2 + 2.0 * x * x),
          y * radial + k.p1 * (r2 + 2.0 * y * y) + 2.0 * k.p2 * x * y};
}

Eigen::Matrix2d distortJacobian(const Eigen::Vector2d& xy, const BrownConrady& k) {
  const double x = xy.x(), y = xy.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k.k1 + r2 * (k.k2 + r2 * k.k3));
  // d(radial)/d(r2), and d(r2)/dx = 2x, d(r2)/dy = 2y.
  const double dRadial = k.k1 + r2 * (2.0 * k.k2 + 3.0 * r2 * k.k3);
  Eigen::Matrix2d j;
  j(0, 0) = radial + x * dRadial * 2.0 * x + 2.0 * k.p1 * y + k.p2 * 6.0 * x;
  j(0, 1) = x * dRadial * 2.0 * y + 2.0 * k.p1 * x + k.p2 * 2.0 * y;
  j(1, 0) = y * dRadial * 2.0 * x + k.p1 * 2.0 * x + 2.0 * k.p2 * y;
  j(1, 1) = radial + y * dRadial * 2.0 * y + k.p1 * 6.0 * y + 2.0 * k.p2 * x;
  return j;
}

Eigen::Vector2d undistortNormalized(const Eigen::Vector2d& xyDistorted, const BrownConrady& k) {
  if (k.isIdentity()) return xyDistorted;
  // Newton on f(x) = distort(x) - target, started at the target: for lenses
  // whose distortion is a small perturbation this converges quadratically in a
  // handful of steps. A step is halved while it does not reduce the residual,
  // which keeps it stable near the edge of strongly barrel-distorted fields.
  Eigen::Vector2d x = xyDistorted;
  Eigen::Vector2d f = distortNormalized(x, k) - xyDistorted;
  const double tolerance = 1e-14 * std::max(1.0, xyDistorted.norm());
  for (int it = 0; it < 100 && f.norm() > tolerance; ++it) {
    const Eigen::Matrix2d j = distortJacobian(x, k);
    const double det = j.determinant();
    if (!(std::abs(det) > 1e-300)) break;
    Eigen::Vector2d step = j.inverse() * f;
    double t = 1.0;
    Eigen::Vector2d next = x - step;
    Eigen::Vector2d fNext = distortNormalized(next, k) - xyDistorted;
    while (fNext.norm() >= f.norm() && t > 1e-6) {
      t *= 0.5;
      next = x - t * step;
      fNext = distortNormalized(next, k) - xyDistorted;
    }
    if (fNext.norm() >= f.norm()) break;
    x = next;
    f = fNext;
  }
  if (!(f.norm() <= 1e-10)) {
    std::ostringstream msg;
    msg << "undistortNormalized: no convergence at (" << xyDistorted.x() << ", " << xyDistorted.y()
        << "), residual " << f.norm() << " (the distortion model is not invertible there)";
    throw std::runtime_error(msg.str());
  }
  return x;
}

}  // namespace projmark
