#include "generator/generate.h"

#include <atomic>
#include <chrono>
#include <exception>
#include <mutex>
#include <thread>

#include <tbb/global_control.h>
#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include "core/atomic_file.h"
#include "core/cli.h"
#include "generator/item_record.h"
#include "generator/user_negatives.h"

namespace projmark {

namespace {

std::size_t sampleCount(const WorkItem& w, const nlohmann::json& rec) {
  if (w.set == SetKind::Positives) return rec["positives"].size();
  if (w.set == SetKind::Negatives) return rec["negatives"].size();
  return 1;
}

}  // namespace

GenerateReport generateDataset(const DatasetSpec& spec, const std::filesystem::path& dir,
                               const GenerateOptions& options) {
  auto start = std::chrono::steady_clock::now();
  auto now = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  GenerateReport report;
  std::vector<WorkItem> plan = buildPlan(spec);
  report.itemsInPlan = static_cast<int>(plan.size());
  const nlohmann::json planJson = makePlanJson(spec, options.seed, plan);
  writeOrCheckPlan(dir, planJson);
  if (planJson.contains("user_negatives")) importUserNegatives(planJson["user_negatives"], dir);

  std::vector<WorkItem> mine;
  for (const WorkItem& w : plan)
    if (options.shard.contains(w)) mine.push_back(w);
  report.itemsInShard = static_cast<int>(mine.size());

  // Progress per set, in samples (positive/negative crops) or frames.
  auto unitOf = [](SetKind s) {
    return s == SetKind::Positives || s == SetKind::Negatives ? "samples" : "frames";
  };
  auto expected = [&](SetKind s) -> std::uint64_t {
    std::uint64_t frames = 0;
    for (const WorkItem& w : mine) frames += w.set == s;
    if (s == SetKind::Positives)
      return std::min<std::uint64_t>(frames * spec.positives.markersPerFrame, spec.positives.count);
    if (s == SetKind::Negatives)
      return std::min<std::uint64_t>(frames * negativeTilesPerFrame(spec), spec.negatives.count);
    return frames;
  };

  const int threads = resolveThreads(options.threads);
  const int inFlight = std::max(
      1, std::min<int>(options.itemsInFlight > 0 ? options.itemsInFlight : std::min(threads, 2),
                       static_cast<int>(std::max<std::size_t>(mine.size(), 1))));
  report.itemsInFlight = inFlight;

  PartCache parts;
  FrameOptions fo = options.frame;
  fo.threads = threads;

  // Shared state of the workers, under `mutex`. Progress goes to the set of
  // the earliest unfinished item, so stages appear once each, in plan order,
  // however the items in flight finish.
  std::mutex mutex;
  std::vector<char> finished(mine.size(), 0);
  std::vector<long> crops(mine.size(), 0);  // of finished items
  std::size_t firstUnfinished = 0;
  std::uint64_t done[5] = {0, 0, 0, 0, 0};
  int reportedSet = -1;  // SetKind of the stage last reported
  enum class Outcome { Ran, Complete, Surplus };
  auto finishItem = [&](std::size_t i, std::size_t samples, const ItemTiming* timing,
                        double itemStart, Outcome outcome) {
    std::lock_guard lock(mutex);
    const WorkItem& w = mine[i];
    const int k = static_cast<int>(w.set);
    finished[i] = 1;
    crops[i] = static_cast<long>(samples);
    done[k] += samples;
    if (outcome == Outcome::Surplus) {
      ++report.itemsSurplus;
    } else if (outcome == Outcome::Ran) {
      ++report.itemsRun;
      report.timing.add(*timing);
      SetReport& s = report.sets[k];
      ++s.items;
      s.timing.add(*timing);
      if (s.firstStart < 0 || itemStart < s.firstStart) s.firstStart = itemStart;
      s.lastEnd = std::max(s.lastEnd, now());
      s.wallSeconds = s.lastEnd - s.firstStart;
    } else {
      ++report.itemsSkipped;
    }
    while (firstUnfinished < mine.size() && finished[firstUnfinished]) ++firstUnfinished;
    if (!options.progress) return;
    const SetKind current =
        firstUnfinished < mine.size() ? mine[firstUnfinished].set : mine.back().set;
    // Close the stages before `current` at their final counts.
    for (std::size_t j = 0; j < mine.size() && mine[j].set != current; ++j) {
      const int kj = static_cast<int>(mine[j].set);
      if (kj <= reportedSet) continue;
      const std::uint64_t total = expected(mine[j].set);
      options.progress(
          {setName(mine[j].set), std::min(done[kj], total), total, unitOf(mine[j].set)});
      reportedSet = kj;
    }
    const int kc = static_cast<int>(current);
    const std::uint64_t total = expected(current);
    options.progress({setName(current), std::min(done[kc], total), total, unitOf(current)});
    reportedSet = kc;
  };

  // Whether the records finished so far prove mine[i] surplus
  // (work_plan.h): its set's earlier items of this shard already hold the
  // set's count. Items of other shards are not counted (a lower bound).
  auto provenSurplus = [&](std::size_t i) {
    const WorkItem& w = mine[i];
    const int quota = surplusQuota(spec, w.set);
    if (quota <= 0) return false;
    std::lock_guard lock(mutex);
    long before = 0;
    for (std::size_t j = 0; j < i; ++j)
      if (mine[j].set == w.set && finished[j]) before += crops[j];
    return provesSurplus(quota, alwaysKept(spec, w.set), w, before);
  };

  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::atomic<int> itemsCompletedHere{0};
  auto worker = [&] {
    for (std::size_t i; !failed && (i = next++) < mine.size();) {
      const WorkItem& w = mine[i];
      try {
        if (auto rec = readCompleteRecord(dir, w)) {
          finishItem(i, sampleCount(w, *rec), nullptr, 0, Outcome::Complete);
          continue;
        }
        if (provenSurplus(i)) {
          writeFileAtomic(dir / recordPath(w), dumpJson(surplusRecord(w)));
          finishItem(i, 0, nullptr, 0, Outcome::Surplus);
          continue;
        }
        const double itemStart = now();
        ItemTiming timing;
        nlohmann::json r;
        // Isolated: while this item waits inside a parallel stage (BVH
        // build, sensor rows), its thread must not pick up another item.
        tbb::this_task_arena::isolate(
            [&] { r = runItem(spec, w, options.seed, parts, fo, dir, &timing); });
        // The record goes last: it is what marks the item complete.
        writeFileAtomic(dir / recordPath(w), dumpJson(r));
        finishItem(i, sampleCount(w, r), &timing, itemStart, Outcome::Ran);
        if (options.pauseAfterItems > 0 && ++itemsCompletedHere == options.pauseAfterItems)
          std::this_thread::sleep_for(std::chrono::duration<double>(options.pauseSeconds));
      } catch (...) {
        failed = true;
        throw;
      }
    }
  };
  if (!mine.empty()) {
    // The renders make arenas of their own with `threads` slots, which would
    // take a worker each per item in flight on a larger machine: the limit
    // keeps the whole run to `threads` threads, as one item at a time was.
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    tbb::task_arena arena(inFlight);
    arena.execute([&] {
      tbb::task_group group;
      for (int t = 0; t < inFlight; ++t) group.run(worker);
      group.wait();
    });
  }

  if (options.merge && incompleteItems(dir, plan).empty()) {
    if (options.progress) options.progress({"merge", 0, 1, "steps"});
    const auto tMerge = std::chrono::steady_clock::now();
    report.summary = mergeDataset(dir);
    report.mergeSeconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - tMerge).count();
    report.merged = true;
    if (options.progress) options.progress({"merge", 1, 1, "steps"});
  }
  report.seconds = now();
  return report;
}

}  // namespace projmark
