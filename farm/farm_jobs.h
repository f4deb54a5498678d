// DIR/farm/jobs.json: what `projmark farm submit` and `farm resume` sent to
// Slurm for a dataset directory, so that `status` and `resume` know which job
// ran which shard. Written atomically after every submission.
//
// | name          | type     | unit | default  | meaning                                        |
// |---------------|----------|------|----------|------------------------------------------------|
// | format        | string   | -    | required | "projmark-farm-jobs/1"                         |
// | spec          | string   | -    | required | absolute path of the dataset spec              |
// | output        | string   | -    | required | absolute path of the dataset directory         |
// | projmark      | string   | -    | required | absolute path of the projmark binary the jobs run
// | | shards        | int      | -    | required | N of --shard i/N                               |
// | seed          | int/null | -    | null     | --seed passed to generate (null: spec's seed)  |
// | partition     | string   | -    | ""       | --partition ("" = cluster default)             |
// | time          | string   | -    | ""       | --time per shard task                          |
// | mem           | string   | -    | ""       | --mem per shard task                           |
// | cpus          | int      | -    | 1        | --cpus-per-task and generate --threads         |
// | requeue       | bool     | -    | false    | --requeue on the shard tasks                   |
// | submissions   | [object] | -    | []       | in submission order, see Submission            |
//
// Submission: kind ("shards" | "merge"), job_id (string), tasks (shard indices
// of a "shards" array job), after (job ids a "merge" waits for), script (path
// relative to DIR).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace projmark {

inline constexpr const char* kFarmJobsFormat = "projmark-farm-jobs/1";

enum class SubmissionKind { Shards, Merge };

struct Submission {
  SubmissionKind kind = SubmissionKind::Shards;
  std::string jobId;
  std::vector<int> tasks;          // Shards: the shard indices (= array task ids)
  std::vector<std::string> after;  // Merge: dependencies ("123" or "123_4")
  std::string script;              // relative to the dataset directory
};

struct FarmJobs {
  std::filesystem::path spec;
  std::filesystem::path output;
  std::filesystem::path projmark;
  int shards = 1;
  std::optional<std::uint64_t> seed;
  std::string partition;
  std::string time;
  std::string mem;
  int cpus = 1;
  bool requeue = false;
  std::vector<Submission> submissions;

  // The latest submission that ran shard `i` (nullptr if none).
  const Submission* lastShardSubmission(int i) const;
  // All job ids of merge submissions.
  std::vector<std::string> mergeJobIds() const;
  // All job ids, in submission order.
  std::vector<std::string> jobIds() const;
};

// DIR/farm, DIR/farm/jobs.json.
std::filesystem::path farmDirectory(const std::filesystem::path& datasetDir);
std::filesystem::path farmJobsPath(const std::filesystem::path& datasetDir);

std::string farmJobsToJson(const FarmJobs& jobs);
// Parses jobs.json text; `name` is used in error messages (InputError naming
// the file and JSON path).
FarmJobs parseFarmJobs(std::string_view text, const std::string& name);
FarmJobs loadFarmJobs(const std::filesystem::path& file);
void saveFarmJobs(const std::filesystem::path& file, const FarmJobs& jobs);

}  // namespace projmark
