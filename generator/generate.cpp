#include "generator/generate.h"

#include <chrono>

#include "core/atomic_file.h"
#include "generator/frame_builder.h"

namespace projmark {

GenerateReport generateDataset(const DatasetSpec& spec, const std::filesystem::path& dir,
                               const GenerateOptions& options) {
  auto start = std::chrono::steady_clock::now();
  GenerateReport report;
  std::vector<WorkItem> plan = buildPlan(spec);
  report.itemsInPlan = static_cast<int>(plan.size());
  writeOrCheckPlan(dir, makePlanJson(spec, options.seed, plan));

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

  PartCache parts;
  FrameOptions fo;
  fo.threads = options.threads;
  SetKind current = SetKind::Positives;
  std::uint64_t done = 0;
  bool started = false;
  for (const WorkItem& w : mine) {
    if (!started || w.set != current) {
      current = w.set;
      done = 0;
      started = true;
    }
    if (auto rec = readCompleteRecord(dir, w)) {
      ++report.itemsSkipped;
      if (w.set == SetKind::Positives)
        done += (*rec)["positives"].size();
      else if (w.set == SetKind::Negatives)
        done += (*rec)["negatives"].size();
      else
        ++done;
    } else {
      double rays = 0;
      nlohmann::json r = runItem(spec, w, options.seed, parts, fo, dir, &rays, &report.timing);
      // The record goes last: it is what marks the item complete.
      writeFileAtomic(dir / recordPath(w), dumpJson(r));
      ++report.itemsRun;
      report.cameraRays += rays;
      if (w.set == SetKind::Positives)
        done += r["positives"].size();
      else if (w.set == SetKind::Negatives)
        done += r["negatives"].size();
      else
        ++done;
    }
    if (options.progress) {
      std::uint64_t total = expected(w.set);
      options.progress({setName(w.set), std::min(done, total), total, unitOf(w.set)});
    }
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
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace projmark
