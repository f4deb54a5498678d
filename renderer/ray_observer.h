// An observer of a render's rays, passed in RenderSettings::observer: the
// benchmarks use it to count every render's rays and to keep some of them
// for a replay in raw Embree (bench/ray_replay.h), also of renders whose
// settings they do not build (the generator's, FrameOptions::rayObserver).
// Observing changes no output byte.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "renderer/render.h"

namespace projmark {

// How the integrator traced a ray, so that a replay can trace it the same
// way: alone, or in one of the pixel's streams (renderer/render.cpp).
enum class RayCall : std::uint8_t {
  Single,                  // rtcIntersect1 / rtcOccluded1
  CameraStream,            // the pixel's camera rays, rtcIntersect1M coherent, 16 at a time
  CoherentShadowStream,    // the pixel's shadow rays from camera hits, rtcOccluded1M coherent
  IncoherentShadowStream,  // the pixel's other shadow rays, rtcOccluded1M incoherent
};

struct RecordedRay {
  float org[3];
  float dir[3];  // unit
  float tnear, tfar;
  bool shadow;  // occlusion (true) or nearest hit (false)
  RayCall call = RayCall::Single;
  // CoherentShadowStream: which of the pixel's coherent shadow streams (one
  // per light: projectors, then lamps; 255 and up share one).
  std::uint8_t stream = 0;
  std::uint32_t pixel = 0;  // the pixel's index (y w + x): streams group by it
};

class TraceScene;  // renderer/trace_scene.h

// The rays of every pixelStride-th pixel of one render, in the order the
// integrator cast them (Embree-ready floats), one list per tile.
struct RayLog {
  int pixelStride = 64;
  std::vector<std::vector<RecordedRay>> perTile;
  // The Embree scene the rays were traced in (parts, and lamps if any), kept
  // alive for a replay.
  std::shared_ptr<const TraceScene> scene;
};

// Concurrent renders (the generator's items in flight) call one observer
// from several threads: implementations synchronise.
class RayObserver {
 public:
  virtual ~RayObserver() = default;
  // Before a render traces: record the rays of every n-th pixel (n >= 1),
  // or 0: record none.
  virtual int recordStride() = 0;
  // After it: its ray counts and, if recordStride() asked for them, its rays.
  virtual void rendered(const RenderStats& stats, RayLog&& rays) = 0;
};

}  // namespace projmark
