#include "farm/farm_plan.h"

#include <algorithm>

namespace projmark {

std::string arraySpec(const std::vector<int>& tasksIn) {
  std::vector<int> tasks = tasksIn;
  std::sort(tasks.begin(), tasks.end());
  tasks.erase(std::unique(tasks.begin(), tasks.end()), tasks.end());
  std::string s;
  for (std::size_t i = 0; i < tasks.size();) {
    std::size_t j = i;
    while (j + 1 < tasks.size() && tasks[j + 1] == tasks[j] + 1) ++j;
    if (!s.empty()) s += ',';
    s += std::to_string(tasks[i]);
    if (j > i) s += "-" + std::to_string(tasks[j]);
    i = j + 1;
  }
  return s;
}

// --no-merge: only the merge job writes the aggregate files, after checking
// every shard, so no two shards finishing together write them at once.
std::string shardCommand(const FarmJobs& farm) {
  std::string c = shellQuote(farm.projmark.string()) + " generate " +
                  shellQuote(farm.spec.string()) + " -o " + shellQuote(farm.output.string()) +
                  " --shard \"${SLURM_ARRAY_TASK_ID}/" + std::to_string(farm.shards) +
                  "\" --threads " + std::to_string(farm.cpus) + " --no-merge";
  if (farm.seed) c += " --seed " + std::to_string(*farm.seed);
  return c;
}

namespace {

BatchJob baseJob(const FarmJobs& farm) {
  BatchJob job;
  job.partition = farm.partition;
  job.workdir = farm.output;
  return job;
}

}  // namespace

BatchJob shardArrayJob(const FarmJobs& farm, const std::vector<int>& tasks) {
  BatchJob job = baseJob(farm);
  job.name = "projmark-shard";
  job.array = arraySpec(tasks);
  job.time = farm.time;
  job.mem = farm.mem;
  job.cpus = farm.cpus;
  job.requeue = farm.requeue;
  job.output = farm.output / "farm" / "logs" / "shard-%A_%a.out";
  // The start/end lines give per-shard wall times without accounting storage;
  // SLURM_RESTART_COUNT shows a requeued run.
  const std::string tag = "shard ${SLURM_ARRAY_TASK_ID}/" + std::to_string(farm.shards);
  job.commands = {
      "echo \"projmark-farm: " + tag +
          " start $(date +%s) host $(hostname) restart ${SLURM_RESTART_COUNT:-0}\"",
      shardCommand(farm),
      "echo \"projmark-farm: " + tag + " end $(date +%s)\"",
  };
  return job;
}

BatchJob mergeJob(const FarmJobs& farm, const std::vector<std::string>& after) {
  BatchJob job = baseJob(farm);
  job.name = "projmark-merge";
  job.time = farm.time;
  job.mem = farm.mem;
  job.cpus = 1;
  job.output = farm.output / "farm" / "logs" / "merge-%j.out";
  job.afterOk = after;
  job.commands = {
      "echo \"projmark-farm: merge start $(date +%s)\"",
      shellQuote(farm.projmark.string()) + " farm merge " + shellQuote(farm.output.string()),
      "echo \"projmark-farm: merge end $(date +%s)\"",
  };
  return job;
}

}  // namespace projmark
