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

// Traces `rays` in `scene` and returns how many hit (a shadow ray "hits" when
// it is occluded); the count keeps the work from being optimised away and
// is printed as a sanity check against the integrator's own hit fraction.
inline std::uint64_t replayRecordedRays(RTCScene scene, const std::vector<RecordedRay>& rays) {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  std::uint64_t hits = 0;
  for (const RecordedRay& q : rays) {
    RTCRayHit rh;
    rh.ray.org_x = q.org[0];
    rh.ray.org_y = q.org[1];
    rh.ray.org_z = q.org[2];
    rh.ray.dir_x = q.dir[0];
    rh.ray.dir_y = q.dir[1];
    rh.ray.dir_z = q.dir[2];
    rh.ray.tnear = q.tnear;
    rh.ray.tfar = q.tfar;
    rh.ray.time = 0;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.ray.id = 0;
    rh.ray.flags = 0;
    if (q.shadow) {
      rtcOccluded1(scene, &ctx, &rh.ray);
      hits += rh.ray.tfar < 0;
    } else {
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
      rtcIntersect1(scene, &ctx, &rh);
      hits += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
    }
  }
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
