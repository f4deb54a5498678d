#include "farm/farm_jobs.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "core/error.h"

namespace projmark {
namespace {

FarmJobs example() {
  FarmJobs farm;
  farm.spec = "/s/spec.json";
  farm.output = "/o/ds";
  farm.projmark = "/b/projmark";
  farm.shards = 4;
  farm.seed = 11;
  farm.partition = "cpu";
  farm.cpus = 2;
  farm.requeue = true;
  farm.submissions = {{SubmissionKind::Shards, "40", {0, 1, 2, 3}, {}, "farm/shard.sbatch"},
                      {SubmissionKind::Merge, "41", {}, {"40"}, "farm/merge.sbatch"},
                      {SubmissionKind::Shards, "42", {2}, {}, "farm/shard-resume-1.sbatch"},
                      {SubmissionKind::Merge, "43", {}, {"42"}, "farm/merge-resume-1.sbatch"}};
  return farm;
}

TEST(FarmJobs, RoundTripsThroughJson) {
  FarmJobs a = example();
  FarmJobs b = parseFarmJobs(farmJobsToJson(a), "jobs.json");
  EXPECT_EQ(farmJobsToJson(b), farmJobsToJson(a));
  EXPECT_EQ(b.seed, 11u);
  EXPECT_EQ(b.submissions.size(), 4u);
  EXPECT_EQ(b.submissions[3].after, (std::vector<std::string>{"42"}));
  a.seed.reset();
  EXPECT_FALSE(parseFarmJobs(farmJobsToJson(a), "jobs.json").seed.has_value());
}

TEST(FarmJobs, LatestSubmissionPerShard) {
  FarmJobs farm = example();
  EXPECT_EQ(farm.lastShardSubmission(2)->jobId, "42");
  EXPECT_EQ(farm.lastShardSubmission(1)->jobId, "40");
  EXPECT_EQ(farm.lastShardSubmission(7), nullptr);
  EXPECT_EQ(farm.mergeJobIds(), (std::vector<std::string>{"41", "43"}));
}

TEST(FarmJobs, SavesAtomicallyAndLoads) {
  std::filesystem::path dir = std::filesystem::path(PROJMARK_TEST_OUTPUT_DIR) / "farm_jobs";
  std::filesystem::remove_all(dir);
  saveFarmJobs(farmJobsPath(dir), example());
  EXPECT_TRUE(std::filesystem::exists(dir / "farm" / "jobs.json"));
  EXPECT_FALSE(std::filesystem::exists(temporaryPathFor(farmJobsPath(dir))));
  EXPECT_EQ(loadFarmJobs(farmJobsPath(dir)).shards, 4);
}

void expectError(const std::string& text, const std::string& fragment) {
  try {
    parseFarmJobs(text, "DIR/farm/jobs.json");
    FAIL() << "expected InputError for " << text;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("DIR/farm/jobs.json"), std::string::npos) << e.what();
  }
}

TEST(FarmJobs, BadRecordsNameTheField) {
  std::string good = farmJobsToJson(example());
  auto replace = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  expectError(replace("\"shards\": 4", "\"shards\": 0"), "/shards");
  expectError(replace("\"shards\": 4", "\"shardz\": 4"), "shards");
  expectError(replace("projmark-farm-jobs/1", "other/2"), "/format");
  expectError(replace("\"kind\": \"merge\"", "\"kind\": \"train\""), "/submissions/1/kind");
  expectError(replace("\"tasks\": [\n        2\n      ]", "\"tasks\": [9]"),
              "/submissions/2/tasks/0");
  expectError(replace("\"cpus\": 2", "\"cpus\": 2, \"extra\": 1"), "extra");
}

}  // namespace
}  // namespace projmark
