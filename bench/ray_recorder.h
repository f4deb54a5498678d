// The benchmarks' RayObserver (renderer/ray_observer.h): counts every
// render's rays and keeps the recorded rays of renders until a cap, for a
// replay in raw Embree (bench/ray_replay.h).
#pragma once

#include <cstddef>
#include <mutex>
#include <utility>
#include <vector>

#include "renderer/ray_observer.h"
#include "renderer/render.h"

namespace projmark::bench {

class RayRecorder final : public RayObserver {
 public:
  // Records every `pixelStride`-th pixel's rays of each render that starts
  // before `maxRays` rays are recorded.
  explicit RayRecorder(int pixelStride, std::size_t maxRays = std::size_t(1) << 24)
      : pixelStride_(pixelStride), maxRays_(maxRays) {}

  int recordStride() override {
    std::lock_guard lock(mutex_);
    if (rays_ < maxRays_) return pixelStride_;
    ++skipped_;
    return 0;
  }
  void rendered(const RenderStats& stats, RayLog&& log) override {
    std::lock_guard lock(mutex_);
    stats_.add(stats);
    if (log.perTile.empty()) return;
    for (const auto& t : log.perTile) rays_ += t.size();
    logs_.push_back(std::move(log));
  }

  // Read after the renders.
  const std::vector<RayLog>& logs() const { return logs_; }
  std::size_t skipped() const { return skipped_; }     // renders not recorded (cap reached)
  const RenderStats& stats() const { return stats_; }  // every render's counts, recorded or not

 private:
  int pixelStride_;
  std::size_t maxRays_;
  std::mutex mutex_;
  std::vector<RayLog> logs_;
  std::size_t rays_ = 0, skipped_ = 0;
  RenderStats stats_;
};

}  // namespace projmark::bench
