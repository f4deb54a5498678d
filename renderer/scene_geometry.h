// Ray casting against the loaded parts of a scene: the geometry the
// integrator, the placement code and the generator share. Built once per set
// of parts; thread-safe for queries.
#pragma once

#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "scenes/scene.h"

struct RTCSceneTy;  // Embree's scene handle (RTCScene), for the benchmark

namespace projmark {

struct Ray {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  // need not be unit length
  double tMin = 0.0;
  double tMax = std::numeric_limits<double>::infinity();  // in units of |direction|
};

struct Hit {
  double t = 0;                     // ray parameter of the hit
  Eigen::Vector3d position;         // world
  Eigen::Vector3d geometricNormal;  // world, unit, facing the ray origin
  Eigen::Vector3d shadingNormal;    // world, unit, interpolated, same side as geometricNormal
  int part = -1;                    // index into Scene::parts
  unsigned primitive = 0;           // triangle index within the part
};

class SceneGeometry {
 public:
  // Loads every part's glTF (InputError naming the part and file if it fails)
  // and builds the acceleration structure.
  explicit SceneGeometry(const Scene& scene);
  ~SceneGeometry();
  SceneGeometry(SceneGeometry&&) noexcept;
  SceneGeometry& operator=(SceneGeometry&&) noexcept;
  SceneGeometry(const SceneGeometry&) = delete;
  SceneGeometry& operator=(const SceneGeometry&) = delete;

  std::optional<Hit> intersect(const Ray& ray) const;
  // True if anything blocks the open segment between a and b (the ends are
  // excluded by a small relative epsilon, so surface points can be passed).
  bool occluded(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const;
  // True if anything blocks the ray within (tMin, tMax).
  bool occluded(const Ray& ray) const;

  std::size_t triangleCount() const;
  Eigen::AlignedBox3d bounds() const;  // world bounds of all parts

  // For the integrator and the benchmark (renderer/scene_geometry_impl.h).
  struct Impl;
  const Impl& impl() const { return *impl_; }
  // Shared ownership for what must outlive this object (a TraceScene kept by
  // a benchmark's ray log).
  std::shared_ptr<const Impl> sharedImpl() const { return impl_; }
  RTCSceneTy* embreeScene() const;

 private:
  std::shared_ptr<Impl> impl_;
};

}  // namespace projmark
