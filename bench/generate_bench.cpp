// Benchmark of `projmark generate` on the paper's largest training set:
// "Full" (1000 positives, 1000 negatives at 100x100) plus 20 validation
// frames (scenes/datasets/square_full.json with its test set dropped and 20
// validation frames). Prints wall time, positives per second, where the time
// went (setup / render / sensor+labels / crop+encode+write / merge), the
// generator's ray rate (every ray its renders traced) and, in the same run
// and on the same threads, raw Embree's rate on the generator's own rays:
// while it runs, a ray recorder (bench/ray_recorder.h) keeps the rays of every
// `stride`-th pixel of every render, in the Embree scene that render traced
// (its part, and its lamps); afterwards those rays are re-cast with no
// shading, best of 3, as bench_render does: one at a time (rtcIntersect1 /
// rtcOccluded1) and with the renderer's own per-pixel streams
// (bench/ray_replay.h); the faster is the baseline.
// The ratios say how much of the machine's ray budget the generator turns
// into data: over the whole run, and over the render stage alone.
// Per set (positives, negatives, validation) it prints the wall time, the
// camera samples traced and, with adaptive sampling, the saving: samples
// traced / samples a fixed spp would trace.
// Usage (bench_generate --help lists the options with their defaults):
//   bench_generate [SPEC] [--threads T] [--out DIR] [--scale F]
//                  [--stride N] [--max-recorded M] [--rr]
//                  [--in-flight K] [--min-spp N] [--tolerance X]
//                  [--criterion variance|net_halves]
//                  [--marker-tolerance X] [--marker-spp N]
//                  [--projector-lens-points K]
//                  [--noise-study N [--pinhole camera|projector|both]
//                  [--max-depth D] [--adaptive]] [--spp N]
//                  [--sampler sobol|independent]
//   --rr renders with Russian roulette (FrameOptions::russianRoulette; the
//   renderer's default is off) to compare ray budgets.
//   --scale F multiplies the counts (e.g. 0.1 for a quick check).
//   --in-flight K items side by side (GenerateOptions::itemsInFlight; 0 =
//   the default, 1 = one item at a time).
//   --min-spp / --tolerance / --criterion / --marker-tolerance /
//   --marker-spp override the spec's adaptive sampling (min-spp 0 = off).
//   --sampler sobol|independent overrides the renders' RenderSettings::sampler
//   (FrameOptions::sampler) to compare the two.
//   --noise-study N renders the first N frames of each set twice with
//   independent render seeds and prints how the Monte Carlo noise of the
//   spec's spp compares with the sensor's noise at each frame's exposure
//   (sensorRadianceNoise), then exits. --pinhole renders the camera, the
//   projectors or both through pinholes (lens aperture 0: the exposure, the
//   power calibration and the focus stay the frame's) and --max-depth D caps
//   the path length (1: direct light only), so that runs with and without
//   them split the noise into the lenses' defocus and the indirect light.
//   With --adaptive the study's renders use the spec's adaptive sampling
//   (min_spp, tolerance, criterion; spp the cap) as the generator does, and
//   it also prints the camera samples they traced against fixed spp: the
//   error measured is the one the datasets carry. --spp N overrides the
//   spec's spp (the adaptive cap) for the study and for a generate run.
#include <embree3/rtcore.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "bench/ray_recorder.h"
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
double replayRaysPerSecond(const projmark::bench::RayRecorder& rec, int threads, std::size_t* rays,
                           double* hitFraction, bool asTraced) {
  std::vector<std::pair<RTCScene, const std::vector<projmark::RecordedRay>*>> lists;
  *rays = 0;
  for (const auto& log : rec.logs())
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

// Monte Carlo noise of a frame against its sensor's noise, from two renders
// that differ only in their render seed: per pixel d = L1 - L2 has variance
// 2 se^2 (se: the standard error of one render's mean radiance), so
// d^2 / (2 sigma^2(L)) estimates (se / sigma)^2. Averaged over 8 x 8 blocks
// (64 pixels: the estimate is good to ~18 %) it gives a distribution over the
// frame; the spp an adaptive render would need in a block follows from
// se ~ 1 / sqrt(n): n = spp (r / tolerance)^2, rounded up to a multiple of
// min_spp, within [min_spp, spp].
struct NoiseStudy {
  double pixels = 0, sumRatio2 = 0;
  double markerPixels = 0, markerSumRatio2 = 0;
  std::vector<double> blockRatios;
  // The RMS ratio over the marker pixels of each 8 x 8 block that holds at
  // least 16 of them (a pixel's own pair is a one-degree-of-freedom estimate).
  std::vector<double> markerBlockRatios;
  double predictedSamples = 0, fixedSamples = 0;
};

void studyFrame(const projmark::RenderedFrame& a, const projmark::RenderedFrame& b, int spp,
                int minSpp, double tolerance, NoiseStudy& st) {
  const cv::Mat& la = a.aov.radiance;
  const cv::Mat& lb = b.aov.radiance;
  constexpr int kBlock = 8;
  for (int by = 0; by + kBlock <= la.rows; by += kBlock)
    for (int bx = 0; bx + kBlock <= la.cols; bx += kBlock) {
      double block = 0, markerBlock = 0;
      int markers = 0;
      for (int y = by; y < by + kBlock; ++y)
        for (int x = bx; x < bx + kBlock; ++x) {
          const double l1 = la.at<float>(y, x), l2 = lb.at<float>(y, x);
          const double var = a.sensorNoise.variance(std::max(0.0, 0.5 * (l1 + l2)));
          const double r2 = (l1 - l2) * (l1 - l2) / (2 * var);
          block += r2;
          st.pixels += 1;
          st.sumRatio2 += r2;
          if (a.aov.markerId.at<int>(y, x) >= 0) {
            st.markerPixels += 1;
            st.markerSumRatio2 += r2;
            markerBlock += r2;
            ++markers;
          }
        }
      const double r = std::sqrt(block / (kBlock * kBlock));
      st.blockRatios.push_back(r);
      if (markers >= 16) st.markerBlockRatios.push_back(std::sqrt(markerBlock / markers));
      double n = spp * (r / tolerance) * (r / tolerance);
      n = std::clamp(std::ceil(n / minSpp) * minSpp, double(minSpp), double(spp));
      st.predictedSamples += n * kBlock * kBlock;
      st.fixedSamples += double(spp) * kBlock * kBlock;
    }
}

int runNoiseStudy(const projmark::DatasetSpec& s, int frames, int threads, int minSpp,
                  double tolerance, std::optional<projmark::Sampler> sampler,
                  const std::string& pinhole, int maxDepth, bool adaptive) {
  using namespace projmark;
  DatasetSpec spec = s;
  if (!adaptive) spec.adaptive.minSpp = 0;  // the study is of the fixed-spp render
  const std::vector<WorkItem> plan = buildPlan(spec);
  PartCache parts;
  std::printf(
      "noise study: %d frames per set, 2 renders each at %d spp, sampler %s; blocks of 8x8 px; "
      "predicted spp for min_spp %d, tolerance %.2f; pinhole %s, max depth %s, projector lens "
      "points %d; %s\n",
      frames, spec.spp, sampler ? samplerName(*sampler) : "as the renders set it (default sobol)",
      minSpp, tolerance, pinhole.empty() ? "none" : pinhole.c_str(),
      maxDepth > 0 ? std::to_string(maxDepth).c_str() : "the frame's", spec.projectorLensPoints,
      adaptive && spec.adaptive.minSpp > 0
          ? ("adaptive: min_spp " + std::to_string(spec.adaptive.minSpp) + ", tolerance " +
             std::to_string(spec.adaptive.tolerance) + " (markers " +
             std::to_string(spec.adaptive.markerTolerance > 0 ? spec.adaptive.markerTolerance
                                                              : spec.adaptive.tolerance) +
             ", up to " + std::to_string(std::max(spec.spp, spec.adaptive.markerSpp)) +
             " spp), criterion " +
             (spec.adaptive.criterion == AdaptiveCriterion::NetHalves ? "net_halves" : "variance") +
             ", spp the cap")
                .c_str()
          : "fixed spp");
  for (SetKind set : {SetKind::Positives, SetKind::Negatives, SetKind::Validation}) {
    NoiseStudy st;
    int n = 0;
    double traced = 0, fixed = 0;
    for (const WorkItem& w : plan) {
      if (w.set != set || n >= frames) continue;
      ++n;
      FrameOptions fo;
      fo.threads = threads;
      fo.sampler = sampler;
      FrameRecipe ra = planFrame(spec, w, 1, parts);
      ra.windowCap = cv::Mat();  // every window pixel at the spec's spp
      // After the effects: the sensor keeps the camera's f-number.
      if (pinhole == "camera" || pinhole == "both") ra.scene.camera.fNumber = 0;
      if (pinhole == "projector" || pinhole == "both")
        for (ProjectorModel& p : ra.scene.projectors) p.apertureRadiusM = 0;
      if (maxDepth > 0) ra.render.maxDepth = std::min(ra.render.maxDepth, maxDepth);
      FrameRecipe rb = ra;
      reseedRender(rb, 0x5EED2);  // independent Monte Carlo noise, all else the same
      const RenderedFrame a = renderFrame(spec, ra, fo);
      const RenderedFrame b = renderFrame(spec, rb, fo);
      studyFrame(a, b, spec.spp, minSpp, tolerance, st);
      traced += a.cameraRays + b.cameraRays;
      fixed += a.fixedSppCameraRays + b.fixedSppCameraRays;
    }
    if (st.blockRatios.empty()) continue;
    std::vector<double>& v = st.blockRatios;
    std::sort(v.begin(), v.end());
    auto pct = [&](double p) { return v[std::size_t(p * (v.size() - 1))]; };
    auto below = [&](double t) {
      return 100.0 * double(std::lower_bound(v.begin(), v.end(), t) - v.begin()) / v.size();
    };
    std::printf(
        "  %-10s %d frames, %.2f M px: se/sigma RMS %.3f (marker pixels %.3f); blocks p10 %.3f "
        "p50 %.3f p90 %.3f p99 %.3f max %.3f; blocks below 0.25: %.1f%%, below 0.5: %.1f%%; "
        "predicted samples %.3f of fixed; traced %.3f of fixed\n",
        setName(set), n, st.pixels * 1e-6, std::sqrt(st.sumRatio2 / st.pixels),
        st.markerPixels > 0 ? std::sqrt(st.markerSumRatio2 / st.markerPixels) : 0.0, pct(0.1),
        pct(0.5), pct(0.9), pct(0.99), v.back(), below(0.25), below(0.5),
        st.predictedSamples / st.fixedSamples, fixed > 0 ? traced / fixed : 1.0);
    std::vector<double>& m = st.markerBlockRatios;
    if (m.empty()) continue;
    std::sort(m.begin(), m.end());
    const double mBelow =
        100.0 * double(std::lower_bound(m.begin(), m.end(), 0.25) - m.begin()) / m.size();
    std::printf(
        "  %-10s marker blocks (>= 16 marker px of 8x8): %zu, se/sigma p50 %.3f p90 %.3f p99 %.3f "
        "max %.3f; below 0.25: %.1f%%\n",
        setName(set), m.size(), m[m.size() / 2], m[std::size_t(0.9 * (m.size() - 1))],
        m[std::size_t(0.99 * (m.size() - 1))], m.back(), mBelow);
  }
  return 0;
}

void printSet(const char* name, const projmark::SetReport& r) {
  if (r.items == 0) return;
  const auto& t = r.timing;
  std::printf(
      "  %-10s %4d items, wall %.1f s (%.1f-%.1f s of the run), camera samples %.1f M of %.1f M "
      "at fixed spp (%.3f), item-seconds: setup %.1f, render %.1f, sensor+labels %.1f, write "
      "%.1f\n",
      name, r.items, r.wallSeconds, r.firstStart, r.lastEnd, t.cameraSamples * 1e-6,
      t.fixedSppSamples * 1e-6, t.fixedSppSamples > 0 ? t.cameraSamples / t.fixedSppSamples : 1.0,
      t.setup, t.render, t.sensor, t.write);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app(
      "projmark generate on the paper's \"Full\" set (1000 positives, 1000 negatives, 20 "
      "validation frames): wall time, time split and ray rate vs raw Embree.");
  std::string spec = std::string(PROJMARK_SOURCE_DIR) + "/scenes/datasets/square_full.json";
  std::string out = "bench-generate-out";
  int threads = 0, stride = 61, inFlight = 0, noiseStudy = 0, minSpp = -1, maxDepth = 0;
  int lensPoints = 0, spp = 0, markerSpp = 0;
  double markerTolerance = 0;
  bool adaptiveStudy = false;
  std::string pinhole, criterion;
  double scale = 1.0, maxRecorded = 3e7, tolerance = -1;
  bool rr = false, pointPanel = false;
  std::string samplerName;  // empty: the renders' own (RenderSettings default)
  app.add_option("spec", spec,
                 "dataset spec JSON (its test set is dropped, validation set to 10 x scale poses "
                 "at 250 ms, tilt 0 and 15 deg)")
      ->capture_default_str();
  app.add_option("--threads", threads, "threads, 0 = all")->capture_default_str();
  app.add_option("--out", out, "dataset directory (removed first)")->capture_default_str();
  app.add_option("--scale", scale, "multiplies the positive and negative counts, e.g. 0.1")
      ->check(CLI::Range(0.001, 1000.0))
      ->capture_default_str();
  app.add_option("--stride", stride, "record the rays of every N-th pixel of every render")
      ->check(CLI::Range(1, 1 << 30))
      ->capture_default_str();
  app.add_option("--max-recorded", maxRecorded,
                 "cap on recorded rays; renders past it are not recorded")
      ->check(CLI::Range(0.0, 1e12))
      ->capture_default_str();
  app.add_flag("--rr", rr, "render with Russian roulette (the renderer's default is off)");
  app.add_option("--in-flight", inFlight,
                 "items side by side (GenerateOptions::itemsInFlight; 0 = the default, 1 = one "
                 "at a time)")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  app.add_option("--min-spp", minSpp,
                 "overrides the spec's adaptive sampling min_spp (0 = off, -1 = the spec's)")
      ->check(CLI::Range(-1, 1 << 20))
      ->capture_default_str();
  app.add_option("--tolerance", tolerance,
                 "overrides the spec's adaptive sampling tolerance (<= 0 = the spec's)")
      ->capture_default_str();
  app.add_flag("--point-sampled-panel", pointPanel,
               "the spec's projector_footprint off: the panel sampled at points (the "
               "renderer's reference, with the pixel grid's Monte Carlo speckle)");
  app.add_option("--projector-lens-points", lensPoints,
                 "overrides the spec's projector_lens_points (1: the sampled aperture point "
                 "only; 0 = the spec's)")
      ->check(CLI::Range(0, 32))
      ->capture_default_str();
  app.add_option("--noise-study", noiseStudy,
                 "render the first N frames of each set twice with independent render seeds, "
                 "print Monte Carlo noise vs sensor noise, and exit (0 = off)")
      ->check(CLI::Range(0, 1 << 20))
      ->capture_default_str();
  app.add_option("--pinhole", pinhole,
                 "--noise-study: render the camera, the projectors or both through pinholes "
                 "(same exposure and focus)")
      ->check(CLI::IsMember({"camera", "projector", "both"}));
  app.add_option("--max-depth", maxDepth,
                 "--noise-study: cap on the path vertices after the camera (1 = direct light "
                 "only; 0 = the frame's)")
      ->check(CLI::Range(0, 64))
      ->capture_default_str();
  app.add_option("--criterion", criterion,
                 "overrides the spec's adaptive sampling criterion (variance or net_halves)")
      ->check(CLI::IsMember({"variance", "net_halves"}));
  app.add_option("--marker-tolerance", markerTolerance,
                 "overrides the spec's adaptive sampling marker_tolerance (0 = the spec's)")
      ->check(CLI::Range(0.0, 10.0));
  app.add_option("--marker-spp", markerSpp,
                 "overrides the spec's adaptive sampling marker_spp (0 = the spec's)")
      ->check(CLI::Range(0, 1 << 16));
  app.add_flag("--adaptive", adaptiveStudy,
               "--noise-study: render with the spec's adaptive sampling (spp the cap), as the "
               "generator does, instead of at fixed spp");
  app.add_option("--spp", spp, "overrides the spec's spp (the adaptive cap; 0 = the spec's)")
      ->check(CLI::Range(0, 1 << 16))
      ->capture_default_str();
  app.add_option("--sampler", samplerName,
                 "overrides the renders' depth-0 sampler: sobol or independent (default: the "
                 "renders' own, sobol)")
      ->check(CLI::IsMember({"sobol", "independent"}));
  if (auto code = projmark::parseCommandLine(app, argc, argv)) return *code;
  // Empty: the renders' own (RenderSettings default).
  std::optional<projmark::Sampler> sampler;
  if (!samplerName.empty()) sampler = projmark::samplerFromName(samplerName);
  projmark::DatasetSpec s = projmark::loadDatasetSpec(spec);
  if (pointPanel) s.projectorFootprint = false;
  if (lensPoints > 0) s.projectorLensPoints = lensPoints;
  if (spp > 0) s.spp = spp;
  s.positives.count = static_cast<int>(s.positives.count * scale);
  s.negatives.count = static_cast<int>(s.negatives.count * scale);
  s.test.clear();
  s.validation.resize(1);
  s.validation[0].poses = std::max(1, static_cast<int>(10 * scale));
  s.validation[0].exposureMs = {250};
  s.validation[0].tiltDeg = {0, 15};
  if (minSpp >= 0) s.adaptive.minSpp = minSpp;
  if (tolerance > 0) s.adaptive.tolerance = tolerance;
  if (markerTolerance > 0) s.adaptive.markerTolerance = markerTolerance;
  if (markerSpp > 0) s.adaptive.markerSpp = markerSpp;
  if (criterion == "variance") s.adaptive.criterion = projmark::AdaptiveCriterion::SampleVariance;
  if (criterion == "net_halves") s.adaptive.criterion = projmark::AdaptiveCriterion::NetHalves;
  if (noiseStudy > 0)
    return runNoiseStudy(s, noiseStudy, projmark::resolveThreads(threads),
                         s.adaptive.minSpp > 0 ? s.adaptive.minSpp : 4, s.adaptive.tolerance,
                         sampler, pinhole, maxDepth, adaptiveStudy);
  std::filesystem::remove_all(out);
  projmark::GenerateOptions o;
  o.seed = 1;
  o.threads = projmark::resolveThreads(threads);
  o.itemsInFlight = inFlight;
  projmark::ProgressBar bar(false);
  o.progress = bar.callback();
  // Recording costs a little (a push_back per recorded ray, ~1/stride of
  // them); the rates below include it.
  projmark::bench::RayRecorder recorder(stride, static_cast<std::size_t>(maxRecorded));
  o.frame.rayObserver = &recorder;
  if (rr) o.frame.russianRoulette = true;
  o.frame.sampler = sampler;
  auto t0 = std::chrono::steady_clock::now();
  projmark::GenerateReport r = projmark::generateDataset(s, out, o);
  bar.finish();
  const double secs = since(t0);
  double hitFraction = 0;
  std::size_t replayed = 0;
  const double single = replayRaysPerSecond(recorder, o.threads, &replayed, &hitFraction, false);
  const double streams = replayRaysPerSecond(recorder, o.threads, &replayed, &hitFraction, true);
  const double raw = std::max(single, streams);
  const auto& t = r.timing;
  std::printf("spec %s x%.3g: %d positives, %d negatives, %d validation frames (%d markers)\n",
              spec.c_str(), scale, r.summary.positives, r.summary.negatives,
              r.summary.validationFrames, r.summary.validationMarkers);
  std::printf(
      "wall %.1f s, %.2f positives/s, %d items run (%d surplus skipped, %d rewritten at the "
      "merge), %d threads, %d items in flight\n",
      secs, r.summary.positives / secs, r.itemsRun, r.itemsSurplus, r.summary.surplusRewritten,
      o.threads, r.itemsInFlight);
  // With several items in flight the stages overlap: their item-seconds add
  // up to more than the wall time (at most in-flight x wall).
  std::printf(
      "time split (item-seconds, %d in flight): setup %.1f s (%.0f%% of wall), render %.1f s "
      "(%.0f%%), sensor+labels %.1f s (%.0f%%), crop+encode+write %.1f s (%.0f%%), merge %.1f s "
      "(%.0f%%)\n",
      r.itemsInFlight, t.setup, 100 * t.setup / secs, t.render, 100 * t.render / secs, t.sensor,
      100 * t.sensor / secs, t.write, 100 * t.write / secs, r.mergeSeconds,
      100 * r.mergeSeconds / secs);
  std::printf(
      "camera samples %.1f M (%.2f M/s of wall time) of %.1f M at a fixed %d spp: %.3f "
      "(adaptive sampling %s)\n",
      t.cameraSamples * 1e-6, t.cameraSamples / secs * 1e-6, t.fixedSppSamples * 1e-6, s.spp,
      t.fixedSppSamples > 0 ? t.cameraSamples / t.fixedSppSamples : 1.0,
      s.adaptive.minSpp > 0 ? ("min_spp " + std::to_string(s.adaptive.minSpp) + ", tolerance " +
                               std::to_string(s.adaptive.tolerance))
                                  .c_str()
                            : "off");
  std::printf("per set:\n");
  printSet("positives", r.set(projmark::SetKind::Positives));
  printSet("negatives", r.set(projmark::SetKind::Negatives));
  printSet("validation", r.set(projmark::SetKind::Validation));
  // Render item-seconds / items in flight: the renders of the items in
  // flight share the threads, so this is about the rate while rendering.
  const double renderWall = t.render / r.itemsInFlight;
  std::printf(
      "generator rays %.1f M traced: %.2f M rays/s of wall time, %.2f M rays/s while "
      "rendering (render item-seconds / %d in flight)\n",
      t.embreeRays * 1e-6, t.embreeRays / secs * 1e-6,
      renderWall > 0 ? t.embreeRays / renderWall * 1e-6 : 0.0, r.itemsInFlight);
  std::printf(
      "raw Embree %.2f M rays/s (the faster of one at a time %.2f and as traced, with the "
      "renderer's per-pixel streams, %.2f): replay of %.2f M recorded generator rays (every "
      "%d-th pixel of %zu renders, %zu renders past the %.3g-ray cap not recorded; %.0f%% hit), "
      "same threads, best of 3\n",
      raw * 1e-6, single * 1e-6, streams * 1e-6, replayed * 1e-6, stride, recorder.logs().size(),
      recorder.skipped(), maxRecorded, 100 * hitFraction);
  std::printf("ratio generator / raw Embree = %.1f%% (whole run), %.1f%% (render stage)\n",
              100 * t.embreeRays / secs / raw,
              renderWall > 0 ? 100 * t.embreeRays / renderWall / raw : 0.0);
  std::printf("russian roulette %s\n", rr ? "on (--rr)" : "as the renders set it (default off)");
  std::printf("sampler %s\n",
              sampler ? projmark::samplerName(*sampler) : "as the renders set it (default sobol)");
  projmark::bench::printRayBudget(recorder.stats());
  return 0;
}
