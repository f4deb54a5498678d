// `projmark generate` as a library call: plan, shard, skip complete items,
// run the rest, and merge once every item of the plan is complete.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>

#include "core/progress.h"
#include "generator/dataset_spec.h"
#include "generator/dataset_writer.h"
#include "generator/frame_builder.h"
#include "generator/work_plan.h"

namespace projmark {

struct GenerateOptions {
  std::uint64_t seed = 0;
  int threads = 0;  // renderer threads, 0 = all
  Shard shard;
  bool merge = true;  // merge when the plan is complete after this run
  ProgressCallback progress;
};

struct GenerateReport {
  int itemsInPlan = 0;
  int itemsInShard = 0;
  int itemsSkipped = 0;  // already complete (resume)
  int itemsRun = 0;
  bool merged = false;
  MergeSummary summary;
  double seconds = 0;
  double cameraRays = 0;  // camera samples traced by this run
  ItemTiming timing;      // wall seconds by stage, summed over the items run
  double mergeSeconds = 0;
};

// Writes into `dir`: plan.json first, then items, then (if complete) the
// aggregates. Throws InputError if `dir` holds a different dataset.
GenerateReport generateDataset(const DatasetSpec& spec, const std::filesystem::path& dir,
                               const GenerateOptions& options);

}  // namespace projmark
