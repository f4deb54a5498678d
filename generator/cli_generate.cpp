// `projmark generate SPEC.json -o DIR [--seed S] [--threads T] [--shard i/N]`
// and `projmark generate --merge DIR`.
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>

#include "core/cli.h"
#include "core/error.h"
#include "core/progress.h"
#include "generator/dataset_writer.h"
#include "generator/generate.h"

namespace projmark {

namespace {

// PROJMARK_PAUSE_AFTER_ITEMS=N:SECONDS (GenerateOptions::pauseAfterItems),
// the tests' way to interrupt a shard at a known point.
void pauseFromEnvironment(GenerateOptions& opt) {
  const char* env = std::getenv("PROJMARK_PAUSE_AFTER_ITEMS");
  if (!env || !*env) return;
  const std::string text = env;
  const auto colon = text.find(':');
  char* end = nullptr;
  const long n = std::strtol(text.c_str(), &end, 10);
  const bool countOk = colon != std::string::npos && end == text.c_str() + colon && n > 0;
  const char* secondsText = countOk ? text.c_str() + colon + 1 : "";
  const double seconds = std::strtod(secondsText, &end);
  if (!countOk || end == secondsText || *end != '\0' || !(seconds >= 0 && seconds <= 3600))
    throw InputError(
        "environment variable PROJMARK_PAUSE_AFTER_ITEMS: expected N:SECONDS with N "
        "> 0 items and 0 <= SECONDS <= 3600, got '" +
        text + "'");
  opt.pauseAfterItems = static_cast<int>(n);
  opt.pauseSeconds = seconds;
}

}  // namespace

int generateCommand(int argc, char** argv) {
  CLI::App app(
      "Render a labeled dataset (positives, negatives, validation and test sets) from a "
      "dataset spec (docs/dataset-spec.md).",
      argv[0]);
  std::string specFile, outDir, shardText = "0/1", mergeDir;
  std::uint64_t seed = 1;
  int threads = 0;
  bool quiet = false, noMerge = false;
  app.add_option("spec", specFile, "dataset spec JSON");
  app.add_option("-o,--output", outDir, "output dataset directory");
  app.add_option("--seed", seed, "random seed: same spec and seed, same bytes")
      ->capture_default_str();
  app.add_option("--threads", threads, "render threads, 0 = all cores")->capture_default_str();
  app.add_option("--shard", shardText, "run only items with ordinal % N == i (i/N)")
      ->capture_default_str();
  app.add_option("--merge", mergeDir,
                 "only merge DIR (all shards complete): write lists, .vec, COCO and manifest");
  app.add_flag("--no-merge", noMerge, "do not merge even if this run completes the plan");
  app.add_flag("-q,--quiet", quiet, "no progress output");
  if (auto rc = parseCommandLine(app, argc, argv)) return *rc;

  if (!mergeDir.empty()) {
    if (!specFile.empty() || !outDir.empty())
      throw InputError("--merge DIR takes no spec and no -o");
    MergeSummary s = mergeDataset(mergeDir);
    if (!quiet)
      std::fprintf(stderr, "merged %s: %d positives, %d negatives, %d validation, %d test frames\n",
                   mergeDir.c_str(), s.positives, s.negatives, s.validationFrames, s.testFrames);
    return kExitOk;
  }
  if (specFile.empty()) throw InputError("missing SPEC.json (see projmark generate --help)");
  if (outDir.empty()) throw InputError("missing -o DIR (see projmark generate --help)");
  // Everything is validated before the first byte is written.
  DatasetSpec spec = loadDatasetSpec(specFile);
  GenerateOptions opt;
  opt.seed = seed;
  opt.threads = resolveThreads(threads);
  opt.shard = parseShard(shardText);
  opt.merge = !noMerge;
  pauseFromEnvironment(opt);
  ProgressBar bar(quiet);
  opt.progress = bar.callback();
  GenerateReport r = generateDataset(spec, outDir, opt);
  bar.finish();
  if (!quiet) {
    std::fprintf(stderr,
                 "%s: %d of %d items in shard %s (%d already complete, %d surplus), %.1f s, %.2f "
                 "Msamples/s%s\n",
                 outDir.c_str(), r.itemsInShard, r.itemsInPlan, shardText.c_str(), r.itemsSkipped,
                 r.itemsSurplus, r.seconds,
                 r.seconds > 0 ? r.timing.cameraSamples / r.seconds * 1e-6 : 0.0,
                 r.merged ? "" : " (not merged: other shards incomplete)");
    if (r.merged)
      std::fprintf(stderr,
                   "dataset: %d positives, %d negatives%s, %d validation frames (%d markers), %d "
                   "test frames (%d markers)%s\n",
                   r.summary.positives, r.summary.negatives,
                   r.summary.centredNegatives > 0
                       ? (" (+ " + std::to_string(r.summary.centredNegatives) + " centred)").c_str()
                       : "",
                   r.summary.validationFrames, r.summary.validationMarkers, r.summary.testFrames,
                   r.summary.testMarkers,
                   (r.summary.positivesShort || r.summary.negativesShort)
                       ? " -- SHORT of the spec's counts, see manifest.json"
                       : "");
  }
  return kExitOk;
}

}  // namespace projmark
