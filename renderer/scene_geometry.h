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

class TraceScene;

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

  // The flat traced scene of these parts and these lamps (TraceScene): taken
  // from a cache of the last kTraceSceneCacheSize lamp geometries, or built
  // (and cached) when none matches. Why: the generator renders each frame
  // several times with the same lamps (power probe, main render, the class
  // windows), and on the door each build costs ~50 ms. Lamps match when
  // their triangle vertices (TraceScene::lampVertices) are equal bit for
  // bit: their power does not enter the BVH. Thread-safe; the build runs
  // outside the lock (two renders may then build the same lamps at once;
  // one result is kept). `built`, if given, says whether this call built it.
  std::shared_ptr<const TraceScene> traceScene(const std::vector<AreaLamp>& lamps,
                                               bool* built = nullptr) const;
  // Bounded memory: each entry holds one BVH over every part (a few MB for
  // the door's 51 k triangles). Three covers the generator's two items in flight
  // with one to spare while one item moves on to its next frame.
  static constexpr std::size_t kTraceSceneCacheSize = 3;

 private:
  struct TraceCache;
  std::shared_ptr<Impl> impl_;
  std::unique_ptr<TraceCache> cache_;
};

}  // namespace projmark
