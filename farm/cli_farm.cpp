// `projmark farm submit|status|merge|resume`: run a dataset's shards as a Slurm
// array job plus a dependent merge job. docs/farm.md is the user's guide.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "core/atomic_file.h"
#include "core/cli.h"
#include "core/error.h"
#include "core/subprocess.h"
#include "farm/farm_dataset.h"
#include "farm/farm_jobs.h"
#include "farm/farm_plan.h"
#include "farm/farm_slurm.h"

namespace fs = std::filesystem;

namespace projmark {

namespace {

fs::path absoluteNormal(const fs::path& p) {
  return fs::absolute(p).lexically_normal();
}

using TaskKey = std::pair<std::string, int>;  // (array job id, task) or (job id, -1)

std::map<TaskKey, JobStatus> slurmStates(SlurmClient& slurm, const FarmJobs& farm) {
  std::map<TaskKey, JobStatus> states;
  std::vector<std::string> ids = farm.jobIds();
  // Accounting first (may be disabled), then the controller's view, which is
  // fresher for live jobs and overrides it.
  for (const JobStatus& s : slurm.accounting(ids)) states[{s.jobId, s.arrayTask.value_or(-1)}] = s;
  for (const JobStatus& s : slurm.queue(ids)) {
    JobStatus merged = s;
    auto it = states.find({s.jobId, s.arrayTask.value_or(-1)});
    if (it != states.end()) merged.elapsed = it->second.elapsed;
    states[{s.jobId, s.arrayTask.value_or(-1)}] = merged;
  }
  return states;
}

std::optional<JobStatus> shardJobState(const std::map<TaskKey, JobStatus>& states,
                                       const FarmJobs& farm, int shard) {
  const Submission* sub = farm.lastShardSubmission(shard);
  if (!sub) return std::nullopt;
  auto it = states.find({sub->jobId, shard});
  if (it != states.end()) return it->second;
  JobStatus unknown;
  unknown.jobId = sub->jobId;
  unknown.arrayTask = shard;
  unknown.slurmState = "not known to Slurm any more";
  return unknown;
}

bool active(JobState s) {
  return s == JobState::Pending || s == JobState::Running;
}

std::string problemList(const DatasetState& state, std::size_t maxPerShard) {
  std::ostringstream m;
  for (const ShardState& s : state.shards) {
    if (s.complete()) continue;
    m << "\n  shard " << s.index << "/" << state.shards.size() << ": " << s.itemsComplete << " of "
      << s.itemsTotal << " items complete";
    for (std::size_t k = 0; k < s.problems.size() && k < maxPerShard; ++k)
      m << "\n    " << s.problems[k];
    if (s.problems.size() > maxPerShard)
      m << "\n    ... and " << s.problems.size() - maxPerShard << " more";
  }
  return m.str();
}

// Writes `job`'s script to DIR/`name` and submits it; returns the job id.
std::string writeAndSubmit(SlurmClient& slurm, const FarmJobs& farm, const BatchJob& job,
                           const std::string& name) {
  fs::path script = farm.output / name;
  writeFileAtomic(script, batchScript(job));
  return slurm.submit(job, script);
}

// A fresh script name under farm/ ("farm/shard-resume-2.sbatch").
std::string freshScriptName(const FarmJobs& farm, const std::string& stem) {
  for (int k = 1;; ++k) {
    std::string name = "farm/" + stem + "-" + std::to_string(k) + ".sbatch";
    if (!fs::exists(farm.output / name)) return name;
  }
}

void printDryRun(const std::string& path, const BatchJob& job, const std::string& dependency) {
  std::cout << "# " << path;
  if (!dependency.empty()) std::cout << "   (sbatch --dependency=afterok:" << dependency << ")";
  std::cout << "\n" << batchScript(job) << "\n";
}

struct ResourceOptions {
  std::string partition, time, mem;
};

void addResourceOptions(CLI::App* cmd, ResourceOptions& r) {
  cmd->add_option("--partition", r.partition, "Slurm partition (default: the cluster's)");
  cmd->add_option("--time", r.time, "time limit per shard task, Slurm syntax (e.g. 02:00:00)");
  cmd->add_option("--mem", r.mem, "memory per shard task, Slurm syntax (e.g. 4G)");
}

int runSubmit(const fs::path& specIn, const fs::path& outIn, int shards, int cpus,
              std::optional<std::uint64_t> seed, bool requeue, bool dryRun,
              const ResourceOptions& res) {
  FarmJobs farm;
  farm.spec = absoluteNormal(specIn);
  farm.output = absoluteNormal(outIn);
  farm.projmark = selfExecutable();
  farm.shards = shards;
  farm.cpus = cpus;
  farm.seed = seed;
  farm.requeue = requeue;
  farm.partition = res.partition;
  farm.time = res.time;
  farm.mem = res.mem;
  std::size_t items = checkSpec(farm.spec);  // a bad spec fails here, not on the cluster
  if (static_cast<std::size_t>(shards) > items && items > 0)
    throwInputError("", "--shards",
                    std::to_string(shards) + " shards for " + std::to_string(items) +
                        " work items: some shards would be empty; use at most " +
                        std::to_string(items));

  std::vector<int> all(shards);
  for (int i = 0; i < shards; ++i) all[i] = i;
  BatchJob shardJob = shardArrayJob(farm, all);
  if (dryRun) {
    printDryRun((farm.output / "farm/shard.sbatch").string(), shardJob, "");
    printDryRun((farm.output / "farm/merge.sbatch").string(), mergeJob(farm, {"SHARD_JOB_ID"}),
                "SHARD_JOB_ID");
    return kExitOk;
  }
  fs::path jobsFile = farmJobsPath(farm.output);
  if (fs::exists(jobsFile))
    throwInputError(jobsFile.string(), "",
                    "already submitted; use 'projmark farm status " + farm.output.string() +
                        "' or 'projmark farm resume " + farm.output.string() + "'");
  fs::create_directories(farmDirectory(farm.output) / "logs");  // Slurm does not create it

  PosixProcessRunner runner;
  SlurmClient slurm(runner);
  std::string shardId = writeAndSubmit(slurm, farm, shardJob, "farm/shard.sbatch");
  farm.submissions.push_back({SubmissionKind::Shards, shardId, all, {}, "farm/shard.sbatch"});
  saveFarmJobs(jobsFile, farm);  // recorded before the merge, in case that submission fails
  BatchJob merge = mergeJob(farm, {shardId});
  std::string mergeId = writeAndSubmit(slurm, farm, merge, "farm/merge.sbatch");
  farm.submissions.push_back({SubmissionKind::Merge, mergeId, {}, {shardId}, "farm/merge.sbatch"});
  saveFarmJobs(jobsFile, farm);
  std::cout << "submitted shard array job " << shardId << " (" << shards
            << " tasks, --array=" << shardJob.array << ") and merge job " << mergeId
            << " (afterok:" << shardId << ")\nrecorded in " << jobsFile.string() << "\n";
  return kExitOk;
}

int runStatus(const fs::path& dirIn) {
  fs::path dir = absoluteNormal(dirIn);
  FarmJobs farm = loadFarmJobs(farmJobsPath(dir));
  DatasetState state = inspectDataset(farm.spec, farm.output, farm.shards, false);
  PosixProcessRunner runner;
  SlurmClient slurm(runner);
  auto states = slurmStates(slurm, farm);
  std::size_t done = 0;
  for (const ShardState& s : state.shards) {
    done += s.complete();
    std::cout << "shard " << s.index << "/" << farm.shards << ": "
              << (s.complete() ? "complete" : "incomplete") << " (" << s.itemsComplete << "/"
              << s.itemsTotal << " items)";
    if (auto js = shardJobState(states, farm, s.index)) {
      std::cout << "  job " << js->jobId << "_" << s.index << " " << js->slurmState;
      if (!js->elapsed.empty()) std::cout << " " << js->elapsed;
    }
    std::cout << "\n";
  }
  for (const std::string& id : farm.mergeJobIds()) {
    auto it = states.find({id, -1});
    std::cout << "merge job " << id << ": "
              << (it != states.end() ? it->second.slurmState : "not known to Slurm any more")
              << "\n";
  }
  std::cout << done << " of " << farm.shards << " shards complete; dataset "
            << (state.merged ? "merged" : "not merged") << "\n";
  return kExitOk;
}

int runMerge(const fs::path& dirIn, const fs::path& specIn, int shardsIn) {
  fs::path dir = absoluteNormal(dirIn);
  fs::path spec;
  int shards = shardsIn;
  fs::path jobsFile = farmJobsPath(dir);
  if (fs::exists(jobsFile)) {
    FarmJobs farm = loadFarmJobs(jobsFile);
    spec = farm.spec;
    if (shards == 0) shards = farm.shards;
  }
  if (!specIn.empty()) spec = absoluteNormal(specIn);
  if (shards == 0)
    throwInputError(jobsFile.string(), "",
                    "not found; give --shards N for a dataset not submitted with 'projmark farm "
                    "submit'");
  DatasetState state = inspectDataset(spec, dir, shards, true);
  if (!state.complete())
    throwInputError(
        dir.string(), "",
        "refusing to merge an incomplete or inconsistent set of shards:" + problemList(state, 10) +
            "\nrun 'projmark farm resume " + dir.string() + "' to rerun them");
  writeMergedDataset(dir);
  std::cout << "merged " << shards << " shards into " << dir.string()
            << " (every record and checksum verified)\n";
  return kExitOk;
}

int runResume(const fs::path& dirIn, bool dryRun, const ResourceOptions& res,
              std::optional<bool> requeue) {
  fs::path dir = absoluteNormal(dirIn);
  fs::path jobsFile = farmJobsPath(dir);
  FarmJobs farm = loadFarmJobs(jobsFile);
  if (!res.partition.empty()) farm.partition = res.partition;
  if (!res.time.empty()) farm.time = res.time;
  if (!res.mem.empty()) farm.mem = res.mem;
  if (requeue) farm.requeue = *requeue;
  // The binary may have been rebuilt elsewhere; the jobs run the one resuming.
  farm.projmark = selfExecutable();
  DatasetState state = inspectDataset(farm.spec, farm.output, farm.shards, true);
  PosixProcessRunner runner;
  SlurmClient slurm(runner);
  auto states = slurmStates(slurm, farm);

  std::vector<int> rerun;
  std::vector<std::string> waitFor;  // still queued or running shard tasks
  for (const ShardState& s : state.shards) {
    if (s.complete()) continue;
    std::optional<JobStatus> js = shardJobState(states, farm, s.index);
    if (js && active(js->state)) {
      waitFor.push_back(js->jobId + "_" + std::to_string(s.index));
      std::cout << "shard " << s.index << ": still " << js->slurmState << " as job "
                << waitFor.back() << "\n";
    } else {
      rerun.push_back(s.index);
      std::cout << "shard " << s.index << ": " << s.itemsComplete << "/" << s.itemsTotal << " items"
                << (js ? ", last job " + js->jobId + "_" + std::to_string(s.index) + " " +
                             js->slurmState
                       : std::string())
                << " -> resubmitting\n";
    }
  }
  std::vector<std::string> liveMerges;
  for (const std::string& id : farm.mergeJobIds()) {
    auto it = states.find({id, -1});
    if (it != states.end() && active(it->second.state)) liveMerges.push_back(id);
  }
  if (rerun.empty() && state.complete() && state.merged) {
    std::cout << "nothing to resume: all " << farm.shards << " shards complete and merged\n";
    return kExitOk;
  }
  if (rerun.empty() && !liveMerges.empty()) {
    std::cout << "nothing to resubmit: merge job " << liveMerges.back()
              << " is still waiting or running\n";
    return kExitOk;
  }

  std::string shardScript = freshScriptName(farm, "shard-resume");
  std::string mergeScript = freshScriptName(farm, "merge-resume");
  BatchJob shardJob = shardArrayJob(farm, rerun);
  if (dryRun) {
    if (!rerun.empty()) printDryRun((dir / shardScript).string(), shardJob, "");
    std::vector<std::string> after = waitFor;
    if (!rerun.empty()) after.push_back("SHARD_JOB_ID");
    printDryRun((dir / mergeScript).string(), mergeJob(farm, after), "");
    if (!liveMerges.empty()) std::cout << "# would cancel stale merge job(s) first\n";
    return kExitOk;
  }
  // A merge still pending waits for the jobs that failed; replace it.
  if (!liveMerges.empty()) {
    slurm.cancel(liveMerges);
    std::cout << "cancelled stale merge job(s)";
    for (const std::string& id : liveMerges) std::cout << " " << id;
    std::cout << "\n";
  }
  fs::create_directories(farmDirectory(farm.output) / "logs");
  std::vector<std::string> after = waitFor;
  if (!rerun.empty()) {
    std::string id = writeAndSubmit(slurm, farm, shardJob, shardScript);
    farm.submissions.push_back({SubmissionKind::Shards, id, rerun, {}, shardScript});
    saveFarmJobs(jobsFile, farm);
    after.push_back(id);
    std::cout << "submitted shard array job " << id << " (--array=" << shardJob.array << ")\n";
  }
  BatchJob merge = mergeJob(farm, after);
  std::string mergeId = writeAndSubmit(slurm, farm, merge, mergeScript);
  farm.submissions.push_back({SubmissionKind::Merge, mergeId, {}, after, mergeScript});
  saveFarmJobs(jobsFile, farm);
  std::cout << "submitted merge job " << mergeId;
  if (!after.empty()) {
    std::cout << " (afterok";
    for (const std::string& a : after) std::cout << ":" << a;
    std::cout << ")";
  }
  std::cout << "\n";
  return kExitOk;
}

}  // namespace

int farmMain(int argc, char** argv) {
  CLI::App app{
      "Run a dataset's shards on a Slurm cluster: an array job of `projmark generate "
      "--shard i/N` tasks plus a dependent merge job (docs/farm.md)",
      argv[0]};
  app.require_subcommand(1, 1);

  ResourceOptions submitRes;
  fs::path spec, out;
  int shards = 0, cpus = 1;
  std::optional<std::uint64_t> seed;
  bool requeue = false, dryRun = false;
  CLI::App* submit = app.add_subcommand("submit", "write and submit the shard and merge jobs");
  submit->add_option("spec", spec, "dataset spec (JSON)")->required()->check(CLI::ExistingFile);
  submit->add_option("-o,--output", out, "dataset directory (on a shared file system)")->required();
  submit->add_option("--shards", shards, "number of shards N (array tasks)")
      ->required()
      ->check(CLI::Range(1, 100000));
  submit->add_option("--cpus", cpus, "CPUs per shard task (also generate --threads)")
      ->capture_default_str()
      ->check(CLI::Range(1, 4096));
  submit->add_option("--seed", seed, "seed passed to generate (default: generate's)");
  submit->add_flag("--requeue", requeue, "let Slurm requeue a preempted or failed-node task");
  submit->add_flag("--dry-run", dryRun, "print the scripts, submit nothing");
  addResourceOptions(submit, submitRes);

  fs::path dir;
  CLI::App* status = app.add_subcommand("status", "per-shard state from the dataset and Slurm");
  status->add_option("dir", dir, "dataset directory")->required()->check(CLI::ExistingDirectory);

  fs::path mergeSpec;
  int mergeShards = 0;
  CLI::App* merge = app.add_subcommand(
      "merge", "check every shard's records and checksums, then write the merged dataset");
  merge->add_option("dir", dir, "dataset directory")->required()->check(CLI::ExistingDirectory);
  merge->add_option("--spec", mergeSpec,
                    "dataset spec (default: DIR/farm/jobs.json's; only needed without plan.json)");
  merge->add_option("--shards", mergeShards, "number of shards (default: from jobs.json)")
      ->check(CLI::Range(1, 100000));

  ResourceOptions resumeRes;
  bool resumeDry = false;
  std::optional<bool> resumeRequeue;
  CLI::App* resume =
      app.add_subcommand("resume", "resubmit the missing or failed shards and a new merge job");
  resume->add_option("dir", dir, "dataset directory")->required()->check(CLI::ExistingDirectory);
  resume->add_flag("--dry-run", resumeDry, "print the scripts, submit nothing");
  resume->add_flag("--requeue,!--no-requeue", resumeRequeue, "change the --requeue setting");
  addResourceOptions(resume, resumeRes);

  if (auto code = parseCommandLine(app, argc, argv)) return *code;
  if (submit->parsed()) return runSubmit(spec, out, shards, cpus, seed, requeue, dryRun, submitRes);
  if (status->parsed()) return runStatus(dir);
  if (merge->parsed()) return runMerge(dir, mergeSpec, mergeShards);
  return runResume(dir, resumeDry, resumeRes, resumeRequeue);
}

}  // namespace projmark
