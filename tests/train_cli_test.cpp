// End-to-end: `projmark createsamples` and `projmark train` run as programs on
// drawn markers: the .vec layout, a cascade OpenCV loads, resume after a real
// kill between stages (SIGKILL), the out-of-negatives stop, and flag errors.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include "core/vec_file.h"
#include "trainer/drawn_markers.h"

namespace fs = std::filesystem;
using namespace projmark;

#include "cli_support.h"

namespace {

using pmtest::CmdResult;
using pmtest::slurp;

const fs::path kOut = fs::path(PROJMARK_TEST_OUTPUT_DIR) / "train_e2e";

CmdResult projmark(const std::string& args) {
  return pmtest::runProjmark(args, kOut);
}

// Drawn scenes with markers listed in info.dat, and marker-free backgrounds in
// bg.txt: the inputs opencv_createsamples and opencv_traincascade take.
struct Inputs {
  fs::path dir = kOut / "inputs";
  Inputs() {
    if (fs::exists(dir / "bg.txt")) return;
    fs::create_directories(dir / "pos");
    fs::create_directories(dir / "neg");
    std::vector<InfoEntry> info;
    for (int k = 0; k < 70; ++k) {
      trainer::DrawnScene s =
          trainer::drawScene(trainer::DrawnShape::Square, {200, 150}, 4, 14, 30, 21, k);
      fs::path img = dir / "pos" / ("scene" + std::to_string(k) + ".png");
      cv::imwrite(img.string(), s.image);
      info.push_back({img, s.windows});
    }
    writeInfoFile(dir / "info.dat", info);
    std::vector<fs::path> bgs;
    for (int k = 0; k < 10; ++k) {
      fs::path img = dir / "neg" / ("bg" + std::to_string(k) + ".png");
      cv::imwrite(img.string(),
                  trainer::drawBackground(trainer::DrawnShape::Square, {240, 180}, 22, k));
      bgs.push_back(img);
    }
    writeBackgroundList(dir / "bg.txt", bgs);
  }
};

const Inputs& inputs() {
  static Inputs in;
  return in;
}

std::string trainArgs(const fs::path& data, int stages) {
  const Inputs& in = inputs();
  return "train -data " + data.string() + " -vec " + (in.dir / "pos.vec").string() + " -bg " +
         (in.dir / "bg.txt").string() +
         " -numPos 200 -numNeg 300 -w 18 -h 18 -mode ALL -numStages " + std::to_string(stages) +
         " --neg-stride 2 --seed 5";
}

void makeVec() {
  if (fs::exists(inputs().dir / "pos.vec")) return;
  CmdResult r = projmark("createsamples -info " + (inputs().dir / "info.dat").string() + " -vec " +
                         (inputs().dir / "pos.vec").string() + " -num 240 -w 18 -h 18");
  ASSERT_EQ(r.code, 0) << r.err;
}

TEST(TrainCli, CreatesamplesWritesTheVecLayout) {
  makeVec();
  const std::string bytes = slurp(inputs().dir / "pos.vec");
  auto i32 = [&](int o) {
    return int(static_cast<unsigned char>(bytes[o]) |
               static_cast<unsigned char>(bytes[o + 1]) << 8 |
               static_cast<unsigned char>(bytes[o + 2]) << 16 |
               static_cast<unsigned char>(bytes[o + 3]) << 24);
  };
  ASSERT_GE(bytes.size(), 12u);
  EXPECT_EQ(i32(0), 240);                                       // count
  EXPECT_EQ(i32(4), 18 * 18);                                   // vecSize
  EXPECT_EQ(i32(8), 0);                                         // int16 min, max
  EXPECT_EQ(bytes.size(), 12u + 240u * (1u + 2u * 18u * 18u));  // a zero byte + int16 per pixel
  // The first sample is the first box of the first image, resized as
  // opencv_createsamples does: INTER_AREA for a box at least the window in
  // both dimensions, INTER_LINEAR_EXACT otherwise.
  auto info = readInfoFile(inputs().dir / "info.dat");
  cv::Mat img = cv::imread(info[0].image.string(), cv::IMREAD_GRAYSCALE), expect;
  const cv::Rect b0 = info[0].boxes[0];
  cv::resize(img(b0), expect, {18, 18}, 0, 0,
             b0.width >= 18 && b0.height >= 18 ? cv::INTER_AREA : cv::INTER_LINEAR_EXACT);
  EXPECT_EQ(bytes[12], '\0');
  for (int k = 0; k < 18 * 18; ++k) {
    ASSERT_EQ(static_cast<unsigned char>(bytes[13 + 2 * k]), expect.data[k]) << k;
    ASSERT_EQ(bytes[14 + 2 * k], '\0');
  }
}

TEST(TrainCli, TrainsACascadeOpenCvLoads) {
  makeVec();
  const fs::path data = kOut / "cascade";
  fs::remove_all(data);
  CmdResult r = projmark(trainArgs(data, 3));
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("===== TRAINING 0-stage ====="), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("|  N |    HR   |    FA   |"), std::string::npos);
  for (const char* f : {"params.xml", "stage0.xml", "cascade.xml"})
    EXPECT_TRUE(fs::exists(data / f)) << f;
  cv::CascadeClassifier c((data / "cascade.xml").string());
  ASSERT_FALSE(c.empty());
  EXPECT_EQ(c.getOriginalWindowSize(), cv::Size(18, 18));
  const std::string params = slurp(data / "params.xml");
  for (const char* key : {"<stageType>BOOST</stageType>", "<featureType>HAAR</featureType>",
                          "<boostType>GAB</boostType>", "<mode>ALL</mode>",
                          "<maxWeakCount>100</maxWeakCount>", "<width>18</width>"})
    EXPECT_NE(params.find(key), std::string::npos) << key;
  // Running again resumes after the finished stages and rewrites the same cascade
  // (this small set reaches the false alarm target 0.5^3 after a stage or two).
  const std::string before = slurp(data / "cascade.xml");
  r = projmark(trainArgs(data, 3));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("resuming after"), std::string::npos) << r.out;
  EXPECT_EQ(slurp(data / "cascade.xml"), before);
  // -baseFormatSave (not a training parameter: the same directory resumes)
  // rewrites cascade.xml in the old format; OpenCV loads it and detects what
  // the current format detects on an unseen scene.
  const fs::path current = kOut / "cascade_current.xml";
  std::ofstream(current, std::ios::binary) << before;
  r = projmark(trainArgs(data, 3) + " -baseFormatSave");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(slurp(data / "cascade.xml").find("type_id=\"opencv-haar-classifier\""),
            std::string::npos);
  cv::CascadeClassifier a(current.string()), b((data / "cascade.xml").string());
  ASSERT_FALSE(b.empty());
  trainer::DrawnScene scene =
      trainer::drawScene(trainer::DrawnShape::Square, {200, 150}, 4, 14, 30, 21, 999);
  std::vector<cv::Rect> fa, fb;
  a.detectMultiScale(scene.image, fa, 1.1, 0, 0, {18, 18});
  b.detectMultiScale(scene.image, fb, 1.1, 0, 0, {18, 18});
  auto byPos = [](const cv::Rect& l, const cv::Rect& q) {
    return std::tie(l.y, l.x, l.width) < std::tie(q.y, q.x, q.width);
  };
  std::sort(fa.begin(), fa.end(), byPos);
  std::sort(fb.begin(), fb.end(), byPos);
  EXPECT_FALSE(fa.empty());
  EXPECT_TRUE(fa == fb) << fa.size() << " vs " << fb.size() << " detections";
  // `projmark detect` runs the old format whole but cuts only the current
  // one to its first stages (eval/detector.h): --stages exits 2 naming it.
  const fs::path png = kOut / "old_format_scene.png";
  ASSERT_TRUE(cv::imwrite(png.string(), scene.image));
  const std::string detect = "detect --cascade " + (data / "cascade.xml").string() + " -o " +
                             (kOut / "old_detect").string();
  r = projmark(detect + " " + png.string());
  EXPECT_EQ(r.code, 0) << r.err;
  r = projmark(detect + " --stages 1 " + png.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("cascade.xml"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("current format"), std::string::npos) << r.err;
  // Different parameters in the same directory are refused.
  r = projmark(trainArgs(data, 3) + " -minHitRate 0.99");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("minHitRate"), std::string::npos) << r.err;
}

TEST(TrainCli, ResumesAfterAKillBetweenStages) {
  makeVec();
  const fs::path whole = kOut / "whole", killed = kOut / "killed";
  fs::remove_all(whole);
  fs::remove_all(killed);
  CmdResult r = projmark(trainArgs(whole, 4));
  ASSERT_EQ(r.code, 0) << r.err;

  // Start the same training, SIGKILL it once stage1.xml exists, start again.
  const std::string cmd = std::string(PROJMARK_BINARY) + " " + trainArgs(killed, 4) + " --quiet";
  pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", ("exec " + cmd).c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  const auto t0 = std::chrono::steady_clock::now();
  while (!fs::exists(killed / "stage1.xml") &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(300))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const bool lastStagePending = !fs::exists(killed / "stage3.xml");
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(fs::exists(killed / "stage1.xml"));
  EXPECT_TRUE(lastStagePending) << "training finished before it could be killed";
  EXPECT_TRUE(WIFSIGNALED(status));
  r = projmark(trainArgs(killed, 4));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("resuming after"), std::string::npos) << r.out;
  // Same seed, same bytes: the resumed cascade is the uninterrupted one.
  EXPECT_EQ(slurp(killed / "cascade.xml"), slurp(whole / "cascade.xml"));
}

// -featureType LBP: an LBP cascade OpenCV loads, which detects markers in an
// unseen scene; a rerun resumes after its stages and rewrites the same bytes;
// --neg-sampling traincascade trains from the tool's window stream.
TEST(TrainCli, TrainsAnLbpCascadeOpenCvLoads) {
  makeVec();
  for (const char* sampling : {"dense", "traincascade"}) {
    const fs::path data = kOut / (std::string("lbp_") + sampling);
    fs::remove_all(data);
    const std::string args =
        trainArgs(data, 4) + " -featureType LBP --neg-sampling " + std::string(sampling);
    CmdResult r = projmark(args);
    ASSERT_EQ(r.code, 0) << r.out << r.err;
    EXPECT_NE(r.out.find("LBP 18x18"), std::string::npos) << r.out;
    const std::string xml = slurp(data / "cascade.xml");
    EXPECT_NE(xml.find("<featureType>LBP</featureType>"), std::string::npos);
    cv::CascadeClassifier c((data / "cascade.xml").string());
    ASSERT_FALSE(c.empty());
    trainer::DrawnScene scene =
        trainer::drawScene(trainer::DrawnShape::Square, {200, 150}, 4, 14, 30, 21, 998);
    std::vector<cv::Rect> found;
    c.detectMultiScale(scene.image, found, 1.1, 3, 0, {18, 18});
    EXPECT_GE(trainer::scoreDetections(scene.markers, found, 0.25).truePositives, 2) << sampling;
    const std::string params = slurp(data / "params.xml");
    EXPECT_NE(params.find("<featureType>LBP</featureType>"), std::string::npos);
    EXPECT_EQ(params.find("traincascade") != std::string::npos,
              std::string(sampling) == "traincascade");
    r = projmark(args);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("resuming after"), std::string::npos) << r.out;
    EXPECT_EQ(slurp(data / "cascade.xml"), xml);
  }
}

TEST(TrainCli, OutOfNegativesIsAClearStop) {
  makeVec();
  const fs::path data = kOut / "noneg";
  fs::remove_all(data);
  CmdResult r = projmark(trainArgs(data, 3) + " -numNeg 10000000");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("out of negatives at stage 0"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("acceptance ratio"), std::string::npos) << r.err;
}

// --more-negatives: a tiny rendered dataset whose two backgrounds (one frame
// of 245x163 and its one crop) are used up after one or two stages (198 of
// the 200 windows at stage 1 on main: the render decides which);
// bootstrapping renders 8 negative frames per round from the spec (3 rounds)
// and trains further.
// Two runs from scratch write the same cascade.xml; a rerun reuses the rounds.
TEST(TrainCli, MoreNegativesRendersRoundsAndTrainsFurther) {
  const fs::path dir = kOut / "more_negatives";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path spec = dir / "spec.json";
  pmtest::writeText(spec, R"({
  "name": "more-negatives-e2e",
  "marker": {"shape": "square", "size_px": 26},
  "effects": "full",
  "spp": 1,
  "vec_size": [16, 16],
  "positives": {"count": 160, "part": "plate", "markers_per_frame": 12},
  "negatives": {"count": 1, "full_frames": 1, "spare_frames": 0, "resolution_scale": 0.05,
                "lit_fraction": 0.5},
  "distractors": {"shapes": {"values": [2, 4]}, "partial_markers": {"values": [1, 2]},
                  "patches": {"values": [2, 4]}}
})");
  CmdResult r = projmark("generate " + spec.string() + " -o " + (dir / "data").string() +
                         " --seed 1 --threads 2 --quiet");
  ASSERT_EQ(r.code, 0) << r.err;
  auto args = [&](const std::string& data) {
    return "train -data " + (dir / data).string() + " --dataset " + (dir / "data").string() +
           " -numPos 140 -numNeg 200 -numStages 17 -w 16 -h 16 -mode ALL --seed 1";
  };
  const std::string more =
      " --more-negatives " + spec.string() + " --more-negatives-frames 8 --more-negatives-rounds 3";
  auto stages = [](const std::string& out) {
    const auto at = out.find(" stages, ");
    const auto open = out.rfind('(', at);
    return at == std::string::npos ? -1 : std::stoi(out.substr(open + 1, at - open - 1));
  };
  r = projmark(args("plain"));
  ASSERT_EQ(r.code, 0) << r.err;
  const int without = stages(r.out);
  // The two backgrounds are used up: too few windows the cascade accepts,
  // or none at all (the acceptance ratio 0 reads as the false-alarm target
  // reached).
  ASSERT_TRUE(without == 1 || without == 2) << r.out;
  EXPECT_TRUE(r.err.find("out of negatives at stage " + std::to_string(without)) !=
                  std::string::npos ||
              r.err.find("acceptance ratio 0 <=") != std::string::npos)
      << r.err;

  r = projmark(args("a") + more);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  const int with = stages(r.out);
  std::printf("stages without --more-negatives %d, with %d\n", without, with);
  EXPECT_GT(with, without);
  for (int k = 1; k <= 3; ++k) {
    EXPECT_NE(r.out.find("more negatives round " + std::to_string(k) + ": 8 frames rendered"),
              std::string::npos)
        << r.out;
    EXPECT_TRUE(fs::exists(dir / "a" / "more-negatives" / ("round-" + std::to_string(k)) /
                           "manifest.json"));
  }
  EXPECT_NE(
      r.out.find("more backgrounds round 1 (stage " + std::to_string(without) + "): +8 images"),
      std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("acceptance ratio"), std::string::npos);
  // The plain run's stages are the bootstrapped run's first ones.
  for (int k = 0; k < without; ++k) {
    const std::string stage = "stage" + std::to_string(k) + ".xml";
    EXPECT_FALSE(slurp(dir / "plain" / stage).empty()) << stage;
    EXPECT_EQ(slurp(dir / "plain" / stage), slurp(dir / "a" / stage)) << stage;
  }

  // Same seed, same rounds, same bytes (on another thread count too).
  r = projmark(args("b") + more + " -numThreads 1 --quiet");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(slurp(dir / "b" / "cascade.xml"), slurp(dir / "a" / "cascade.xml"));
  EXPECT_EQ(slurp(dir / "b" / "more-negatives" / "round-2" / "train" / "neg" / "f000003.png"),
            slurp(dir / "a" / "more-negatives" / "round-2" / "train" / "neg" / "f000003.png"));
  // A rerun resumes and reuses the rounds already rendered.
  r = projmark(args("a") + more);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("more negatives round 1: 8 frames reused"), std::string::npos) << r.out;
  EXPECT_EQ(slurp(dir / "b" / "cascade.xml"), slurp(dir / "a" / "cascade.xml"));

  // Bad values exit with 2.
  r = projmark(args("a") + " --more-negatives " + spec.string() + " --more-negatives-frames 9");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("rendered from another spec or --more-negatives-frames"), std::string::npos)
      << r.err;
  r = projmark(args("c") + " --more-negatives " + spec.string() + " --more-negatives-frames 0");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--more-negatives-frames: expected a value in [1, 100000]"),
            std::string::npos)
      << r.err;
  r = projmark(args("c") + " --more-negatives-rounds 2");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("only with --more-negatives"), std::string::npos) << r.err;
  r = projmark(args("c") + " --more-negatives " + (dir / "missing.json").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("missing.json: expected a dataset spec file"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "c"));
}

TEST(TrainCli, FlagErrorsExitWithTwo) {
  CmdResult r = projmark("train -data x -vec y -bg z -numPoss 3");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("unknown flag '-numPoss'"), std::string::npos) << r.err;
  r = projmark("train -data x -vec y -bg z -numPos many");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("-numPos: expected an integer"), std::string::npos) << r.err;
  r = projmark("train -data x -vec y -bg z -minHitRate 1.5");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("-minHitRate: expected a value in [0, 1]"), std::string::npos) << r.err;
  r = projmark("train -data x -vec y -bg z -mode SOME");
  EXPECT_EQ(r.code, 2);
  r = projmark("train -data " + (kOut / "nothing").string() + " -vec " +
               (kOut / "missing.vec").string() + " -bg z");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("missing.vec"), std::string::npos) << r.err;
  r = projmark("train -data x -vec y -bg z -featureType HOG");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("-featureType HOG: not built"), std::string::npos) << r.err;
  r = projmark("train -data x -vec y -bg z -featureType LBP -baseFormatSave");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("Haar cascades only"), std::string::npos) << r.err;
  r = projmark("train -data x -vec y -bg z --neg-sampling random");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("expected one of dense, traincascade"), std::string::npos) << r.err;
  r = projmark("train -data x -vec y -bg z --neg-transforms 3");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--neg-transforms 3: expected 1, 2, 4 or 8"), std::string::npos) << r.err;
  r = projmark("train -data x -vec y -bg z --neg-transforms 8 --neg-sampling traincascade");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("only with --neg-sampling dense"), std::string::npos) << r.err;
  r = projmark("train --help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("--neg-transforms N"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("-maxFalseAlarmRate R"), std::string::npos);
  EXPECT_NE(r.out.find("[default 0.5]"), std::string::npos);
  EXPECT_NE(r.out.find("(HAAR|LBP|HOG)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("--neg-sampling VALUE"), std::string::npos) << r.out;
  for (const char* flag : {"--more-negatives VALUE", "--more-negatives-frames N",
                           "--more-negatives-rounds N", "[default 8]", "[default 4]"})
    EXPECT_NE(r.out.find(flag), std::string::npos) << flag;
  r = projmark("createsamples --help");
  EXPECT_EQ(r.code, 0);
  for (const char* flag : {"-img VALUE", "-bgcolor N", "-bgthresh N", "-inv ", "-randinv",
                           "-maxidev N", "-maxxangle R", "-maxyangle R", "-maxzangle R",
                           "-maxscale R", "-rngseed N", "-show", "-o VALUE"})
    EXPECT_NE(r.out.find(flag), std::string::npos) << flag;
  r = projmark("createsamples -img x.png");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("nothing to do"), std::string::npos) << r.err;
}

}  // namespace
