#include "farm/farm_slurm.h"

#include <deque>

#include <gtest/gtest.h>

namespace projmark {
namespace {

// Records every argv and answers from a queue of canned results.
class FakeRunner : public ProcessRunner {
 public:
  std::vector<std::vector<std::string>> calls;
  std::deque<ProcessResult> answers;
  ProcessResult run(const std::vector<std::string>& argv) override {
    calls.push_back(argv);
    if (answers.empty()) return {};
    ProcessResult r = answers.front();
    answers.pop_front();
    return r;
  }
};

TEST(ShellQuote, LeavesPlainWordsAndQuotesTheRest) {
  EXPECT_EQ(shellQuote("/usr/bin/projmark"), "/usr/bin/projmark");
  EXPECT_EQ(shellQuote("a b"), "'a b'");
  EXPECT_EQ(shellQuote("it's"), "'it'\\''s'");
  EXPECT_EQ(shellQuote("$HOME"), "'$HOME'");
  EXPECT_EQ(shellQuote(""), "''");
}

TEST(BatchScript, RendersDirectivesAndCommands) {
  BatchJob job;
  job.name = "projmark-shard";
  job.array = "0-3";
  job.partition = "cpu";
  job.time = "01:00:00";
  job.mem = "4G";
  job.cpus = 2;
  job.requeue = true;
  job.output = "/data/ds/farm/logs/shard-%A_%a.out";
  job.workdir = "/data/ds";
  job.afterOk = {"99"};  // not a directive: passed to sbatch
  job.commands = {"echo one", "echo two"};
  std::string s = batchScript(job);
  EXPECT_EQ(s,
            "#!/bin/sh\n"
            "#SBATCH --job-name=projmark-shard\n"
            "#SBATCH --array=0-3\n"
            "#SBATCH --partition=cpu\n"
            "#SBATCH --time=01:00:00\n"
            "#SBATCH --mem=4G\n"
            "#SBATCH --nodes=1\n#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=2\n"
            "#SBATCH --requeue\n"
            "#SBATCH --output=/data/ds/farm/logs/shard-%A_%a.out\n"
            "#SBATCH --open-mode=append\n"
            "#SBATCH --chdir=/data/ds\n"
            "set -eu\necho one\necho two\n");
  job.requeue = false;
  job.partition.clear();
  std::string t = batchScript(job);
  EXPECT_NE(t.find("#SBATCH --no-requeue\n"), std::string::npos);
  EXPECT_EQ(t.find("--partition"), std::string::npos);
}

TEST(SlurmClient, SubmitBuildsSbatchWithDependenciesAndParsesTheId) {
  FakeRunner runner;
  runner.answers.push_back({0, "1234\n", ""});
  runner.answers.push_back({0, "sbatch: warning: something\n1235;cluster\n", ""});
  SlurmClient slurm(runner);
  BatchJob shards;
  EXPECT_EQ(slurm.submit(shards, "/d/farm/shard.sbatch"), "1234");
  BatchJob merge;
  merge.afterOk = {"1234", "1200_3"};
  EXPECT_EQ(slurm.submit(merge, "/d/farm/merge.sbatch"), "1235");
  ASSERT_EQ(runner.calls.size(), 2u);
  EXPECT_EQ(runner.calls[0],
            (std::vector<std::string>{"sbatch", "--parsable", "/d/farm/shard.sbatch"}));
  EXPECT_EQ(runner.calls[1],
            (std::vector<std::string>{"sbatch", "--parsable", "--dependency=afterok:1234:1200_3",
                                      "--kill-on-invalid-dep=yes", "/d/farm/merge.sbatch"}));
}

TEST(SlurmClient, SubmitFailureCarriesSbatchsMessage) {
  FakeRunner runner;
  runner.answers.push_back({1, "", "sbatch: error: invalid partition specified: gpu\n"});
  SlurmClient slurm(runner);
  try {
    slurm.submit(BatchJob{}, "/d/farm/shard.sbatch");
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("invalid partition specified: gpu"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("/d/farm/shard.sbatch"), std::string::npos);
  }
  runner.answers.push_back({0, "Submitted batch job 12\n", ""});  // not --parsable output
  EXPECT_THROW(slurm.submit(BatchJob{}, "/x"), std::runtime_error);
}

TEST(SlurmClient, QueueParsesArrayTasksAndStates) {
  FakeRunner runner;
  runner.answers.push_back({0,
                            "12_0|COMPLETED\n12_1|RUNNING\n12_2|CANCELLED\n12_3|PENDING\n"
                            "13|PENDING\n14_[5-7]|PENDING\n",
                            ""});
  SlurmClient slurm(runner);
  std::vector<JobStatus> rows = slurm.queue({"12", "13"});
  EXPECT_EQ(runner.calls.at(0),
            (std::vector<std::string>{"squeue", "--noheader", "--array", "--states=all",
                                      "--jobs=12,13", "--format=%i|%T"}));
  ASSERT_EQ(rows.size(), 6u);
  EXPECT_EQ(rows[0].jobId, "12");
  EXPECT_EQ(rows[0].arrayTask, 0);
  EXPECT_EQ(rows[0].state, JobState::Completed);
  EXPECT_EQ(rows[1].state, JobState::Running);
  EXPECT_EQ(rows[2].state, JobState::Cancelled);
  EXPECT_EQ(rows[3].state, JobState::Pending);
  EXPECT_EQ(rows[4].jobId, "13");
  EXPECT_FALSE(rows[4].arrayTask.has_value());
  EXPECT_EQ(rows[5].jobId, "14");
  EXPECT_FALSE(rows[5].arrayTask.has_value());  // an unexpanded range is not one task
}

TEST(SlurmClient, QueueOfForgottenJobsIsEmpty) {
  FakeRunner runner;
  runner.answers.push_back({1, "", "slurm_load_jobs error: Invalid job id specified\n"});
  SlurmClient slurm(runner);
  EXPECT_TRUE(slurm.queue({"12"}).empty());
  EXPECT_TRUE(slurm.queue({}).empty());
  EXPECT_EQ(runner.calls.size(), 1u);  // no call for no ids
}

TEST(SlurmClient, AccountingParsesSacctAndToleratesDisabledAccounting) {
  FakeRunner runner;
  runner.answers.push_back(
      {0, "12_0|COMPLETED|00:00:41\n12_1|CANCELLED by 0|00:00:07\n12_2|OUT_OF_MEMORY|00:01:00\n",
       ""});
  runner.answers.push_back({1, "", "sacct: error: Slurm accounting storage is disabled\n"});
  SlurmClient slurm(runner);
  std::vector<JobStatus> rows = slurm.accounting({"12"});
  EXPECT_EQ(runner.calls.at(0),
            (std::vector<std::string>{"sacct", "--noheader", "--parsable2", "--allocations",
                                      "--jobs=12", "--format=JobID,State,Elapsed"}));
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].elapsed, "00:00:41");
  EXPECT_EQ(rows[1].state, JobState::Cancelled);
  EXPECT_EQ(rows[2].state, JobState::Failed);
  EXPECT_TRUE(slurm.accounting({"12"}).empty());
}

TEST(SlurmClient, CancelNamesTasksAndReportsFailure) {
  FakeRunner runner;
  runner.answers.push_back({0, "", ""});
  runner.answers.push_back(
      {1, "", "scancel: error: Kill job error on job id 99: Invalid job id\n"});
  SlurmClient slurm(runner);
  slurm.cancel({"12_2", "13"});
  EXPECT_EQ(runner.calls.at(0), (std::vector<std::string>{"scancel", "12_2", "13"}));
  EXPECT_THROW(slurm.cancel({"99"}), std::runtime_error);
}

TEST(JobStates, MapSlurmWords) {
  EXPECT_EQ(parseJobState("REQUEUED"), JobState::Pending);
  EXPECT_EQ(parseJobState("COMPLETING"), JobState::Running);
  EXPECT_EQ(parseJobState("TIMEOUT"), JobState::Failed);
  EXPECT_EQ(parseJobState("NODE_FAIL"), JobState::Failed);
  EXPECT_EQ(parseJobState("PREEMPTED"), JobState::Failed);
  EXPECT_EQ(parseJobState("something new"), JobState::Unknown);
}

TEST(PosixProcessRunner, CapturesOutputErrorAndExitCode) {
  PosixProcessRunner runner;
  ProcessResult r = runner.run({"sh", "-c", "echo out; echo err >&2; exit 3"});
  EXPECT_EQ(r.exitCode, 3);
  EXPECT_EQ(r.out, "out\n");
  EXPECT_EQ(r.err, "err\n");
  // More than a pipe buffer on both streams must not deadlock.
  ProcessResult big =
      runner.run({"sh", "-c", "head -c 200000 /dev/zero; head -c 200000 /dev/zero >&2"});
  EXPECT_EQ(big.exitCode, 0);
  EXPECT_EQ(big.out.size(), 200000u);
  EXPECT_EQ(big.err.size(), 200000u);
  EXPECT_EQ(runner.run({"/nonexistent/program"}).exitCode, 127);
}

}  // namespace
}  // namespace projmark
