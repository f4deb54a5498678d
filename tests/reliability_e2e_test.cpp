// End-to-end reliability checks on the real `projmark` program:
// - absurd requests are refused with exit code 2 and the exact limit message
//   (core/limits.h) before anything is allocated or written;
// - a disk that fills up partway through `projmark generate` (injected with
//   PROJMARK_FAIL_WRITES_AFTER_BYTES, core/atomic_file.h) ends the run with a
//   clear error and a non-zero exit, leaves no temporary files, every file it
//   did finish is byte-identical to an uninterrupted run's, and a rerun
//   completes the dataset byte-identical to the uninterrupted run.
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>

#include <gtest/gtest.h>

namespace fs = std::filesystem;

namespace {

struct CommandResult {
  int exitCode = -1;
  std::string output;  // stdout + stderr
};

CommandResult run(const std::string& args, const std::string& env = "") {
  const std::string cmd = env + " " PROJMARK_BINARY " " + args + " 2>&1";
  CommandResult r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  int status = ::pclose(p);
  r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

fs::path outDir(const std::string& name) {
  fs::path d = fs::path(PROJMARK_TEST_OUTPUT_DIR) / "reliability" / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void writeText(const fs::path& p, const std::string& s) {
  std::ofstream(p, std::ios::binary) << s;
}

std::string readBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Every regular file below `dir`, by path relative to it.
std::map<std::string, std::string> tree(const fs::path& dir) {
  std::map<std::string, std::string> files;
  if (!fs::exists(dir)) return files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file())
      files[fs::relative(e.path(), dir).generic_string()] = readBytes(e.path());
  return files;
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

// A small spec: 6 positive crops and 6 negative crops, a few seconds to render.
constexpr const char* kSmallSpec = R"({
  "name": "reliability",
  "marker": {"shape": "square", "size_px": 26},
  "effects": "full",
  "spp": 2,
  "positives": {"count": 6, "part": "plate", "markers_per_frame": 6},
  "negatives": {"count": 6, "parts": ["door_inside"], "resolution_scale": 0.1}
})";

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
  for (const auto& [rel, bytes] : cutFiles) {
    EXPECT_FALSE(isTemporary(rel)) << "temporary file left behind: " << rel;
    if (rel == "plan.json" || isTemporary(rel)) continue;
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

}  // namespace
