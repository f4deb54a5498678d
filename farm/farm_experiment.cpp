#include "farm/farm_experiment.h"

#include <cstdio>
#include <map>
#include <ostream>

#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/json_reader.h"

namespace projmark {

namespace fs = std::filesystem;

namespace {

// Accounting first (often disabled), then the controller's view, which is
// fresher for live jobs and overrides it. Step jobs are not arrays.
std::map<std::string, JobStatus> jobStates(SlurmClient& slurm,
                                           const std::vector<std::string>& ids) {
  std::map<std::string, JobStatus> states;
  if (ids.empty()) return states;
  for (const JobStatus& s : slurm.accounting(ids))
    if (!s.arrayTask) states[s.jobId] = s;
  for (const JobStatus& s : slurm.queue(ids))
    if (!s.arrayTask) states[s.jobId] = s;
  return states;
}

JobStatus stateOf(const std::map<std::string, JobStatus>& states, const std::string& id) {
  auto it = states.find(id);
  if (it != states.end()) return it->second;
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
    if (j.step == step) last = &j;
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
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (const ExperimentJob& e : jobs.jobs)
    list.push_back(
        {{"step", e.step}, {"job_id", e.jobId}, {"after", e.after}, {"script", e.script}});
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

std::vector<SubmittedStep> submitExperiment(const std::vector<ExperimentStep>& steps,
                                            ExperimentJobs& jobs, SlurmClient& slurm, bool dryRun) {
  const ExperimentRunOptions opt = experimentJobRunOptions(jobs);
  const auto states = jobStates(slurm, jobs.jobIds());
  const fs::path jobsFile = experimentJobsPath(jobs.output);
  auto submit = [&](const std::string& step, const BatchJob& job) {
    if (dryRun) return "DRY-" + step;
    fs::create_directories(experimentSlurmDirectory(jobs.output) / "logs");  // Slurm won't
    const std::string script = freshScript(jobs, step);
    writeFileAtomic(jobs.output / script, batchScript(job));
    const std::string id = slurm.submit(job, jobs.output / script);
    jobs.jobs.push_back({step, id, job.afterOk, script});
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
      r.jobId = submit(r.step, experimentStepJob(jobs, r.step, r.after));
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
    report.jobId = submit(kReportJobStep, experimentReportJob(jobs, report.after));
    result.push_back(report);
  }
  return result;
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
    if (!s.jobId.empty()) out << " (job " << s.jobId << ", " << s.slurmState << ")";
    if (s.state == StepFarmState::Failed)
      out << "; log slurm/logs/" << s.step << "-" << s.jobId << ".out";
    out << "\n";
  }
  out << status.size() - 1 << " steps and the report: " << count[StepFarmState::Done] << " done, "
      << count[StepFarmState::Submitted] << " submitted, " << count[StepFarmState::Failed]
      << " failed, " << count[StepFarmState::Pending] << " pending\n";
}

}  // namespace projmark
