// `projmark generate` as a library call: plan, shard, skip complete items,
// run the rest, and merge once every item of the plan is complete.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>

#include "core/progress.h"
#include "generator/dataset_spec.h"
#include "generator/dataset_writer.h"
#include "generator/item_record.h"
#include "generator/work_plan.h"

namespace projmark {

struct GenerateOptions {
  std::uint64_t seed = 0;
  int threads = 0;  // renderer threads, 0 = all
  // Items in flight at once, 0 = min(threads, 2). Two side by side keep
  // both cores busy through one item's single-threaded stretches (setup,
  // labels, PNG encoding) while the other renders; bytes do not depend on it.
  int itemsInFlight = 0;
  Shard shard;
  bool merge = true;  // merge when the plan is complete after this run
  // Fault injection for tests that interrupt a run (the Slurm kill and
  // requeue checks): after this process has completed `pauseAfterItems`
  // items, the worker that completed the last of them sleeps
  // `pauseSeconds` once before going on, so that a kill or requeue sent
  // in that window lands mid-run however fast the items are. 0 = off.
  // `projmark generate` takes it from PROJMARK_PAUSE_AFTER_ITEMS=N:SECONDS.
  int pauseAfterItems = 0;
  double pauseSeconds = 0;
  ProgressCallback progress;
  FrameOptions frame;  // every frame's (its threads: `threads`)
};

// One set's share of a run (items run, not skipped ones).
struct SetReport {
  int items = 0;
  // Wall seconds from the first of its items starting to the last finishing
  // (sets overlap a little where one ends and the next begins).
  double wallSeconds = 0;
  double firstStart = -1, lastEnd = 0;  // seconds since the run started
  ItemTiming timing;                    // summed over its items
};

struct GenerateReport {
  int itemsInPlan = 0;
  int itemsInShard = 0;
  int itemsSkipped = 0;  // already complete (resume)
  int itemsSurplus = 0;  // not run: their set's count was reached before them (work_plan.h)
  int itemsRun = 0;
  bool merged = false;
  MergeSummary summary;
  double seconds = 0;
  ItemTiming timing;  // wall seconds by stage and camera samples, summed over the items run
  double mergeSeconds = 0;
  int itemsInFlight = 1;
  SetReport sets[5];  // indexed by SetKind (1..4)
  const SetReport& set(SetKind k) const { return sets[static_cast<int>(k)]; }
};

// Writes into `dir`: plan.json first, then items, then (if complete) the
// aggregates. Throws InputError if `dir` holds a different dataset. Items
// are taken in plan order by itemsInFlight workers; each writes its files
// and then its record, so a kill at any moment leaves only complete items
// (and unreferenced temporary or orphan files that a resume overwrites).
GenerateReport generateDataset(const DatasetSpec& spec, const std::filesystem::path& dir,
                               const GenerateOptions& options);

}  // namespace projmark
