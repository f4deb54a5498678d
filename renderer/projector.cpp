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
      fluxPerPixel_(m.powerW / (double(m.panelWidth) * double(m.panelHeight))) {}

Eigen::Vector3d ProjectorLight::lensPoint(double dx, double dy) const {
  double r = model_->apertureRadiusM;
  return worldFromProjector_ * Eigen::Vector3d(r * dx, r * dy, 0.0);
}

double ProjectorLight::panelTransmission(const Eigen::Vector2d& px) const {
  const ProjectorModel& m = *model_;
  if (!(px.x() >= 0 && px.y() >= 0 && px.x() < m.panelWidth && px.y() < m.panelHeight)) return 0;
  int i = static_cast<int>(px.x()), j = static_cast<int>(px.y());
  // The lit square is centred in the pixel.
  if (std::abs(px.x() - i - 0.5) > halfSide_ || std::abs(px.y() - j - 0.5) > halfSide_) return 0;
  double v = m.panel.empty() ? 1.0 : m.panel.at<float>(j, i);
  return (black_ + (1.0 - black_) * v) * invFill_;
}

ProjectorLight::Emission ProjectorLight::emission(const Eigen::Vector3d& aWorld,
                                                  const Eigen::Vector3d& xWorld) const {
  Emission e;
  Eigen::Vector3d a = projectorFromWorld_ * aWorld;
  Eigen::Vector3d x = projectorFromWorld_ * xWorld;
  Eigen::Vector3d ax = x - a;
  if (ax.z() <= 0) return e;
  e.cosTheta = ax.z() / ax.norm();
  // Where the ray a -> x crosses the focus plane, and that point's chief ray.
  double zf = model_->focusDistanceM;
  Eigen::Vector3d p = a + ax * ((zf - a.z()) / ax.z());
  double dx = p.x() / zf, dy = p.y() / zf;
  e.panelPx = {focal_ * dx + cx_, focal_ * dy + cy_};
  double t = panelTransmission(e.panelPx);
  if (t <= 0) return e;
  double cos2 = 1.0 / (1.0 + dx * dx + dy * dy);
  double cos3 = cos2 * std::sqrt(cos2);
  e.intensity = fluxPerPixel_ * t * focal_ * focal_ / cos3;
  return e;
}

bool ProjectorLight::intersectAperture(const Eigen::Vector3d& oWorld, const Eigen::Vector3d& dWorld,
                                       double& t) const {
  double r = model_->apertureRadiusM;
  if (r <= 0) return false;
  Eigen::Vector3d o = projectorFromWorld_ * oWorld;
  Eigen::Vector3d d = projectorFromWorld_.linear() * dWorld;
  if (d.z() >= 0 || o.z() <= 0) return false;  // only light leaving the front of the lens
  t = -o.z() / d.z();
  Eigen::Vector3d h = o + t * d;
  return h.x() * h.x() + h.y() * h.y() <= r * r;
}

}  // namespace projmark
