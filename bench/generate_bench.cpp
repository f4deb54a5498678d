// Benchmark of `projmark generate` on the paper's largest training set:
// "Full" (1000 positives, 1000 negatives at 100x100) plus 20 validation
// frames (scenes/datasets/square_full.json with its test set dropped and 20
// validation frames). Prints wall time, positives per second and the camera
// sample rate. Usage: bench_generate [SPEC] [--threads T] [--out DIR] [--scale F]
//   --scale F multiplies the counts (e.g. 0.1 for a quick check).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "core/cli.h"
#include "core/json_reader.h"
#include "generator/generate.h"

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
  double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("spec %s x%.3g: %d positives, %d negatives, %d validation frames (%d markers)\n",
              spec.c_str(), scale, r.summary.positives, r.summary.negatives,
              r.summary.validationFrames, r.summary.validationMarkers);
  std::printf(
      "wall %.1f s, %.1f positives/s, %d items, %.2f M camera samples/s (%.0f M samples), %d "
      "threads\n",
      secs, r.summary.positives / secs, r.itemsRun, r.cameraRays / secs * 1e-6, r.cameraRays * 1e-6,
      o.threads);
  return 0;
}
