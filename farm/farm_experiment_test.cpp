#include "farm/farm_experiment.h"

#include <deque>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"

namespace projmark {
namespace {

namespace fs = std::filesystem;

using Argv = std::vector<std::string>;

// Records every argv and answers from a queue of canned results.
class FakeRunner : public ProcessRunner {
 public:
  std::vector<Argv> calls;
  std::deque<ProcessResult> answers;
  ProcessResult run(const Argv& argv) override {
    calls.push_back(argv);
    if (answers.empty()) return {};
    ProcessResult r = answers.front();
    answers.pop_front();
    return r;
  }
  std::vector<Argv> callsOf(const std::string& program) const {
    std::vector<Argv> v;
    for (const Argv& c : calls)
      if (c[0] == program) v.push_back(c);
    return v;
  }
};

// The Slurm test's spec: generate_negatives, generate_train_square_full,
// train_square_full, generate_test_door_square, eval_square_full_on_door.
const fs::path kSpec = fs::path(PROJMARK_SOURCE_DIR) / "tests/slurm/experiment.json";

struct Fixture {
  ExperimentJobs jobs;
  std::vector<ExperimentStep> steps;
};

Fixture fixture(const std::string& name) {
  Fixture f;
  f.jobs.spec = kSpec;
  f.jobs.output = fs::path(PROJMARK_TEST_OUTPUT_DIR) / "farm_experiment" / name;
  fs::remove_all(f.jobs.output);
  f.jobs.projmark = "/opt/pm/projmark";
  f.jobs.seed = 7;
  f.jobs.partition = "cpu";
  f.jobs.time = "01:00:00";
  f.jobs.mem = "2G";
  f.jobs.cpus = 2;
  f.steps = planExperiment(loadExperimentSpec(kSpec), experimentJobRunOptions(f.jobs));
  return f;
}

// Makes `s` complete on disk: its spec file, stand-ins for missing inputs,
// and a DONE.json with its signature.
void markComplete(const ExperimentStep& s, const ExperimentRunOptions& opt) {
  if (s.specToWrite)
    writeFileAtomic(opt.outDir / "specs" / (s.id + ".json"), s.specToWrite->dump(2) + "\n");
  for (const fs::path& in : s.inputs)
    if (!fs::exists(in)) writeFileAtomic(in, "{}\n");
  writeFileAtomic(opt.outDir / s.stepDir() / "DONE.json",
                  nlohmann::json{{"signature", stepSignature(s, opt)}}.dump());
}

std::string dependencyOf(const Argv& sbatch) {
  for (const std::string& a : sbatch)
    if (a.rfind("--dependency=", 0) == 0) return a;
  return "";
}

TEST(ExperimentJobs, StepJobRunsTheLocalRunnerOnOneStep) {
  Fixture f = fixture("script");
  const BatchJob job = experimentStepJob(f.jobs, "train_square_full", {"11", "12"});
  const std::string dir = f.jobs.output.string();
  EXPECT_EQ(batchScript(job),
            "#!/bin/sh\n"
            "#SBATCH --job-name=projmark-train_square_full\n"
            "#SBATCH --partition=cpu\n"
            "#SBATCH --time=01:00:00\n"
            "#SBATCH --mem=2G\n"
            "#SBATCH --nodes=1\n#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=2\n"
            "#SBATCH --no-requeue\n"
            "#SBATCH --output=" +
                dir + "/slurm/logs/train_square_full-%j.out\n" +
                "#SBATCH --open-mode=append\n"
                "#SBATCH --chdir=" +
                dir +
                "\n"
                "set -eu\n"
                "/opt/pm/projmark experiment " +
                kSpec.string() + " -o " + dir + " --seed 7 --threads 2 --step train_square_full\n");
  EXPECT_EQ(SlurmClient::sbatchArgv(job, "/d/s.sbatch"),
            (Argv{"sbatch", "--parsable", "--dependency=afterok:11:12", "--kill-on-invalid-dep=yes",
                  "/d/s.sbatch"}));
  const BatchJob report = experimentReportJob(f.jobs, {"13"});
  EXPECT_EQ(report.cpus, 1);
  EXPECT_EQ(report.commands.back(), "/opt/pm/projmark experiment " + kSpec.string() + " -o " + dir +
                                        " --seed 7 --threads 2 --report");
}

TEST(ExperimentJobs, StepDependenciesFollowTheInputs) {
  Fixture f = fixture("deps");
  ASSERT_EQ(f.steps.size(), 5u);
  const fs::path& dir = f.jobs.output;
  EXPECT_TRUE(stepDependencies(f.steps, 0, dir).empty());  // generate_negatives
  EXPECT_TRUE(stepDependencies(f.steps, 1, dir).empty());  // generate_train_square_full
  EXPECT_EQ(stepDependencies(f.steps, 2, dir), (std::vector<std::size_t>{0, 1}));  // train
  EXPECT_TRUE(stepDependencies(f.steps, 3, dir).empty());  // generate_test_door_square
  EXPECT_EQ(stepDependencies(f.steps, 4, dir), (std::vector<std::size_t>{2, 3}));  // eval
}

TEST(ExperimentJobs, FirstSubmissionChainsEveryStepAndTheReport) {
  Fixture f = fixture("first");
  FakeRunner runner;
  for (int id = 101; id <= 106; ++id) runner.answers.push_back({0, std::to_string(id) + "\n", ""});
  SlurmClient slurm(runner);
  const auto result = submitExperiment(f.steps, f.jobs, slurm, false);
  // No earlier jobs: Slurm is not asked about any, only sbatch runs.
  ASSERT_EQ(runner.calls.size(), 6u);
  ASSERT_EQ(runner.callsOf("sbatch").size(), 6u);
  const auto& c = runner.calls;
  EXPECT_EQ(dependencyOf(c[0]), "");
  EXPECT_EQ(dependencyOf(c[1]), "");
  EXPECT_EQ(dependencyOf(c[2]), "--dependency=afterok:101:102");
  EXPECT_EQ(dependencyOf(c[3]), "");
  EXPECT_EQ(dependencyOf(c[4]), "--dependency=afterok:103:104");
  EXPECT_EQ(dependencyOf(c[5]), "--dependency=afterok:101:102:103:104:105");
  EXPECT_EQ(c[2].back(), (f.jobs.output / "slurm/train_square_full.sbatch").string());
  EXPECT_EQ(c[5].back(), (f.jobs.output / "slurm/report.sbatch").string());
  ASSERT_EQ(result.size(), 6u);
  for (const auto& r : result) EXPECT_EQ(r.action, SubmittedStep::Action::Submitted) << r.step;
  EXPECT_TRUE(fs::is_directory(f.jobs.output / "slurm/logs"));
  EXPECT_NE(readFile(f.jobs.output / "slurm/eval_square_full_on_door.sbatch")
                .find("--step eval_square_full_on_door\n"),
            std::string::npos);

  // The record on disk holds every job with what it waits for.
  const ExperimentJobs saved = loadExperimentJobs(experimentJobsPath(f.jobs.output));
  ASSERT_EQ(saved.jobs.size(), 6u);
  EXPECT_EQ(saved.jobs[4].step, "eval_square_full_on_door");
  EXPECT_EQ(saved.jobs[4].jobId, "105");
  EXPECT_EQ(saved.jobs[4].after, (std::vector<std::string>{"103", "104"}));
  EXPECT_EQ(saved.jobs[5].step, kReportJobStep);
  EXPECT_EQ(experimentJobsToJson(saved), experimentJobsToJson(f.jobs));
}

TEST(ExperimentJobs, ShardedGenerateStepsAreArraysWhoseStepJobMerges) {
  Fixture f = fixture("shards");
  f.jobs.shards = 4;
  FakeRunner runner;
  for (int id = 101; id <= 108; ++id) runner.answers.push_back({0, std::to_string(id) + "\n", ""});
  SlurmClient slurm(runner);
  const auto result = submitExperiment(f.steps, f.jobs, slurm, false);
  const auto& c = runner.calls;
  ASSERT_EQ(c.size(), 8u);
  const fs::path dir = f.jobs.output;
  // Shards = min(4, the items of the step's plan): the negatives and the
  // training set (3 items) get arrays, the test set (1 frame) does not.
  EXPECT_EQ(c[0].back(), (dir / "slurm/generate_negatives-shards.sbatch").string());
  EXPECT_EQ(dependencyOf(c[0]), "");
  EXPECT_EQ(dependencyOf(c[1]), "--dependency=afterok:101");
  EXPECT_EQ(c[1].back(), (dir / "slurm/generate_negatives.sbatch").string());
  EXPECT_EQ(dependencyOf(c[3]), "--dependency=afterok:103");
  EXPECT_EQ(dependencyOf(c[4]), "--dependency=afterok:102:104");  // train after both merges
  EXPECT_EQ(c[5].back(), (dir / "slurm/generate_test_door_square.sbatch").string());
  EXPECT_EQ(dependencyOf(c[5]), "");
  EXPECT_EQ(dependencyOf(c[6]), "--dependency=afterok:105:106");
  EXPECT_EQ(dependencyOf(c[7]), "--dependency=afterok:102:104:105:106:107");
  EXPECT_EQ(result[1].shardTasks, 3);
  EXPECT_EQ(result[1].shardsJobId, "103");
  EXPECT_EQ(result[3].shardTasks, 0);

  const std::string array = readFile(dir / "slurm/generate_train_square_full-shards.sbatch");
  EXPECT_NE(array.find("#SBATCH --array=0-2\n"), std::string::npos) << array;
  EXPECT_NE(array.find("/opt/pm/projmark generate " +
                       (dir / "specs/generate_train_square_full.json").string() + " -o " +
                       (dir / "steps/generate_train_square_full/out").string() +
                       " --shard \"${SLURM_ARRAY_TASK_ID}/3\" --threads 2 --no-merge --seed 7\n"),
            std::string::npos)
      << array;
  EXPECT_NE(array.find("--output=" + (dir / "slurm/logs").string() +
                       "/generate_train_square_full-shard-%A_%a.out"),
            std::string::npos);
  // The shards need their spec before any step job has written it.
  EXPECT_EQ(readFile(dir / "specs/generate_train_square_full.json"),
            f.steps[1].specToWrite->dump(2) + "\n");

  const ExperimentJobs saved = loadExperimentJobs(experimentJobsPath(dir));
  EXPECT_EQ(saved.shards, 4);
  ASSERT_EQ(saved.jobs.size(), 8u);
  EXPECT_EQ(saved.jobs[2].array, "0-2");
  EXPECT_EQ(saved.latest("generate_train_square_full")->jobId, "104");
  EXPECT_EQ(saved.latestShards("generate_train_square_full")->jobId, "103");

  // Status names the array a pending merge waits for.
  FakeRunner q;
  q.answers.push_back({1, "", ""});
  q.answers.push_back(
      {0, "101_0|COMPLETED\n101_1|RUNNING\n101_2|RUNNING\n101_3|PENDING\n102|PENDING\n", ""});
  SlurmClient slurm2(q);
  const auto st = experimentStatus(f.steps, saved, slurm2);
  EXPECT_EQ(st[0].shardsJobId, "101");
  EXPECT_EQ(st[0].shardsState, "1 COMPLETED, 2 RUNNING, 1 PENDING");
  std::ostringstream out;
  printExperimentStatus(out, st);
  EXPECT_NE(out.str().find("submitted (job 102, PENDING; shards job 101: 1 COMPLETED, 2 RUNNING, "
                           "1 PENDING)"),
            std::string::npos)
      << out.str();
}

TEST(ExperimentJobs, CompleteStepsAreNotSubmittedAndNothingLeftSubmitsNothing) {
  Fixture f = fixture("complete");
  const ExperimentRunOptions opt = experimentJobRunOptions(f.jobs);
  markComplete(f.steps[0], opt);
  markComplete(f.steps[1], opt);
  FakeRunner runner;
  for (int id = 201; id <= 204; ++id) runner.answers.push_back({0, std::to_string(id) + "\n", ""});
  SlurmClient slurm(runner);
  auto result = submitExperiment(f.steps, f.jobs, slurm, false);
  ASSERT_EQ(runner.calls.size(), 4u);
  EXPECT_EQ(result[0].action, SubmittedStep::Action::Complete);
  EXPECT_EQ(result[1].action, SubmittedStep::Action::Complete);
  EXPECT_EQ(dependencyOf(runner.calls[0]), "");  // train: its inputs are complete
  EXPECT_NE(runner.calls[0].back().find("train_square_full.sbatch"), std::string::npos);
  EXPECT_EQ(dependencyOf(runner.calls[2]), "--dependency=afterok:201:202");
  EXPECT_EQ(dependencyOf(runner.calls[3]), "--dependency=afterok:201:202:203");

  // Everything complete and no job alive: nothing is submitted, not even the report.
  for (const auto& s : f.steps) markComplete(s, opt);
  FakeRunner idle;
  idle.answers.push_back({1, "", "sacct: accounting disabled"});
  idle.answers.push_back({0, "201|COMPLETED\n202|COMPLETED\n203|COMPLETED\n204|COMPLETED\n", ""});
  SlurmClient slurm2(idle);
  result = submitExperiment(f.steps, f.jobs, slurm2, false);
  EXPECT_TRUE(idle.callsOf("sbatch").empty());
  ASSERT_EQ(result.size(), 5u);
  for (const auto& r : result) EXPECT_EQ(r.action, SubmittedStep::Action::Complete) << r.step;
}

TEST(ExperimentJobs, ResubmissionAfterAFailureSubmitsOnlyWhatIsNotFinished) {
  Fixture f = fixture("resubmit");
  FakeRunner first;
  for (int id = 101; id <= 106; ++id) first.answers.push_back({0, std::to_string(id) + "\n", ""});
  SlurmClient slurm1(first);
  submitExperiment(f.steps, f.jobs, slurm1, false);
  // The generate steps of the training data finished; the training failed;
  // the test set still renders; the eval and the report wait, doomed.
  const ExperimentRunOptions opt = experimentJobRunOptions(f.jobs);
  markComplete(f.steps[0], opt);
  markComplete(f.steps[1], opt);
  ExperimentJobs again = loadExperimentJobs(experimentJobsPath(f.jobs.output));
  FakeRunner runner;
  runner.answers.push_back({1, "", "sacct: error: accounting storage is disabled"});
  runner.answers.push_back(
      {0, "101|COMPLETED\n102|COMPLETED\n103|FAILED\n104|RUNNING\n105|PENDING\n106|PENDING\n", ""});
  runner.answers.push_back({0, "107\n", ""});  // sbatch train
  runner.answers.push_back({0, "", ""});       // scancel 105
  runner.answers.push_back({0, "108\n", ""});  // sbatch eval
  runner.answers.push_back({0, "", ""});       // scancel 106
  runner.answers.push_back({0, "109\n", ""});  // sbatch report
  SlurmClient slurm(runner);
  const auto result = submitExperiment(f.steps, again, slurm, false);
  ASSERT_EQ(runner.calls.size(), 7u);
  EXPECT_EQ(runner.calls[0], SlurmClient::sacctArgv({"101", "102", "103", "104", "105", "106"}));
  EXPECT_EQ(runner.calls[1], SlurmClient::squeueArgv({"101", "102", "103", "104", "105", "106"}));
  EXPECT_EQ(dependencyOf(runner.calls[2]), "");
  EXPECT_NE(runner.calls[2].back().find("slurm/train_square_full-2.sbatch"), std::string::npos);
  EXPECT_EQ(runner.calls[3], (Argv{"scancel", "105"}));
  EXPECT_EQ(dependencyOf(runner.calls[4]), "--dependency=afterok:107:104");
  EXPECT_EQ(runner.calls[5], (Argv{"scancel", "106"}));
  EXPECT_EQ(dependencyOf(runner.calls[6]), "--dependency=afterok:107:104:108");
  ASSERT_EQ(result.size(), 6u);
  EXPECT_EQ(result[0].action, SubmittedStep::Action::Complete);
  EXPECT_EQ(result[1].action, SubmittedStep::Action::Complete);
  EXPECT_EQ(result[2].action, SubmittedStep::Action::Submitted);
  EXPECT_EQ(result[3].action, SubmittedStep::Action::Live);
  EXPECT_EQ(result[3].jobId, "104");
  EXPECT_EQ(result[3].slurmState, "RUNNING");
  EXPECT_EQ(result[4].jobId, "108");
  EXPECT_EQ(result[5].jobId, "109");
  EXPECT_EQ(loadExperimentJobs(experimentJobsPath(f.jobs.output)).jobs.size(), 9u);
}

TEST(ExperimentJobs, DryRunSubmitsAndWritesNothing) {
  Fixture f = fixture("dry");
  FakeRunner runner;
  SlurmClient slurm(runner);
  const auto result = submitExperiment(f.steps, f.jobs, slurm, true);
  EXPECT_TRUE(runner.calls.empty());
  ASSERT_EQ(result.size(), 6u);
  EXPECT_EQ(result[4].after,
            (std::vector<std::string>{"DRY-train_square_full", "DRY-generate_test_door_square"}));
  EXPECT_FALSE(fs::exists(f.jobs.output));
  EXPECT_TRUE(f.jobs.jobs.empty());
}

TEST(ExperimentJobs, StatusCombinesTheDiskAndSlurm) {
  Fixture f = fixture("status");
  const ExperimentRunOptions opt = experimentJobRunOptions(f.jobs);
  f.jobs.jobs = {{"generate_negatives", "101", {}, "slurm/generate_negatives.sbatch"},
                 {"generate_train_square_full", "102", {}, "s"},
                 {"train_square_full", "103", {"101", "102"}, "s"},
                 {"generate_test_door_square", "104", {}, "s"},
                 {"report", "106", {"103", "104"}, "s"}};
  markComplete(f.steps[0], opt);
  FakeRunner runner;
  runner.answers.push_back({1, "", ""});  // no accounting
  // 102 is forgotten by Slurm (MinJobAge) without completing its step.
  runner.answers.push_back({0, "101|COMPLETED\n103|PENDING\n104|RUNNING\n106|PENDING\n", ""});
  SlurmClient slurm(runner);
  const auto st = experimentStatus(f.steps, f.jobs, slurm);
  ASSERT_EQ(st.size(), 6u);
  EXPECT_EQ(st[0].state, StepFarmState::Done);
  EXPECT_EQ(st[1].state, StepFarmState::Failed);
  EXPECT_EQ(st[1].slurmState, "not known to Slurm any more");
  EXPECT_EQ(st[2].state, StepFarmState::Submitted);
  EXPECT_EQ(st[2].slurmState, "PENDING");
  EXPECT_EQ(st[3].state, StepFarmState::Submitted);
  EXPECT_EQ(st[3].jobId, "104");
  EXPECT_EQ(st[4].state, StepFarmState::Pending);  // eval: never submitted
  EXPECT_TRUE(st[4].jobId.empty());
  EXPECT_EQ(st[5].step, kReportJobStep);
  EXPECT_EQ(st[5].state, StepFarmState::Submitted);
  std::ostringstream out;
  printExperimentStatus(out, st);
  const std::string text = out.str();
  EXPECT_NE(text.find("train_square_full"), std::string::npos);
  EXPECT_NE(text.find("submitted (job 104, RUNNING)"), std::string::npos) << text;
  EXPECT_NE(text.find("failed (job 102, not known to Slurm any more); log "
                      "slurm/logs/generate_train_square_full-102.out"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("5 steps and the report: 1 done, 3 submitted, 1 failed, 1 pending"),
            std::string::npos)
      << text;

  // A job that failed while its step is complete (a later run finished it) is done;
  // one that completed while the step is out of date is pending.
  markComplete(f.steps[1], opt);
  FakeRunner later;
  later.answers.push_back({1, "", ""});
  later.answers.push_back({0, "101|COMPLETED\n102|FAILED\n103|COMPLETED\n", ""});
  SlurmClient slurm2(later);
  const auto st2 = experimentStatus(f.steps, f.jobs, slurm2);
  EXPECT_EQ(st2[1].state, StepFarmState::Done);
  EXPECT_EQ(st2[2].state, StepFarmState::Pending);
  EXPECT_EQ(st2[2].slurmState, "COMPLETED");
}

TEST(ExperimentJobs, CancelCancelsOnlyTheJobsStillQueuedOrRunning) {
  Fixture f = fixture("cancel");
  ExperimentJob shards{"generate_negatives", "100", {}, "s"};
  shards.array = "0-3";
  f.jobs.jobs = {shards,
                 {"generate_negatives", "101", {"100"}, "s"},
                 {"generate_train_square_full", "102", {}, "s"},
                 {"train_square_full", "103", {"101", "102"}, "s"},
                 {"report", "106", {"103"}, "s"}};
  FakeRunner runner;
  runner.answers.push_back({1, "", ""});  // no accounting
  // One shard task still runs; 102 ended, 101's own row says PENDING.
  runner.answers.push_back({0,
                            "100_0|COMPLETED\n100_1|COMPLETED\n100_2|RUNNING\n100_3|COMPLETED\n"
                            "101|PENDING\n102|COMPLETED\n103|PENDING\n106|PENDING\n",
                            ""});
  runner.answers.push_back({0, "", ""});  // scancel
  SlurmClient slurm(runner);
  const auto live = cancelExperiment(f.jobs, slurm, false);
  ASSERT_EQ(live.size(), 4u);
  EXPECT_EQ(live[0].jobId, "100");
  EXPECT_EQ(live[0].array, "0-3");
  EXPECT_EQ(live[3].step, kReportJobStep);
  ASSERT_EQ(runner.calls.size(), 3u);
  EXPECT_EQ(runner.calls[2], (Argv{"scancel", "100", "101", "103", "106"}));

  // --dry-run lists the same jobs and cancels nothing; nothing live: no scancel.
  FakeRunner dry;
  dry.answers.push_back({1, "", ""});
  dry.answers.push_back({0, "100_2|RUNNING\n103|PENDING\n", ""});
  SlurmClient slurmDry(dry);
  EXPECT_EQ(cancelExperiment(f.jobs, slurmDry, true).size(), 2u);
  EXPECT_TRUE(dry.callsOf("scancel").empty());
  FakeRunner ended;
  ended.answers.push_back({1, "", ""});
  ended.answers.push_back({1, "", "slurm_load_jobs error: Invalid job id specified"});
  SlurmClient slurmEnded(ended);
  EXPECT_TRUE(cancelExperiment(f.jobs, slurmEnded, false).empty());
  EXPECT_TRUE(ended.callsOf("scancel").empty());
}

TEST(ExperimentJobs, RecordRoundTripsAndBadRecordsNameTheField) {
  Fixture f = fixture("record");
  f.jobs.jobs = {{"train_square_full", "103", {"101", "102"}, "slurm/train_square_full.sbatch"}};
  const ExperimentJobs back = parseExperimentJobs(experimentJobsToJson(f.jobs), "jobs.json");
  EXPECT_EQ(experimentJobsToJson(back), experimentJobsToJson(f.jobs));
  EXPECT_EQ(back.cpus, 2);
  EXPECT_EQ(back.latest("train_square_full")->after, (std::vector<std::string>{"101", "102"}));
  auto j = nlohmann::json::parse(experimentJobsToJson(f.jobs));
  j["format"] = "projmark-farm-jobs/1";
  try {
    parseExperimentJobs(j.dump(), "DIR/slurm/jobs.json");
    FAIL() << "accepted a foreign format";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("DIR/slurm/jobs.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("format"), std::string::npos) << e.what();
  }
  j = nlohmann::json::parse(experimentJobsToJson(f.jobs));
  j["jobs"][0]["job"] = "x";
  EXPECT_THROW(parseExperimentJobs(j.dump(), "jobs.json"), InputError);
  j = nlohmann::json::parse(experimentJobsToJson(f.jobs));
  j["cpus"] = 0;
  EXPECT_THROW(parseExperimentJobs(j.dump(), "jobs.json"), InputError);
}

}  // namespace
}  // namespace projmark
