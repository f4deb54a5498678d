#include "farm/farm_experiment.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <ostream>

#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/json_reader.h"
#include "farm/farm_jobs.h"
#include "farm/farm_plan.h"
#include "generator/dataset_spec.h"
#include "generator/work_plan.h"

namespace projmark {

namespace fs = std::filesystem;

namespace {

struct SlurmView {
  std::map<std::string, JobStatus> jobs;                   // step and report jobs
  std::map<std::string, std::map<int, JobStatus>> arrays;  // shard arrays, per task
};

// Accounting first (often disabled), then the controller's view, which is
// fresher for live jobs and overrides it.
SlurmView jobStates(SlurmClient& slurm, const std::vector<std::string>& ids) {
  SlurmView v;
  if (ids.empty()) return v;
  auto put = [&](const JobStatus& s) {
    if (s.arrayTask)
      v.arrays[s.jobId][*s.arrayTask] = s;
    else
      v.jobs[s.jobId] = s;
  };
  for (const JobStatus& s : slurm.accounting(ids)) put(s);
  for (const JobStatus& s : slurm.queue(ids)) put(s);
  return v;
}

// "2 RUNNING, 1 PENDING, 1 COMPLETED" for a shard array's tasks.
std::string arraySummary(const SlurmView& v, const std::string& id) {
  auto it = v.arrays.find(id);
  if (it == v.arrays.end()) return "not known to Slurm any more";
  std::map<std::string, int> count;
  std::vector<std::string> order;
  for (const auto& [task, st] : it->second)
    if (count[st.slurmState]++ == 0) order.push_back(st.slurmState);
  std::string s;
  for (const std::string& w : order)
    s += (s.empty() ? "" : ", ") + std::to_string(count[w]) + " " + w;
  return s;
}

JobStatus stateOf(const SlurmView& states, const std::string& id) {
  auto it = states.jobs.find(id);
  if (it != states.jobs.end()) return it->second;
  JobStatus unknown;
  unknown.jobId = id;
  unknown.slurmState = "not known to Slurm any more";
  return unknown;
}

bool active(JobState s) {
  return s == JobState::Pending || s == JobState::Running;
}

BatchJob baseJob(const ExperimentJobs& jobs, const std::string& name) {
  BatchJob job;
  job.name = "projmark-" + name;
  job.partition = jobs.partition;
  job.time = jobs.time;
  job.mem = jobs.mem;
  job.cpus = jobs.cpus;
  job.workdir = jobs.output;
  job.output = experimentSlurmDirectory(jobs.output) / "logs" / (name + "-%j.out");
  return job;
}

std::string experimentCommand(const ExperimentJobs& jobs) {
  return shellQuote(jobs.projmark.string()) + " experiment " + shellQuote(jobs.spec.string()) +
         " -o " + shellQuote(jobs.output.string()) + " --seed " + std::to_string(jobs.seed) +
         " --threads " + std::to_string(jobs.cpus);
}

// slurm/ID.sbatch, then slurm/ID-2.sbatch, ... for resubmissions.
std::string freshScript(const ExperimentJobs& jobs, const std::string& name) {
  for (int k = 1;; ++k) {
    std::string rel = "slurm/" + name + (k == 1 ? "" : "-" + std::to_string(k)) + ".sbatch";
    if (!fs::exists(jobs.output / rel)) return rel;
  }
}

}  // namespace

const ExperimentJob* ExperimentJobs::latest(const std::string& step) const {
  const ExperimentJob* last = nullptr;
  for (const ExperimentJob& j : jobs)
    if (j.step == step && j.array.empty()) last = &j;
  return last;
}

const ExperimentJob* ExperimentJobs::latestShards(const std::string& step) const {
  const ExperimentJob* last = nullptr;
  for (const ExperimentJob& j : jobs)
    if (j.step == step && !j.array.empty()) last = &j;
  return last;
}

std::vector<std::string> ExperimentJobs::jobIds() const {
  std::vector<std::string> ids;
  for (const ExperimentJob& j : jobs) ids.push_back(j.jobId);
  return ids;
}

fs::path experimentSlurmDirectory(const fs::path& dir) {
  return dir / "slurm";
}

fs::path experimentJobsPath(const fs::path& dir) {
  return experimentSlurmDirectory(dir) / "jobs.json";
}

std::string experimentJobsToJson(const ExperimentJobs& jobs) {
  nlohmann::ordered_json j;
  j["format"] = kExperimentJobsFormat;
  j["spec"] = jobs.spec.string();
  j["output"] = jobs.output.string();
  j["projmark"] = jobs.projmark.string();
  j["seed"] = jobs.seed;
  j["partition"] = jobs.partition;
  j["time"] = jobs.time;
  j["mem"] = jobs.mem;
  j["cpus"] = jobs.cpus;
  j["shards"] = jobs.shards;
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (const ExperimentJob& e : jobs.jobs)
    list.push_back({{"step", e.step},
                    {"job_id", e.jobId},
                    {"after", e.after},
                    {"script", e.script},
                    {"array", e.array}});
  j["jobs"] = list;
  return j.dump(2) + "\n";
}

ExperimentJobs parseExperimentJobs(std::string_view text, const std::string& name) {
  JsonDocument doc = JsonDocument::parse(text, name);
  JsonReader r = doc.root();
  if (!r.isObject()) r.fail("expected an object");
  if (r.string("format") != kExperimentJobsFormat)
    r.failAt("format", std::string("expected \"") + kExperimentJobsFormat + "\"");
  ExperimentJobs jobs;
  jobs.spec = r.string("spec");
  jobs.output = r.string("output");
  jobs.projmark = r.string("projmark");
  jobs.seed = static_cast<std::uint64_t>(r.integer("seed", {.min = 0, .max = std::nullopt}));
  jobs.partition = r.string("partition", "");
  jobs.time = r.string("time", "");
  jobs.mem = r.string("mem", "");
  jobs.cpus = static_cast<int>(r.integer("cpus", 1, {.min = 1, .max = 4096}));
  jobs.shards = static_cast<int>(r.integer("shards", 1, {.min = 1, .max = 100000}));
  if (auto list = r.optionalArray("jobs")) {
    for (std::size_t i = 0; i < list->size(); ++i) {
      JsonReader e = (*list)[i];
      if (!e.isObject()) e.fail("expected an object");
      ExperimentJob job;
      job.step = e.string("step");
      job.jobId = e.string("job_id");
      JsonReader after = e.array("after");
      for (std::size_t k = 0; k < after.size(); ++k) job.after.push_back(after[k].asString());
      job.script = e.string("script");
      job.array = e.string("array", "");
      e.finish();
      jobs.jobs.push_back(job);
    }
  }
  r.finish();
  return jobs;
}

ExperimentJobs loadExperimentJobs(const fs::path& file) {
  return parseExperimentJobs(readFile(file), file.string());
}

ExperimentRunOptions experimentJobRunOptions(const ExperimentJobs& jobs) {
  ExperimentRunOptions opt;
  opt.outDir = jobs.output;
  opt.seed = jobs.seed;
  opt.threads = jobs.cpus;
  return opt;
}

BatchJob experimentStepJob(const ExperimentJobs& jobs, const std::string& stepId,
                           const std::vector<std::string>& after) {
  BatchJob job = baseJob(jobs, stepId);
  job.afterOk = after;
  job.commands = {experimentCommand(jobs) + " --step " + shellQuote(stepId)};
  return job;
}

BatchJob experimentReportJob(const ExperimentJobs& jobs, const std::vector<std::string>& after) {
  BatchJob job = baseJob(jobs, kReportJobStep);
  job.cpus = 1;  // reads metrics, draws a few plots
  job.afterOk = after;
  job.commands = {experimentCommand(jobs) + " --report"};
  return job;
}

BatchJob experimentShardJob(const ExperimentJobs& jobs, const ExperimentStep& step, int tasks) {
  FarmJobs farm;
  farm.spec = stepSpecFile(jobs.output, step.id);
  farm.output = stepOutDir(jobs.output, step.id);
  farm.projmark = jobs.projmark;
  farm.shards = tasks;
  farm.seed = jobs.seed;
  farm.partition = jobs.partition;
  farm.time = jobs.time;
  farm.mem = jobs.mem;
  farm.cpus = jobs.cpus;
  std::vector<int> all(tasks);
  for (int t = 0; t < tasks; ++t) all[t] = t;
  BatchJob job = shardArrayJob(farm, all);
  job.name = "projmark-" + step.id + "-shard";
  job.output = experimentSlurmDirectory(jobs.output) / "logs" / (step.id + "-shard-%A_%a.out");
  job.workdir = jobs.output;  // the step's folder may not exist before the first task
  return job;
}

namespace {

// Shard tasks for a generate step: the items of its plan, at most jobs.shards.
int shardTasks(const ExperimentJobs& jobs, const ExperimentStep& step) {
  if (jobs.shards <= 1 || step.kind != StepKind::Generate || !step.specToWrite) return 1;
  const fs::path specFile = stepSpecFile(jobs.output, step.id);
  const JsonDocument doc = JsonDocument::parse(step.specToWrite->dump(2), specFile.string());
  const std::size_t items = buildPlan(parseDatasetSpec(doc.root())).size();
  return static_cast<int>(std::min<std::size_t>(jobs.shards, std::max<std::size_t>(items, 1)));
}

// What runExperimentStep does before it runs the tool, done before the shard
// tasks write into the step's folder: the spec file, and a fresh folder if the
// step's signature changed (the step job would otherwise wipe their work).
void prepareShardedStep(const ExperimentStep& step, const ExperimentRunOptions& opt) {
  writeStepSpec(step, opt.outDir);
  clearStaleStepFolder(step, opt);
}

}  // namespace

std::vector<SubmittedStep> submitExperiment(const std::vector<ExperimentStep>& steps,
                                            ExperimentJobs& jobs, SlurmClient& slurm, bool dryRun) {
  const ExperimentRunOptions opt = experimentJobRunOptions(jobs);
  const auto states = jobStates(slurm, jobs.jobIds());
  const fs::path jobsFile = experimentJobsPath(jobs.output);
  // Writes DIR/slurm/STEM.sbatch, submits it and records the job for `step`.
  auto submit = [&](const std::string& step, const std::string& stem, const BatchJob& job) {
    if (dryRun) return "DRY-" + stem;
    fs::create_directories(experimentSlurmDirectory(jobs.output) / "logs");  // Slurm won't
    const std::string script = freshScript(jobs, stem);
    writeFileAtomic(jobs.output / script, batchScript(job));
    const std::string id = slurm.submit(job, jobs.output / script);
    jobs.jobs.push_back({step, id, job.afterOk, script, job.array});
    writeFileAtomic(jobsFile, experimentJobsToJson(jobs));
    return id;
  };

  std::vector<SubmittedStep> result;
  std::vector<std::string> waitOn(steps.size());  // the job each step's dependents wait for
  std::vector<bool> fresh(steps.size(), false);   // submitted by this call
  for (std::size_t i = 0; i < steps.size(); ++i) {
    SubmittedStep r;
    r.step = steps[i].id;
    bool depFresh = false;
    for (std::size_t j : stepDependencies(steps, i, opt.outDir)) {
      if (!waitOn[j].empty()) r.after.push_back(waitOn[j]);
      depFresh = depFresh || fresh[j];
    }
    const ExperimentJob* last = jobs.latest(r.step);
    const JobStatus st = last ? stateOf(states, last->jobId) : JobStatus{};
    if (last && active(st.state) && !depFresh) {
      // Still queued or running, after jobs that are themselves still live.
      r.action = SubmittedStep::Action::Live;
      r.jobId = last->jobId;
      r.slurmState = st.slurmState;
      r.after.clear();
      waitOn[i] = r.jobId;
    } else if (r.after.empty() && stepComplete(steps[i], opt)) {
      r.action = SubmittedStep::Action::Complete;
      r.after.clear();
    } else {
      // A live job waiting for a dependency that is being resubmitted would
      // wait for the wrong (failed) run: replace it.
      if (last && active(st.state) && !dryRun) slurm.cancel({last->jobId});
      r.action = SubmittedStep::Action::Submitted;
      // Sharded: the array renders the items, the step job after it merges.
      const int tasks = stepComplete(steps[i], opt) ? 1 : shardTasks(jobs, steps[i]);
      if (tasks > 1) {
        if (!dryRun) prepareShardedStep(steps[i], opt);
        r.shardTasks = tasks;
        r.shardsJobId =
            submit(r.step, r.step + "-shards", experimentShardJob(jobs, steps[i], tasks));
        r.after.push_back(r.shardsJobId);
      }
      r.jobId = submit(r.step, r.step, experimentStepJob(jobs, r.step, r.after));
      waitOn[i] = r.jobId;
      fresh[i] = true;
    }
    result.push_back(r);
  }

  SubmittedStep report;
  report.step = kReportJobStep;
  bool anyFresh = false;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    if (!waitOn[i].empty()) report.after.push_back(waitOn[i]);
    anyFresh = anyFresh || fresh[i];
  }
  const ExperimentJob* lastReport = jobs.latest(kReportJobStep);
  const JobStatus rst = lastReport ? stateOf(states, lastReport->jobId) : JobStatus{};
  const bool reportLive = lastReport && active(rst.state);
  if (reportLive && !anyFresh) {
    report.action = SubmittedStep::Action::Live;
    report.jobId = lastReport->jobId;
    report.slurmState = rst.slurmState;
    report.after.clear();
    result.push_back(report);
  } else if (!report.after.empty()) {
    if (reportLive && !dryRun) slurm.cancel({lastReport->jobId});
    report.action = SubmittedStep::Action::Submitted;
    report.jobId = submit(kReportJobStep, kReportJobStep, experimentReportJob(jobs, report.after));
    result.push_back(report);
  }
  return result;
}

std::vector<ExperimentJob> cancelExperiment(const ExperimentJobs& jobs, SlurmClient& slurm,
                                            bool dryRun) {
  const SlurmView states = jobStates(slurm, jobs.jobIds());
  std::vector<ExperimentJob> live;
  for (const ExperimentJob& j : jobs.jobs) {
    bool isLive = active(stateOf(states, j.jobId).state);
    if (auto it = states.arrays.find(j.jobId); it != states.arrays.end())
      for (const auto& [task, st] : it->second) isLive = isLive || active(st.state);
    if (isLive) live.push_back(j);
  }
  if (!live.empty() && !dryRun) {
    std::vector<std::string> ids;
    for (const ExperimentJob& j : live) ids.push_back(j.jobId);
    slurm.cancel(ids);
  }
  return live;
}

const char* stepFarmStateName(StepFarmState s) {
  switch (s) {
    case StepFarmState::Done:
      return "done";
    case StepFarmState::Submitted:
      return "submitted";
    case StepFarmState::Pending:
      return "pending";
    case StepFarmState::Failed:
      return "failed";
  }
  return "?";
}

std::vector<StepStatus> experimentStatus(const std::vector<ExperimentStep>& steps,
                                         const ExperimentJobs& jobs, SlurmClient& slurm) {
  const ExperimentRunOptions opt = experimentJobRunOptions(jobs);
  const auto states = jobStates(slurm, jobs.jobIds());
  auto fromJob = [&](StepStatus& s, bool complete) {
    const ExperimentJob* last = jobs.latest(s.step);
    if (last) {
      const JobStatus st = stateOf(states, last->jobId);
      s.jobId = last->jobId;
      s.slurmState = st.slurmState;
      if (active(st.state)) {
        s.state = StepFarmState::Submitted;
        return;
      }
      if (!complete && st.state != JobState::Completed) {
        s.state = StepFarmState::Failed;
        return;
      }
    }
    s.state = complete ? StepFarmState::Done : StepFarmState::Pending;
  };
  std::vector<StepStatus> out;
  bool allDone = true;
  for (const ExperimentStep& step : steps) {
    StepStatus s;
    s.step = step.id;
    fromJob(s, stepComplete(step, opt));
    // The shard array the step job (its merge) waits for.
    const ExperimentJob* last = jobs.latest(step.id);
    const ExperimentJob* shards = jobs.latestShards(step.id);
    if (last && shards &&
        std::find(last->after.begin(), last->after.end(), shards->jobId) != last->after.end()) {
      s.shardsJobId = shards->jobId;
      s.shardsState = arraySummary(states, shards->jobId);
    }
    allDone = allDone && s.state == StepFarmState::Done;
    out.push_back(s);
  }
  StepStatus report;
  report.step = kReportJobStep;
  fromJob(report, allDone && fs::exists(jobs.output / "report.md"));
  out.push_back(report);
  return out;
}

void printExperimentStatus(std::ostream& out, const std::vector<StepStatus>& status) {
  std::map<StepFarmState, std::size_t> count;
  for (std::size_t i = 0; i < status.size(); ++i) {
    const StepStatus& s = status[i];
    ++count[s.state];
    char head[96];
    std::snprintf(head, sizeof head, "[%zu/%zu] %-44s ", i + 1, status.size(), s.step.c_str());
    out << head << stepFarmStateName(s.state);
    if (!s.jobId.empty()) {
      out << " (job " << s.jobId << ", " << s.slurmState;
      if (!s.shardsJobId.empty()) out << "; shards job " << s.shardsJobId << ": " << s.shardsState;
      out << ")";
    }
    if (s.state == StepFarmState::Failed)
      out << "; log slurm/logs/" << s.step << "-" << s.jobId << ".out";
    out << "\n";
  }
  out << status.size() - 1 << " steps and the report: " << count[StepFarmState::Done] << " done, "
      << count[StepFarmState::Submitted] << " submitted, " << count[StepFarmState::Failed]
      << " failed, " << count[StepFarmState::Pending] << " pending\n";
}

}  // namespace projmark
