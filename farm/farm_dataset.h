// What a farm knows about a dataset directory from the dataset itself (not
// from Slurm): which shards have finished all their items with files that
// still hash to their records, and whether the merged dataset exists. Built on
// the generator's own plan and completion records (generator/), so the farm and
// `projmark generate` agree on what "complete" means.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace projmark {

struct ShardState {
  int index = 0;
  std::size_t itemsTotal = 0;     // items the plan gives this shard
  std::size_t itemsComplete = 0;  // items with a record whose files check out
  // One line per missing or corrupt item: "positives item 12: missing record",
  // "train/positives/000012.png: checksum mismatch (record a1b2..., file 9f8e...)".
  std::vector<std::string> problems;
  bool complete() const { return itemsComplete == itemsTotal && problems.empty(); }
};

struct DatasetState {
  std::vector<ShardState> shards;
  bool merged = false;  // manifest.json present
  bool complete() const {
    for (const ShardState& s : shards)
      if (!s.complete()) return false;
    return true;
  }
};

// Parses the spec (throws InputError for a bad one, naming file and field) and
// returns the number of work items, to check a submission before any job runs.
std::size_t checkSpec(const std::filesystem::path& spec);

// Inspects `dir` as an N-shard run (shard i holds the plan items with ordinal
// % N == i, as generate --shard i/N). The plan is DIR/plan.json once a shard
// has started, else the one `spec` gives (`spec` may be empty if plan.json
// exists). verifyChecksums re-hashes every file a record lists, as the merge
// does, and names each missing or corrupt record or file; without it, records
// that exist and parse are counted (cheap, for status).
DatasetState inspectDataset(const std::filesystem::path& spec, const std::filesystem::path& dir,
                            int shards, bool verifyChecksums);

// Writes the aggregate files and manifest.json from the item records (the
// generator's merge step). Call only when inspectDataset(...).complete().
void writeMergedDataset(const std::filesystem::path& dir);

}  // namespace projmark
