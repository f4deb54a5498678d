// `projmark experiment SPEC -o DIR --farm slurm`: an experiment's steps
// (eval/experiment.h) as Slurm jobs. Each step is one job running
// `projmark experiment SPEC -o DIR --seed S --threads C --step ID`, i.e. the
// local runner on that one step: the same command, the same STEP.json /
// DONE.json bookkeeping, so the outputs are the same bytes as a local run and
// either kind of run resumes the other. A step waits (`--dependency=afterok`)
// for the jobs of the steps that produce its inputs; a last job writes the
// report (`--report`). Steps complete on disk are not submitted; a step whose
// latest job is still pending or running is not submitted again. With
// shards > 1 a generate step is first an array job of `projmark generate
// --shard i/N --no-merge` tasks (farm_plan.h's shardArrayJob), and its step
// job, afterok on the array, finds every item rendered and only merges (the
// generator resumes from its item records), giving the same bytes.
//
// DIR/slurm/jobs.json, written atomically after every sbatch:
//
// | name        | type     | default  | meaning                                           |
// |-------------|----------|----------|---------------------------------------------------|
// | format      | string   | required | "projmark-experiment-jobs/1"                      |
// | spec        | string   | required | absolute path of the experiment spec              |
// | output      | string   | required | absolute path of DIR                              |
// | projmark    | string   | required | absolute path of the binary the jobs run          |
// | seed        | int      | required | --seed of every step                              |
// | partition   | string   | ""       | --partition ("" = the cluster's default)          |
// | time        | string   | ""       | --time per job                                    |
// | mem         | string   | ""       | --mem per job                                     |
// | cpus        | int      | 1        | --cpus-per-task, and --threads of every step      |
// | shards      | int      | 1        | shard tasks per generate step (at most its items) |
// | jobs        | [object] | []       | in submission order, see ExperimentJob            |
//
// ExperimentJob: step (a step id, or "report"), job_id, after (job ids it
// waits for), script (relative to DIR), array ("" or a shard array's tasks).
#pragma once

#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include "eval/experiment.h"
#include "farm/farm_slurm.h"

namespace projmark {

inline constexpr const char* kExperimentJobsFormat = "projmark-experiment-jobs/1";
inline constexpr const char* kReportJobStep = "report";

struct ExperimentJob {
  std::string step;  // step id, or kReportJobStep
  std::string jobId;
  std::vector<std::string> after;
  std::string script;  // relative to DIR
  std::string array;   // a generate step's shard array job: its --array; "" otherwise
};

struct ExperimentJobs {
  std::filesystem::path spec, output, projmark;
  std::uint64_t seed = 1;
  std::string partition, time, mem;
  int cpus = 1;
  int shards = 1;
  std::vector<ExperimentJob> jobs;

  // The latest step job (not shard array) submitted for `step` (nullptr if none).
  const ExperimentJob* latest(const std::string& step) const;
  // The latest shard array job of a generate step (nullptr if none).
  const ExperimentJob* latestShards(const std::string& step) const;
  std::vector<std::string> jobIds() const;
};

// DIR/slurm, DIR/slurm/jobs.json.
std::filesystem::path experimentSlurmDirectory(const std::filesystem::path& dir);
std::filesystem::path experimentJobsPath(const std::filesystem::path& dir);

std::string experimentJobsToJson(const ExperimentJobs& jobs);
// InputError naming `name` and the JSON path for a bad record.
ExperimentJobs parseExperimentJobs(std::string_view text, const std::string& name);
ExperimentJobs loadExperimentJobs(const std::filesystem::path& file);

// The run options every job passes on: DIR, seed, --threads = cpus.
ExperimentRunOptions experimentJobRunOptions(const ExperimentJobs& jobs);

// The batch job of one step, and of the report; pure. Logs go to
// DIR/slurm/logs/ID-JOBID.out.
BatchJob experimentStepJob(const ExperimentJobs& jobs, const std::string& stepId,
                           const std::vector<std::string>& after);
BatchJob experimentReportJob(const ExperimentJobs& jobs, const std::vector<std::string>& after);
// The shard array of generate step `step` with `tasks` shards (> 1): writes
// nothing; logs go to DIR/slurm/logs/ID-shard-JOB_TASK.out.
BatchJob experimentShardJob(const ExperimentJobs& jobs, const ExperimentStep& step, int tasks);

// What a submission did with each step (and the report, last).
struct SubmittedStep {
  enum class Action { Complete, Live, Submitted };
  std::string step;
  Action action = Action::Complete;
  std::string jobId;               // Live / Submitted
  std::vector<std::string> after;  // Submitted: the job ids it waits for
  std::string slurmState;          // Live: what Slurm says
  std::string shardsJobId;         // a generate step submitted with shards: the array job
  int shardTasks = 0;              // and its number of tasks
};

// Submits the jobs `steps` (planExperiment with experimentJobRunOptions(jobs))
// still need, records each in `jobs` and DIR/slurm/jobs.json as it goes
// (unless dryRun: then nothing is written or submitted and the job ids are
// "DRY-ID", "DRY-ID-shards"). A step is submitted when it is not complete or a step it needs
// is submitted or still live; its job then skips it if it is complete by the
// time it runs. A live report job is kept when nothing new was submitted,
// else cancelled and replaced. Nothing left to do: no job, and the report is
// not submitted (the caller writes it).
std::vector<SubmittedStep> submitExperiment(const std::vector<ExperimentStep>& steps,
                                            ExperimentJobs& jobs, SlurmClient& slurm, bool dryRun);

// `projmark experiment --cancel DIR`: the recorded jobs (step jobs, shard
// arrays, the report) Slurm still has pending or running, in submission
// order; unless dryRun they are cancelled with one scancel. Jobs that ended
// are left alone, and so is every file: the steps that completed stay
// complete, a resubmission carries on from them.
std::vector<ExperimentJob> cancelExperiment(const ExperimentJobs& jobs, SlurmClient& slurm,
                                            bool dryRun);

// Per-step state for `projmark experiment --status DIR`.
enum class StepFarmState { Done, Submitted, Pending, Failed };
struct StepStatus {
  std::string step;  // step id, or kReportJobStep
  StepFarmState state = StepFarmState::Pending;
  std::string jobId;        // the latest job, if any
  std::string slurmState;   // Slurm's word for it, or "not known to Slurm any more"
  std::string shardsJobId;  // a generate step's latest shard array, if any
  std::string shardsState;  // its tasks by state, e.g. "2 RUNNING, 2 PENDING"
};
const char* stepFarmStateName(StepFarmState s);

// done: DONE.json matches (the report: report.md exists and its job, if any,
// ended); submitted: the latest job is pending or running; failed: the latest
// job ended otherwise (failed, cancelled by a failed dependency, timed out,
// forgotten by Slurm); pending: never submitted, or its job completed but the
// step is out of date (an input changed since).
std::vector<StepStatus> experimentStatus(const std::vector<ExperimentStep>& steps,
                                         const ExperimentJobs& jobs, SlurmClient& slurm);
void printExperimentStatus(std::ostream& out, const std::vector<StepStatus>& status);

}  // namespace projmark
