// Perspective distortion: the camera views the surface obliquely, so markers
// are foreshortened. Paper Fig. 4, from "reduced" on.
//
// clang-format off
// | key      | unit | default  | allowed     | when set                                            | off                                    |
// |----------|------|----------|-------------|-----------------------------------------------------|----------------------------------------|
// | tilt_deg | deg  | [0, 30]  | [0, 80]     | turns the camera about its x axis through its target| camera axis along the surface normal   |
// | roll_deg | deg  | [0, 360] | [-360, 360] | turns the camera about its optical axis             | no roll                                |
// clang-format on
// The target is the first part surface the optical axis meets (given the
// geometry), else the point at the camera's focus distance. Roll comes
// first, then tilt about the rolled x axis.
#include <optional>

#include <Eigen/Geometry>

#include "core/math.h"
#include "generator/effects/effect_table.h"
#include "renderer/scene_geometry.h"
#include "scenes/scene.h"

namespace projmark {
namespace {

// Turns the camera about the world point `pivot` by `rotation` (world frame).
void rotateCameraAbout(CameraModel& camera, const Eigen::Vector3d& pivot,
                       const Eigen::Matrix3d& rotation) {
  Transform turn = Transform::Identity();
  turn.linear() = rotation;
  turn.translation() = pivot - rotation * pivot;
  camera.worldFromCamera = turn * camera.worldFromCamera;
}

struct LookPoint {
  Eigen::Vector3d position;
  std::optional<Eigen::Vector3d> normal;  // facing the camera, if a surface was hit
};

LookPoint cameraLookPoint(const CameraModel& camera, const SceneGeometry* geometry) {
  const Eigen::Vector3d origin = camera.worldFromCamera.translation();
  const Eigen::Vector3d axis = camera.worldFromCamera.linear().col(2).normalized();
  if (geometry) {
    Ray ray;
    ray.origin = origin;
    ray.direction = axis;
    if (auto hit = geometry->intersect(ray)) return {hit->position, hit->shadingNormal};
  }
  return {origin + camera.focusDistanceM * axis, std::nullopt};
}

void apply(const EffectValues& v, Scene& scene, SensorParams&, const SceneGeometry* geometry) {
  const double tilt = v.tiltDeg.value_or(0), roll = v.rollDeg.value_or(0);
  if (tilt == 0 && roll == 0) return;
  CameraModel& cam = scene.camera;
  const Eigen::Vector3d pivot = cameraLookPoint(cam, geometry).position;
  const Eigen::Vector3d axis = cam.worldFromCamera.linear().col(2).normalized();
  rotateCameraAbout(cam, pivot, Eigen::AngleAxisd(roll * kDegToRad, axis).toRotationMatrix());
  const Eigen::Vector3d xAxis = cam.worldFromCamera.linear().col(0).normalized();
  rotateCameraAbout(cam, pivot, Eigen::AngleAxisd(tilt * kDegToRad, xAxis).toRotationMatrix());
}

// Turns the camera about the point it looks at until its axis is the
// surface normal there; unchanged if the axis meets no part.
void remove(Scene& scene, SensorParams&, const SceneGeometry* geometry) {
  std::optional<SceneGeometry> built;
  if (!geometry) geometry = &built.emplace(scene);
  CameraModel& cam = scene.camera;
  const LookPoint look = cameraLookPoint(cam, geometry);
  if (!look.normal) return;
  const Eigen::Vector3d axis = cam.worldFromCamera.linear().col(2).normalized();
  const Eigen::Matrix3d turn =
      Eigen::Quaterniond::FromTwoVectors(axis, -*look.normal).toRotationMatrix();
  rotateCameraAbout(cam, look.position, turn);
}

}  // namespace

const EffectDefinition& perspectiveEffect() {
  // clang-format off
  static const EffectDefinition def{
      Effect::Perspective, "perspective",
      {{"tilt_deg", "deg", &EffectRanges::tiltDeg, &EffectValues::tiltDeg, 0, 80, false,
        "turns the camera about its x axis through the point it looks at"},
       {"roll_deg", "deg", &EffectRanges::inPlaneRotationDeg, &EffectValues::rollDeg, -360, 360,
        false, "turns the camera about its optical axis"}},
      "",
      "camera axis along the surface normal (tilt 0), no roll",
      "the camera views the surface obliquely, so markers are foreshortened",
      "Effects.PerspectiveOffLooksAlongTheNormal, Effects.TiltTurnsTheCameraAboutItsTarget",
      apply, remove};
  // clang-format on
  return def;
}

}  // namespace projmark
