// The one place projmark talks to Slurm. Every sbatch/squeue/sacct/scancel call
// is built here as an argv and run through a ProcessRunner, so the command
// construction and the parsing of Slurm's answers are unit-tested with a fake
// runner, without a cluster.
//
// A BatchJob is any list of shell commands with resources and dependencies: the
// farm's shard array and merge job are two of them, and an experiment runner can
// submit its generate/train/eval steps the same way (submit() returns the job id
// that later jobs name in `afterOk`).
//
// BatchJob fields (rendered as #SBATCH directives by batchScript()):
//   name          string    ""        --job-name
//   array         string    ""        --array, e.g. "0-3" or "1,3" (empty: no array)
//   partition     string    ""        --partition (empty: the cluster default)
//   time          string    ""        --time, Slurm syntax "[D-]HH:MM:SS" or minutes
//   mem           string    ""        --mem per node, e.g. "4G" (empty: default)
//   cpus          int       1         --cpus-per-task
//   requeue       bool      false     --requeue (a preempted/failed-node task reruns)
//   output        path      ""        --output pattern (%A job, %a task, %j id)
//   workdir       path      ""        --chdir
//   afterOk       strings   {}        --dependency=afterok:A:B (ids, "123" or "123_4")
//   killInvalidDependency bool true   --kill-on-invalid-dep=yes: a job whose
//                                     dependency failed is cancelled, not left
//                                     pending forever
//   commands      strings   {}        shell lines, run with `set -eu` in order
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/enum_names.h"

namespace projmark {

struct ProcessResult {
  int exitCode = 0;  // 127 if the program could not be started
  std::string out;   // standard output
  std::string err;   // standard error
};

// Runs a program (argv[0] looked up in PATH) and captures its output.
class ProcessRunner {
 public:
  virtual ~ProcessRunner() = default;
  virtual ProcessResult run(const std::vector<std::string>& argv) = 0;
};

// fork/exec with pipes; the real runner.
class PosixProcessRunner : public ProcessRunner {
 public:
  ProcessResult run(const std::vector<std::string>& argv) override;
};

struct BatchJob {
  std::string name;
  std::string array;
  std::string partition;
  std::string time;
  std::string mem;
  int cpus = 1;
  bool requeue = false;
  std::filesystem::path output;
  std::filesystem::path workdir;
  std::vector<std::string> afterOk;
  bool killInvalidDependency = true;
  std::vector<std::string> commands;
};

// Quotes `s` for a POSIX shell ('...' with embedded quotes escaped).
std::string shellQuote(const std::string& s);

// The batch script for `job`: shebang, #SBATCH directives for everything but
// the dependencies (which depend on ids known only at submission and so are
// passed on the sbatch command line), then the commands.
std::string batchScript(const BatchJob& job);

// Slurm job states, reduced to what the farm acts on.
enum class JobState { Pending, Running, Completed, Failed, Cancelled, Unknown };
inline constexpr EnumNames<JobState, 6> kJobStateNames{"job state",
                                                       {{{JobState::Pending, "pending"},
                                                         {JobState::Running, "running"},
                                                         {JobState::Completed, "completed"},
                                                         {JobState::Failed, "failed"},
                                                         {JobState::Cancelled, "cancelled"},
                                                         {JobState::Unknown, "unknown"}}}};
inline const char* jobStateName(JobState s) {
  return kJobStateNames.name(s);
}
// Maps a Slurm state word ("RUNNING", "CANCELLED by 0", "OUT_OF_MEMORY", ...).
JobState parseJobState(const std::string& slurmState);

// One row of squeue/sacct: a job or one task of an array job.
struct JobStatus {
  std::string jobId;             // the array's job id (or the job's)
  std::optional<int> arrayTask;  // task index for array tasks
  JobState state = JobState::Unknown;
  std::string slurmState;  // the word Slurm printed
  std::string elapsed;     // sacct Elapsed, "" from squeue
};

class SlurmClient {
 public:
  // `runner` must outlive the client.
  explicit SlurmClient(ProcessRunner& runner) : runner_(&runner) {}

  // argv of the sbatch call submitting `script` for `job`.
  static std::vector<std::string> sbatchArgv(const BatchJob& job,
                                             const std::filesystem::path& script);
  // Submits `script` (which should be batchScript(job)); returns the job id.
  // Throws std::runtime_error with sbatch's message if sbatch fails.
  std::string submit(const BatchJob& job, const std::filesystem::path& script);

  // Jobs still known to squeue among `jobIds` (pending/running), expanded per
  // array task. Empty if squeue is not available.
  static std::vector<std::string> squeueArgv(const std::vector<std::string>& jobIds);
  std::vector<JobStatus> queue(const std::vector<std::string>& jobIds);
  // Finished and running jobs from accounting (sacct); empty if sacct is
  // unavailable or accounting is disabled.
  static std::vector<std::string> sacctArgv(const std::vector<std::string>& jobIds);
  std::vector<JobStatus> accounting(const std::vector<std::string>& jobIds);

  // Cancels jobs or array tasks ("123", "123_4"); throws if scancel fails.
  void cancel(const std::vector<std::string>& ids);

  // Parsers of the outputs, public for the tests.
  static std::string parseSubmitOutput(const std::string& out);
  static std::vector<JobStatus> parseQueueOutput(const std::string& out);
  static std::vector<JobStatus> parseAccountingOutput(const std::string& out);

 private:
  ProcessRunner* runner_;
};

}  // namespace projmark
