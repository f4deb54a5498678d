#include "renderer/trace_scene.h"

#include <stdexcept>

namespace projmark {

TraceScene::TraceScene(const SceneGeometry::Impl& parts, const std::vector<AreaLamp>& lamps)
    : parts_(parts), device_(parts.device), partsRtc_(parts.rtc) {
  rtcRetainDevice(device_);
  rtcRetainScene(partsRtc_);
  rtc_ = partsRtc_;
  if (lamps.empty()) return;
  RTCGeometry inst = nullptr, quads = nullptr;
  try {
    top_ = rtcNewScene(device_);
    inst = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(inst, partsRtc_);
    rtcSetGeometryTimeStepCount(inst, 1);
    const float identity[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
    rtcSetGeometryTransform(inst, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, identity);
    rtcCommitGeometry(inst);
    rtcAttachGeometry(top_, inst);
    rtcReleaseGeometry(inst);
    inst = nullptr;

    // One quad per lamp, primitive index = lamp index.
    quads = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_QUAD);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
        quads, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), 4 * lamps.size()));
    auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        quads, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT4, 4 * sizeof(unsigned), lamps.size()));
    if (!v || !idx) throw std::runtime_error("cannot allocate the Embree lamp buffers");
    for (std::size_t i = 0; i < lamps.size(); ++i) {
      const AreaLamp& l = lamps[i];
      const Eigen::Vector3d c = l.worldFromLamp.translation();
      const Eigen::Vector3d u = 0.5 * l.widthM * l.worldFromLamp.linear().col(0);
      const Eigen::Vector3d w = 0.5 * l.heightM * l.worldFromLamp.linear().col(1);
      const Eigen::Vector3d corner[4] = {c - u - w, c + u - w, c + u + w, c - u + w};
      for (int k = 0; k < 4; ++k)
        for (int a = 0; a < 3; ++a) v[12 * i + 3 * k + a] = float(corner[k][a]);
      for (int k = 0; k < 4; ++k) idx[4 * i + k] = unsigned(4 * i + k);
    }
    rtcCommitGeometry(quads);
    lampGeom_ = rtcAttachGeometry(top_, quads);
    rtcReleaseGeometry(quads);
    quads = nullptr;
    rtcCommitScene(top_);
    if (rtcGetDeviceError(device_) != RTC_ERROR_NONE)
      throw std::runtime_error("Embree failed to build the lamp scene");
    rtc_ = top_;
  } catch (...) {
    if (inst) rtcReleaseGeometry(inst);
    if (quads) rtcReleaseGeometry(quads);
    if (top_) rtcReleaseScene(top_);
    rtcReleaseScene(partsRtc_);
    rtcReleaseDevice(device_);
    throw;
  }
}

TraceScene::~TraceScene() {
  if (top_) rtcReleaseScene(top_);
  rtcReleaseScene(partsRtc_);
  rtcReleaseDevice(device_);
}

}  // namespace projmark
