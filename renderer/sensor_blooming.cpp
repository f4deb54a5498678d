// Blooming: a pixel cannot hold more than its full well. The excess charge of
// an overfilled region flows outward ring by ring (4-connected rings around
// the region): at every step a fraction bloom_spill of what is still flowing
// moves on to the next ring and the rest is removed by the anti-blooming
// drain; a ring takes as much as its wells have room for (shared in
// proportion to the free room), and what does not fit flows on. So a strongly
// overexposed marker grows a halo of full pixels fading at its rim, and the
// total charge is conserved:
//   totalBefore == totalAfter + drained.
// Charge of one region is pooled before it spreads: the halo has the same
// width all around the region (a simplification; real blooming favours the
// readout direction in CCDs, and is nearly isotropic in CMOS sensors).
// With blooming off the excess is clipped (all of it counts as drained).
#include <algorithm>
#include <vector>

#include "renderer/sensor.h"

namespace projmark {

BloomStats SensorModel::bloom(cv::Mat& charge) const {
  CV_Assert(charge.type() == CV_64FC1 && charge.isContinuous());
  BloomStats stats;
  const int w = charge.cols, h = charge.rows;
  const std::size_t n = static_cast<std::size_t>(w) * h;
  double* q = charge.ptr<double>();
  const double full = p_.fullWellE;
  for (std::size_t i = 0; i < n; ++i) stats.totalBefore += q[i];

  const double spill = p_.blooming ? p_.bloomSpill : 0.0;
  if (spill > 0) {
    // Stamp of the region whose flow last visited a pixel (0 = none yet).
    std::vector<std::uint32_t> visited(n, 0);
    std::uint32_t region = 0;
    std::vector<std::size_t> frontier, next, members;
    auto forNeighbours = [&](std::size_t i, auto&& fn) {
      const int x = static_cast<int>(i % w), y = static_cast<int>(i / w);
      if (x > 0) fn(i - 1);
      if (x + 1 < w) fn(i + 1);
      if (y > 0) fn(i - w);
      if (y + 1 < h) fn(i + w);
    };
    for (std::size_t seed = 0; seed < n; ++seed) {
      if (!(q[seed] > full)) continue;
      ++region;
      // The 4-connected overfilled region containing `seed`, in BFS order.
      members.assign(1, seed);
      visited[seed] = region;
      for (std::size_t m = 0; m < members.size(); ++m)
        forNeighbours(members[m], [&](std::size_t j) {
          if (visited[j] != region && q[j] > full) {
            visited[j] = region;
            members.push_back(j);
          }
        });
      double flowing = 0;
      for (std::size_t i : members) {
        flowing += q[i] - full;
        q[i] = full;
      }
      frontier = members;
      while (flowing > 0) {
        const double moving = flowing * spill;
        stats.drained += flowing - moving;
        flowing = moving;
        next.clear();
        for (std::size_t i : frontier)
          forNeighbours(i, [&](std::size_t j) {
            if (visited[j] != region) {
              visited[j] = region;
              next.push_back(j);
            }
          });
        if (next.empty()) break;  // the whole image is full
        double room = 0;
        for (std::size_t j : next) room += std::max(0.0, full - q[j]);
        if (room >= flowing) {
          const double share = flowing / room;
          for (std::size_t j : next) q[j] += std::max(0.0, full - q[j]) * share;
          flowing = 0;
        } else {
          for (std::size_t j : next) q[j] = std::max(q[j], full);
          flowing -= room;
        }
        frontier.swap(next);
      }
      stats.drained += flowing;  // nowhere left to go
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (q[i] >= full) {
      stats.drained += q[i] - full;
      q[i] = full;
      ++stats.saturatedPixels;
    }
    stats.totalAfter += q[i];
  }
  return stats;
}

}  // namespace projmark
