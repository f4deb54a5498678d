#include "renderer/projector.h"

#include <cmath>

namespace projmark {

ProjectorLight::ProjectorLight(const ProjectorModel& m)
    : model_(&m),
      worldFromProjector_(m.worldFromProjector),
      projectorFromWorld_(m.worldFromProjector.inverse()),
      focal_(m.focalPx()),
      cx_(m.cxPx()),
      cy_(m.cyPx()),
      black_(1.0 / m.contrastRatio),
      invFill_(1.0 / m.fillFactor),
      halfSide_(0.5 * std::sqrt(m.fillFactor)),
      fluxPerPixel_(m.powerW / (double(m.panelWidth) * double(m.panelHeight))),
      invFocus_(1.0 / m.focusDistanceM) {
  grid_.width = m.panelWidth;
  grid_.height = m.panelHeight;
  grid_.values = m.panel.empty() ? nullptr : &m.panel;
  grid_.blackLevel = black_;
  grid_.halfSide = halfSide_;
  grid_.invFill = invFill_;
}

// The panel position of x seen from lens point a (projector frame) is
// focal (a_xy / z_f + (x - a)_xy k / (x - a)_z) + c with k = 1 - a_z / z_f
// (emission()); its Jacobian in x at fixed a is
//   focal k / dz [[1, 0, -dx / dz], [0, 1, -dy / dz]],   (dx, dy, dz) = x - a.
// `a` and `ax` = x - a in the projector's frame, ax.z() > 0; `panelPx` the
// panel position of x.
PanelParallelogram ProjectorLight::parallelogram(const Eigen::Vector3d& a,
                                                 const Eigen::Vector3d& ax,
                                                 const Eigen::Vector2d& panelPx,
                                                 const PixelFootprint& fp) const {
  const double invZ = 1.0 / ax.z();
  const double s = focal_ * (1.0 - a.z() * invFocus_) * invZ;
  const double gx = ax.x() * invZ, gy = ax.y() * invZ;
  const auto& r = projectorFromWorld_.linear();
  auto map = [&](const Eigen::Vector3d& dWorld) {
    const Eigen::Vector3d d = r * dWorld;
    return Eigen::Vector2d(s * (d.x() - gx * d.z()), s * (d.y() - gy * d.z()));
  };
  PanelParallelogram p;
  p.e1 = map(fp.dpdx);
  p.e2 = map(fp.dpdy);
  // The pixel's centre: the sample sits at offset (ox, oy) pixels from it.
  p.centre = panelPx - fp.offset.x() * p.e1 - fp.offset.y() * p.e2;
  return p;
}

PanelParallelogram ProjectorLight::panelFootprint(const Eigen::Vector3d& aWorld,
                                                  const Eigen::Vector3d& xWorld,
                                                  const PixelFootprint& fp) const {
  const Eigen::Vector3d a = projectorFromWorld_ * aWorld;
  const Eigen::Vector3d ax = projectorFromWorld_ * xWorld - a;
  return parallelogram(a, ax, emission(aWorld, xWorld).panelPx, fp);
}

ProjectorLight::Emission ProjectorLight::emissionOverFootprint(const Eigen::Vector3d& aWorld,
                                                               const Eigen::Vector3d& xWorld,
                                                               const PixelFootprint& fp,
                                                               bool* pointed) const {
  Emission e;
  const Eigen::Vector3d a = projectorFromWorld_ * aWorld;
  const Eigen::Vector3d ax = projectorFromWorld_ * xWorld - a;
  if (ax.z() <= 0) return e;
  const double invZ = 1.0 / ax.z();
  e.cosTheta = ax.z() / ax.norm();
  const double toFocus = (1.0 - a.z() * invFocus_) * invZ;
  const double dx = a.x() * invFocus_ + ax.x() * toFocus;
  const double dy = a.y() * invFocus_ + ax.y() * toFocus;
  e.panelPx = {focal_ * dx + cx_, focal_ * dy + cy_};
  const PanelParallelogram p = parallelogram(a, ax, e.panelPx, fp);
  const double area = p.area();
  double t;
  if (!(area > 0) || !(footprintSpan(p) <= kMaxFootprintCells)) {  // NaN and inf too
    if (pointed) *pointed = true;
    t = panelTransmission(e.panelPx, e.blackOnly);
  } else {
    const FootprintMean m = meanOverParallelogram(grid_, p);
    t = m.transmission;
    e.blackOnly = m.blackOnly;
  }
  if (t <= 0) return e;
  const double q = 1.0 + dx * dx + dy * dy;
  e.intensity = fluxPerPixel_ * t * focal_ * focal_ * (q * std::sqrt(q));
  return e;
}

}  // namespace projmark
