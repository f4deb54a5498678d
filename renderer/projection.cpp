#include "renderer/projection.h"

#include <cmath>

#include "renderer/distortion.h"

namespace projmark {

namespace {
BrownConrady toBrownConrady(const LensDistortion& d) {
  return {d.k1, d.k2, d.k3, d.p1, d.p2};
}
}  // namespace

cv::Matx33d cameraMatrix(const CameraModel& c) {
  return {c.fxPx(), 0.0, c.cxPx(), 0.0, c.fyPx(), c.cyPx(), 0.0, 0.0, 1.0};
}

cv::Mat distCoeffs(const CameraModel& c) {
  const LensDistortion& d = c.distortion;
  return (cv::Mat_<double>(1, 5) << d.k1, d.k2, d.p1, d.p2, d.k3);
}

std::optional<Eigen::Vector2d> projectToImage(const CameraModel& c, const Eigen::Vector3d& world) {
  Eigen::Vector3d p = c.worldFromCamera.inverse() * world;
  if (p.z() <= 0) return std::nullopt;
  Eigen::Vector2d xy(p.x() / p.z(), p.y() / p.z());
  if (!c.distortion.isIdentity()) xy = distortNormalized(xy, toBrownConrady(c.distortion));
  return Eigen::Vector2d(c.fxPx() * xy.x() + c.cxPx(), c.fyPx() * xy.y() + c.cyPx());
}

Ray cameraRay(const CameraModel& c, const Eigen::Vector2d& px) {
  Eigen::Vector2d xy((px.x() - c.cxPx()) / c.fxPx(), (px.y() - c.cyPx()) / c.fyPx());
  if (!c.distortion.isIdentity()) xy = undistortNormalized(xy, toBrownConrady(c.distortion));
  Ray r;
  r.origin = c.worldFromCamera.translation();
  r.direction = (c.worldFromCamera.linear() * Eigen::Vector3d(xy.x(), xy.y(), 1.0)).normalized();
  return r;
}

std::optional<Eigen::Vector2d> projectToPanel(const ProjectorModel& p,
                                              const Eigen::Vector3d& world) {
  Eigen::Vector3d q = p.worldFromProjector.inverse() * world;
  if (q.z() <= 0) return std::nullopt;
  double f = p.focalPx();
  return Eigen::Vector2d(f * q.x() / q.z() + p.cxPx(), f * q.y() / q.z() + p.cyPx());
}

Ray panelRay(const ProjectorModel& p, const Eigen::Vector2d& panelPx) {
  double f = p.focalPx();
  Eigen::Vector3d d((panelPx.x() - p.cxPx()) / f, (panelPx.y() - p.cyPx()) / f, 1.0);
  Ray r;
  r.origin = p.worldFromProjector.translation();
  r.direction = (p.worldFromProjector.linear() * d).normalized();
  return r;
}

bool insidePanel(const ProjectorModel& p, const Eigen::Vector2d& px) {
  return px.x() >= 0 && px.y() >= 0 && px.x() < p.panelWidth && px.y() < p.panelHeight;
}

}  // namespace projmark
