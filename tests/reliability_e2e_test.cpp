// End-to-end reliability checks on the real `projmark` program:
// - absurd requests are refused with exit code 2 and the exact limit message
//   (core/limits.h) before anything is allocated or written;
// - a disk that fills up partway through `projmark generate` (injected with
//   PROJMARK_FAIL_WRITES_AFTER_BYTES, core/atomic_file.h) ends the run with a
//   clear error and a non-zero exit, leaves no temporary files, every file it
//   did finish is byte-identical to an uninterrupted run's, and a rerun
//   completes the dataset byte-identical to the uninterrupted run;
// - the same with a real full disk: a tmpfs a third of the dataset's size
//   (~90 KB) mounted for the test (skipped, with the reason, where mount(2)
//   is not permitted), then remounted larger for the rerun.
#include <sys/mount.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <set>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.h"

namespace fs = std::filesystem;

namespace {

struct CommandResult {
  int exitCode = -1;
  std::string output;  // stdout + stderr
};

// Sets one environment variable for the life of the object (the child
// process of runProjmark inherits it); the tests of this binary run one at a
// time, so the process environment is theirs.
class ScopedEnv {
 public:
  explicit ScopedEnv(const std::string& assignment) {
    const auto eq = assignment.find('=');
    if (eq == std::string::npos) return;
    name_ = assignment.substr(0, eq);
    if (const char* old = std::getenv(name_.c_str())) old_ = old;
    ::setenv(name_.c_str(), assignment.substr(eq + 1).c_str(), 1);
  }
  ~ScopedEnv() {
    if (name_.empty()) return;
    if (old_)
      ::setenv(name_.c_str(), old_->c_str(), 1);
    else
      ::unsetenv(name_.c_str());
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  std::string name_;
  std::optional<std::string> old_;
};

// Runs `projmark ARGS` with the optional environment assignment NAME=VALUE;
// the captured streams go to the test output folder's reliability/logs/.
CommandResult run(const std::string& args, const std::string& env = "") {
  ScopedEnv e(env);
  const auto* info = testing::UnitTest::GetInstance()->current_test_info();
  static int counter = 0;
  const auto r = pmtest::runProjmark(
      args, fs::path(PROJMARK_TEST_OUTPUT_DIR) / "reliability" / "logs",
      std::string(info ? info->name() : "run") + "." + std::to_string(counter++));
  return {r.code, r.out + r.err};
}

fs::path outDir(const std::string& name) {
  return pmtest::freshDir(fs::path(PROJMARK_TEST_OUTPUT_DIR) / "reliability" / name);
}

using pmtest::writeText;

// Every regular file below `dir`, by path relative to it (temporaries included).
std::map<std::string, std::string> tree(const fs::path& dir) {
  return pmtest::fileTree(dir);
}

bool isTemporary(const std::string& rel) {
  return fs::path(rel).filename().string().find(".tmp.") != std::string::npos;
}

TEST(ReliabilityLimits, RenderRefusesAHugeImageBeforeAllocating) {
  fs::path d = outDir("huge_image");
  writeText(d / "scene.json", R"({"camera": {"resolution": [60000, 60000]}, "parts": []})");
  CommandResult r =
      run("render " + (d / "scene.json").string() + " -o " + (d / "out.exr").string());
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_NE(r.output.find("error: " + (d / "scene.json").string() +
                          ": /camera/resolution: 3600000000 px exceeds the image_pixels limit of "
                          "100000000 px (camera width x height); raise it with the environment "
                          "variable PROJMARK_MAX_IMAGE_PIXELS=N"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(d / "out.exr"));
}

TEST(ReliabilityLimits, RenderRefusesAbsurdSamplesPerPixel) {
  fs::path d = outDir("huge_spp");
  writeText(d / "scene.json", R"({"camera": {"resolution": [8, 8]}, "parts": []})");
  CommandResult r = run("render " + (d / "scene.json").string() + " -o " +
                        (d / "out.exr").string() + " --spp 1000000");
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_NE(r.output.find("error: --spp: 1000000 samples exceeds the samples_per_pixel limit of "
                          "65536 samples (samples per pixel of one render); raise it with the "
                          "environment variable PROJMARK_MAX_SAMPLES_PER_PIXEL=N"),
            std::string::npos)
      << r.output;
}

TEST(ReliabilityLimits, TheEnvironmentVariableRaisesALimit) {
  fs::path d = outDir("raised_spp");
  writeText(d / "scene.json", R"({"camera": {"resolution": [4, 4]}, "parts": []})");
  CommandResult r = run("render -q " + (d / "scene.json").string() + " -o " +
                            (d / "out.exr").string() + " --spp 70000",
                        "PROJMARK_MAX_SAMPLES_PER_PIXEL=100000");
  EXPECT_EQ(r.output.find("samples_per_pixel limit"), std::string::npos) << r.output;
}

TEST(ReliabilityLimits, GenerateRefusesAnAbsurdCount) {
  fs::path d = outDir("huge_count");
  writeText(d / "spec.json",
            R"({"marker": "square", "positives": {"count": 1000000000, "part": "plate"}})");
  CommandResult r = run("generate " + (d / "spec.json").string() + " -o " + (d / "out").string());
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_NE(r.output.find("error: " + (d / "spec.json").string() +
                          ": /positives/count: 1000000000 items exceeds the dataset_items limit "
                          "of 10000000 items (items one dataset spec asks for); raise it with the "
                          "environment variable PROJMARK_MAX_DATASET_ITEMS=N"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(d / "out" / "manifest.json"));
}

TEST(ReliabilityLimits, TrainRefusesAHugeWindow) {
  fs::path d = outDir("huge_window");
  CommandResult r =
      run("train -data " + (d / "cascade").string() + " -vec x.vec -bg bg.txt -w 200 -h 200");
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_NE(r.output.find("error: -w: 200 px exceeds the window_side limit of 64 px (detection "
                          "window width); raise it with the environment variable "
                          "PROJMARK_MAX_WINDOW_SIDE=N"),
            std::string::npos)
      << r.output;
}

TEST(ReliabilityLimits, AVecHeaderClaimingBillionsOfSamplesIsRefused) {
  fs::path d = outDir("huge_vec");
  std::string header(12, '\0');
  const std::uint32_t count = 2000000000u, size = 576;
  for (int i = 0; i < 4; ++i) header[i] = static_cast<char>((count >> (8 * i)) & 0xFF);
  for (int i = 0; i < 4; ++i) header[4 + i] = static_cast<char>((size >> (8 * i)) & 0xFF);
  writeText(d / "x.vec", header);
  writeText(d / "bg.txt", "none.png\n");
  CommandResult r = run("train -data " + (d / "cascade").string() + " -vec " +
                        (d / "x.vec").string() + " -bg " + (d / "bg.txt").string());
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_NE(r.output.find("error: " + (d / "x.vec").string() +
                          ": header: 2000000000 samples exceeds the vec_samples limit of 10000000 "
                          "samples (samples the .vec header claims); raise it with the "
                          "environment variable PROJMARK_MAX_VEC_SAMPLES=N"),
            std::string::npos)
      << r.output;
}

// Images take the same write path as every other output (renderer/
// image_output.cpp encodes in memory, then core/atomic_file.h): a disk that
// is full when the EXR is written ends `projmark render` with the file's name
// and the reason, and leaves neither the EXR nor a temporary file; with room,
// the EXR and PNG are complete files of their formats.
TEST(ReliabilityDiskFull, RenderImagesGoThroughTheAtomicWritePath) {
  fs::path d = outDir("render_write");
  writeText(d / "scene.json",
            R"({"camera": {"resolution": [16, 12]}, "dome": {"radiance": 1}, "parts": []})");
  const std::string args =
      "render -q " + (d / "scene.json").string() + " -o " + (d / "out.exr").string() + " --spp 1";
  CommandResult full = run(args, "PROJMARK_FAIL_WRITES_AFTER_BYTES=0");
  EXPECT_EQ(full.exitCode, 1) << full.output;
  EXPECT_EQ(full.output,
            "error: cannot write " + (d / "out.exr").string() + ": No space left on device\n");
  const auto cutFiles = tree(d);
  EXPECT_FALSE(cutFiles.count("out.exr"));
  for (const auto& [rel, bytes] : cutFiles) EXPECT_FALSE(isTemporary(rel)) << rel;

  CommandResult ok = run(args);
  ASSERT_EQ(ok.exitCode, 0) << ok.output;
  const std::string exr = pmtest::slurp(d / "out.exr"), png = pmtest::slurp(d / "out.png");
  EXPECT_EQ(exr.substr(0, 4), std::string("\x76\x2f\x31\x01", 4)) << "not an OpenEXR file";
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << "not a PNG file";
  // The PNG ends with its IEND chunk: the encoder's whole output was written.
  EXPECT_EQ(png.substr(png.size() - 8, 4), "IEND");
  for (const auto& [rel, bytes] : tree(d)) EXPECT_FALSE(isTemporary(rel)) << rel;
}

// A small spec: 6 positive crops and 6 negative crops, a few seconds to render.
constexpr const char* kSmallSpec = R"({
  "name": "reliability",
  "marker": {"shape": "square", "size_px": 26},
  "effects": "full",
  "spp": 2,
  "positives": {"count": 6, "part": "plate", "markers_per_frame": 6},
  "negatives": {"count": 6, "parts": ["door_inside"], "resolution_scale": 0.1}
})";

// Files of an interrupted run that the finished dataset replaces by design:
// a surplus item (generator/work_plan.h) that ran, here the spare positive
// frame in flight beside the first, keeps its full record and its crops
// until the merge removes the crops and writes its short record. Those are
// complete files too, just not the final ones: the paths in `cut` of every
// item whose record in `ref` is a surplus record.
std::set<std::string> surplusItemFiles(const std::map<std::string, std::string>& ref,
                                       const std::map<std::string, std::string>& cut) {
  std::set<std::string> out;
  for (const auto& [rel, bytes] : ref) {
    if (rel.rfind("items/", 0) != 0) continue;
    if (!nlohmann::json::parse(bytes).value("surplus", false)) continue;
    auto it = cut.find(rel);
    if (it == cut.end()) continue;
    out.insert(rel);
    const nlohmann::json record = nlohmann::json::parse(it->second);
    for (auto f = record.at("files").begin(); f != record.at("files").end(); ++f)
      out.insert(f.key());
  }
  return out;
}

TEST(ReliabilityDiskFull, InterruptedRunLosesNothingAndRerunCompletesIdentically) {
  fs::path d = outDir("disk_full");
  writeText(d / "spec.json", kSmallSpec);
  const std::string spec = (d / "spec.json").string();

  // The reference: one uninterrupted run.
  CommandResult ref =
      run("generate -q " + spec + " -o " + (d / "ref").string() + " --seed 3 --threads 2");
  ASSERT_EQ(ref.exitCode, 0) << ref.output;
  const auto refFiles = tree(d / "ref");
  ASSERT_TRUE(refFiles.count("manifest.json")) << "no manifest in the reference run";
  std::size_t total = 0;
  for (const auto& [rel, bytes] : refFiles) total += bytes.size();

  // The disk fills up after a third of the bytes the whole run writes.
  const long long budget = static_cast<long long>(total / 3);
  CommandResult cut =
      run("generate -q " + spec + " -o " + (d / "cut").string() + " --seed 3 --threads 2",
          "PROJMARK_FAIL_WRITES_AFTER_BYTES=" + std::to_string(budget));
  EXPECT_NE(cut.exitCode, 0) << cut.output;
  EXPECT_NE(cut.output.find("error: "), std::string::npos) << cut.output;
  EXPECT_NE(cut.output.find("No space left on device"), std::string::npos) << cut.output;

  const auto cutFiles = tree(d / "cut");
  EXPECT_LT(cutFiles.size(), refFiles.size()) << "the injected failure did not cut the run short";
  EXPECT_FALSE(cutFiles.count("manifest.json")) << "a manifest for an incomplete dataset";
  const std::set<std::string> replaced = surplusItemFiles(refFiles, cutFiles);
  for (const auto& [rel, bytes] : cutFiles) {
    EXPECT_FALSE(isTemporary(rel)) << "temporary file left behind: " << rel;
    if (rel == "plan.json" || isTemporary(rel) || replaced.count(rel)) continue;
    auto it = refFiles.find(rel);
    ASSERT_NE(it, refFiles.end()) << "file the uninterrupted run does not write: " << rel;
    EXPECT_TRUE(it->second == bytes) << "finished file differs from the uninterrupted run: " << rel;
  }

  // The rerun (same command, disk space back) completes the same dataset.
  CommandResult again =
      run("generate -q " + spec + " -o " + (d / "cut").string() + " --seed 3 --threads 2");
  ASSERT_EQ(again.exitCode, 0) << again.output;
  const auto doneFiles = tree(d / "cut");
  for (const auto& [rel, bytes] : refFiles) {
    auto it = doneFiles.find(rel);
    ASSERT_NE(it, doneFiles.end()) << "missing after the rerun: " << rel;
    EXPECT_TRUE(it->second == bytes) << "differs from the uninterrupted run: " << rel;
  }
  for (const auto& [rel, bytes] : doneFiles)
    EXPECT_TRUE(refFiles.count(rel)) << "extra file after the rerun: " << rel;
}

// A tmpfs mounted for one test and unmounted (lazily, so an open file cannot
// keep it) when the test ends, pass or fail.
class ScopedTmpfs {
 public:
  // Returns the strerror of a failed mount(2) in `error` (EPERM where the
  // test does not run as root or the container forbids mounts).
  bool mount(const fs::path& dir, std::size_t bytes, std::string* error) {
    fs::create_directories(dir);
    const std::string opts = "size=" + std::to_string(bytes) + ",mode=0755";
    if (::mount("tmpfs", dir.c_str(), "tmpfs", 0, opts.c_str()) != 0) {
      *error = std::strerror(errno);
      return false;
    }
    dir_ = dir;
    return true;
  }
  // Gives the file system more room; its files stay.
  bool grow(std::size_t bytes) {
    const std::string opts = "size=" + std::to_string(bytes) + ",mode=0755";
    return ::mount("tmpfs", dir_.c_str(), "tmpfs", MS_REMOUNT, opts.c_str()) == 0;
  }
  ~ScopedTmpfs() {
    if (!dir_.empty()) ::umount2(dir_.c_str(), MNT_DETACH);
  }

 private:
  fs::path dir_;
};

TEST(ReliabilityDiskFull, RealFullTmpfsLosesNothingAndRerunWithMoreSpaceCompletesIdentically) {
  const fs::path base = fs::path(PROJMARK_TEST_OUTPUT_DIR) / "reliability" / "tmpfs_full";
  ::umount2((base / "small").c_str(), MNT_DETACH);  // left mounted by a killed earlier run
  fs::path d = outDir("tmpfs_full");
  writeText(d / "spec.json", kSmallSpec);
  const std::string spec = (d / "spec.json").string();

  CommandResult ref =
      run("generate -q " + spec + " -o " + (d / "ref").string() + " --seed 3 --threads 2");
  ASSERT_EQ(ref.exitCode, 0) << ref.output;
  const auto refFiles = tree(d / "ref");
  ASSERT_TRUE(refFiles.count("manifest.json")) << "no manifest in the reference run";
  std::size_t total = 0;
  for (const auto& [rel, bytes] : refFiles) total += bytes.size();

  // Room for about a third of the dataset (tmpfs counts whole 4 KiB pages).
  ScopedTmpfs small;
  std::string why;
  if (!small.mount(d / "small", std::max<std::size_t>(total / 3, 64 * 1024), &why)) {
    // Where the test must run (CI runs as root: .ci/test sets the variable),
    // a refused mount is a failure, not a silent skip.
    if (const char* need = std::getenv("PROJMARK_REQUIRE_TMPFS"); need && *need && *need != '0')
      FAIL() << "cannot mount a tmpfs for the full-disk case (" << why
             << ") and PROJMARK_REQUIRE_TMPFS is set";
    GTEST_SKIP() << "cannot mount a tmpfs for the full-disk case (" << why
                 << "); the injected-failure test above covers the same path";
  }
  const fs::path out = d / "small" / "out";
  CommandResult cut = run("generate -q " + spec + " -o " + out.string() + " --seed 3 --threads 2");
  // A full disk is not bad input: exit code 1, one line naming the file that
  // could not be written and the system's reason.
  EXPECT_EQ(cut.exitCode, 1) << cut.output;
  const std::string prefix = "error: cannot write " + out.string() + "/";
  const std::string suffix = ": No space left on device\n";
  EXPECT_EQ(cut.output.rfind(prefix, 0), 0u) << cut.output;
  EXPECT_TRUE(cut.output.size() > suffix.size() &&
              cut.output.compare(cut.output.size() - suffix.size(), suffix.size(), suffix) == 0)
      << cut.output;
  EXPECT_EQ(std::count(cut.output.begin(), cut.output.end(), '\n'), 1) << cut.output;

  const auto cutFiles = tree(out);
  EXPECT_LT(cutFiles.size(), refFiles.size()) << "the small tmpfs did not cut the run short";
  EXPECT_FALSE(cutFiles.count("manifest.json")) << "a manifest for an incomplete dataset";
  const std::set<std::string> replaced = surplusItemFiles(refFiles, cutFiles);
  for (const auto& [rel, bytes] : cutFiles) {
    EXPECT_FALSE(isTemporary(rel)) << "temporary file left behind: " << rel;
    if (rel == "plan.json" || isTemporary(rel) || replaced.count(rel)) continue;
    auto it = refFiles.find(rel);
    ASSERT_NE(it, refFiles.end()) << "file the uninterrupted run does not write: " << rel;
    EXPECT_TRUE(it->second == bytes) << "finished file differs from the uninterrupted run: " << rel;
  }

  ASSERT_TRUE(small.grow(4 * total + 1024 * 1024)) << std::strerror(errno);
  CommandResult again =
      run("generate -q " + spec + " -o " + out.string() + " --seed 3 --threads 2");
  ASSERT_EQ(again.exitCode, 0) << again.output;
  const auto doneFiles = tree(out);
  for (const auto& [rel, bytes] : refFiles) {
    auto it = doneFiles.find(rel);
    ASSERT_NE(it, doneFiles.end()) << "missing after the rerun: " << rel;
    EXPECT_TRUE(it->second == bytes) << "differs from the uninterrupted run: " << rel;
  }
  for (const auto& [rel, bytes] : doneFiles)
    EXPECT_TRUE(refFiles.count(rel)) << "extra file after the rerun: " << rel;
}

}  // namespace
