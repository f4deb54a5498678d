// `projmark experiment SPEC.json -o DIR [--threads T] [--seed S] [--dry-run]`:
// the paper's experiment grid end to end (eval/experiment.h, docs/experiment.md),
// locally or, with `--farm slurm`, as Slurm jobs (farm/farm_experiment.h). The
// command line lives in app/ because it combines eval (the runner, which
// depends on core and OpenCV only) with farm (Slurm), and farm already sits
// above eval's planner: the arrows stay one way.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "core/cli.h"
#include "core/error.h"
#include "core/subprocess.h"
#include "eval/experiment.h"
#include "eval/refinement.h"
#include "farm/farm_experiment.h"
#include "farm/farm_slurm.h"

namespace projmark {

namespace fs = std::filesystem;

namespace {

// The refinement mode's steps depend on earlier results (a kept candidate
// changes the next one), so a dry run can only list the fixed steps.
int runRefinementCommand(const RefinementSpec& spec, const ExperimentRunOptions& opt, bool dryRun) {
  if (dryRun) {
    std::size_t variants = 0;
    for (const auto& f : spec.factors) variants += f.values.size();
    std::printf(
        "refinement '%s' (%s, %s): base + up to %zu candidates over %zu factors, each a train "
        "and an eval step on the validation set; the candidates depend on earlier results\n",
        spec.name.c_str(), spec.marker.c_str(), spec.preset.c_str(), variants, spec.factors.size());
    return kExitOk;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const RefinementResult result =
      runRefinement(spec, opt, [](const std::string& step, const std::string& state) {
        std::printf("%s: %s\n", step.c_str(), state.c_str());
        std::fflush(stdout);
      });
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string table = writeRefinementReport(spec, opt, result, wall);
  std::size_t skipped = 0;
  for (const auto& o : result.steps) skipped += o.skipped;
  std::cout << "\n" << table;
  std::printf("%zu steps (%zu skipped as complete) in %.1f s; report: %s\n", result.steps.size(),
              skipped, wall, (opt.outDir / "report.md").c_str());
  return kExitOk;
}

// A grid spec (refinement specs cannot be farmed: their steps depend on results).
ExperimentSpec loadGridSpec(const fs::path& specFile, const char* what) {
  if (!fs::exists(specFile))
    throw InputError(specFile.string() + ": experiment spec does not exist");
  const JsonDocument doc = JsonDocument::load(specFile.string());
  if (isRefinementSpec(doc))
    throwInputError(specFile.string(), "/mode",
                    std::string("a refinement spec cannot run ") + what +
                        ": each candidate depends on the results before it; run it locally");
  return parseExperimentSpec(doc);
}

// `--step ID`: one step with the local runner's bookkeeping (what a job runs).
int runOneStep(const std::vector<ExperimentStep>& steps, const ExperimentRunOptions& opt,
               const std::string& id) {
  for (const ExperimentStep& s : steps) {
    if (s.id != id) continue;
    const StepOutcome o = runExperimentStep(s, opt);
    if (o.skipped)
      std::printf("%s: skipped (complete)\n", id.c_str());
    else
      std::printf("%s: done in %.1f s\n", id.c_str(), o.seconds);
    return kExitOk;
  }
  std::string known;
  for (const ExperimentStep& s : steps) known += (known.empty() ? "" : ", ") + s.id;
  throwInputError("", "--step", "no step '" + id + "' in this experiment; its steps: " + known);
}

// `--report`: the report from complete steps only (the report job).
int writeReportOnly(const ExperimentSpec& spec, const std::vector<ExperimentStep>& steps,
                    const ExperimentRunOptions& opt) {
  std::vector<StepOutcome> outcomes;
  std::string missing;
  for (const ExperimentStep& s : steps) {
    if (!stepComplete(s, opt)) {
      missing += " " + s.id;
      continue;
    }
    outcomes.push_back(runExperimentStep(s, opt));  // complete: only reads DONE.json
  }
  if (!missing.empty())
    throw std::runtime_error("cannot write the report: steps not complete:" + missing);
  writeExperimentReport(spec, opt, steps, outcomes, -1.0);
  std::printf("report: %s\n", (opt.outDir / "report.md").c_str());
  return kExitOk;
}

struct FarmOptions {
  std::string farm;  // "" = local, "slurm"
  std::string partition, time = "04:00:00", mem = "4G";
  int cpus = 2;
  int shards = 1;
};

int submitToSlurm(const fs::path& specFile, const ExperimentSpec& spec, const fs::path& outDir,
                  std::uint64_t seed, const FarmOptions& f, bool dryRun) {
  const fs::path jobsFile = experimentJobsPath(outDir);
  ExperimentJobs jobs;
  if (fs::exists(jobsFile)) jobs = loadExperimentJobs(jobsFile);  // earlier submissions
  jobs.spec = fs::absolute(specFile).lexically_normal();
  jobs.output = outDir;
  jobs.projmark = selfExecutable();
  jobs.seed = seed;
  jobs.partition = f.partition;
  jobs.time = f.time;
  jobs.mem = f.mem;
  jobs.cpus = f.cpus;
  jobs.shards = f.shards;
  const ExperimentRunOptions opt = experimentJobRunOptions(jobs);
  const std::vector<ExperimentStep> steps = planExperiment(spec, opt);

  PosixProcessRunner runner;
  SlurmClient slurm(runner);
  const auto result = submitExperiment(steps, jobs, slurm, dryRun);
  std::size_t complete = 0, live = 0, submitted = 0;
  for (const SubmittedStep& r : result) {
    std::string line;
    switch (r.action) {
      case SubmittedStep::Action::Complete:
        ++complete;
        line = "complete, not submitted";
        break;
      case SubmittedStep::Action::Live:
        ++live;
        line = "still " + r.slurmState + " as job " + r.jobId;
        break;
      case SubmittedStep::Action::Submitted:
        submitted += r.shardTasks > 0 ? 2 : 1;  // a shard array and its step job
        line = (dryRun ? "would submit" : "submitted job " + r.jobId);
        if (r.shardTasks > 0)
          line = (dryRun ? "would submit a shard array ("
                         : "submitted shard array job " + r.shardsJobId + " (") +
                 std::to_string(r.shardTasks) + " tasks) and " +
                 (dryRun ? "the step job" : "job " + r.jobId);
        if (!r.after.empty()) {
          line += " (afterok";
          for (const std::string& a : r.after) line += ":" + a;
          line += ")";
        }
        break;
    }
    std::printf("%-44s %s\n", r.step.c_str(), line.c_str());
    if (dryRun && r.shardTasks > 0)
      for (const ExperimentStep& s : steps)
        if (s.id == r.step)
          std::cout << batchScript(experimentShardJob(jobs, s, r.shardTasks)) << "\n";
    if (dryRun && r.action == SubmittedStep::Action::Submitted)
      std::cout << batchScript(r.step == kReportJobStep ? experimentReportJob(jobs, r.after)
                                                        : experimentStepJob(jobs, r.step, r.after))
                << "\n";
  }
  if (submitted == 0 && live == 0) {
    // Everything is complete: the report is cheap, write it here.
    if (!dryRun) writeReportOnly(spec, steps, opt);
    std::printf("nothing to submit: all %zu steps complete\n", steps.size());
    return kExitOk;
  }
  std::printf("%zu steps: %zu complete, %zu still queued or running, %zu jobs %s%s\n", steps.size(),
              complete, live, submitted, dryRun ? "to submit" : "submitted",
              dryRun ? "" : ("; recorded in " + jobsFile.string()).c_str());
  if (!dryRun) std::printf("projmark experiment --status %s shows their state\n", outDir.c_str());
  return kExitOk;
}

// The record of `projmark experiment SPEC -o DIR --farm slurm` that `option`
// (--status, --cancel) reads; InputError naming DIR/slurm/jobs.json if there
// is none, with `hint` after the message.
ExperimentJobs loadJobRecord(const fs::path& dir, const std::string& option,
                             const std::string& hint) {
  const fs::path jobsFile = experimentJobsPath(dir);
  if (!fs::exists(jobsFile))
    throwInputError(jobsFile.string(), "",
                    "not found: " + option + " reads the record of 'projmark experiment SPEC -o " +
                        dir.string() + " --farm slurm'" + hint);
  return loadExperimentJobs(jobsFile);
}

int showStatus(const fs::path& dirIn) {
  const fs::path dir = fs::absolute(dirIn);
  const ExperimentJobs jobs = loadJobRecord(
      dir, "--status",
      "; for a local run, 'projmark experiment SPEC -o DIR --dry-run' shows each step's state");
  const ExperimentSpec spec = loadGridSpec(jobs.spec, "as Slurm jobs");
  const auto steps = planExperiment(spec, experimentJobRunOptions(jobs));
  PosixProcessRunner runner;
  SlurmClient slurm(runner);
  printExperimentStatus(std::cout, experimentStatus(steps, jobs, slurm));
  return kExitOk;
}

// --cancel DIR: the jobs of DIR's record that are still queued or running.
int cancelJobs(const fs::path& dirIn, bool dryRun) {
  const fs::path dir = fs::absolute(dirIn);
  const ExperimentJobs jobs = loadJobRecord(dir, "--cancel", "");
  PosixProcessRunner runner;
  SlurmClient slurm(runner);
  const auto live = cancelExperiment(jobs, slurm, dryRun);
  for (const ExperimentJob& j : live)
    std::printf("%s %-24s job %s%s\n", dryRun ? "would cancel" : "cancelled", j.step.c_str(),
                j.jobId.c_str(), j.array.empty() ? "" : (" (shards " + j.array + ")").c_str());
  std::printf(
      "%zu of %zu recorded jobs %s; the steps already complete stay complete, and "
      "'projmark experiment %s -o %s --farm slurm' submits the rest again\n",
      live.size(), jobs.jobs.size(),
      dryRun ? "still queued or running" : "were queued or running and are cancelled",
      jobs.spec.c_str(), dir.c_str());
  return kExitOk;
}

}  // namespace

int runExperimentCommand(int argc, char** argv) {
  CLI::App app(
      "Run an experiment grid end to end: generate training sets, train a cascade per marker "
      "kind x preset, generate test sets, evaluate every model on its test sets, write the "
      "paper's Tables 3/5 beside ours, plots and DIR/report.md. Completed steps are skipped. "
      "With --farm slurm every step is a Slurm job (sbatch --dependency=afterok on the steps "
      "it needs) and a last job writes the report; --status DIR shows each step's state, "
      "--cancel DIR cancels the jobs still queued or running.",
      argv[0]);
  std::string specFile, outDir, statusDir, cancelDir, stepId;
  ExperimentRunOptions opt;
  bool dryRun = false, reportOnly = false;
  FarmOptions farm;
  app.add_option("spec", specFile, "experiment spec JSON (scenes/experiments/*.json)");
  app.add_option("-o,--output", outDir, "output directory (with --farm: on a shared file system)");
  app.add_option("--seed", opt.seed, "seed passed to every generate and train step")
      ->capture_default_str();
  auto* threads = app.add_option("--threads", opt.threads, "threads per step, 0 = all cores")
                      ->check(CLI::NonNegativeNumber)
                      ->capture_default_str();
  app.add_flag("--dry-run", dryRun,
               "print the steps, their commands and state (with --farm: the job scripts); "
               "write and submit nothing");
  app.add_option("--farm", farm.farm, "run the steps as jobs of a cluster: slurm")
      ->check(CLI::IsMember({"slurm"}));
  app.add_option("--partition", farm.partition, "--farm: Slurm partition (default: the cluster's)");
  app.add_option("--time", farm.time, "--farm: time limit per job, Slurm syntax")
      ->capture_default_str();
  app.add_option("--mem", farm.mem, "--farm: memory per job, Slurm syntax (e.g. 4G)")
      ->capture_default_str();
  app.add_option("--cpus", farm.cpus, "--farm: CPUs per job, also every step's --threads")
      ->check(CLI::Range(1, 4096))
      ->capture_default_str();
  app.add_option("--shards", farm.shards,
                 "--farm: shard tasks per generate step (an array job; the step job merges)")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  app.add_option("--status", statusDir,
                 "per-step state of DIR submitted with --farm slurm: done, submitted (job id, "
                 "Slurm state), pending, failed");
  app.add_option("--cancel", cancelDir,
                 "cancel the jobs of DIR (submitted with --farm slurm) that are still queued or "
                 "running; with --dry-run only list them");
  app.add_option("--step", stepId, "run only step ID (what each Slurm job runs)");
  app.add_flag("--report", reportOnly,
               "only write the report, from complete steps (what the report job runs)");
  if (auto rc = parseCommandLine(app, argc, argv)) return *rc;

  if (!cancelDir.empty()) {
    if (!specFile.empty() || !outDir.empty() || !statusDir.empty())
      throwInputError("", "--cancel",
                      "takes only DIR (and --dry-run): the spec is in DIR/slurm/jobs.json");
    return cancelJobs(cancelDir, dryRun);
  }
  if (!statusDir.empty()) {
    if (!specFile.empty() || !outDir.empty())
      throwInputError("", "--status", "takes only DIR (the spec is in DIR/slurm/jobs.json)");
    return showStatus(statusDir);
  }
  if (specFile.empty()) throwInputError("", "spec", "an experiment spec is required");
  if (outDir.empty()) throwInputError("", "-o", "an output directory is required");
  // Not normalized: the steps' commands (and so their signatures) hold this path.
  const fs::path out = fs::absolute(outDir);
  opt.outDir = out;

  if (!farm.farm.empty()) {
    if (!stepId.empty() || reportOnly)
      throwInputError("", "--farm", "cannot be combined with --step or --report");
    if (threads->count() > 0 && opt.threads != farm.cpus)
      throwInputError("", "--threads",
                      "with --farm every step runs with --threads = --cpus (" +
                          std::to_string(farm.cpus) + "); give --cpus instead");
    const ExperimentSpec spec = loadGridSpec(specFile, "as Slurm jobs");
    return submitToSlurm(specFile, spec, out, opt.seed, farm, dryRun);
  }
  for (const char* o : {"--partition", "--time", "--mem", "--cpus", "--shards"})
    if (app.count(o) > 0) throwInputError("", o, "only applies with --farm slurm");

  if (!stepId.empty() || reportOnly) {
    if (!stepId.empty() && reportOnly)
      throwInputError("", "--step", "cannot be combined with --report");
    const ExperimentSpec spec = loadGridSpec(specFile, "step by step");
    const auto steps = planExperiment(spec, opt);
    return reportOnly ? writeReportOnly(spec, steps, opt) : runOneStep(steps, opt, stepId);
  }

  if (!fs::exists(specFile)) throw InputError(specFile + ": experiment spec does not exist");
  const JsonDocument doc = JsonDocument::load(specFile);
  if (isRefinementSpec(doc)) return runRefinementCommand(parseRefinementSpec(doc), opt, dryRun);
  const ExperimentSpec spec = parseExperimentSpec(doc);
  if (dryRun) {
    const auto steps = planExperiment(spec, opt);
    std::size_t done = 0;
    for (std::size_t i = 0; i < steps.size(); ++i) {
      const bool complete = stepComplete(steps[i], opt);
      done += complete;
      std::printf("[%zu/%zu] %-44s %s\n    projmark", i + 1, steps.size(), steps[i].id.c_str(),
                  complete ? "complete" : "to run");
      for (const auto& a : steps[i].args) std::printf(" %s", a.c_str());
      std::printf("\n");
    }
    std::printf("%zu steps, %zu complete, %zu to run\n", steps.size(), done, steps.size() - done);
    return kExitOk;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const auto steps = planExperiment(spec, opt);
  auto outcomes = runExperiment(
      spec, opt,
      [](std::size_t i, std::size_t n, const ExperimentStep& s, const std::string& state) {
        std::printf("[%zu/%zu] %s: %s\n", i + 1, n, s.id.c_str(), state.c_str());
        std::fflush(stdout);
      });
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string tables = writeExperimentReport(spec, opt, steps, outcomes, wall);
  std::size_t skipped = 0;
  for (const auto& o : outcomes) skipped += o.skipped;
  std::cout << "\n" << tables;
  std::printf("%zu steps (%zu skipped as complete) in %.1f s; report: %s\n", outcomes.size(),
              skipped, wall, (opt.outDir / "report.md").c_str());
  return kExitOk;
}

}  // namespace projmark
