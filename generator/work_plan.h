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

#include "core/enum_names.h"
#include "generator/dataset_spec.h"

namespace projmark {

enum class SetKind { Positives = 1, Negatives = 2, Validation = 3, Test = 4 };
inline constexpr EnumNames<SetKind, 4> kSetNames{"set",
                                                 {{{SetKind::Positives, "positives"},
                                                   {SetKind::Negatives, "negatives"},
                                                   {SetKind::Validation, "validation"},
                                                   {SetKind::Test, "test"}}}};
inline const char* setName(SetKind s) {
  return kSetNames.name(s);
}

// Whether a spec object's "sets" (its positives / negatives / validation /
// test flags, as CellSpec and ClutterSpec hold them) include `set`.
template <class SetFlags>
bool setSelected(const SetFlags& s, SetKind set) {
  switch (set) {
    case SetKind::Positives:
      return s.positives;
    case SetKind::Negatives:
      return s.negatives;
    case SetKind::Validation:
      return s.validation;
    case SetKind::Test:
      return s.test;
  }
  return false;
}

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

// Surplus items. The positive (negative) set is the first `count` crops in
// plan order, so an item of that set whose predecessors in the set already
// hold `count` crops adds nothing: it is surplus (negatives: unless it is one
// of the first `full_frames`, whose whole frame is a background). Which items
// are surplus follows from the records alone, whatever the thread count or
// shard split; a run skips an item once the records it has seen prove it
// surplus, and the merge removes the files of any surplus item that did run
// (a shard cannot see another's records) and gives it the same short
// record, so every run gives the same dataset.
//
// The quota of a set (0: no surplus, validation and test frames), and the
// number of leading items that are always kept (negatives: full_frames).
int surplusQuota(const DatasetSpec& spec, SetKind set);
int alwaysKept(const DatasetSpec& spec, SetKind set);
// Whether an item is surplus given the crops of its set's earlier items:
// `cropsBefore` counts crops of earlier items whose records are complete
// (a lower bound of the true prefix count suffices to prove surplus).
bool provesSurplus(int quota, int kept, const WorkItem& item, long cropsBefore);
// The record of a surplus item: set, index, no files, no crops, "surplus".
nlohmann::json surplusRecord(const WorkItem& item);
bool isSurplusRecord(const nlohmann::json& record);

// The deterministic serialisation every generated JSON file uses (sorted keys,
// two-space indent, trailing newline).
std::string dumpJson(const nlohmann::json& j);

}  // namespace projmark
