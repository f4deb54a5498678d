#include "farm/farm_dataset.h"

#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/sha256.h"
#include "generator/work_plan.h"

namespace fs = std::filesystem;

namespace projmark {
namespace {

// A dataset directory as the generator leaves it, without rendering: a
// plan.json with `n` positive items and, for each item in `done`, its image
// and a record naming it with its SHA-256 (the layout of generator/work_plan.h).
fs::path makeDataset(const std::string& name, int n, const std::vector<int>& done) {
  fs::path dir = fs::path(PROJMARK_TEST_OUTPUT_DIR) / "farm_dataset" / name;
  fs::remove_all(dir);
  nlohmann::json items = nlohmann::json::array();
  for (int i = 0; i < n; ++i) items.push_back({"positives", i, -1, -1, 0.0, 0.0});
  writeFileAtomic(dir / "plan.json", nlohmann::json({{"items", items}}).dump(2));
  for (int i : done) {
    WorkItem w;
    w.set = SetKind::Positives;
    w.index = i;
    w.ordinal = i;
    std::string image = "train/pos/" + frameStem(w) + ".png";
    std::string bytes = "image bytes of item " + std::to_string(i);
    writeFileAtomic(dir / image, bytes);
    nlohmann::json record = {
        {"set", "positives"}, {"index", i}, {"files", {{image, sha256Hex(bytes)}}}};
    writeFileAtomic(dir / recordPath(w), dumpJson(record));
  }
  return dir;
}

TEST(InspectDataset, GroupsItemsByShardAsGenerateDoes) {
  fs::path dir = makeDataset("grouping", 10, {0, 1, 2, 3, 4, 5, 6, 7, 8, 9});
  DatasetState s = inspectDataset("", dir, 4, true);
  ASSERT_EQ(s.shards.size(), 4u);
  // ordinal % 4: shards 0 and 1 get 3 items, 2 and 3 get 2.
  EXPECT_EQ(s.shards[0].itemsTotal, 3u);
  EXPECT_EQ(s.shards[1].itemsTotal, 3u);
  EXPECT_EQ(s.shards[2].itemsTotal, 2u);
  EXPECT_EQ(s.shards[3].itemsTotal, 2u);
  EXPECT_TRUE(s.complete());
  EXPECT_FALSE(s.merged);
}

TEST(InspectDataset, NamesTheMissingShardAndRecord) {
  // Shard 2 of 4 (items 2 and 6) never ran; item 6 of it is missing.
  fs::path dir = makeDataset("missing", 8, {0, 1, 2, 3, 4, 5, 7});
  DatasetState s = inspectDataset("", dir, 4, true);
  EXPECT_FALSE(s.complete());
  EXPECT_TRUE(s.shards[0].complete());
  EXPECT_FALSE(s.shards[2].complete());
  EXPECT_EQ(s.shards[2].itemsComplete, 1u);
  ASSERT_EQ(s.shards[2].problems.size(), 1u);
  EXPECT_EQ(s.shards[2].problems[0], "positives item 6: items/positives/000006.json missing");
}

TEST(InspectDataset, NamesACorruptOrMissingFile) {
  fs::path dir = makeDataset("corrupt", 4, {0, 1, 2, 3});
  writeFileAtomic(dir / "train/pos/000001.png", "flipped bytes");
  fs::remove(dir / "train/pos/000003.png");
  DatasetState s = inspectDataset("", dir, 2, true);
  EXPECT_TRUE(s.shards[0].complete());
  ASSERT_EQ(s.shards[1].problems.size(), 2u);
  EXPECT_NE(s.shards[1].problems[0].find("train/pos/000001.png checksum mismatch"),
            std::string::npos)
      << s.shards[1].problems[0];
  EXPECT_EQ(s.shards[1].problems[1], "positives item 3: train/pos/000003.png missing");
  // Status's cheap count trusts records; the merge's check does not.
  EXPECT_TRUE(inspectDataset("", dir, 2, false).complete());
}

TEST(InspectDataset, HalfWrittenRecordIsNotComplete) {
  fs::path dir = makeDataset("halfwritten", 2, {0, 1});
  writeFileAtomic(dir / "items/positives/000001.json", "{\"set\": \"posit");
  DatasetState s = inspectDataset("", dir, 1, true);
  ASSERT_EQ(s.shards[0].problems.size(), 1u);
  EXPECT_EQ(s.shards[0].problems[0],
            "positives item 1: items/positives/000001.json is not valid JSON");
  EXPECT_EQ(inspectDataset("", dir, 1, false).shards[0].itemsComplete, 1u);
}

TEST(InspectDataset, WithoutPlanNeedsTheSpec) {
  fs::path dir = fs::path(PROJMARK_TEST_OUTPUT_DIR) / "farm_dataset" / "noplan";
  fs::remove_all(dir);
  fs::create_directories(dir);
  EXPECT_THROW(inspectDataset("", dir, 2, true), InputError);
}

}  // namespace
}  // namespace projmark
