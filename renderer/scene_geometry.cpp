// The one owning wrapper around Embree: device, error callback, one triangle
// geometry per part, commit, queries. Lifecycle (Embree tutorials/minimal):
// rtcNewDevice -> rtcNewScene -> rtcNewGeometry + buffers -> rtcCommitGeometry
// -> rtcAttachGeometry -> rtcReleaseGeometry -> rtcCommitScene; released in
// reverse order by the destructor.
#include "renderer/scene_geometry_impl.h"

#include <cmath>
#include <deque>
#include <mutex>
#include <stdexcept>
#include <string>

#include "core/error.h"
#include "renderer/trace_scene.h"

namespace projmark {

namespace {

struct ErrorSink {
  std::mutex mutex;
  std::string message;
};

void embreeError(void* user, RTCError code, const char* str) {
  auto* sink = static_cast<ErrorSink*>(user);
  std::lock_guard lock(sink->mutex);
  if (sink->message.empty())
    sink->message = "Embree error " + std::to_string(int(code)) + ": " + (str ? str : "");
}

ErrorSink& errorSink() {
  static ErrorSink sink;
  return sink;
}

void throwIfEmbreeFailed() {
  ErrorSink& sink = errorSink();
  std::lock_guard lock(sink.mutex);
  if (!sink.message.empty()) {
    std::string m = std::move(sink.message);
    sink.message.clear();
    throw std::runtime_error(m);
  }
}

}  // namespace

SceneGeometry::Impl::Impl(const Scene& scene) {
  // Single rays trace ~15% faster on the AVX2 path than on AVX-512 on this
  // kind of machine (DESIGN.md); fall back to the default if unavailable.
  device = rtcNewDevice("isa=avx2");
  if (!device) device = rtcNewDevice(nullptr);
  if (!device) throw std::runtime_error("cannot create the Embree device");
  rtcSetDeviceErrorFunction(device, embreeError, &errorSink());
  // The destructor does not run when the constructor throws (a missing or bad
  // part), so the handles made so far are released here before rethrowing.
  RTCGeometry geom = nullptr;
  try {
    rtc = rtcNewScene(device);
    rtcSetSceneBuildQuality(rtc, RTC_BUILD_QUALITY_HIGH);
    meshes.reserve(scene.parts.size());
    for (std::size_t i = 0; i < scene.parts.size(); ++i) {
      const Part& part = scene.parts[i];
      TriangleMesh mesh;
      if (part.mesh) {
        mesh = *part.mesh;
      } else {
        try {
          mesh = loadGltfMesh(part.gltf);
        } catch (const InputError& e) {
          throw InputError("part \"" + part.name + "\": " + e.what());
        }
      }
      std::shared_ptr<const GltfSurface> surface;
      if (std::holds_alternative<GltfMaterialRef>(part.material)) {
        const std::string what = "part \"" + part.name + "\": material \"gltf\": ";
        if (part.gltf.empty()) throw InputError(what + "the part has no glTF file");
        try {
          surface = std::make_shared<GltfSurface>(loadGltfPbr(part.gltf));
        } catch (const InputError& e) {
          throw InputError(what + e.what());
        }
        if (surface->textured() && mesh.uvs.empty())
          throw InputError(what + part.gltf.string() +
                           ": the material has textures but the mesh has no TEXCOORD_0");
      }
      surfaces.push_back(std::move(surface));
      transformMesh(mesh, part.worldFromPart, part.scale);
      geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
      auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0,
                                                            RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                            mesh.positions.size()));
      auto* idx = static_cast<unsigned*>(
          rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                  3 * sizeof(unsigned), mesh.triangleCount()));
      throwIfEmbreeFailed();
      for (std::size_t k = 0; k < mesh.positions.size(); ++k)
        for (int c = 0; c < 3; ++c) v[3 * k + c] = mesh.positions[k][c];
      for (std::size_t k = 0; k < mesh.indices.size(); ++k) idx[k] = mesh.indices[k];
      rtcCommitGeometry(geom);
      unsigned id = rtcAttachGeometry(rtc, geom);
      geometries.push_back(geom);  // keeps our reference
      geom = nullptr;
      if (id != i) throw std::logic_error("Embree geometry ids are not sequential");
      bounds.extend(mesh.bounds().cast<double>());
      triangles += mesh.triangleCount();
      meshes.push_back(std::move(mesh));
    }
    rtcCommitScene(rtc);
    throwIfEmbreeFailed();
  } catch (...) {
    if (geom) rtcReleaseGeometry(geom);
    for (RTCGeometry g : geometries) rtcReleaseGeometry(g);
    geometries.clear();
    if (rtc) rtcReleaseScene(rtc);
    rtcReleaseDevice(device);
    rtc = nullptr;
    device = nullptr;
    throw;
  }
}

SceneGeometry::Impl::~Impl() {
  for (RTCGeometry g : geometries) rtcReleaseGeometry(g);
  if (rtc) rtcReleaseScene(rtc);
  if (device) rtcReleaseDevice(device);
}

// Most recently used first. Each entry owns its TraceScene (which shares
// the Impl, not this cache: no ownership cycle).
struct SceneGeometry::TraceCache {
  struct Entry {
    std::vector<float> lampVertices;
    std::shared_ptr<const TraceScene> scene;
  };
  std::mutex mutex;
  std::deque<Entry> entries;
};

SceneGeometry::SceneGeometry(const Scene& scene)
    : impl_(std::make_shared<Impl>(scene)), cache_(std::make_unique<TraceCache>()) {}
SceneGeometry::~SceneGeometry() = default;
SceneGeometry::SceneGeometry(SceneGeometry&&) noexcept = default;
SceneGeometry& SceneGeometry::operator=(SceneGeometry&&) noexcept = default;

std::size_t SceneGeometry::triangleCount() const {
  return impl_->triangles;
}
Eigen::AlignedBox3d SceneGeometry::bounds() const {
  return impl_->bounds;
}
RTCSceneTy* SceneGeometry::embreeScene() const {
  return impl_->rtc;
}

std::shared_ptr<const TraceScene> SceneGeometry::traceScene(const std::vector<AreaLamp>& lamps,
                                                            bool* built) const {
  if (built) *built = false;
  // Without lamps the traced scene is the parts' own: nothing to build.
  if (lamps.empty()) return std::make_shared<const TraceScene>(impl_, lamps);
  std::vector<float> key = TraceScene::lampVertices(lamps);
  auto find = [&]() -> std::shared_ptr<const TraceScene> {
    auto& e = cache_->entries;
    for (auto it = e.begin(); it != e.end(); ++it)
      if (it->lampVertices == key) {
        TraceCache::Entry hit = std::move(*it);
        e.erase(it);
        e.push_front(std::move(hit));
        return e.front().scene;
      }
    return nullptr;
  };
  {
    std::lock_guard lock(cache_->mutex);
    if (auto s = find()) return s;
  }
  // Outside the lock: Embree's parallel build may let this thread pick up
  // another task that asks the cache too (a non-recursive mutex would then
  // deadlock), and the other item in flight need not wait.
  auto scene = std::make_shared<const TraceScene>(impl_, lamps);
  if (built) *built = true;
  std::lock_guard lock(cache_->mutex);
  if (auto s = find()) return s;  // built meanwhile by another render: one copy kept
  cache_->entries.push_front({std::move(key), scene});
  if (cache_->entries.size() > kTraceSceneCacheSize) cache_->entries.pop_back();
  return scene;
}

std::optional<Hit> SceneGeometry::intersect(const Ray& ray) const {
  Eigen::Vector3f o = ray.origin.cast<float>(), d = ray.direction.cast<float>();
  SurfaceHit h;
  if (!impl_->intersect(o, d, float(ray.tMin), std::isinf(ray.tMax) ? kInfinity : float(ray.tMax),
                        h))
    return std::nullopt;
  Hit out;
  out.t = h.t;
  out.position = ray.origin + h.t * ray.direction;
  out.geometricNormal = h.ng.cast<double>();
  out.shadingNormal = h.ns.cast<double>();
  out.part = int(h.part);
  out.primitive = h.primitive;
  return out;
}

bool SceneGeometry::occluded(const Ray& ray) const {
  Eigen::Vector3f o = ray.origin.cast<float>(), d = ray.direction.cast<float>();
  return impl_->occluded(o, d, float(ray.tMin), std::isinf(ray.tMax) ? kInfinity : float(ray.tMax));
}

bool SceneGeometry::occluded(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
  Eigen::Vector3d d = b - a;
  double len = d.norm();
  if (len <= 0) return false;
  Eigen::Vector3f o = a.cast<float>(), df = (d / len).cast<float>();
  float eps = kRayEpsilon * float(1.0 + a.cwiseAbs().maxCoeff());
  return impl_->occluded(o, df, eps, float(len) - eps);
}

}  // namespace projmark
