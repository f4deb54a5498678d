#include "generator/work_plan.h"

#include <gtest/gtest.h>

#include <set>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/sha256.h"

namespace projmark {
namespace {

DatasetSpec smallSpec() {
  DatasetSpec d;
  d.positives.count = 25;
  d.positives.markersPerFrame = 10;  // 3 frames + ceil(0.25 * 3) = 1 spare
  d.negatives.count = 0;
  FrameSession s;
  s.poses = 2;
  s.exposureMs = {100, 250, 400};
  s.tiltDeg = {0, 10};
  d.test.push_back(s);
  return d;
}

TEST(WorkPlan, FixedOrderAndCounts) {
  auto plan = buildPlan(smallSpec());
  ASSERT_EQ(plan.size(), 4u + 12u);
  EXPECT_EQ(plan[0].set, SetKind::Positives);
  EXPECT_EQ(plan[3].index, 3);
  EXPECT_EQ(plan[4].set, SetKind::Test);
  EXPECT_EQ(plan[4].pose, 0);
  EXPECT_DOUBLE_EQ(plan[4].exposureMs, 100);
  EXPECT_DOUBLE_EQ(plan[5].tiltDeg, 10);
  EXPECT_EQ(plan[15].pose, 1);
  for (std::size_t i = 0; i < plan.size(); ++i) EXPECT_EQ(plan[i].ordinal, static_cast<int>(i));
}

// Negative frames come from the tiles asked for plus the spare tiles:
// square_full's 1000 tiles at 96 a frame and 10 % spare are 12 frames (the
// whole-frame count may ask for more).
TEST(WorkPlan, NegativeFramesCoverCountPlusSpareTiles) {
  DatasetSpec d;
  d.negatives.count = 1000;
  ASSERT_EQ(negativeTilesPerFrame(d), 96);  // zeiss at 0.25: 1224 x 816
  EXPECT_DOUBLE_EQ(d.negatives.spareFrames, 0.1);
  EXPECT_EQ(negativeFrameCount(d), 12);  // ceil(1100 / 96)
  d.negatives.spareFrames = 0;
  EXPECT_EQ(negativeFrameCount(d), 11);  // ceil(1000 / 96)
  d.negatives.count = 960;
  EXPECT_EQ(negativeFrameCount(d), 10);  // exactly 10 frames, none spare
  d.negatives.fullFrames = 13;
  EXPECT_EQ(negativeFrameCount(d), 13);
  d.negatives.count = 0;
  EXPECT_EQ(negativeFrameCount(d), 0);
}

TEST(WorkPlan, ShardsPartitionThePlan) {
  auto plan = buildPlan(smallSpec());
  std::multiset<int> seen;
  for (int i = 0; i < 3; ++i) {
    Shard s = parseShard(std::to_string(i) + "/3");
    for (const auto& w : plan)
      if (s.contains(w)) seen.insert(w.ordinal);
  }
  EXPECT_EQ(seen.size(), plan.size());
  for (const auto& w : plan) EXPECT_EQ(seen.count(w.ordinal), 1u);
  EXPECT_THROW(parseShard("3/3"), InputError);
  EXPECT_THROW(parseShard("-1/2"), InputError);
  EXPECT_THROW(parseShard("1"), InputError);
  EXPECT_THROW(parseShard("1/2x"), InputError);
}

TEST(WorkPlan, RecordIsCompleteOnlyWhileItsFilesMatch) {
  auto dir = std::filesystem::path(PROJMARK_TEST_OUTPUT_DIR) / "work_plan_test";
  std::filesystem::remove_all(dir);
  WorkItem w{SetKind::Negatives, 7};
  EXPECT_FALSE(readCompleteRecord(dir, w));
  writeFileAtomic(dir / "train/neg/a.png", "pixels");
  nlohmann::json rec = {
      {"set", "negatives"}, {"index", 7}, {"files", {{"train/neg/a.png", sha256Hex("pixels")}}}};
  writeFileAtomic(dir / recordPath(w), dumpJson(rec));
  EXPECT_TRUE(readCompleteRecord(dir, w));
  EXPECT_FALSE(readCompleteRecord(dir, WorkItem{SetKind::Negatives, 8}));
  writeFileAtomic(dir / "train/neg/a.png", "pixelz");  // corrupted
  EXPECT_FALSE(readCompleteRecord(dir, w));
  writeFileAtomic(dir / "train/neg/a.png", "pixels");
  writeFileAtomic(dir / recordPath(w), "{\"set\": \"negatives\", \"ind");  // torn record
  EXPECT_FALSE(readCompleteRecord(dir, w));
}

// Surplus (work_plan.h): an item is surplus once its set's earlier items hold
// the count, never before, never for the leading kept items (negatives'
// whole frames), and never for a set without a count.
TEST(WorkPlan, SurplusNeedsTheCountReachedBeforeTheItem) {
  DatasetSpec d;
  d.positives.count = 10;
  d.negatives.count = 20;
  d.negatives.fullFrames = 2;
  EXPECT_EQ(surplusQuota(d, SetKind::Positives), 10);
  EXPECT_EQ(surplusQuota(d, SetKind::Negatives), 20);
  EXPECT_EQ(surplusQuota(d, SetKind::Test), 0);
  EXPECT_EQ(alwaysKept(d, SetKind::Negatives), 2);
  EXPECT_EQ(alwaysKept(d, SetKind::Positives), 0);
  const WorkItem p5{SetKind::Positives, 5}, n1{SetKind::Negatives, 1}, n2{SetKind::Negatives, 2};
  EXPECT_FALSE(provesSurplus(10, 0, p5, 9));
  EXPECT_TRUE(provesSurplus(10, 0, p5, 10));
  EXPECT_FALSE(provesSurplus(20, 2, n1, 500));  // a whole frame: kept
  EXPECT_TRUE(provesSurplus(20, 2, n2, 20));
  EXPECT_FALSE(provesSurplus(0, 0, p5, 100));
  const nlohmann::json r = surplusRecord(n2);
  EXPECT_TRUE(isSurplusRecord(r));
  EXPECT_EQ(r["set"], "negatives");
  EXPECT_EQ(r["index"], 2);
  EXPECT_TRUE(r["negatives"].empty());
  EXPECT_TRUE(r["files"].empty());
  EXPECT_FALSE(isSurplusRecord(nlohmann::json{{"set", "negatives"}, {"index", 2}}));
  EXPECT_FALSE(isSurplusRecord(nlohmann::json{{"surplus", "yes"}}));  // damaged: not a boolean
  EXPECT_FALSE(isSurplusRecord(nlohmann::json::array()));
}

}  // namespace
}  // namespace projmark
