// The two kinds of jobs a farm submits for a dataset directory, as BatchJobs:
// an array of shard tasks (task i runs `projmark generate SPEC -o DIR --shard
// i/N`) and a merge job (`projmark farm merge DIR`) that waits for them.
// Pure: no Slurm calls, no files; farm_cli.cpp writes and submits them.
#pragma once

#include <string>
#include <vector>

#include "farm/farm_jobs.h"
#include "farm/farm_slurm.h"

namespace projmark {

// Slurm --array syntax for sorted, distinct indices, runs compressed:
// {0,1,2,3} -> "0-3", {1,3,4,5} -> "1,3-5".
std::string arraySpec(const std::vector<int>& tasks);

// The shard array job for `tasks` (shard indices, 0-based as generate's
// --shard i/N). Each task logs its start and end time (Unix seconds) to its
// output file, DIR/farm/logs/shard-JOB_TASK.out.
BatchJob shardArrayJob(const FarmJobs& farm, const std::vector<int>& tasks);

// The merge job, depending on `after` (job ids or JOB_TASK ids).
BatchJob mergeJob(const FarmJobs& farm, const std::vector<std::string>& after);

// The shell line a shard task runs (tests check it).
std::string shardCommand(const FarmJobs& farm);

}  // namespace projmark
