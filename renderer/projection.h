// Camera and projector projections: world point -> image / panel pixel, and
// pixel -> world ray. They share the conventions of scenes/scene.h: camera
// pixel centres at integer coordinates (OpenCV), panel pixel i covering
// [i, i+1). The renderer generates rays with these, so a rendered point lands
// where these functions (and cv::projectPoints with cameraMatrix() and
// distCoeffs()) put it.
#pragma once

#include <optional>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "renderer/scene_geometry.h"
#include "scenes/scene.h"

namespace projmark {

// OpenCV camera matrix [fx 0 cx; 0 fy cy; 0 0 1] and distCoeffs (k1 k2 p1 p2 k3).
cv::Matx33d cameraMatrix(const CameraModel& camera);
cv::Mat distCoeffs(const CameraModel& camera);

// World point -> distorted image pixel coordinates; nullopt if the point is
// not in front of the camera (z <= 0). The result may lie outside the image.
std::optional<Eigen::Vector2d> projectToImage(const CameraModel& camera,
                                              const Eigen::Vector3d& world);
// Image pixel coordinates -> the chief ray (through the lens centre), world
// frame, unit direction. Distortion is inverted so that projectToImage of any
// point on the ray returns `px`.
Ray cameraRay(const CameraModel& camera, const Eigen::Vector2d& px);

// World point -> continuous panel coordinates through the projector's lens
// centre (no distortion); nullopt if not in front (z <= 0). May lie outside
// the panel.
std::optional<Eigen::Vector2d> projectToPanel(const ProjectorModel& projector,
                                              const Eigen::Vector3d& world);
// Panel coordinates -> world ray from the lens centre, unit direction.
Ray panelRay(const ProjectorModel& projector, const Eigen::Vector2d& panelPx);
bool insidePanel(const ProjectorModel& projector, const Eigen::Vector2d& panelPx);

}  // namespace projmark
