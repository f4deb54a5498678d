#include "farm/farm_plan.h"

#include <gtest/gtest.h>

namespace projmark {
namespace {

FarmJobs exampleFarm() {
  FarmJobs farm;
  farm.spec = "/data/specs/tiny spec.json";
  farm.output = "/data/out/tiny";
  farm.projmark = "/opt/projmark/bin/projmark";
  farm.shards = 4;
  farm.cpus = 2;
  farm.seed = 7;
  farm.time = "00:30:00";
  farm.mem = "2G";
  farm.requeue = true;
  return farm;
}

TEST(ArraySpec, CompressesRuns) {
  EXPECT_EQ(arraySpec({0, 1, 2, 3}), "0-3");
  EXPECT_EQ(arraySpec({5, 1, 3, 4}), "1,3-5");
  EXPECT_EQ(arraySpec({2}), "2");
  EXPECT_EQ(arraySpec({2, 2, 0}), "0,2");
  EXPECT_EQ(arraySpec({}), "");
}

TEST(ShardJob, RunsGenerateWithTheTaskIdAsShard) {
  FarmJobs farm = exampleFarm();
  EXPECT_EQ(shardCommand(farm),
            "/opt/projmark/bin/projmark generate '/data/specs/tiny spec.json' -o /data/out/tiny "
            "--shard \"${SLURM_ARRAY_TASK_ID}/4\" --threads 2 --no-merge --seed 7");
  farm.seed.reset();
  EXPECT_EQ(shardCommand(farm).find("--seed"), std::string::npos);

  BatchJob job = shardArrayJob(exampleFarm(), {1, 3});
  EXPECT_EQ(job.array, "1,3");
  EXPECT_EQ(job.cpus, 2);
  EXPECT_EQ(job.time, "00:30:00");
  EXPECT_EQ(job.mem, "2G");
  EXPECT_TRUE(job.requeue);
  EXPECT_TRUE(job.afterOk.empty());
  EXPECT_EQ(job.output, "/data/out/tiny/farm/logs/shard-%A_%a.out");
  EXPECT_EQ(job.workdir, "/data/out/tiny");
  std::string script = batchScript(job);
  EXPECT_NE(script.find("#SBATCH --array=1,3\n"), std::string::npos);
  EXPECT_NE(script.find(shardCommand(exampleFarm()) + "\n"), std::string::npos);
  EXPECT_NE(script.find("start $(date +%s)"), std::string::npos);
}

TEST(MergeJob, WaitsForTheShardsAndRunsFarmMerge) {
  BatchJob job = mergeJob(exampleFarm(), {"41", "40_2"});
  EXPECT_EQ(job.afterOk, (std::vector<std::string>{"41", "40_2"}));
  EXPECT_TRUE(job.array.empty());
  EXPECT_EQ(job.cpus, 1);
  EXPECT_FALSE(job.requeue);
  std::string script = batchScript(job);
  EXPECT_NE(script.find("/opt/projmark/bin/projmark farm merge /data/out/tiny\n"),
            std::string::npos);
  EXPECT_EQ(script.find("--dependency"), std::string::npos);  // given to sbatch instead
}

}  // namespace
}  // namespace projmark
