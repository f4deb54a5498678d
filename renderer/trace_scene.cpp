#include "renderer/trace_scene.h"

#include <chrono>
#include <stdexcept>

namespace projmark {

std::vector<float> TraceScene::lampVertices(const std::vector<AreaLamp>& lamps) {
  std::vector<float> v(12 * lamps.size());
  for (std::size_t i = 0; i < lamps.size(); ++i) {
    const AreaLamp& l = lamps[i];
    const Eigen::Vector3d c = l.worldFromLamp.translation();
    const Eigen::Vector3d u = 0.5 * l.widthM * l.worldFromLamp.linear().col(0);
    const Eigen::Vector3d w = 0.5 * l.heightM * l.worldFromLamp.linear().col(1);
    const Eigen::Vector3d corner[4] = {c - u - w, c + u - w, c + u + w, c - u + w};
    for (int k = 0; k < 4; ++k)
      for (int a = 0; a < 3; ++a) v[12 * i + 3 * k + a] = float(corner[k][a]);
  }
  return v;
}

TraceScene::TraceScene(std::shared_ptr<const SceneGeometry::Impl> parts,
                       const std::vector<AreaLamp>& lamps)
    : parts_(std::move(parts)) {
  if (!parts_) throw std::logic_error("TraceScene needs the parts' geometry");
  if (lamps.empty()) {
    rtc_ = parts_->rtc;
    rtcRetainScene(rtc_);
    return;
  }
  const auto start = std::chrono::steady_clock::now();
  RTCDevice device = parts_->device;
  RTCGeometry quads = nullptr;
  try {
    rtc_ = rtcNewScene(device);
    // The same build quality as the parts' own scene: traversal speed is
    // what the many rays of a render pay for (docs/scene-format.md has the
    // build times on the door and B-pillar).
    rtcSetSceneBuildQuality(rtc_, RTC_BUILD_QUALITY_HIGH);
    // Part i keeps geometry id i, so hit.part indexes Scene::parts as before.
    for (std::size_t i = 0; i < parts_->geometries.size(); ++i)
      rtcAttachGeometryByID(rtc_, parts_->geometries[i], unsigned(i));

    // Two triangles per lamp (primitive 2 i and 2 i + 1 = lamp i): as
    // triangles the lamps join the parts' BVH; a quad geometry would get a
    // BVH of its own that every ray traverses too (measured: ~1.35x slower
    // rays on plate.json).
    quads = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
        quads, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), 4 * lamps.size()));
    auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        quads, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), 2 * lamps.size()));
    if (!v || !idx) throw std::runtime_error("cannot allocate the Embree lamp buffers");
    const std::vector<float> vertices = lampVertices(lamps);
    std::copy(vertices.begin(), vertices.end(), v);
    for (std::size_t i = 0; i < lamps.size(); ++i) {
      const unsigned b = unsigned(4 * i);
      const unsigned tris[6] = {b, b + 1, b + 2, b, b + 2, b + 3};
      for (int k = 0; k < 6; ++k) idx[6 * i + k] = tris[k];
    }
    rtcCommitGeometry(quads);
    lampGeom_ = unsigned(parts_->geometries.size());
    rtcAttachGeometryByID(rtc_, quads, lampGeom_);
    rtcReleaseGeometry(quads);
    quads = nullptr;
    rtcCommitScene(rtc_);
    if (rtcGetDeviceError(device) != RTC_ERROR_NONE)
      throw std::runtime_error("Embree failed to build the scene with the lamps");
  } catch (...) {
    if (quads) rtcReleaseGeometry(quads);
    if (rtc_) rtcReleaseScene(rtc_);
    throw;
  }
  buildSeconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

TraceScene::~TraceScene() {
  // The scene releases its references to the shared part geometries; the
  // parts (and the device) stay alive as long as parts_ does.
  if (rtc_) rtcReleaseScene(rtc_);
}

}  // namespace projmark
