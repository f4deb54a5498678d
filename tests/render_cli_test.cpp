// End-to-end: the real `projmark render` program on scene files.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include "cli_support.h"

namespace {

namespace fs = std::filesystem;

struct CommandRun {
  int exitCode;
  std::string output;  // stdout + stderr
};

// tests/cli_support.h runs the program; the render tests look for messages
// in either stream.
CommandRun run(const std::string& args) {
  static int calls = 0;
  pmtest::CmdResult r = pmtest::runProjmark(
      args, fs::path(PROJMARK_TEST_OUTPUT_DIR) / "render_cli_streams", std::to_string(calls++));
  return {r.code, r.out + r.err};
}

fs::path workDir(const std::string& name) {
  return pmtest::freshDir(fs::path(PROJMARK_TEST_OUTPUT_DIR) / ("render_cli_" + name));
}

using pmtest::writeText;

// A small valid scene using the committed plate asset.
std::string smallScene(const std::string& projectorExtra) {
  std::string plate = std::string(PROJMARK_SOURCE_DIR) + "/assets/parts/plate.gltf";
  return R"({
  "camera": {"pose": {"position": [0.1, 0.0, 0.55], "look_at": [0, 0, 0]}, "resolution": [64, 48],
             "sensor_mm": [16.9, 12.675], "focal_length_mm": 16, "f_number": 8, "focus_distance_m": 0.56},
  "projectors": [{"pose": {"position": [0, 0, 1.0], "look_at": [0, 0, 0]}, )" +
         projectorExtra + R"("pattern": {"grid": {"rows": 2, "cols": 3, "pitch_px": [300, 300],
             "marker": {"shape": "square", "size_px": 60}}}}],
  "dome": {"radiance": 0.01},
  "parts": [{"name": "plate", "gltf": ")" +
         plate + R"(", "material": {"type": "lambertian", "albedo": 0.5}}]
})";
}

TEST(RenderCli, MalformedSceneExitsTwoNamingTheField) {
  fs::path dir = workDir("malformed");
  writeText(dir / "bad.json", smallScene(R"("fill_factor": 1.5, )"));
  CommandRun r = run("render " + (dir / "bad.json").string() + " -o " + (dir / "out.exr").string());
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_NE(r.output.find("/projectors/0/fill_factor"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("bad.json"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "out.exr"));

  writeText(dir / "unknown.json", smallScene(R"("fill_factr": 0.8, )"));
  r = run("render " + (dir / "unknown.json").string() + " -o " + (dir / "out.exr").string());
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_NE(r.output.find("fill_factr"), std::string::npos) << r.output;

  writeText(dir / "syntax.json", "{\"camera\": {\n  \"resolution\": [64, 48],\n}");
  r = run("render " + (dir / "syntax.json").string() + " -o " + (dir / "out.exr").string());
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_NE(r.output.find("syntax.json"), std::string::npos) << r.output;

  r = run("render " + (dir / "missing.json").string() + " -o " + (dir / "out.exr").string());
  EXPECT_EQ(r.exitCode, 2) << r.output;

  r = run("render --no-such-flag x.json -o y.exr");
  EXPECT_EQ(r.exitCode, 2) << r.output;
}

TEST(RenderCli, RendersExrPngAndSidecar) {
  fs::path dir = workDir("ok");
  writeText(dir / "scene.json", smallScene(R"("fill_factor": 0.8, )"));
  CommandRun r = run("render " + (dir / "scene.json").string() + " -o " +
                     (dir / "out.exr").string() + " --spp 2 --seed 3 --threads 2 -q");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir / "out.exr"));
  EXPECT_TRUE(fs::exists(dir / "out.json"));
  cv::Mat png = cv::imread((dir / "out.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(png.empty());
  EXPECT_EQ(png.cols, 64);
  EXPECT_EQ(png.rows, 48);
  // Same seed: the same EXR, PNG and sidecar bytes on one thread and again on
  // two (the EXR carries no wall-clock time, the sidecar no timing).
  for (const char* again : {"again1 --threads 1", "again2 --threads 2"}) {
    std::string name = std::string(again).substr(0, 6);
    r = run("render " + (dir / "scene.json").string() + " -o " + (dir / (name + ".exr")).string() +
            " --spp 2 --seed 3 -q" + std::string(again).substr(6));
    ASSERT_EQ(r.exitCode, 0) << r.output;
    for (const char* ext : {".exr", ".png", ".json"}) {
      std::string a = pmtest::slurp(dir / (std::string("out") + ext));
      std::string b = pmtest::slurp(dir / (name + ext));
      EXPECT_FALSE(a.empty()) << ext;
      EXPECT_TRUE(a == b) << "out" << ext << " and " << name << ext << " differ (" << a.size()
                          << " vs " << b.size() << " bytes)";
    }
  }
  // Another seed: other EXR bytes (the comparison above can fail).
  r = run("render " + (dir / "scene.json").string() + " -o " + (dir / "seed4.exr").string() +
          " --spp 2 --seed 4 --threads 2 -q");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_FALSE(pmtest::slurp(dir / "out.exr") == pmtest::slurp(dir / "seed4.exr"));
}

}  // namespace
