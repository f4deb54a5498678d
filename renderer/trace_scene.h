// What the integrator traces: one flat Embree scene per lamp set holding the
// parts' triangle geometries and, when the scene has rectangular area lamps,
// one quad (two triangles) per lamp. Without lamps it is the parts' own
// scene.
//
// Why flat: an instance level (a top-level scene holding an instance of the
// parts' scene beside the lamp quads) makes every ray markedly slower in raw
// Embree. Here the parts' RTCGeometry objects (and so their vertex and index
// buffers: no copy) are attached to a new scene beside the lamp quads, and
// its BVH is built once per lamp set (SceneGeometry::traceScene caches the
// last few: the generator renders many frames of one part with other lamps
// each time); buildSeconds() reports the build. Lamps are opaque from both
// sides (the back is the housing) and emit from their +z side
// (renderer/area_lamp.h).
//
// The benchmarks replay recorded rays against embree(): the very scene the
// integrator traced.
#pragma once

#include <algorithm>
#include <memory>
#include <vector>

#include <embree3/rtcore.h>

#include "renderer/scene_geometry_impl.h"
#include "scenes/scene.h"

namespace projmark {

class TraceScene {
 public:
  // Shares ownership of the parts: a TraceScene may outlive the SceneGeometry
  // it came from (a benchmark replays after the generator has freed its
  // geometry).
  TraceScene(std::shared_ptr<const SceneGeometry::Impl> parts, const std::vector<AreaLamp>& lamps);
  ~TraceScene();
  TraceScene(const TraceScene&) = delete;
  TraceScene& operator=(const TraceScene&) = delete;

  // The lamps' triangle vertices as the traced scene stores them: x y z of
  // corners (-u -w), (+u -w), (+u +w), (-u +w) per lamp, in float. Equal
  // vectors give the same BVH (SceneGeometry::traceScene's cache key).
  static std::vector<float> lampVertices(const std::vector<AreaLamp>& lamps);

  RTCScene embree() const { return rtc_; }
  // The parts' world-space meshes and glTF materials (shading at a hit).
  const SceneGeometry::Impl& parts() const { return *parts_; }
  bool hasLamps() const { return lampGeom_ != RTC_INVALID_GEOMETRY_ID; }
  // Wall time of this scene's BVH build (0 without lamps: the parts' BVH is
  // reused as it is).
  double buildSeconds() const { return buildSeconds_; }

  // Nearest hit in (tnear, tfar). A part hit fills hit (lamp = -1); a lamp
  // hit sets hit.t and hit.lamp (index into the lamps given) only.
  bool intersect(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float tnear, float tfar,
                 SurfaceHit& hit) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh;
    SceneGeometry::Impl::initRayHit(rh, o, d, tnear, tfar);
    rtcIntersect1(rtc_, &ctx, &rh);
    return resolve(rh, d, hit);
  }

  // intersect() for n <= 16 coherent rays (one pixel's camera rays) in one
  // rtcIntersect1M stream call with the coherent flag, so that Embree can
  // trace them as a packet; tnear 0, tfar +inf.
  void intersectCoherent(int n, const Eigen::Vector3f* o, const Eigen::Vector3f* d,
                         SurfaceHit* hits, bool* found) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    RTCRayHit rh[16];
    n = std::min(n, 16);
    for (int i = 0; i < n; ++i) SceneGeometry::Impl::initRayHit(rh[i], o[i], d[i], 0.0f, kInfinity);
    rtcIntersect1M(rtc_, &ctx, rh, unsigned(n), sizeof(RTCRayHit));
    for (int i = 0; i < n; ++i) found[i] = resolve(rh[i], d[i], hits[i]);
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
  bool resolve(const RTCRayHit& rh, const Eigen::Vector3f& d, SurfaceHit& hit) const {
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
    if (rh.hit.geomID == lampGeom_) {
      hit.t = rh.ray.tfar;
      hit.lamp = int(rh.hit.primID / 2);  // two triangles per lamp
      return true;
    }
    parts_->resolveHit(rh, d, hit);
    return true;
  }

  std::shared_ptr<const SceneGeometry::Impl> parts_;
  RTCScene rtc_ = nullptr;  // retained: the flat scene, or the parts' scene without lamps
  unsigned lampGeom_ = RTC_INVALID_GEOMETRY_ID;  // geometry id of the lamp quads (= part count)
  double buildSeconds_ = 0;
};

}  // namespace projmark
