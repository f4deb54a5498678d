// End-to-end runs of `projmark generate` on scenes/datasets/tiny.json-like
// specs (small frames, few samples): bad spec -> exit 2 and nothing written;
// 1 vs 2 threads and 1 vs 3 shards give the same bytes; a run killed with
// SIGKILL part way and restarted gives the same bytes as an uninterrupted run.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "cli_support.h"

namespace fs = std::filesystem;

namespace {

struct CliRun {
  int exitCode = -1;
  std::string output;  // stdout then stderr
};

CliRun run(const std::string& args) {
  pmtest::CmdResult r =
      pmtest::runProjmark(args, fs::path(PROJMARK_TEST_OUTPUT_DIR) / "generate_e2e" / "cli");
  return {r.code, r.out + r.err};
}

fs::path outDir(const std::string& name) {
  return pmtest::freshDir(fs::path(PROJMARK_TEST_OUTPUT_DIR) / "generate_e2e" / name);
}

using pmtest::writeText;

// Every file below dir (relative path -> bytes), hidden temporaries left out.
std::map<std::string, std::string> tree(const fs::path& dir) {
  return pmtest::fileTree(dir, /*skipHidden=*/true);
}

void expectSameTree(const fs::path& a, const fs::path& b) {
  auto ta = tree(a), tb = tree(b);
  ASSERT_FALSE(ta.empty());
  EXPECT_EQ(ta.size(), tb.size());
  for (const auto& [rel, bytes] : ta) {
    auto it = tb.find(rel);
    ASSERT_NE(it, tb.end()) << "missing in " << b << ": " << rel;
    EXPECT_TRUE(it->second == bytes) << "differs: " << rel;
  }
}

// Small: 12 positives, 12 negatives + up to 2 crops per negative frame
// centred on its most marker-like spots + 2 whole negative frames (some with
// the projector's flat light), 2 test frames with rotated markers, at 4 spp.
constexpr const char* kSpec = R"({
  "name": "e2e",
  "marker": {"shape": "square", "size_px": 26},
  "effects": "full",
  "spp": 4,
  "positives": {"count": 12, "part": "plate", "markers_per_frame": 6, "resolution_scale": 0.3},
  "negatives": {"count": 12, "parts": ["door_inside", "door_outside"], "resolution_scale": 0.08,
                "full_frames": 2, "lit_fraction": 0.5, "centred_crops": 2, "centred_side_px": [4, 16]},
  "test": [{"part": "door_inside", "poses": 1, "exposure_ms": [100, 400], "resolution_scale": 0.12,
            "rotation_deg": [0, 45]}]
})";

TEST(GenerateCli, BadSpecsExitTwoAndWriteNothing) {
  fs::path d = outDir("bad");
  const std::pair<const char*, const char*> cases[] = {
      {R"({"marker": "hexagon", "positives": {"count": 3}})", "hexagon"},
      {R"({"marker": "square", "positives": {"count": -3}})", "/positives/count"},
      {R"({"marker": "square", "positives": {"count": 3, "tilt_deg": {"range": [20, 5]}}})",
       "/positives/tilt_deg/range: inverted range"},
      {R"({"marker": "square", "positives": {"count": 3, "colour": 1}})",
       "/positives/colour: unknown field"},
  };
  int i = 0;
  for (const auto& [spec, expected] : cases) {
    fs::path s = d / ("spec" + std::to_string(i) + ".json");
    writeText(s, spec);
    fs::path out = d / ("out" + std::to_string(i++));
    CliRun r = run("generate " + s.string() + " -o " + out.string());
    EXPECT_EQ(r.exitCode, 2) << r.output;
    EXPECT_NE(r.output.find(s.string()), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(expected), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out)) << "wrote " << out;
  }
  CliRun r =
      run("generate " + (d / "spec0.json").string() + " -o " + (d / "x").string() + " --shard 3/3");
  EXPECT_EQ(r.exitCode, 2) << r.output;
}

// The Slurm test's hook (PROJMARK_PAUSE_AFTER_ITEMS=N:SECONDS): a value
// that is not N:SECONDS is an input error that names the variable and what it
// expects, before anything is written.
TEST(GenerateCli, MalformedPauseHookIsAnInputError) {
  fs::path d = outDir("pause_hook");
  writeText(d / "spec.json", kSpec);
  for (const char* bad : {"8", "0:5", "1:", "1:x", "x:1", "1:-2", "1:5s"}) {
    ::setenv("PROJMARK_PAUSE_AFTER_ITEMS", bad, 1);
    fs::path out = d / "out";
    CliRun r = run("generate " + (d / "spec.json").string() + " -o " + out.string() + " -q");
    ::unsetenv("PROJMARK_PAUSE_AFTER_ITEMS");
    EXPECT_EQ(r.exitCode, 2) << bad << ": " << r.output;
    EXPECT_NE(r.output.find("PROJMARK_PAUSE_AFTER_ITEMS"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("N:SECONDS"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out)) << bad << " wrote " << out;
  }
}

TEST(GenerateCli, SameBytesOnOneAndTwoThreadsAndAcrossShards) {
  fs::path d = outDir("determinism");
  writeText(d / "spec.json", kSpec);
  const std::string spec = (d / "spec.json").string();
  CliRun a = run("generate -q " + spec + " -o " + (d / "t1").string() + " --seed 9 --threads 1");
  ASSERT_EQ(a.exitCode, 0) << a.output;
  ASSERT_TRUE(fs::exists(d / "t1/manifest.json"));
  ASSERT_TRUE(fs::exists(d / "t1/train/positives.vec"));
  ASSERT_TRUE(fs::exists(d / "t1/test/annotations.json"));
  // The whole negative frames follow the crops in bg.txt.
  const std::string bg = pmtest::slurp(d / "t1/train/bg.txt");
  EXPECT_NE(bg.find("neg/f000000.png\n"), std::string::npos) << bg;
  EXPECT_NE(bg.find("neg/f000001.png\n"), std::string::npos) << bg;
  EXPECT_GT(bg.find("neg/f000000.png"), bg.find("neg/n")) << bg;
  // The centred crops (generator/centred_crops.h) come between the tiles
  // and the whole frames, and are counted apart from negatives.count.
  const auto firstCentred = bg.find("neg/c000000_00.png\n");
  EXPECT_NE(firstCentred, std::string::npos) << bg;
  EXPECT_GT(firstCentred, bg.rfind("neg/n")) << bg;
  EXPECT_LT(bg.rfind("neg/c"), bg.find("neg/f000000.png")) << bg;
  EXPECT_NE(pmtest::slurp(d / "t1/manifest.json").find("\"centred_negatives\""), std::string::npos);
  EXPECT_EQ(cv::imread((d / "t1/train/neg/c000000_00.png").string(), cv::IMREAD_UNCHANGED).size(),
            cv::imread((d / "t1/train/neg/n000000_000.png").string(), cv::IMREAD_UNCHANGED).size());
  EXPECT_NE(pmtest::slurp(d / "t1/test/annotations.json").find("\"rotation_deg\""),
            std::string::npos);
  // Surplus (generator/work_plan.h): positive frames 0 and 1 hold the 12
  // crops asked for, so the one-item-at-a-time run skips spare frame 2. The
  // two-thread run has it in flight beside frame 1, and the shards cannot
  // see each other's records: both render it, and their merges rewrite it
  // to the same record, so the trees below are equal.
  EXPECT_NE(pmtest::slurp(d / "t1/items/positives/000002.json").find("\"surplus\": true"),
            std::string::npos);
  for (const auto& e : fs::directory_iterator(d / "t1/train/pos"))
    EXPECT_NE(e.path().filename().string().rfind("p000002_", 0), 0u) << e.path();
  CliRun b = run("generate -q " + spec + " -o " + (d / "t2").string() + " --seed 9 --threads 2");
  ASSERT_EQ(b.exitCode, 0) << b.output;
  expectSameTree(d / "t1", d / "t2");
  // Three shards, the last one merging.
  for (int i : {1, 0, 2}) {
    CliRun s = run("generate -q " + spec + " -o " + (d / "s3").string() +
                   " --seed 9 --threads 2 --shard " + std::to_string(i) + "/3");
    ASSERT_EQ(s.exitCode, 0) << s.output;
    EXPECT_EQ(fs::exists(d / "s3/manifest.json"), i == 2);
  }
  expectSameTree(d / "t1", d / "s3");
  // Another seed gives another dataset.
  CliRun c = run("generate -q " + spec + " -o " + (d / "t1").string() + " --seed 10");
  EXPECT_EQ(c.exitCode, 2) << c.output;
}

TEST(GenerateCli, KilledRunResumesToTheSameBytes) {
  fs::path d = outDir("kill");
  writeText(d / "spec.json", kSpec);
  const std::string spec = (d / "spec.json").string();
  CliRun ref = run("generate -q " + spec + " -o " + (d / "ref").string() + " --seed 4 --threads 2");
  ASSERT_EQ(ref.exitCode, 0) << ref.output;

  // Start a run, SIGKILL it once it has finished a few items. The run
  // pauses 30 s after its second item (the Slurm test's hook), so that a
  // loaded machine cannot let it finish between the poll and the kill.
  fs::path cut = d / "cut";
  pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::setenv("PROJMARK_PAUSE_AFTER_ITEMS", "2:30", 1);
    ::execl(PROJMARK_BINARY, PROJMARK_BINARY, "generate", "-q", spec.c_str(), "-o", cut.c_str(),
            "--seed", "4", "--threads", "2", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  auto records = [&] {
    int n = 0;
    std::error_code ec;
    if (fs::exists(cut / "items"))
      for (const auto& e : fs::recursive_directory_iterator(cut / "items", ec))
        n += e.is_regular_file() && e.path().extension() == ".json";
    return n;
  };
  auto start = std::chrono::steady_clock::now();
  while (records() < 2 && std::chrono::steady_clock::now() - start < std::chrono::seconds(300))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run finished before it could be killed";
  EXPECT_FALSE(fs::exists(cut / "manifest.json"));

  CliRun again = run("generate -q " + spec + " -o " + cut.string() + " --seed 4 --threads 2");
  ASSERT_EQ(again.exitCode, 0) << again.output;
  expectSameTree(d / "ref", cut);
}

}  // namespace
