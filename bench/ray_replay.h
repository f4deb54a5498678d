// The raw-Embree baseline shared by bench_render and bench_generate: recorded
// rays re-cast one at a time with bare rtcIntersect1 / rtcOccluded1, no
// shading, no sampling, so the ratio against it measures what the
// integrator adds on top of Embree's traversal of the same rays.
#pragma once

#include <cstdint>
#include <cstdio>
#include <vector>

#include <embree3/rtcore.h>

#include "renderer/ray_observer.h"
#include "renderer/render.h"
#include "renderer/scene_geometry_impl.h"

namespace projmark::bench {

// One recorded ray as an Embree ray (renderer/scene_geometry_impl.h's
// initRay / initRayHit: no time, all masks, no flags, no hit yet).
inline Eigen::Vector3f recordedOrigin(const RecordedRay& q) {
  return {q.org[0], q.org[1], q.org[2]};
}
inline Eigen::Vector3f recordedDirection(const RecordedRay& q) {
  return {q.dir[0], q.dir[1], q.dir[2]};
}
inline void toEmbreeRay(const RecordedRay& q, RTCRay& r) {
  SceneGeometry::Impl::initRay(r, recordedOrigin(q), recordedDirection(q), q.tnear, q.tfar);
}
inline void toEmbreeRayHit(const RecordedRay& q, RTCRayHit& rh) {
  SceneGeometry::Impl::initRayHit(rh, recordedOrigin(q), recordedDirection(q), q.tnear, q.tfar);
}

// One ray cast alone with rtcIntersect1 / rtcOccluded1; true when it hits (a
// shadow ray "hits" when it is occluded).
inline bool castOne(RTCScene scene, RTCIntersectContext& ctx, const RecordedRay& q) {
  RTCRayHit rh;
  if (q.shadow) {
    toEmbreeRay(q, rh.ray);
    rtcOccluded1(scene, &ctx, &rh.ray);
    return rh.ray.tfar < 0;
  }
  toEmbreeRayHit(q, rh);
  rtcIntersect1(scene, &ctx, &rh);
  return rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
}

// Traces `rays` in `scene` and returns how many hit; the count keeps the work
// from being optimised away and is printed as a sanity check against the
// integrator's own hit fraction.
inline std::uint64_t replayRecordedRays(RTCScene scene, const std::vector<RecordedRay>& rays) {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  std::uint64_t hits = 0;
  for (const RecordedRay& q : rays) hits += castOne(scene, ctx, q);
  return hits;
}

// The same rays traced the way the integrator traced them
// (RecordedRay::call): per pixel, the camera rays as coherent rtcIntersect1M
// streams of up to 16, the shadow rays from camera hits as one coherent
// rtcOccluded1M stream per light (RecordedRay::stream), the other shadow
// rays as one incoherent stream, the rest one at a time. The fastest raw Embree gets on these rays
// with the calls the integrator uses; returns the hit count like the above.
inline std::uint64_t replayRecordedRaysAsTraced(RTCScene scene,
                                                const std::vector<RecordedRay>& rays) {
  std::uint64_t hits = 0;
  std::vector<RTCRayHit> camera;
  // The integrator's coherent shadow streams: one per light
  // (RecordedRay::stream), traced in that order; grown to the highest
  // stream seen, since the timed replay calls this once per tile's list.
  std::vector<std::vector<RTCRay>> coherent;
  std::vector<RTCRay> incoherent;
  RTCIntersectContext single, coh, incoh;
  rtcInitIntersectContext(&single);
  rtcInitIntersectContext(&coh);
  rtcInitIntersectContext(&incoh);
  coh.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  incoh.flags = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
  auto flushCamera = [&] {
    if (camera.empty()) return;
    rtcIntersect1M(scene, &coh, camera.data(), unsigned(camera.size()), sizeof(RTCRayHit));
    for (const RTCRayHit& h : camera) hits += h.hit.geomID != RTC_INVALID_GEOMETRY_ID;
    camera.clear();
  };
  auto flushShadows = [&] {
    for (std::vector<RTCRay>& c : coherent) {
      if (c.empty()) continue;
      rtcOccluded1M(scene, &coh, c.data(), unsigned(c.size()), sizeof(RTCRay));
      for (const RTCRay& r : c) hits += r.tfar < 0;
      c.clear();
    }
    if (!incoherent.empty())
      rtcOccluded1M(scene, &incoh, incoherent.data(), unsigned(incoherent.size()), sizeof(RTCRay));
    for (const RTCRay& r : incoherent) hits += r.tfar < 0;
    incoherent.clear();
  };
  for (std::size_t i = 0; i < rays.size(); ++i) {
    const RecordedRay& q = rays[i];
    if (i > 0 && q.pixel != rays[i - 1].pixel) {
      flushCamera();
      flushShadows();
    }
    switch (q.call) {
      case RayCall::CameraStream: {
        RTCRayHit& h = camera.emplace_back();
        toEmbreeRayHit(q, h);
        if (camera.size() == 16) flushCamera();
        break;
      }
      case RayCall::CoherentShadowStream:
        if (q.stream >= coherent.size()) coherent.resize(std::size_t(q.stream) + 1);
        toEmbreeRay(q, coherent[q.stream].emplace_back());
        break;
      case RayCall::IncoherentShadowStream:
        toEmbreeRay(q, incoherent.emplace_back());
        break;
      case RayCall::Single:
        hits += castOne(scene, single, q);
        break;
    }
  }
  flushCamera();
  flushShadows();
  return hits;
}

// Where the rays went: per path depth, camera/bounce rays (and how many met
// nothing or carried < 0.1 throughput), next-event rays to projectors and
// lamps (and how many were blocked), per camera sample.
inline void printRayBudget(const RenderStats& s) {
  const double n = s.cameraSamples > 0 ? double(s.cameraSamples) : 1.0;
  std::printf(
      "ray budget       %.3f rays per camera sample (%.2f M samples): %.3f intersect + %.3f "
      "shadow, of which AOV %.3f; Russian roulette stopped %.3f paths per sample\n",
      double(s.intersectRays + s.shadowRays) / n, s.cameraSamples * 1e-6, s.intersectRays / n,
      s.shadowRays / n, s.aovRays / n, s.rouletteStops / n);
  std::printf(
      "bvh builds       %d traced scenes built (renders whose lamps SceneGeometry had not cached), "
      "%.3f s wall in all, %.2f ms each\n",
      s.bvhBuilds, s.bvhBuildSeconds,
      s.bvhBuilds > 0 ? 1e3 * s.bvhBuildSeconds / s.bvhBuilds : 0.0);
  std::printf(
      "  depth  intersect (escaped, thr<0.1)  projector NEE (blocked)  lamp NEE (blocked)   "
      "per camera sample\n");
  for (int d = 0; d < kStatDepths; ++d) {
    const DepthRays& r = s.byDepth[d];
    if (r.intersect + r.projectorShadow + r.lampShadow == 0) continue;
    std::printf("  %d%s     %.3f (%.3f, %.3f)           %.3f (%.3f)            %.3f (%.3f)\n", d,
                d == kStatDepths - 1 ? "+" : " ", r.intersect / n, r.escaped / n,
                r.lowThroughput / n, r.projectorShadow / n, r.projectorOccluded / n,
                r.lampShadow / n, r.lampOccluded / n);
  }
}

}  // namespace projmark::bench
