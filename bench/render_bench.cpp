// bench_render: the integrator's ray throughput against raw Embree casting of
// the same rays, in one run.
//
//   bench_render [SCENE.json] [--spp 16] [--threads 0] [--stride 8] [--rr]
//                [--repeats 3] [--scale 1] [--one-lamp]
//                [--compare rr|lamps|sampler|adaptive] [--min-spp 4]
//                [--tolerance 0.5] [--criterion variance|net_halves]
//                [--sampler sobol|independent] [--noise-curve 4,16,64 [--csv F]]
//                [--against OTHER.json] [--projector-lens-points 16]
//
// 1. Renders the scene (default scenes/plate.json at its 1632 x 1088) at the
//    given spp and counts every rtcIntersect1 / rtcOccluded1 the integrator
//    issues: integrator rays/s = rays / tracing wall time (shading, sampling,
//    AOVs and all). Timed as the best of `repeats` rounds, each round a raw
//    replay (2. below) and then an integrator render, so that both sides
//    see the same host state: on a shared 2-core machine one timed run is
//    mostly noise, and best-of-N against best-of-N is the fair ratio.
//    `--scale` multiplies the camera resolution (same field of view) for
//    reduced runs, e.g. under callgrind.
// 2. Records the rays of every `stride`-th pixel and re-casts exactly those
//    with bare rtcIntersect1 / rtcOccluded1 (no shading) on the same threads,
//    in the Embree scene the integrator traced: raw Embree rays/s. That
//    scene is flat (renderer/trace_scene.h): one BVH over the parts'
//    triangles and the lamps' quads, no instance level. Single-ray calls
//    with a default context are the fastest way Embree traces these
//    incoherent rays one by one. Then the same rays once more with the calls
//    the integrator makes (camera rays and shadow rays as per-pixel
//    rtcIntersect1M / rtcOccluded1M streams, bench/ray_replay.h). The ratio
//    is taken against the faster of the two.
// 3. Prints the ray budget: rays per camera sample by depth and kind.
// Goal: integrator >= 50% of raw.
//
// --compare rr|lamps|sampler instead compares Russian roulette off and on,
// NEE to every lamp against one-sample lamp selection, or independent
// against Sobol' depth-0 samples (RenderSettings::sampler): two renders with
// different seeds each, variance per pixel from their difference
// (E[(a - b)^2] / 2), efficiency = 1 / (variance x tracing time), and both
// means (unbiasedness check).
//
// --noise-curve 4,16,64 measures the Monte Carlo noise on the markers
// against the samples per pixel, with the projector's footprint average
// (RenderSettings::projectorFootprint) off ("off"), on with the sampled
// aperture point alone ("1 point", projectorLensPoints = 1) and on with the
// aperture points of --projector-lens-points (default 16, "on"; renderer/
// projector.h): per spp two renders with
// different seeds, relative noise = sqrt(mean over marker pixels (AOV
// markerId >= 0) of (a - b)^2 / 2) / their mean radiance; the process's CPU
// seconds per render; a least-squares fit noise = C spp^slope and
// CPU s = a + b spp, and from them the CPU seconds to 1 % relative noise.
// --csv writes the rows.
//
// --compare adaptive measures adaptive sampling (RenderSettings::adaptive)
// against the fixed-spp render with a rough sensor noise floor: the scene's
// "sensor" if it has one, else the "zeiss" preset exposed so that the
// 99.9th percentile of the fixed render's radiance fills 80% of the full
// well; sigma^2(L) = var_const + var_per_radiance L as
// generator/sensor_radiance_noise.h derives it (shot, dark and read noise,
// the output step). It prints the samples traced, the tracing times, the
// bias of stopping early (image mean of adaptive minus fixed, same seed:
// they share their first samples) and each render's error against a second
// fixed render (other seed) in units of sigma.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <limits>
#include <string>
#include <vector>

#include <embree3/rtcore.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <opencv2/core.hpp>

#include "bench/ray_recorder.h"
#include "bench/ray_replay.h"
#include "core/cli.h"
#include "generator/sensor_radiance_noise.h"
#include "renderer/render.h"
#include "renderer/scene_geometry.h"
#include "renderer/sensor.h"
#include "renderer/trace_scene.h"
#include "scenes/scene.h"

#ifndef PROJMARK_SOURCE_DIR
#define PROJMARK_SOURCE_DIR "."
#endif

namespace {
double cpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}
// Variance x time of two variants (see the header).
int compareEfficiency(const projmark::Scene& scene, const projmark::SceneGeometry& geometry,
                      projmark::RenderSettings rs, const std::string& what) {
  double eff[2] = {0, 0};
  const bool roulette = what == "rr", sampler = what == "sampler";
  const char* names[2] = {roulette  ? "roulette off"
                          : sampler ? "independent "
                                    : "every lamp ",
                          roulette  ? "roulette on "
                          : sampler ? "sobol       "
                                    : "one lamp   "};
  for (int rr = 0; rr < 2; ++rr) {
    if (roulette)
      rs.russianRoulette = rr == 1;
    else if (sampler)
      rs.sampler = rr == 1 ? projmark::Sampler::Sobol : projmark::Sampler::Independent;
    else
      rs.lampSampling =
          rr == 1 ? projmark::LampSampling::OneByIntensity : projmark::LampSampling::Every;
    double seconds = 0, rays = 0;
    cv::Mat img[2];
    for (int k = 0; k < 2; ++k) {
      rs.seed = 1000 + k;
      projmark::RenderResult r = projmark::render(scene, geometry, rs);
      seconds += r.stats.seconds;
      rays += double(r.stats.intersectRays + r.stats.shadowRays);
      img[k] = r.radiance;
    }
    cv::Mat diff = img[0] - img[1];
    const double variance = cv::mean(diff.mul(diff))[0] / 2.0;  // per render of rs.spp
    const double mean = 0.5 * (cv::mean(img[0])[0] + cv::mean(img[1])[0]);
    eff[rr] = 1.0 / (variance * seconds / 2.0);
    std::printf(
        "%s  mean radiance %.6g, pixel variance %.4g, %.3f s and %.2f M rays per "
        "render, efficiency 1/(var x s) %.4g\n",
        names[rr], mean, variance, seconds / 2.0, rays / 2.0 * 1e-6, eff[rr]);
  }
  std::printf("efficiency %s / %s = %.3f (> 1: less variance per second)\n", names[1], names[0],
              eff[1] / eff[0]);
  return 0;
}

// Marker noise against spp: point-sampled panel, footprint with one aperture
// point, footprint with rs's aperture points (see the header).
int noiseCurve(const projmark::Scene& scene, const projmark::SceneGeometry& geometry,
               projmark::RenderSettings rs, const std::vector<int>& spps, const std::string& csv) {
  std::FILE* out = csv.empty() ? nullptr : std::fopen(csv.c_str(), "w");
  if (!csv.empty() && !out) {
    std::fprintf(stderr, "bench_render: cannot write %s\n", csv.c_str());
    return 2;
  }
  if (out) std::fprintf(out, "footprint,spp,relative_noise,cpu_s_per_render,marker_mean\n");
  std::printf("%-9s %6s %14s %12s %12s\n", "footprint", "spp", "marker noise", "CPU s", "mean");
  const char* names[3] = {"off", "1 point", "on"};
  const int lensPoints = rs.projectorLensPoints;
  double toOnePercent[3] = {0, 0, 0}, means[3] = {0, 0, 0};
  for (int on = 0; on < 3; ++on) {
    rs.projectorFootprint = on > 0;
    rs.projectorLensPoints = on == 2 ? lensPoints : 1;
    std::vector<double> lx, ly, sx, st;
    for (int spp : spps) {
      rs.spp = spp;
      cv::Mat img[2], ids;
      double cpu = 0;
      for (int k = 0; k < 2; ++k) {
        rs.seed = 1000 + k;
        rs.aovs = k == 0;
        const double c0 = cpuSeconds();
        projmark::RenderResult r = projmark::render(scene, geometry, rs);
        cpu += cpuSeconds() - c0;
        img[k] = r.radiance;
        if (k == 0) ids = r.markerId;
      }
      double d2 = 0, sum = 0;
      long n = 0;
      for (int y = 0; y < ids.rows; ++y)
        for (int x = 0; x < ids.cols; ++x) {
          if (ids.at<int>(y, x) < 0) continue;
          const double a = img[0].at<float>(y, x), b = img[1].at<float>(y, x);
          d2 += (a - b) * (a - b) / 2;
          sum += (a + b) / 2;
          ++n;
        }
      if (n == 0) {
        std::fprintf(stderr, "bench_render: the scene shows no marker pixels (AOV markerId)\n");
        return 2;
      }
      const double mean = sum / n, rel = std::sqrt(d2 / n) / mean;
      means[on] = mean;
      std::printf("%-9s %6d %14.5f %12.3f %12.6g\n", names[on], spp, rel, cpu / 2, mean);
      if (out) std::fprintf(out, "%s,%d,%.6g,%.6g,%.8g\n", names[on], spp, rel, cpu / 2, mean);
      lx.push_back(std::log(double(spp)));
      ly.push_back(std::log(rel));
      sx.push_back(spp);
      st.push_back(cpu / 2);
    }
    // Least squares: log noise = log C + slope log spp; CPU s = a + b spp.
    auto fit = [](const std::vector<double>& x, const std::vector<double>& y, double& a,
                  double& b) {
      const double n = double(x.size());
      double mx = 0, my = 0, sxy = 0, sxx = 0;
      for (std::size_t i = 0; i < x.size(); ++i) mx += x[i] / n, my += y[i] / n;
      for (std::size_t i = 0; i < x.size(); ++i)
        sxy += (x[i] - mx) * (y[i] - my), sxx += (x[i] - mx) * (x[i] - mx);
      b = sxx > 0 ? sxy / sxx : 0;
      a = my - b * mx;
    };
    double logC, slope, a, b;
    fit(lx, ly, logC, slope);
    fit(sx, st, a, b);
    // spp at 1 %: log 0.01 = log C + slope log spp.
    const double sppAt1 = slope < 0 ? std::exp((std::log(0.01) - logC) / slope) : HUGE_VAL;
    toOnePercent[on] = a + b * sppAt1;
    std::printf(
        "footprint %-7s: noise = %.4g spp^%.3f; %.4g CPU s per spp; 1 %% at %.4g spp, %.4g "
        "CPU s\n",
        names[on], std::exp(logC), slope, b, sppAt1, toOnePercent[on]);
  }
  std::printf(
      "CPU s to 1 %% marker noise, off / on = %.4g, 1 point / on = %.4g (on: %d aperture "
      "points); marker mean on / off = %.5f, on / 1 point = %.5f\n",
      toOnePercent[0] / toOnePercent[2], toOnePercent[1] / toOnePercent[2], lensPoints,
      means[2] / means[0], means[2] / means[1]);
  if (out) std::fclose(out);
  return 0;
}

// --against OTHER.json: the render time of the scene and of OTHER (e.g.
// scenes/plate.json against scenes/plate_textured.json: the cost of the
// glTF material's texture lookups), interleaved rounds, best of `repeats`.
int compareScenes(const projmark::Scene& a, const projmark::SceneGeometry& ga,
                  const std::string& otherPath, const projmark::RenderSettings& rs, int repeats) {
  projmark::Scene b = projmark::loadScene(otherPath);
  b.camera.width = a.camera.width;  // --scale applies to both
  b.camera.height = a.camera.height;
  b.camera.principalOffsetPx = a.camera.principalOffsetPx;
  const projmark::SceneGeometry gb(b);
  double best[2] = {1e300, 1e300}, rays[2] = {0, 0}, mean[2] = {0, 0};
  for (int rep = 0; rep < repeats; ++rep)
    for (int k = 0; k < 2; ++k) {
      const projmark::RenderResult r = projmark::render(k ? b : a, k ? gb : ga, rs);
      best[k] = std::min(best[k], r.stats.seconds);
      rays[k] = double(r.stats.intersectRays + r.stats.shadowRays);
      mean[k] = cv::mean(r.radiance)[0];
    }
  for (int k = 0; k < 2; ++k)
    std::printf("%s: best of %d %.3f s, %.2f M rays, %.2f M rays/s, mean radiance %.5g\n",
                k ? otherPath.c_str() : "scene", repeats, best[k], rays[k] * 1e-6,
                rays[k] / best[k] * 1e-6, mean[k]);
  std::printf("time %s / scene = %.3f\n", otherPath.c_str(), best[1] / best[0]);
  return 0;
}

// Adaptive sampling against fixed spp (see the header).
int compareAdaptive(const projmark::Scene& scene, const projmark::SceneGeometry& geometry,
                    projmark::RenderSettings rs, int minSpp, double tolerance) {
  rs.seed = 1000;
  const projmark::RenderResult fixed = projmark::render(scene, geometry, rs);
  rs.seed = 1001;
  const projmark::RenderResult other = projmark::render(scene, geometry, rs);
  projmark::SensorParams p = scene.sensor ? projmark::SensorModel::paramsFromJson(*scene.sensor)
                                          : projmark::sensorPreset("zeiss");
  const char* exposure = "the scene's sensor";
  if (!scene.sensor) {
    // Auto exposure: the 99.9th percentile radiance at 80% of the full well.
    cv::Mat sorted = fixed.radiance.reshape(1, 1).clone();
    cv::sort(sorted, sorted, cv::SORT_ASCENDING);
    const double l999 = sorted.at<float>(0, int(0.999 * (sorted.cols - 1)));
    p.fNumber = scene.camera.fNumber > 0 ? scene.camera.fNumber : p.fNumber;
    p.exposureTimeS = 1.0;
    const double kPerSecond = projmark::SensorModel(p).electronsPerRadiance();
    p.exposureTimeS = 0.8 * p.fullWellE / (kPerSecond * l999);
    exposure = "zeiss preset, auto exposure (99.9th percentile at 80% of the full well)";
  }
  const double k = projmark::SensorModel(p).electronsPerRadiance();
  const projmark::SensorRadianceNoise noise = projmark::sensorRadianceNoise(p);
  rs.adaptive.minSpp = minSpp;
  rs.adaptive.tolerance = tolerance;
  rs.adaptive.varConst = noise.varConst;
  rs.adaptive.varPerRadiance = noise.varPerRadiance;
  rs.seed = 1000;
  const projmark::RenderResult adaptive = projmark::render(scene, geometry, rs);

  // Errors against the other-seed render in units of the sensor's sigma at
  // that pixel (both renders' Monte Carlo errors add: a fixed render shows
  // sqrt(2) x its own error here).
  auto errorInSigma = [&](const cv::Mat& img) {
    double sum = 0;
    for (int y = 0; y < img.rows; ++y)
      for (int x = 0; x < img.cols; ++x) {
        const double ref = other.radiance.at<float>(y, x);
        const double sigma2 =
            rs.adaptive.varConst + rs.adaptive.varPerRadiance * std::max(ref, 0.0);
        const double d = img.at<float>(y, x) - ref;
        sum += d * d / sigma2;
      }
    return std::sqrt(sum / double(img.total()));
  };
  const double pixels = double(fixed.radiance.total());
  const double meanFixed = cv::mean(fixed.radiance)[0],
               meanAdaptive = cv::mean(adaptive.radiance)[0];
  std::printf(
      "sensor noise     %s: exposure %.4g s, k %.4g e- per W/(m^2 sr), sigma^2(L) = %.4g + %.4g "
      "L\n",
      exposure, p.exposureTimeS, k, rs.adaptive.varConst, rs.adaptive.varPerRadiance);
  std::printf("fixed            %d spp: %.0f camera samples, %.3f s tracing, %.2f M rays\n", rs.spp,
              double(fixed.stats.cameraSamples), fixed.stats.seconds,
              double(fixed.stats.intersectRays + fixed.stats.shadowRays) * 1e-6);
  std::printf(
      "adaptive         min %d, tolerance %.2f, %s: %.0f camera samples (%.2f per pixel, %.1f%% of "
      "fixed), %.3f s tracing (%.1f%%), %.2f M rays\n",
      minSpp, tolerance,
      rs.adaptive.criterion == projmark::AdaptiveCriterion::NetHalves ? "net halves" : "variance",
      double(adaptive.stats.cameraSamples), double(adaptive.stats.cameraSamples) / pixels,
      100.0 * double(adaptive.stats.cameraSamples) / double(fixed.stats.cameraSamples),
      adaptive.stats.seconds, 100.0 * adaptive.stats.seconds / fixed.stats.seconds,
      double(adaptive.stats.intersectRays + adaptive.stats.shadowRays) * 1e-6);
  std::printf("bias             image mean fixed %.6g, adaptive %.6g: %+.4f%% (same seed)\n",
              meanFixed, meanAdaptive, 100.0 * (meanAdaptive / meanFixed - 1.0));
  std::printf(
      "error / sigma    rms against a second fixed render: fixed %.4f, adaptive %.4f "
      "(sqrt(2) x a render's own error if the two were alike)\n",
      errorInSigma(fixed.radiance), errorInSigma(adaptive.radiance));
  return 0;
}

// One timed integrator round. Out of line under its own name so that
// callgrind can count it alone:
//   valgrind --tool=callgrind --collect-atstart=no
//            --toggle-collect='*timedIntegratorRender*' bench_render ...
// (the other renders, the logged one and the 1 spp buffer check, are not
// the integrator's figure).
__attribute__((noinline)) void timedIntegratorRender(const projmark::Scene& scene,
                                                     const projmark::SceneGeometry& geometry,
                                                     const projmark::RenderSettings& rs,
                                                     projmark::RenderResult& r) {
  projmark::renderInto(scene, geometry, rs, r);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("Integrator vs raw Embree ray throughput on one scene.");
  std::string scenePath = std::string(PROJMARK_SOURCE_DIR) + "/scenes/plate.json";
  int spp = 16, threads = 0, stride = 8, repeats = 3;
  double scale = 1.0;
  bool rr = false, oneLamp = false;
  int minSpp = 4;
  double tolerance = 0.5;
  std::string compare, sampler = "sobol", criterion = "variance", csv, against;
  std::vector<int> noiseSpp;
  app.add_option("scene", scenePath, "scene JSON")->capture_default_str();
  app.add_option("--spp", spp, "samples per pixel")->capture_default_str();
  app.add_option("--threads", threads, "threads, 0 = all")->capture_default_str();
  app.add_option("--stride", stride, "record the rays of every N-th pixel")->capture_default_str();
  app.add_option("--repeats", repeats,
                 "timed rounds, each a raw replay then an integrator render, interleaved (the "
                 "best of each is reported)")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  app.add_option("--scale", scale,
                 "camera resolution factor (same field of view), e.g. 0.25 for a reduced run")
      ->check(CLI::Range(0.01, 1.0))
      ->capture_default_str();
  app.add_flag("--rr", rr, "render with Russian roulette (RenderSettings default: off)");
  app.add_flag("--one-lamp", oneLamp, "one-sample lamp selection instead of NEE to every lamp");
  app.add_option("--compare", compare,
                 "variance x time: rr (roulette off vs on), lamps (every lamp vs one-sample) or "
                 "sampler (independent vs sobol); "
                 "adaptive: adaptive sampling vs fixed spp with a rough sensor noise floor")
      ->check(CLI::IsMember({"rr", "lamps", "sampler", "adaptive"}));
  app.add_option("--min-spp", minSpp, "--compare adaptive: AdaptiveSampling::minSpp")
      ->capture_default_str();
  app.add_option("--tolerance", tolerance, "--compare adaptive: AdaptiveSampling::tolerance")
      ->capture_default_str();
  app.add_option("--criterion", criterion,
                 "--compare adaptive: AdaptiveSampling::criterion, variance (per pixel s^2 / n) "
                 "or net_halves (per 4x4 block, the halves' difference)")
      ->check(CLI::IsMember({"variance", "net_halves"}))
      ->capture_default_str();
  app.add_option("--sampler", sampler,
                 "depth-0 dimension pairs: sobol (RenderSettings default) or independent")
      ->check(CLI::IsMember({"sobol", "independent"}))
      ->capture_default_str();
  app.add_option("--noise-curve", noiseSpp,
                 "marker noise and CPU time at these samples per pixel (comma-separated), the "
                 "projector footprint off, on with one aperture point and on, fitted slopes and "
                 "CPU s to 1 % noise")
      ->delimiter(',')
      ->check(CLI::PositiveNumber);
  app.add_option("--csv", csv, "--noise-curve: also write the rows to this CSV file");
  int lensPoints = 16;
  app.add_option("--projector-lens-points", lensPoints,
                 "RenderSettings::projectorLensPoints (--noise-curve: of its \"on\" rows)")
      ->check(CLI::Range(1, 32))
      ->capture_default_str();
  app.add_option("--against", against,
                 "render time of the scene against that of this other scene JSON, interleaved, "
                 "best of --repeats");
  if (auto code = projmark::parseCommandLine(app, argc, argv)) return *code;

  projmark::Scene scene = projmark::loadScene(scenePath);
  if (scale != 1.0) {
    // fx = focal / sensor width x width: the field of view stays.
    projmark::CameraModel& c = scene.camera;
    c.width = std::max(1, int(std::lround(c.width * scale)));
    c.height = std::max(1, int(std::lround(c.height * scale)));
    c.principalOffsetPx *= scale;
  }
  auto t0 = std::chrono::steady_clock::now();
  projmark::SceneGeometry geometry(scene);
  double buildS = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  projmark::RenderSettings rs;
  rs.spp = spp;
  rs.threads = threads;
  rs.russianRoulette = rr;
  rs.sampler = projmark::samplerFromName(sampler);
  rs.projectorLensPoints = lensPoints;
  rs.lampSampling =
      oneLamp ? projmark::LampSampling::OneByIntensity : projmark::LampSampling::Every;
  rs.adaptive.criterion = criterion == "net_halves" ? projmark::AdaptiveCriterion::NetHalves
                                                    : projmark::AdaptiveCriterion::SampleVariance;
  if (!noiseSpp.empty()) return noiseCurve(scene, geometry, rs, noiseSpp, csv);
  if (compare == "adaptive") return compareAdaptive(scene, geometry, rs, minSpp, tolerance);
  if (!compare.empty()) return compareEfficiency(scene, geometry, rs, compare);
  if (!against.empty()) return compareScenes(scene, geometry, against, rs, repeats);
  projmark::bench::RayRecorder recorder(stride, std::numeric_limits<std::size_t>::max());
  // Warm-up (page faults, TBB start) on a throw-away render without logging.
  {
    projmark::Scene small = scene;
    small.camera.width = 64;
    small.camera.height = 64;
    projmark::RenderSettings w = rs;
    w.spp = 1;
    projmark::render(small, geometry, w);
  }
  // The recorded render: the rays the replays re-cast.
  rs.observer = &recorder;
  projmark::RenderResult r = projmark::render(scene, geometry, rs);
  rs.observer = nullptr;
  const projmark::RayLog& log = recorder.logs().front();
  std::size_t recorded = 0, recordedShadow = 0;
  for (const auto& t : log.perTile) {
    recorded += t.size();
    for (const auto& ray : t) recordedShadow += ray.shadow;
  }
  // The scene the integrator traced: the parts, and the lamps if any, in one
  // flat BVH (renderer/trace_scene.h).
  RTCScene rtc = log.scene->embree();
  tbb::task_arena arena(projmark::resolveThreads(threads));
  // One replay of the recorded rays: wall and process CPU seconds.
  auto replayOnce = [&](RTCScene rtc, bool asTraced, double& wall, double& cpu) {
    std::atomic<std::uint64_t> hits{0};
    auto s = std::chrono::steady_clock::now();
    double c0 = cpuSeconds();
    arena.execute([&] {
      tbb::parallel_for(std::size_t(0), log.perTile.size(), [&](std::size_t tile) {
        hits += asTraced ? projmark::bench::replayRecordedRaysAsTraced(rtc, log.perTile[tile])
                         : projmark::bench::replayRecordedRays(rtc, log.perTile[tile]);
      });
    });
    cpu = cpuSeconds() - c0;
    wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - s).count();
  };
  // Rounds: raw one at a time, raw as traced, then the integrator (without
  // the observer, which costs a little); the best of each over the rounds.
  double best = 1e30, bestCpu = 1e30, streamBest = 1e30, streamCpu = 1e30;
  double integratorBest = 1e30, integratorCpu = 1e30;
  std::vector<double> integratorRuns;
  projmark::RenderResult r2;
  for (int rep = 0; rep < repeats; ++rep) {
    double wall, cpu;
    replayOnce(rtc, false, wall, cpu);
    best = std::min(best, wall);
    bestCpu = std::min(bestCpu, cpu);
    replayOnce(rtc, true, wall, cpu);
    streamBest = std::min(streamBest, wall);
    streamCpu = std::min(streamCpu, cpu);
    const double cpu0 = cpuSeconds();
    timedIntegratorRender(scene, geometry, rs, r2);
    integratorCpu = std::min(integratorCpu, cpuSeconds() - cpu0);
    integratorBest = std::min(integratorBest, r2.stats.seconds);
    integratorRuns.push_back(double(r2.stats.intersectRays + r2.stats.shadowRays) /
                             r2.stats.seconds);
  }
  // Every round traces the same rays (same seed): the stats are the last's.
  double integratorRays = double(r2.stats.intersectRays + r2.stats.shadowRays);
  const projmark::RenderStats budget = r2.stats;
  double integratorRate = integratorRays / integratorBest;
  // For reference: the same rays in the parts' scene alone (no lamp quads).
  // Not the baseline: rays that met a lamp pass through here.
  double partsBest = 0;
  if (log.scene->hasLamps()) {
    partsBest = 1e30;
    for (int rep = 0; rep < repeats; ++rep) {
      double wall, cpu;
      replayOnce(geometry.embreeScene(), false, wall, cpu);
      partsBest = std::min(partsBest, wall);
    }
  }
  double rawRate = double(recorded) / best;
  double streamRate = double(recorded) / streamBest;

  std::printf("scene            %s\n", scenePath.c_str());
  std::printf("resolution       %d x %d, %d spp, %d threads, %zu triangles, BVH build %.3f s\n",
              scene.camera.width, scene.camera.height, spp, projmark::resolveThreads(threads),
              geometry.triangleCount(), buildS);
  std::printf(
      "integrator       %.3f s (best of %d), %.2f M rays (%.2f M intersect + %.2f M shadow): "
      "%.2f Mrays/s\n",
      integratorBest, repeats, integratorRays * 1e-6, r2.stats.intersectRays * 1e-6,
      r2.stats.shadowRays * 1e-6, integratorRate * 1e-6);
  std::printf("integrator runs ");
  for (double rate : integratorRuns) std::printf(" %.2f", rate * 1e-6);
  std::printf(" Mrays/s (each round's, interleaved with the raw replays)\n");
  if (log.scene->hasLamps())
    std::printf(
        "traced scene     flat: the parts' triangles + %zu lamp quads in one BVH (no instance "
        "level), built once per lamp set in %.4f s\n",
        scene.lamps.size(), log.scene->buildSeconds());
  else
    std::printf("traced scene     the parts' scene (no lamps)\n");
  std::printf(
      "raw Embree       %.2f M recorded rays (%.2f M shadow, every %d-th pixel), best of %d, "
      "one at a time (rtcIntersect1/rtcOccluded1): %.3f s: %.2f Mrays/s\n",
      recorded * 1e-6, recordedShadow * 1e-6, stride, repeats, best, rawRate * 1e-6);
  std::printf(
      "raw as traced    the same rays with the integrator's calls (per pixel: camera rays as "
      "coherent rtcIntersect1M streams, shadow rays as rtcOccluded1M streams, the rest one at a "
      "time): %.3f s: %.2f Mrays/s\n",
      streamBest, streamRate * 1e-6);
  const double fastest = std::max(rawRate, streamRate);
  std::printf(
      "ratio            integrator / raw = %.1f%% (goal >= 50%%) against the faster of the two; "
      "%.1f%% against one at a time, %.1f%% against as traced\n",
      100.0 * integratorRate / fastest, 100.0 * integratorRate / rawRate,
      100.0 * integratorRate / streamRate);
  if (partsBest > 0)
    std::printf(
        "parts-only scene same rays without the lamp quads: %.3f s: %.2f Mrays/s (ratio "
        "against it %.1f%%, reference only)\n",
        partsBest, recorded / partsBest * 1e-6, 100.0 * integratorRate / (recorded / partsBest));
  // CPU time of the process (all threads): on a loaded machine wall time
  // measures the other processes too, CPU time mostly this one's work.
  double cpuRatio =
      (integratorRays / integratorCpu) / (double(recorded) / std::min(bestCpu, streamCpu));
  std::printf(
      "cpu time         integrator %.3f s, raw %.3f s (faster replay), best of %d each: ratio "
      "%.1f%% (per CPU second)\n",
      integratorCpu, std::min(bestCpu, streamCpu), repeats, 100.0 * cpuRatio);
  std::printf("russian roulette %s, lamps: %s\n", rs.russianRoulette ? "on (--rr)" : "off",
              oneLamp ? "one-sample selection (--one-lamp)" : "NEE to every lamp");
  projmark::bench::printRayBudget(budget);
  // What a fresh RenderResult costs (allocation, page faults, fill) against
  // renderInto() reusing one, at 1 spp where it shows: process CPU seconds
  // of 3 renders each, same settings.
  {
    projmark::RenderSettings one = rs;
    one.spp = 1;
    double c0 = cpuSeconds();
    for (int k = 0; k < 3; ++k) projmark::render(scene, geometry, one);
    const double fresh = cpuSeconds() - c0;
    projmark::RenderResult reused;
    projmark::renderInto(scene, geometry, one, reused);
    c0 = cpuSeconds();
    for (int k = 0; k < 3; ++k) projmark::renderInto(scene, geometry, one, reused);
    const double again = cpuSeconds() - c0;
    std::printf(
        "result buffers   3 renders at 1 spp: fresh RenderResult %.3f CPU s, renderInto reusing "
        "one %.3f CPU s (%.1f%% less)\n",
        fresh, again, 100.0 * (1.0 - again / fresh));
  }
  (void)r;
  return 0;
}
