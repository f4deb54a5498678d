// Small scenes built in code for the renderer's physics tests.
#pragma once

#include <memory>

#include "core/math.h"
#include "renderer/mesh.h"
#include "scenes/scene.h"

namespace projmark::testing {

inline Transform lookAtTransform(const Eigen::Vector3d& from, const Eigen::Vector3d& to,
                                 const Eigen::Vector3d& up = Eigen::Vector3d::UnitY()) {
  Transform t = Transform::Identity();
  t.linear() = worldFromLookAt(to - from, up).value();
  t.translation() = from;
  return t;
}

// A pinhole camera at `from` looking at `to`, square pixels, w x h, with the
// given horizontal field of view.
inline CameraModel pinholeCamera(const Eigen::Vector3d& from, const Eigen::Vector3d& to, int w,
                                 int h, double hfovDeg) {
  CameraModel c;
  c.worldFromCamera = lookAtTransform(from, to);
  c.width = w;
  c.height = h;
  c.sensorWidthMm = 36.0;
  c.sensorHeightMm = 36.0 * h / w;
  c.focalLengthMm = 18.0 / std::tan(0.5 * hfovDeg * kPi / 180.0);
  c.fNumber = 0;  // pinhole
  return c;
}

inline Part meshPart(const TriangleMesh& mesh, const Transform& pose, const Material& m) {
  Part p;
  p.name = "test";
  p.mesh = std::make_shared<TriangleMesh>(mesh);
  p.worldFromPart = pose;
  p.material = m;
  return p;
}

// A projector with a uniform panel value.
inline ProjectorModel uniformProjector(const Transform& pose, double value, double fillFactor,
                                       double apertureRadius) {
  ProjectorModel p;
  p.worldFromProjector = pose;
  p.fillFactor = fillFactor;
  p.apertureRadiusM = apertureRadius;
  p.clearPanel();
  p.panel.setTo(value);
  return p;
}

}  // namespace projmark::testing
