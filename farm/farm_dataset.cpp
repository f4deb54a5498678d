#include "farm/farm_dataset.h"

#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/sha256.h"
#include "generator/dataset_spec.h"
#include "generator/dataset_writer.h"
#include "generator/work_plan.h"

namespace fs = std::filesystem;

namespace projmark {

namespace {

// The plan the shards work on: DIR/plan.json once any shard has started (the
// generator checks every shard against it), else the one the spec gives.
std::vector<WorkItem> datasetPlan(const fs::path& spec, const fs::path& dir) {
  fs::path planFile = dir / "plan.json";
  std::error_code ec;
  if (fs::exists(planFile, ec)) {
    try {
      return planFromJson(nlohmann::json::parse(readFile(planFile)));
    } catch (const nlohmann::json::exception& e) {
      throwInputError(planFile.string(), "", std::string("not a dataset plan: ") + e.what());
    }
  }
  if (spec.empty())
    throwInputError(planFile.string(), "", "missing (no shard has started): give the spec");
  return buildPlan(loadDatasetSpec(spec));
}

std::string itemName(const WorkItem& w) {
  return std::string(setName(w.set)) + " item " + std::to_string(w.index);
}

// Why `item` is not complete, in the generator's terms (readCompleteRecord
// said no): the record or one of its files, named.
std::vector<std::string> diagnose(const fs::path& dir, const WorkItem& item) {
  fs::path rel = recordPath(item);
  fs::path p = dir / rel;
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) return {itemName(item) + ": " + rel.string() + " missing"};
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(readFile(p));
  } catch (const std::exception&) {
    return {itemName(item) + ": " + rel.string() + " is not valid JSON"};
  }
  if (!j.is_object() || !j.contains("files") || !j["files"].is_object())
    return {itemName(item) + ": " + rel.string() + " lists no files"};
  std::vector<std::string> out;
  for (auto it = j["files"].begin(); it != j["files"].end(); ++it) {
    fs::path f = dir / it.key();
    if (!it.value().is_string()) {
      out.push_back(itemName(item) + ": " + rel.string() + ": no checksum for " + it.key());
    } else if (!fs::is_regular_file(f, ec)) {
      out.push_back(itemName(item) + ": " + it.key() + " missing");
    } else {
      std::string want = it.value().get<std::string>(), got = sha256File(f);
      if (got != want)
        out.push_back(itemName(item) + ": " + it.key() + " checksum mismatch (record " +
                      want.substr(0, 12) + "..., file " + got.substr(0, 12) + "...)");
    }
  }
  if (out.empty()) out.push_back(itemName(item) + ": " + rel.string() + " names another item");
  return out;
}

// Cheap check for status: the record exists and parses.
bool hasRecord(const fs::path& dir, const WorkItem& item) {
  fs::path p = dir / recordPath(item);
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) return false;
  try {
    nlohmann::json j = nlohmann::json::parse(readFile(p));
    return j.is_object() && j.contains("files");
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace

std::size_t checkSpec(const fs::path& spec) {
  return buildPlan(loadDatasetSpec(spec)).size();
}

DatasetState inspectDataset(const fs::path& spec, const fs::path& dir, int shards,
                            bool verifyChecksums) {
  std::vector<WorkItem> plan = datasetPlan(spec, dir);
  DatasetState state;
  state.shards.resize(shards);
  for (int i = 0; i < shards; ++i) state.shards[i].index = i;
  for (const WorkItem& w : plan) {
    ShardState& s = state.shards[w.ordinal % shards];  // generator's Shard::contains
    ++s.itemsTotal;
    if (verifyChecksums) {
      if (readCompleteRecord(dir, w)) {
        ++s.itemsComplete;
      } else {
        std::vector<std::string> why = diagnose(dir, w);
        s.problems.insert(s.problems.end(), why.begin(), why.end());
      }
    } else if (hasRecord(dir, w)) {
      ++s.itemsComplete;
    }
  }
  std::error_code ec;
  state.merged = fs::is_regular_file(dir / "manifest.json", ec);
  return state;
}

void writeMergedDataset(const fs::path& dir) {
  mergeDataset(dir);
}

}  // namespace projmark
