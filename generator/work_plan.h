// The work plan of a dataset: a fixed list of items (set, index) derived from
// the spec alone, so every run, shard and resume agrees on it. An item's
// random parameters come only from Rng{seed, set, index}; it writes its
// images and then a small JSON record (DIR/items/SET/NNNNNN.json) listing its
// files with their SHA-256, all atomically. An item counts as complete when
// its record parses and every listed file still has that checksum.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "generator/dataset_spec.h"

namespace projmark {

enum class SetKind { Positives = 1, Negatives = 2, Validation = 3, Test = 4 };
const char* setName(SetKind s);  // "positives" | "negatives" | "validation" | "test"

struct WorkItem {
  SetKind set = SetKind::Positives;
  int index = 0;    // frame index within its set
  int ordinal = 0;  // position in the whole plan (shards take ordinal % N == i)
  // Validation/test frames: the session and its factors.
  int session = -1;
  int pose = -1;
  double exposureMs = 0;
  double tiltDeg = 0;
};

// Frames needed for a set (spare frames included).
int positiveFrameCount(const DatasetSpec& spec);
int negativeTilesPerFrame(const DatasetSpec& spec);
int negativeFrameCount(const DatasetSpec& spec);

// Items in a fixed order: positives, negatives, validation, test; validation
// and test frames in session, pose, exposure, tilt order.
std::vector<WorkItem> buildPlan(const DatasetSpec& spec);

struct Shard {
  int index = 0;  // i in 0..count-1
  int count = 1;  // N
  bool contains(const WorkItem& w) const { return w.ordinal % count == index; }
};
// Parses "i/N" (0 <= i < N); throws InputError.
Shard parseShard(const std::string& s);

// Relative paths inside a dataset directory.
std::filesystem::path recordPath(const WorkItem& item);  // items/SET/NNNNNN.json
std::string frameStem(const WorkItem& item);             // NNNNNN

// Reads an item record if it is complete (parses, names the item, every file
// listed under "files" exists with that SHA-256); nullopt otherwise.
std::optional<nlohmann::json> readCompleteRecord(const std::filesystem::path& dir,
                                                 const WorkItem& item);

// The deterministic serialisation every generated JSON file uses (sorted keys,
// two-space indent, trailing newline).
std::string dumpJson(const nlohmann::json& j);

}  // namespace projmark
