#include "generator/clutter.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include <Eigen/Geometry>

#include "core/math.h"
#include "generator/frame_recipe.h"
#include "renderer/mesh.h"
#include "renderer/projection.h"

namespace projmark {

namespace {

enum class ObjectKind { Box, Cylinder, Label };

const char* kindName(ObjectKind k) {
  switch (k) {
    case ObjectKind::Box:
      return "box";
    case ObjectKind::Cylinder:
      return "cylinder";
    case ObjectKind::Label:
      return "label";
  }
  return "?";
}

// One object, fully drawn before it is placed (so a failed placement leaves
// the stream where a successful one would).
struct Object {
  ObjectKind kind = ObjectKind::Box;
  Eigen::Vector3d sides = Eigen::Vector3d::Zero();  // x, y footprint; z along the normal; m
  double yaw = 0;
  bool metal = false;
  Material material;
  nlohmann::json materialJson;
};

Object drawObject(const ClutterSpec& spec, Rng& rng) {
  Object o;
  const double u = rng.uniform();
  o.kind = u < spec.labelFraction                           ? ObjectKind::Label
           : u < spec.labelFraction + spec.cylinderFraction ? ObjectKind::Cylinder
                                                            : ObjectKind::Box;
  const double longest = spec.sizeMm.sample(rng) * 1e-3;
  const double a1 = spec.aspect.sample(rng), a2 = spec.aspect.sample(rng);
  const double thickness = rng.uniform(0.5e-3, 1.5e-3);
  const bool tall = rng.uniform() < 0.5;
  switch (o.kind) {
    case ObjectKind::Box:
      o.sides = {longest, longest * a1, longest * a2};
      break;
    case ObjectKind::Cylinder:
      // Plugs and caps (flat) or pins and bolts (tall): the longest side is
      // the diameter or the height.
      o.sides = tall ? Eigen::Vector3d(longest * a1, longest * a1, longest)
                     : Eigen::Vector3d(longest, longest, longest * a1);
      break;
    case ObjectKind::Label:
      o.sides = {longest, longest * a1, thickness};
      break;
  }
  o.yaw = rng.uniform(0, 2 * kPi);
  o.metal = o.kind != ObjectKind::Label && rng.uniform() < spec.metalFraction;
  // Both materials' numbers are drawn, so the stream does not depend on which.
  const double albedo = spec.albedo.sample(rng);
  const double weight = rng.uniform(0, 0.3), paintAlpha = rng.uniform(0.1, 0.5);
  const double metalAlpha = rng.uniform(0.05, 0.4), f0 = rng.uniform(0.5, 0.95);
  if (o.metal) {
    o.material = ConductorMaterial{metalAlpha, f0};
    o.materialJson = {{"type", "conductor"}, {"roughness", round4(metalAlpha)}, {"f0", round4(f0)}};
  } else {
    o.material = DiffuseSpecularMaterial{albedo, weight, paintAlpha, 0.9};
    o.materialJson = {{"type", "diffuse_specular"},
                      {"albedo", round4(albedo)},
                      {"specular_weight", round4(weight)},
                      {"roughness", round4(paintAlpha)}};
  }
  return o;
}

nlohmann::json vec(const Eigen::Vector3d& v) {
  return {round4(v.x()), round4(v.y()), round4(v.z())};
}

}  // namespace

bool clutterAppliesTo(const ClutterSpec& spec, SetKind set) {
  if (!spec.enabled) return false;
  switch (set) {
    case SetKind::Positives:
      return spec.positives;
    case SetKind::Negatives:
      return spec.negatives;
    case SetKind::Validation:
      return spec.validation;
    case SetKind::Test:
      return spec.test;
  }
  return false;
}

nlohmann::json addClutter(const ClutterSpec& spec, const SceneGeometry& geo,
                          const std::vector<ClutterKeepClear>& keepClear, Scene& scene, Rng& rng) {
  nlohmann::json record = nlohmann::json::array();
  const int n = std::max(0, static_cast<int>(std::lround(spec.objects.sample(rng))));
  const CameraModel& cam = scene.camera;
  const Eigen::Vector3d camPos = cam.worldFromCamera.translation();
  for (int i = 0; i < n; ++i) {
    const Object o = drawObject(spec, rng);
    const double reach = 0.5 * o.sides.norm();  // the object's bounding radius, m
    for (int attempt = 0; attempt < 16; ++attempt) {
      const Eigen::Vector2d px(rng.uniform(0, cam.width), rng.uniform(0, cam.height));
      const std::optional<Hit> hit = geo.intersect(cameraRay(cam, px));
      if (!hit) continue;
      const double radiusPx = reach * cam.fxPx() / std::max(1e-6, (hit->position - camPos).norm());
      bool clear = true;
      for (const ClutterKeepClear& k : keepClear)
        clear = clear && (px - k.centerPx).norm() > 3 * k.radiusPx + radiusPx;
      if (!clear) continue;
      // Standing on the surface: z along the normal (facing the camera), x
      // turned by the yaw; sunk 0.2 mm so a curved surface leaves no gap.
      const Eigen::Vector3d z = hit->geometricNormal;
      const Eigen::Vector3d any =
          std::abs(z.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
      const Eigen::Vector3d x0 = z.cross(any).normalized(), y0 = z.cross(x0);
      const Eigen::Vector3d x = std::cos(o.yaw) * x0 + std::sin(o.yaw) * y0;
      Transform pose = Transform::Identity();
      pose.linear().col(0) = x;
      pose.linear().col(1) = z.cross(x);
      pose.linear().col(2) = z;
      const double sink = std::min(2e-4, 0.25 * o.sides.z());
      pose.translation() = hit->position + (0.5 * o.sides.z() - sink) * z;
      Part p;
      p.name = std::string("clutter_") + kindName(o.kind) + "_" + std::to_string(i);
      p.mesh = std::make_shared<const TriangleMesh>(
          o.kind == ObjectKind::Cylinder ? makeCylinderMesh(0.5 * o.sides.x(), o.sides.z())
                                         : makeBoxMesh(o.sides.x(), o.sides.y(), o.sides.z()));
      p.worldFromPart = pose;
      p.material = o.material;
      scene.parts.push_back(std::move(p));
      record.push_back({{"kind", kindName(o.kind)},
                        {"size_mm", vec(o.sides * 1e3)},
                        {"position_m", vec(pose.translation())},
                        {"normal", vec(z)},
                        {"on", scene.parts.at(static_cast<std::size_t>(hit->part)).name},
                        {"material", o.materialJson}});
      break;
    }
  }
  return record;
}

}  // namespace projmark
