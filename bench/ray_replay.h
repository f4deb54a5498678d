// The raw-Embree baseline shared by bench_render and bench_generate: recorded
// rays re-cast one at a time with bare rtcIntersect1 / rtcOccluded1, no
// shading, no sampling, so the ratio against it measures what the
// integrator adds on top of Embree's traversal of the same rays.
#pragma once

#include <cstdint>
#include <cstdio>
#include <vector>

#include <embree3/rtcore.h>

#include "renderer/render.h"

namespace projmark::bench {

// One recorded ray as an Embree ray (no time, all masks, no flags).
inline void toEmbreeRay(const RecordedRay& q, RTCRay& r) {
  r.org_x = q.org[0];
  r.org_y = q.org[1];
  r.org_z = q.org[2];
  r.dir_x = q.dir[0];
  r.dir_y = q.dir[1];
  r.dir_z = q.dir[2];
  r.tnear = q.tnear;
  r.tfar = q.tfar;
  r.time = 0;
  r.mask = 0xFFFFFFFFu;
  r.id = 0;
  r.flags = 0;
}

// One ray cast alone with rtcIntersect1 / rtcOccluded1; true when it hits (a
// shadow ray "hits" when it is occluded).
inline bool castOne(RTCScene scene, RTCIntersectContext& ctx, const RecordedRay& q) {
  RTCRayHit rh;
  toEmbreeRay(q, rh.ray);
  if (q.shadow) {
    rtcOccluded1(scene, &ctx, &rh.ray);
    return rh.ray.tfar < 0;
  }
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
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
// rtcOccluded1M stream, the other shadow rays as one incoherent stream, the
// rest one at a time. The fastest raw Embree gets on these rays with the
// calls the integrator uses; returns the hit count like the above.
inline std::uint64_t replayRecordedRaysAsTraced(RTCScene scene,
                                                const std::vector<RecordedRay>& rays) {
  std::uint64_t hits = 0;
  std::vector<RTCRayHit> camera;
  std::vector<RTCRay> coherent, incoherent;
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
    if (!coherent.empty())
      rtcOccluded1M(scene, &coh, coherent.data(), unsigned(coherent.size()), sizeof(RTCRay));
    if (!incoherent.empty())
      rtcOccluded1M(scene, &incoh, incoherent.data(), unsigned(incoherent.size()), sizeof(RTCRay));
    for (const RTCRay& r : coherent) hits += r.tfar < 0;
    for (const RTCRay& r : incoherent) hits += r.tfar < 0;
    coherent.clear();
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
        toEmbreeRay(q, h.ray);
        h.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        h.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        if (camera.size() == 16) flushCamera();
        break;
      }
      case RayCall::CoherentShadowStream:
        toEmbreeRay(q, coherent.emplace_back());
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
