// Benchmark of `projmark generate` on the paper's largest training set:
// "Full" (1000 positives, 1000 negatives at 100x100) plus 20 validation
// frames (scenes/datasets/square_full.json with its test set dropped and 20
// validation frames). Prints wall time, positives per second, where the time
// went (setup / render / sensor+labels / crop+encode+write / merge), the
// generator's ray rate (every ray its renders traced, per wall second of the
// whole run) and, in the same run and on the same threads, raw Embree's rate
// (bare rtcIntersect1 of camera rays at the plate, no shading): the ratio
// says how much of the machine's ray budget the generator turns into data.
// Usage: bench_generate [SPEC] [--threads T] [--out DIR] [--scale F]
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

#include "core/cli.h"
#include "core/json_reader.h"
#include "generator/generate.h"
#include "renderer/scene_geometry.h"

namespace {

double since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// Raw Embree: a pinhole camera 0.57 m in front of the plate (along its
// thinnest axis), 1224 x 816 pixels x 16 jittered samples, 30 deg field of
// view, rtcIntersect1 per ray on `threads` threads. Best of 3 runs.
double rawEmbreeRaysPerSecond(int threads, double* hitFraction) {
  projmark::Scene scene;
  projmark::Part part;
  part.name = "plate";
  part.gltf = projmark::builtinAssetDir() / "parts" / "plate.gltf";
  scene.parts.push_back(part);
  projmark::SceneGeometry geo(scene);
  Eigen::AlignedBox3d b = geo.bounds();
  Eigen::Vector3d size = b.sizes(), c = b.center();
  int thin = 0;
  for (int i = 1; i < 3; ++i)
    if (size[i] < size[thin]) thin = i;
  const int u = (thin + 1) % 3, v = (thin + 2) % 3;
  Eigen::Vector3d org = c;
  org[thin] = b.max()[thin] + 0.57;
  const int w = 1224, h = 816, spp = 16;
  const double tanHalf = std::tan(15.0 * 3.14159265358979323846 / 180.0);
  RTCScene rtc = geo.embreeScene();
  tbb::task_arena arena(threads);
  double best = 1e30;
  std::atomic<std::uint64_t> hits{0};
  for (int rep = 0; rep < 3; ++rep) {
    hits = 0;
    auto t0 = std::chrono::steady_clock::now();
    arena.execute([&] {
      tbb::parallel_for(0, h, [&](int y) {
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        std::uint64_t hh = 0;
        for (int x = 0; x < w; ++x)
          for (int s = 0; s < spp; ++s) {
            // A fixed sub-pixel pattern (4 x 4): no RNG cost in the raw loop.
            double px = x + (s % 4 + 0.5) / 4, py = y + (s / 4 + 0.5) / 4;
            Eigen::Vector3d d = Eigen::Vector3d::Zero();
            d[thin] = -1;
            d[u] = (2 * px / w - 1) * tanHalf;
            d[v] = (2 * py / h - 1) * tanHalf * h / w;
            d.normalize();
            RTCRayHit rh;
            rh.ray.org_x = float(org.x());
            rh.ray.org_y = float(org.y());
            rh.ray.org_z = float(org.z());
            rh.ray.dir_x = float(d.x());
            rh.ray.dir_y = float(d.y());
            rh.ray.dir_z = float(d.z());
            rh.ray.tnear = 0;
            rh.ray.tfar = 1e30f;
            rh.ray.time = 0;
            rh.ray.mask = 0xFFFFFFFFu;
            rh.ray.id = 0;
            rh.ray.flags = 0;
            rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
            rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
            rtcIntersect1(rtc, &ctx, &rh);
            hh += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
          }
        hits += hh;
      });
    });
    best = std::min(best, since(t0));
  }
  const double rays = double(w) * h * spp;
  *hitFraction = double(hits.load()) / rays;
  return rays / best;
}

}  // namespace

int main(int argc, char** argv) {
  std::string spec = std::string(PROJMARK_SOURCE_DIR) + "/scenes/datasets/square_full.json";
  std::string out = "bench-generate-out";
  int threads = 0;
  double scale = 1.0;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--threads" && i + 1 < argc)
      threads = std::atoi(argv[++i]);
    else if (a == "--out" && i + 1 < argc)
      out = argv[++i];
    else if (a == "--scale" && i + 1 < argc)
      scale = std::atof(argv[++i]);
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
  auto t0 = std::chrono::steady_clock::now();
  projmark::GenerateReport r = projmark::generateDataset(s, out, o);
  bar.finish();
  const double secs = since(t0);
  double hitFraction = 0;
  const double raw = rawEmbreeRaysPerSecond(o.threads, &hitFraction);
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
  std::printf("raw Embree %.2f M rays/s (camera rays at the plate, %.0f%% hit, same threads)\n",
              raw * 1e-6, 100 * hitFraction);
  std::printf("ratio generator / raw Embree = %.1f%% (whole run), %.1f%% (render stage)\n",
              100 * t.embreeRays / secs / raw,
              t.render > 0 ? 100 * t.embreeRays / t.render / raw : 0.0);
  return 0;
}
