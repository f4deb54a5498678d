// Soak benchmark: generate a small dataset and train a short cascade on it,
// again and again in one process, for SOAK_SECONDS (default 120). Checks
// that
//   - memory stays flat: resident set size after each iteration, compared
//     from the second iteration on (the first warms caches, Embree and TBB
//     pools), may not grow by more than SOAK_RSS_SLACK_MB (default 32) plus
//     5%;
//   - results stay byte-identical: the SHA-256 of every file the generator
//     writes, and of the cascade XML, equal the first iteration's.
// Prints one line per iteration and a summary; exits 1 on growth or a
// difference.
//
// Usage: bench_soak [SPEC] (default: a built-in spec of 8 positives and 8
// negatives). Env: SOAK_SECONDS, SOAK_RSS_SLACK_MB, SOAK_DIR (scratch
// folder, default /tmp/projmark-soak).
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

#include "core/json_reader.h"
#include "core/sha256.h"
#include "core/vec_file.h"
#include "generator/dataset_spec.h"
#include "generator/generate.h"
#include "trainer/cascade.h"
#include "trainer/train.h"

namespace fs = std::filesystem;
using namespace projmark;

namespace {

constexpr const char* kSpec = R"({
  "name": "soak",
  "marker": {"shape": "square", "size_px": 26},
  "effects": "full",
  "spp": 2,
  "positives": {"count": 8, "part": "plate", "markers_per_frame": 8},
  "negatives": {"count": 8, "parts": ["door_inside"], "resolution_scale": 0.1}
})";

double rssMb() {
  std::ifstream statm("/proc/self/statm");
  long pages = 0, resident = 0;
  statm >> pages >> resident;
  return resident * static_cast<double>(::sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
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
  const double slackMb = envNumber("SOAK_RSS_SLACK_MB", 32);
  const fs::path scratch = std::getenv("SOAK_DIR") ? std::getenv("SOAK_DIR") : "/tmp/projmark-soak";
  JsonDocument doc = argc > 1 ? JsonDocument::load(argv[1])
                              : JsonDocument::parse(kSpec, (scratch / "soak.json").string());
  const DatasetSpec spec = parseDatasetSpec(doc.root());

  std::map<std::string, std::string> first;
  std::vector<double> rss;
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
    opts.numStages = 2;
    trainer::TrainResult result = trainer::trainCascade(positives, backgrounds, params, opts);
    trainer::Cascade cascade{params, result.stages};

    auto h = hashes(dir);
    h["(cascade.xml)"] = sha256Hex(trainer::cascadeXml(cascade));
    if (it == 0) {
      first = h;
    } else if (h != first) {
      ++differences;
      for (const auto& [k, v] : h)
        if (!first.count(k) || first[k] != v) std::printf("  differs: %s\n", k.c_str());
    }
    rss.push_back(rssMb());
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("iteration %d: %.1f s, %zu files, %zu stages, RSS %.1f MiB%s\n", it, dt, h.size(),
                result.stages.size(), rss.back(), it > 0 && h != first ? "  DIFFERS" : "");
    std::fflush(stdout);
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (elapsed + dt > seconds && it >= 2) break;  // at least three iterations
  }
  fs::remove_all(scratch / "dataset");

  const double base = rss[1], last = rss.back();
  double peak = 0;
  for (std::size_t i = 1; i < rss.size(); ++i) peak = std::max(peak, rss[i]);
  const double allowed = base * 1.05 + slackMb;
  const bool grew = peak > allowed;
  std::printf(
      "soak: %zu iterations; RSS after iteration 1 %.1f MiB, last %.1f MiB, peak %.1f MiB "
      "(allowed %.1f); growth per iteration %.2f MiB; outputs %s\n",
      rss.size(), base, last, peak, allowed,
      rss.size() > 2 ? (last - base) / static_cast<double>(rss.size() - 2) : 0.0,
      differences ? "DIFFER" : "byte-identical");
  return grew || differences ? 1 : 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "error: %s\n", e.what());
  return 2;
}
