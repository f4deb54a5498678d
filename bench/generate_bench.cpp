// Benchmark of `projmark generate` on the paper's largest training set:
// "Full" (1000 positives, 1000 negatives at 100x100) plus 20 validation
// frames (scenes/datasets/square_full.json with its test set dropped and 20
// validation frames). Prints wall time, positives per second, where the time
// went (setup / render / sensor+labels / crop+encode+write / merge), the
// generator's ray rate (every ray its renders traced) and, in the same run
// and on the same threads, raw Embree's rate on the generator's own rays:
// while it runs, a ray recorder (renderer/render.h) keeps the rays of every
// `stride`-th pixel of every render, in the Embree scene that render traced
// (its part, and its lamps); afterwards those rays are re-cast with no
// shading, best of 3, as bench_render does: one at a time (rtcIntersect1 /
// rtcOccluded1) and with the renderer's own per-pixel streams
// (bench/ray_replay.h); the faster is the baseline.
// The ratios say how much of the machine's ray budget the generator turns
// into data: over the whole run, and over the render stage alone.
// Usage: bench_generate [SPEC] [--threads T] [--out DIR] [--scale F]
//                       [--stride N] [--max-recorded M] [--rr]
//   --rr renders with Russian roulette (a benchmark override through the ray
//   recorder; the renderer's default is off) for before/after ray budgets.
//   --scale F multiplies the counts (e.g. 0.1 for a quick check).
#include <embree3/rtcore.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "bench/ray_replay.h"
#include "core/cli.h"
#include "core/json_reader.h"
#include "generator/generate.h"
#include "renderer/render.h"
#include "renderer/trace_scene.h"

namespace {

double since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// Raw Embree on the recorded rays: every (render, tile) list is one task,
// rays cast in the order the integrator cast them. Best of 3.
double replayRaysPerSecond(const projmark::RayRecorder& rec, int threads, std::size_t* rays,
                           double* hitFraction, bool asTraced) {
  std::vector<std::pair<RTCScene, const std::vector<projmark::RecordedRay>*>> lists;
  *rays = 0;
  for (const auto& log : rec.logs)
    for (const auto& t : log.perTile)
      if (!t.empty()) {
        lists.emplace_back(log.scene->embree(), &t);
        *rays += t.size();
      }
  tbb::task_arena arena(threads);
  double best = 1e30;
  std::atomic<std::uint64_t> hits{0};
  for (int rep = 0; rep < 3; ++rep) {
    hits = 0;
    auto t0 = std::chrono::steady_clock::now();
    arena.execute([&] {
      tbb::parallel_for(std::size_t(0), lists.size(), [&](std::size_t i) {
        hits += asTraced
                    ? projmark::bench::replayRecordedRaysAsTraced(lists[i].first, *lists[i].second)
                    : projmark::bench::replayRecordedRays(lists[i].first, *lists[i].second);
      });
    });
    best = std::min(best, since(t0));
  }
  *hitFraction = *rays ? double(hits.load()) / double(*rays) : 0.0;
  return double(*rays) / best;
}

}  // namespace

int main(int argc, char** argv) {
  std::string spec = std::string(PROJMARK_SOURCE_DIR) + "/scenes/datasets/square_full.json";
  std::string out = "bench-generate-out";
  int threads = 0, stride = 61;
  double scale = 1.0, maxRecorded = 3e7;
  bool rr = false;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--threads" && i + 1 < argc)
      threads = std::atoi(argv[++i]);
    else if (a == "--out" && i + 1 < argc)
      out = argv[++i];
    else if (a == "--scale" && i + 1 < argc)
      scale = std::atof(argv[++i]);
    else if (a == "--stride" && i + 1 < argc)
      stride = std::max(1, std::atoi(argv[++i]));
    else if (a == "--rr")
      rr = true;
    else if (a == "--max-recorded" && i + 1 < argc)
      maxRecorded = std::atof(argv[++i]);
    else
      spec = a;
  }
  projmark::DatasetSpec s = projmark::loadDatasetSpec(spec);
  s.positives.count = static_cast<int>(s.positives.count * scale);
  s.negatives.count = static_cast<int>(s.negatives.count * scale);
  s.test.clear();
  s.validation.resize(1);
  s.validation[0].poses = std::max(1, static_cast<int>(10 * scale));
  s.validation[0].exposureMs = {250};
  s.validation[0].tiltDeg = {0, 15};
  std::filesystem::remove_all(out);
  projmark::GenerateOptions o;
  o.seed = 1;
  o.threads = projmark::resolveThreads(threads);
  projmark::ProgressBar bar(false);
  o.progress = bar.callback();
  // Recording costs a little (a push_back per recorded ray, ~1/stride of
  // them); the rates below include it.
  projmark::RayRecorder recorder;
  recorder.pixelStride = stride;
  recorder.maxRays = static_cast<std::size_t>(maxRecorded);
  if (rr) recorder.russianRoulette = 1;
  projmark::installRayRecorder(&recorder);
  auto t0 = std::chrono::steady_clock::now();
  projmark::GenerateReport r = projmark::generateDataset(s, out, o);
  bar.finish();
  const double secs = since(t0);
  projmark::installRayRecorder(nullptr);
  double hitFraction = 0;
  std::size_t replayed = 0;
  const double single = replayRaysPerSecond(recorder, o.threads, &replayed, &hitFraction, false);
  const double streams = replayRaysPerSecond(recorder, o.threads, &replayed, &hitFraction, true);
  const double raw = std::max(single, streams);
  const auto& t = r.timing;
  std::printf("spec %s x%.3g: %d positives, %d negatives, %d validation frames (%d markers)\n",
              spec.c_str(), scale, r.summary.positives, r.summary.negatives,
              r.summary.validationFrames, r.summary.validationMarkers);
  std::printf("wall %.1f s, %.2f positives/s, %d items, %d threads\n", secs,
              r.summary.positives / secs, r.itemsRun, o.threads);
  std::printf(
      "time split: setup %.1f s (%.0f%%), render %.1f s (%.0f%%), sensor+labels %.1f s (%.0f%%), "
      "crop+encode+write %.1f s (%.0f%%), merge %.1f s (%.0f%%)\n",
      t.setup, 100 * t.setup / secs, t.render, 100 * t.render / secs, t.sensor,
      100 * t.sensor / secs, t.write, 100 * t.write / secs, r.mergeSeconds,
      100 * r.mergeSeconds / secs);
  std::printf("camera samples %.1f M (%.2f M/s of wall time)\n", r.cameraRays * 1e-6,
              r.cameraRays / secs * 1e-6);
  std::printf(
      "generator rays %.1f M traced: %.2f M rays/s of wall time, %.2f M rays/s while "
      "rendering\n",
      t.embreeRays * 1e-6, t.embreeRays / secs * 1e-6,
      t.render > 0 ? t.embreeRays / t.render * 1e-6 : 0.0);
  std::printf(
      "raw Embree %.2f M rays/s (the faster of one at a time %.2f and as traced, with the "
      "renderer's per-pixel streams, %.2f): replay of %.2f M recorded generator rays (every "
      "%d-th pixel of %zu renders, %zu renders past the %.3g-ray cap not recorded; %.0f%% hit), "
      "same threads, best of 3\n",
      raw * 1e-6, single * 1e-6, streams * 1e-6, replayed * 1e-6, stride, recorder.logs.size(),
      recorder.skipped, maxRecorded, 100 * hitFraction);
  std::printf("ratio generator / raw Embree = %.1f%% (whole run), %.1f%% (render stage)\n",
              100 * t.embreeRays / secs / raw,
              t.render > 0 ? 100 * t.embreeRays / t.render / raw : 0.0);
  std::printf("russian roulette %s\n", rr ? "on (--rr)" : "as the renders set it (default off)");
  projmark::bench::printRayBudget(recorder.stats);
  return 0;
}
