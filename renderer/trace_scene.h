// What the integrator traces: the parts' Embree scene and, when the scene has
// rectangular area lamps, a small top-level Embree scene holding an instance
// of the parts' scene beside one quad per lamp. The parts' BVH is built once
// per SceneGeometry (the generator renders many frames of one part with other
// lamps each time); the top level holds only the instance and the lamps, so it
// builds in microseconds per render. Lamps are opaque from both sides (the
// back is the housing) and emit from their +z side (renderer/area_lamp.h).
//
// The benchmarks replay recorded rays against embree(): the same scene, with
// the same instance level, that the integrator traced.
#pragma once

#include <vector>

#include <embree3/rtcore.h>

#include "renderer/scene_geometry_impl.h"
#include "scenes/scene.h"

namespace projmark {

class TraceScene {
 public:
  // Retains the parts' device and scene: a TraceScene may outlive `parts`
  // (a benchmark replays after the generator has freed its geometry).
  TraceScene(const SceneGeometry::Impl& parts, const std::vector<AreaLamp>& lamps);
  ~TraceScene();
  TraceScene(const TraceScene&) = delete;
  TraceScene& operator=(const TraceScene&) = delete;

  RTCScene embree() const { return rtc_; }
  bool hasLamps() const { return lampGeom_ != RTC_INVALID_GEOMETRY_ID; }

  // Nearest hit in (tnear, tfar). A part hit fills hit (lamp = -1); a lamp
  // hit sets hit.t and hit.lamp (index into the lamps given) only.
  bool intersect(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float tnear, float tfar,
                 SurfaceHit& hit) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh;
    SceneGeometry::Impl::initRay(rh.ray, o, d, tnear, tfar);
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(rtc_, &ctx, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
    if (hasLamps() && rh.hit.instID[0] == RTC_INVALID_GEOMETRY_ID) {
      hit.t = rh.ray.tfar;
      hit.lamp = int(rh.hit.primID);
      return true;
    }
    // The instance transform is the identity, so Ng is already in world space.
    parts_.resolveHit(rh, d, hit);
    return true;
  }

  bool occluded(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float tnear, float tfar) const {
    if (!(tfar > tnear)) return false;
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRay r;
    SceneGeometry::Impl::initRay(r, o, d, tnear, tfar);
    rtcOccluded1(rtc_, &ctx, &r);
    return r.tfar < 0.0f;  // Embree sets tfar = -inf on a hit
  }

 private:
  const SceneGeometry::Impl& parts_;
  RTCDevice device_ = nullptr;
  RTCScene partsRtc_ = nullptr;
  RTCScene top_ = nullptr;  // null without lamps
  RTCScene rtc_ = nullptr;  // what is traced: top_ or partsRtc_
  unsigned lampGeom_ = RTC_INVALID_GEOMETRY_ID;
};

}  // namespace projmark
