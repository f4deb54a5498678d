// Soak benchmark: generate a small dataset and train a cascade on it, again
// and again in one process. Checks that
//   - memory stays flat: resident set size after each iteration, compared
//     from the end of the warm-up on (SOAK_WARMUP iterations, default 1: the
//     first warms caches, Embree and TBB pools), may not grow by more than
//     SOAK_RSS_SLACK_MB (default 32) plus 5%;
//   - results stay byte-identical: the SHA-256 of every file the generator
//     writes, and of the cascade XML, equal the first iteration's.
// Beside the resident set it reports the heap glibc's allocator holds in use
// (mallinfo2: uordblks + hblkhd), so that growth of the resident set can be
// told apart: a leak grows the heap in use; an allocator that keeps freed
// pages, or a cache filling, grows the resident set only.
// Prints one line per iteration and a summary; exits 1 on growth or a
// difference.
//
// Usage: bench_soak [SPEC] (default: a built-in spec of 8 positives and 8
// negatives on the plain parts, or on the textured parts with
// SOAK_TEXTURED=1). Env:
//   SOAK_SECONDS       run until this much time has passed (default 120), at
//                      least three iterations
//   SOAK_ITERATIONS    run exactly this many iterations instead (>= 3)
//   SOAK_STAGES        stages of the cascade (default 2)
//   SOAK_DEEP_STAGES   also train, every iteration, a cascade of this many
//                      stages (e.g. 17, the paper's) on drawn markers
//                      (trainer/drawn_markers.h: 60 positives, 30 negatives
//                      per stage, SOAK_DEEP_BACKGROUNDS cluttered 816 x 544
//                      backgrounds, default 80, drawn once): the rendered
//                      soak set's cascade stops after a few stages, and the
//                      stages, mining and boosting of a deep training are
//                      what a long run repeats. Its false alarm target is
//                      that of 8 stages more, so that it trains all of them
//                      (0: off, the default)
//   SOAK_TRIM          1: after each iteration's figures, malloc_trim(0) hands
//                      the allocator's free pages back to the kernel, and the
//                      resident set after it is reported too: growth that the
//                      trim removes is memory freed but kept by the allocator
//   SOAK_WARMUP        iterations before the resident set is compared
//   SOAK_RSS_SLACK_MB  allowed growth (default 32) on top of 5 %
//   SOAK_CURVE         STEM: write STEM.csv (iteration, seconds, stages of
//                      both cascades, RSS and heap in use, MiB) and STEM.png (both curves)
//   SOAK_DIR           scratch folder (default /tmp/projmark-soak)
#include <malloc.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/json_reader.h"
#include "core/sha256.h"
#include "core/vec_file.h"
#include "generator/dataset_spec.h"
#include "generator/generate.h"
#include "trainer/cascade.h"
#include "trainer/drawn_markers.h"
#include "trainer/train.h"

namespace fs = std::filesystem;
using namespace projmark;

namespace {

// The built-in spec; textured: on the textured parts
// (assets/parts/*_textured.gltf), so that every frame opens, filters and
// drops the parts' four texture images.
std::string builtinSpec(bool textured) {
  const std::string suffix = textured ? "_textured" : "";
  return R"({"name": "soak)" + suffix + R"(", "marker": {"shape": "square", "size_px": 26},
  "effects": "full", "spp": 2,
  "positives": {"count": 8, "part": "plate)" +
         suffix + R"(", "markers_per_frame": 8},
  "negatives": {"count": 8, "parts": ["door)" +
         suffix + R"(_inside"], "resolution_scale": 0.1}})";
}

double rssMb() {
  std::ifstream statm("/proc/self/statm");
  long pages = 0, resident = 0;
  statm >> pages >> resident;
  return resident * static_cast<double>(::sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

// Bytes glibc's allocator has handed out and not had back: the small-block
// arenas' in-use bytes plus the mmap'ed large blocks.
double heapInUseMb() {
  const struct mallinfo2 mi = ::mallinfo2();
  return static_cast<double>(mi.uordblks + mi.hblkhd) / (1024.0 * 1024.0);
}

struct Sample {
  double seconds = 0, rss = 0, heap = 0, trimmed = 0;  // trimmed: RSS after malloc_trim
  std::size_t stages = 0, drawnStages = 0;
};

// STEM.csv and STEM.png: RSS and heap in use per iteration.
void writeCurve(const std::string& stem, const std::vector<Sample>& s, int warmup) {
  std::string csv =
      "iteration,seconds,stages,drawn_stages,rss_mib,heap_in_use_mib,rss_after_trim_mib\n";
  char line[160];
  for (std::size_t i = 0; i < s.size(); ++i) {
    std::snprintf(line, sizeof line, "%zu,%.2f,%zu,%zu,%.3f,%.3f,%.3f\n", i, s[i].seconds,
                  s[i].stages, s[i].drawnStages, s[i].rss, s[i].heap, s[i].trimmed);
    csv += line;
  }
  writeFileAtomic(stem + ".csv", csv);

  const int w = 900, h = 500, left = 80, right = 20, top = 40, bottom = 60;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  double lo = 1e300, hi = -1e300;
  for (const Sample& x : s) {
    lo = std::min({lo, x.rss, x.heap, x.trimmed > 0 ? x.trimmed : x.rss});
    hi = std::max({hi, x.rss, x.heap, x.trimmed});
  }
  lo = std::floor(lo / 8) * 8 - 8;  // a margin, so no curve runs along the frame
  hi = std::max(lo + 16, std::ceil(hi / 8) * 8 + 8);
  const double n = std::max<std::size_t>(1, s.size() - 1);
  auto px = [&](std::size_t i, double v) {
    return cv::Point(left + static_cast<int>((w - left - right) * (i / n)),
                     h - bottom - static_cast<int>((h - top - bottom) * (v - lo) / (hi - lo)));
  };
  const auto font = cv::FONT_HERSHEY_SIMPLEX;
  cv::rectangle(img, {left, top}, {w - right, h - bottom}, cv::Scalar(0, 0, 0), 1);
  for (int k = 0; k <= 4; ++k) {
    const double v = lo + (hi - lo) * k / 4;
    std::snprintf(line, sizeof line, "%.0f", v);
    cv::putText(img, line, px(0, v) + cv::Point(-60, 5), font, 0.45, cv::Scalar(0, 0, 0), 1);
  }
  for (std::size_t i = 0; i < s.size(); i += std::max<std::size_t>(1, s.size() / 10)) {
    std::snprintf(line, sizeof line, "%zu", i);
    cv::putText(img, line, px(i, lo) + cv::Point(-5, 20), font, 0.45, cv::Scalar(0, 0, 0), 1);
  }
  cv::line(img, px(warmup, lo), px(warmup, hi), cv::Scalar(180, 180, 180), 1);
  for (std::size_t i = 1; i < s.size(); ++i) {
    cv::line(img, px(i - 1, s[i - 1].rss), px(i, s[i].rss), cv::Scalar(200, 80, 0), 2);
    cv::line(img, px(i - 1, s[i - 1].heap), px(i, s[i].heap), cv::Scalar(0, 140, 0), 2);
    if (s[i].trimmed > 0)
      cv::line(img, px(i - 1, s[i - 1].trimmed), px(i, s[i].trimmed), cv::Scalar(0, 0, 200), 1);
  }
  cv::putText(img, "bench_soak, MiB: resident set (blue), heap in use (green), after trim (red)",
              {left, 25}, font, 0.5, cv::Scalar(0, 0, 0), 1);
  cv::putText(img, "iteration (grey line: end of warm-up)", {w / 2 - 150, h - 15}, font, 0.5,
              cv::Scalar(0, 0, 0), 1);
  std::vector<unsigned char> png;
  cv::imencode(".png", img, png);
  writeFileAtomic(stem + ".png", std::string(png.begin(), png.end()));
}

double envNumber(const char* name, double def) {
  const char* v = std::getenv(name);
  return v && *v ? std::atof(v) : def;
}

std::map<std::string, std::string> hashes(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file())
      out[fs::relative(e.path(), dir).generic_string()] = sha256File(e.path());
  return out;
}

}  // namespace

int main(int argc, char** argv) try {
  const double seconds = envNumber("SOAK_SECONDS", 120);
  const int iterations = static_cast<int>(envNumber("SOAK_ITERATIONS", 0));
  const int stages = static_cast<int>(envNumber("SOAK_STAGES", 2));
  const int deepStages = static_cast<int>(envNumber("SOAK_DEEP_STAGES", 0));
  const int deepBackgrounds = static_cast<int>(envNumber("SOAK_DEEP_BACKGROUNDS", 80));
  const int warmup = static_cast<int>(envNumber("SOAK_WARMUP", 1));
  const double slackMb = envNumber("SOAK_RSS_SLACK_MB", 32);
  const bool textured = envNumber("SOAK_TEXTURED", 0) != 0;

  const char* curve = std::getenv("SOAK_CURVE");
  const bool trim = envNumber("SOAK_TRIM", 0) != 0;
  const fs::path scratch = std::getenv("SOAK_DIR") ? std::getenv("SOAK_DIR") : "/tmp/projmark-soak";
  if (iterations != 0 && iterations < 3)
    throw std::runtime_error("SOAK_ITERATIONS: expected at least 3, got " +
                             std::to_string(iterations));
  if (deepStages < 0 || deepStages > 64)
    throw std::runtime_error("SOAK_DEEP_STAGES: expected 0-64, got " + std::to_string(deepStages));
  if (deepBackgrounds < 1 || deepBackgrounds > 10000)
    throw std::runtime_error("SOAK_DEEP_BACKGROUNDS: expected 1-10000, got " +
                             std::to_string(deepBackgrounds));
  if (stages < 1 || stages > 64)
    throw std::runtime_error("SOAK_STAGES: expected 1-64, got " + std::to_string(stages));
  if (warmup < 1 || (iterations != 0 && warmup >= iterations - 1))
    throw std::runtime_error("SOAK_WARMUP: expected at least 1 and two iterations after it");
  JsonDocument doc =
      argc > 1 ? JsonDocument::load(argv[1])
               : JsonDocument::parse(
                     builtinSpec(textured),
                     (scratch / (textured ? "soak_textured.json" : "soak.json")).string());
  const DatasetSpec spec = parseDatasetSpec(doc.root());

  std::map<std::string, std::string> first;
  std::vector<cv::Mat> drawnPositives, drawnBackgrounds;
  if (deepStages > 0) {
    for (int i = 0; i < 80; ++i)
      drawnPositives.push_back(trainer::drawPositive(trainer::DrawnShape::Square, {24, 24}, 1, i));
    for (int i = 0; i < deepBackgrounds; ++i)
      drawnBackgrounds.push_back(
          trainer::drawBackground(trainer::DrawnShape::Square, {816, 544}, 2, i));
  }
  std::vector<Sample> samples;
  int differences = 0;
  const auto start = std::chrono::steady_clock::now();
  for (int it = 0;; ++it) {
    const auto t0 = std::chrono::steady_clock::now();
    const fs::path dir = scratch / "dataset";
    fs::remove_all(dir);
    GenerateOptions gen;
    gen.seed = 11;
    gen.threads = 2;
    generateDataset(spec, dir, gen);

    trainer::CascadeParams params;
    params.window = spec.vecSize;
    const auto positives =
        readVecFile(dir / "train" / "positives.vec", spec.vecSize.width, spec.vecSize.height);
    std::vector<cv::Mat> backgrounds;
    for (const auto& p : readBackgroundList(dir / "train" / "bg.txt"))
      backgrounds.push_back(cv::imread(p.string(), cv::IMREAD_GRAYSCALE));
    params.projmark.numPos = static_cast<int>(positives.size() * 0.9);
    params.projmark.numNeg = 2 * params.projmark.numPos;
    params.projmark.seed = 5;
    trainer::TrainOptions opts;
    opts.numStages = stages;
    trainer::TrainResult result = trainer::trainCascade(positives, backgrounds, params, opts);
    trainer::Cascade cascade{params, result.stages};
    if (it == 0 && static_cast<int>(result.stages.size()) < stages)
      std::printf("  %zu of %d stages: %s\n", result.stages.size(), stages, result.message.c_str());

    auto h = hashes(dir);
    h["(cascade.xml)"] = sha256Hex(trainer::cascadeXml(cascade));
    std::size_t deep = 0;
    if (deepStages > 0) {
      trainer::CascadeParams dp;
      dp.window = {24, 24};
      dp.mode = trainer::HaarMode::All;
      dp.projmark.numPos = 60;
      dp.projmark.numNeg = 30;
      dp.projmark.seed = 5;
      trainer::TrainOptions dopts;
      dopts.numStages = deepStages + 8;
      dopts.maxNewStages = deepStages;
      trainer::TrainResult dr = trainer::trainCascade(drawnPositives, drawnBackgrounds, dp, dopts);
      deep = dr.stages.size();
      if (it == 0 && static_cast<int>(deep) < deepStages)
        std::printf("  drawn cascade: %zu of %d stages: %s\n", deep, deepStages,
                    dr.message.c_str());
      h["(drawn cascade.xml)"] = sha256Hex(trainer::cascadeXml(trainer::Cascade{dp, dr.stages}));
    }
    if (it == 0) {
      first = h;
    } else if (h != first) {
      ++differences;
      for (const auto& [k, v] : h)
        if (!first.count(k) || first[k] != v) std::printf("  differs: %s\n", k.c_str());
    }
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    Sample sample;
    sample.seconds = dt;
    sample.rss = rssMb();
    sample.heap = heapInUseMb();
    sample.stages = result.stages.size();
    sample.drawnStages = deep;
    samples.push_back(sample);
    if (trim) {
      ::malloc_trim(0);
      samples.back().trimmed = rssMb();
    }
    std::printf(
        "iteration %d: %.1f s, %zu files, %zu stages%s, RSS %.1f MiB%s, heap in use %.1f MiB%s\n",
        it, dt, h.size(), result.stages.size(),
        deepStages > 0 ? (" + " + std::to_string(deep) + " drawn").c_str() : "", samples.back().rss,
        trim ? (" (" + std::to_string(samples.back().trimmed).substr(0, 6) + " after the trim)")
                   .c_str()
             : "",
        samples.back().heap, it > 0 && h != first ? "  DIFFERS" : "");
    std::fflush(stdout);
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (iterations > 0 ? it + 1 >= iterations : elapsed + dt > seconds && it >= warmup + 1) break;
  }
  fs::remove_all(scratch / "dataset");
  if (curve) writeCurve(curve, samples, warmup);

  // From the end of the warm-up on: the baseline, the peak, the spread, and
  // the least-squares slope per iteration (less noisy than last - first).
  const std::size_t b = static_cast<std::size_t>(warmup);
  auto stats = [&](double Sample::*f, double& lo, double& hi, double& slope) {
    lo = 1e300, hi = -1e300;
    double sx = 0, sy = 0, sxx = 0, sxy = 0, n = 0;
    for (std::size_t i = b; i < samples.size(); ++i) {
      const double y = samples[i].*f;
      lo = std::min(lo, y), hi = std::max(hi, y);
      sx += i, sy += y, sxx += double(i) * i, sxy += i * y, n += 1;
    }
    slope = n > 1 ? (n * sxy - sx * sy) / (n * sxx - sx * sx) : 0;
  };
  double rLo, rHi, rSlope, hLo, hHi, hSlope, tLo, tHi, tSlope;
  stats(&Sample::rss, rLo, rHi, rSlope);
  stats(&Sample::heap, hLo, hHi, hSlope);
  stats(&Sample::trimmed, tLo, tHi, tSlope);
  const double base = samples[b].rss;
  const double allowed = base * 1.05 + slackMb;
  const bool grew = rHi > allowed;
  std::printf(
      "soak: %zu iterations (%d warm-up); after the warm-up RSS %.1f MiB, last %.1f MiB, range "
      "%.2f MiB (peak %.1f, allowed %.1f), slope %+.3f MiB/iteration; heap in use %.1f-%.1f MiB, "
      "range %.2f MiB, slope %+.3f MiB/iteration; outputs %s\n",
      samples.size(), warmup, base, samples.back().rss, rHi - rLo, rHi, allowed, rSlope, hLo, hHi,
      hHi - hLo, hSlope, differences ? "DIFFER" : "byte-identical");
  if (trim)
    std::printf(
        "soak: RSS after malloc_trim %.1f-%.1f MiB, range %.2f MiB, slope %+.3f MiB/iteration\n",
        tLo, tHi, tHi - tLo, tSlope);
  return grew || differences ? 1 : 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "error: %s\n", e.what());
  return 2;
}
