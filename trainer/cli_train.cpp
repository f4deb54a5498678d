// `projmark train`: opencv_traincascade's command line over the trainer
// library. Writes DIR/params.xml first, DIR/stageN.xml after each stage (and
// DIR/cascade.xml with the stages so far), so a killed run started again with
// the same flags resumes after the last finished stage.
#include <tbb/global_control.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/limits.h"
#include "core/more_negatives.h"
#include "core/rng.h"
#include "core/subprocess.h"
#include "core/vec_file.h"
#include "trainer/flags.h"
#include "trainer/train.h"

namespace projmark {

namespace {

using trainer::FlagSpec;
using trainer::FlagType;

std::vector<FlagSpec> trainFlags() {
  const double big = 1e9;
  return {
      {"-data", FlagType::String, "",
       "directory for params.xml, stageN.xml and cascade.xml (required)"},
      {"-vec", FlagType::String, "",
       "positive samples (.vec from createsamples or projmark generate)"},
      {"-bg", FlagType::String, "", "background image list (bg.txt), paths relative to it"},
      {"-numPos", FlagType::Int, "2000", "positives per stage", 1, big},
      {"-numNeg", FlagType::Int, "1000", "negatives per stage", 1, big},
      {"-numStages", FlagType::Int, "20", "stages to train", 1, 1000},
      {"-precalcValBufSize", FlagType::Double, "1024", "MB for precalculated feature values", 1,
       1e7},
      {"-precalcIdxBufSize", FlagType::Double, "1024",
       "MB, added to the value buffer (we store one byte per value)", 0, 1e7},
      {"-baseFormatSave", FlagType::Switch, "",
       "write cascade.xml in the old opencv_haartraining format (type_id opencv-haar-classifier)"},
      {"-numThreads", FlagType::Int, "0", "worker threads (0 = all cores)", 0, 4096},
      {"-acceptanceRatioBreakValue", FlagType::Double, "-1",
       "stop when the negative acceptance ratio falls below this (-1 = never)", -1, 1},
      {"-stageType", FlagType::String, "BOOST", "stage classifier type", 0, 0, {"BOOST"}},
      {"-featureType",
       FlagType::String,
       "HAAR",
       "Haar-like features, or multi-block LBP codes with 256-way subset splits (HOG is "
       "refused: cv::CascadeClassifier in OpenCV 4 loads only HAAR and LBP cascades)",
       0,
       0,
       {"HAAR", "LBP", "HOG"}},
      {"-w", FlagType::Int, "24", "window width in pixels", 3, 256},
      {"-h", FlagType::Int, "24", "window height in pixels", 3, 256},
      {"-bt",
       FlagType::String,
       "GAB",
       "boosting: Discrete, Real, Logit or Gentle AdaBoost",
       0,
       0,
       {"DAB", "RAB", "LB", "GAB"}},
      {"-minHitRate", FlagType::Double, "0.995", "hit rate each stage keeps on its positives", 0,
       1},
      {"-maxFalseAlarmRate", FlagType::Double, "0.5", "false alarm rate each stage must reach", 0,
       1},
      {"-weightTrimRate", FlagType::Double, "0.95", "weight trimming (1 = none)", 0, 1},
      {"-maxDepth", FlagType::Int, "1", "depth of each weak tree", 1, 16},
      {"-maxWeakCount", FlagType::Int, "100", "weak classifiers per stage at most", 1, 100000},
      {"-mode",
       FlagType::String,
       "BASIC",
       "Haar feature set (LBP ignores it)",
       0,
       0,
       {"BASIC", "CORE", "ALL"}},
      {"--dataset", FlagType::String, "",
       "a `projmark generate` directory: uses DIR/positives.vec or DIR/train/positives.vec and "
       "DIR/bg.txt or "
       "DIR/train/bg.txt unless -vec/-bg are given"},
      {"--seed", FlagType::Int, "0", "seed of negative sampling and rotation augmentation", 0,
       9.0e15},
      {"--rotate-deg", FlagType::Double, "0",
       "augment positives with in-plane rotations up to +-this angle", 0, 180},
      {"--rotate-copies", FlagType::Int, "1", "rotated copies per positive with --rotate-deg", 1,
       64},
      {"--neg-stride", FlagType::Int, "1", "sliding-window step (pixels) when mining negatives", 1,
       256},
      {"--neg-scale-factor", FlagType::Double, "1.1", "pyramid scale step when mining negatives",
       1.01, 4},
      {"--neg-sampling",
       FlagType::String,
       "dense",
       "negatives: every window of a --neg-scale-factor pyramid at --neg-stride, sampled at "
       "random (dense), or opencv_traincascade's reader: sqrt(2) pyramid, half-window grid, "
       "windows in order (traincascade; ignores --neg-stride/--neg-scale-factor)",
       0,
       0,
       {"dense", "traincascade"}},
      {"--neg-transforms", FlagType::Int, "1",
       "dense mining also takes each background mirrored and turned: 1 as it is, 2 with its "
       "mirror image, 4 also turned by 180 degrees and mirrored top-bottom, 8 every rotation by "
       "90 degrees and mirror (8 times the negative windows of each rendered frame)",
       1, 8},
      {"--more-negatives", FlagType::String, "",
       "hard-negative bootstrapping: when a stage runs short of negatives, render more negative "
       "frames with `projmark generate` from this dataset spec (its negatives only) into "
       "DATA/more-negatives/round-K and mine them too"},
      {"--more-negatives-frames", FlagType::Int, "8",
       "whole negative frames rendered per --more-negatives round", 1, 100000},
      {"--more-negatives-rounds", FlagType::Int, "4",
       "--more-negatives rounds at most over the whole training", 1, 1000},
      {"--quiet", FlagType::Switch, "", "print only the final message"},
  };
}

std::filesystem::path firstExisting(const std::filesystem::path& dir,
                                    std::initializer_list<const char*> names) {
  for (const char* n : names)
    if (std::filesystem::exists(dir / n)) return dir / n;
  std::string list;
  for (const char* n : names) list += (list.empty() ? "" : " or ") + (dir / n).string();
  throw InputError("--dataset " + dir.string() + ": expected " + list);
}

}  // namespace

int trainCommand(int argc, char** argv) {
  trainer::Flags flags(
      argv[0],
      "Trains a Viola-Jones cascade of Haar or LBP features, with opencv_traincascade's flags and "
      "defaults.",
      trainFlags());
  if (auto code = flags.parse(argc, argv)) return *code;
  const bool quiet = flags.on("--quiet");
  if (!flags.given("--more-negatives")) {
    for (const char* f : {"--more-negatives-frames", "--more-negatives-rounds"})
      if (flags.given(f))
        throw InputError(std::string(f) + ": only with --more-negatives SPEC.json");
  } else if (!std::filesystem::is_regular_file(flags.text("--more-negatives"))) {
    throw InputError("--more-negatives " + flags.text("--more-negatives") +
                     ": expected a dataset spec file (docs/dataset-spec.md)");
  } else {
    // A spec that cannot be read is refused before anything is written.
    moreNegativesSpec(flags.text("--more-negatives"), 1);
  }
  if (flags.text("-featureType") == "HOG")
    throw InputError(
        "-featureType HOG: not built: cv::CascadeClassifier in OpenCV 4 loads only HAAR and LBP "
        "cascades, so a HOG cascade could not be used; use HAAR or LBP");
  const trainer::FeatureType featureType =
      trainer::parseFeatureType(flags.text("-featureType"), "", "-featureType");
  if (featureType == trainer::FeatureType::Lbp && flags.on("-baseFormatSave"))
    throw InputError(
        "-baseFormatSave: the opencv_haartraining format holds Haar cascades only; drop it for "
        "-featureType LBP");
  const trainer::CascadeFormat format =
      flags.on("-baseFormatSave") ? trainer::CascadeFormat::Haar : trainer::CascadeFormat::Current;

  std::filesystem::path vecPath = flags.text("-vec"), bgPath = flags.text("-bg");
  if (flags.given("--dataset")) {
    const std::filesystem::path ds = flags.text("--dataset");
    if (vecPath.empty()) vecPath = firstExisting(ds, {"positives.vec", "train/positives.vec"});
    if (bgPath.empty()) bgPath = firstExisting(ds, {"bg.txt", "train/bg.txt"});
  }
  if (flags.text("-data").empty()) throw InputError("-data: the output directory is required");
  if (vecPath.empty())
    throw InputError("-vec: the positive samples are required (or --dataset DIR)");
  if (bgPath.empty()) throw InputError("-bg: the background list is required (or --dataset DIR)");
  const std::filesystem::path dir = flags.text("-data");

  trainer::CascadeParams p;
  p.window = cv::Size(static_cast<int>(flags.integer("-w")), static_cast<int>(flags.integer("-h")));
  p.featureType = featureType;
  p.mode = trainer::parseHaarMode(flags.text("-mode"), "", "-mode");
  p.stage.boost = trainer::parseBoostType(flags.text("-bt"), "", "-bt");
  p.stage.minHitRate = flags.real("-minHitRate");
  p.stage.maxFalseAlarm = flags.real("-maxFalseAlarmRate");
  p.stage.weightTrimRate = flags.real("-weightTrimRate");
  p.stage.maxDepth = static_cast<int>(flags.integer("-maxDepth"));
  p.stage.maxWeakCount = static_cast<int>(flags.integer("-maxWeakCount"));
  p.stage.bufferBytes = static_cast<std::size_t>(
      (flags.real("-precalcValBufSize") + flags.real("-precalcIdxBufSize")) * 1048576.0);
  p.projmark.seed = static_cast<std::uint64_t>(flags.integer("--seed"));
  p.projmark.rotateDeg = flags.real("--rotate-deg");
  p.projmark.rotateCopies =
      flags.given("--rotate-deg") ? static_cast<int>(flags.integer("--rotate-copies")) : 1;
  p.projmark.negStride = static_cast<int>(flags.integer("--neg-stride"));
  p.projmark.negScaleFactor = flags.real("--neg-scale-factor");
  p.projmark.numPos = static_cast<int>(flags.integer("-numPos"));
  p.projmark.numNeg = static_cast<int>(flags.integer("-numNeg"));
  p.projmark.negSampling =
      trainer::parseNegSampling(flags.text("--neg-sampling"), "", "--neg-sampling");
  p.projmark.negTransforms = static_cast<int>(flags.integer("--neg-transforms"));
  if (!trainer::isNegTransformCount(p.projmark.negTransforms))
    throw InputError(
        "--neg-transforms " + std::to_string(p.projmark.negTransforms) +
        ": expected 1, 2, 4 or 8 (the first N of the square's eight symmetries, trainer/mining.h)");
  if (p.projmark.negTransforms != 1 && p.projmark.negSampling == trainer::NegSampling::Traincascade)
    throw InputError("--neg-transforms " + std::to_string(p.projmark.negTransforms) +
                     ": only with --neg-sampling dense (opencv_traincascade's reader takes the "
                     "images as they are)");
  // Refused before the .vec is read or features are enumerated (core/limits.h):
  // features grow as side^4, samples as numPos + numNeg.
  checkLimit(Limit::WindowSide, p.window.width, "", "-w", "detection window width");
  checkLimit(Limit::WindowSide, p.window.height, "", "-h", "detection window height");
  checkLimit(Limit::VecSamples, flags.integer("-numPos"), "", "-numPos", "positives per stage");
  checkLimit(Limit::VecSamples, flags.integer("-numNeg"), "", "-numNeg", "negatives per stage");
  trainer::TrainOptions options;
  options.numStages = static_cast<int>(flags.integer("-numStages"));
  options.acceptanceRatioBreakValue = flags.real("-acceptanceRatioBreakValue");

  std::optional<tbb::global_control> threads;
  if (flags.integer("-numThreads") > 0)
    threads.emplace(tbb::global_control::max_allowed_parallelism,
                    static_cast<std::size_t>(flags.integer("-numThreads")));

  auto log = [&](const std::string& s) {
    if (!quiet) std::cout << s << std::endl;
  };
  std::vector<cv::Mat> positives = readVecFile(vecPath, p.window.width, p.window.height);
  std::vector<cv::Mat> backgrounds = readBackgroundImages(readBackgroundList(bgPath), bgPath);
  log("positives: " + std::to_string(positives.size()) + " from " + vecPath.string() +
      "; backgrounds: " + std::to_string(backgrounds.size()) + " from " + bgPath.string());

  // Resume: the same parameters, then every consecutive stageN.xml.
  const int numFeatures = trainer::featureCount(p);
  std::vector<trainer::Stage> done;
  if (std::filesystem::exists(dir / "params.xml")) {
    auto diff = trainer::paramDifferences(trainer::readParams(dir / "params.xml"), p);
    if (!diff.empty()) {
      std::string list;
      for (const auto& d : diff) list += (list.empty() ? "" : ", ") + d;
      throwInputError((dir / "params.xml").string(), "",
                      "this directory holds a training with different parameters (" + list +
                          "): use the same flags to resume, or a new -data directory");
    }
    while (static_cast<int>(done.size()) < options.numStages) {
      const int k = static_cast<int>(done.size());
      const auto f = dir / ("stage" + std::to_string(k) + ".xml");
      if (!std::filesystem::exists(f)) break;
      done.push_back(
          trainer::readStage(f, k, numFeatures, featureType == trainer::FeatureType::Lbp));
    }
    if (!done.empty())
      log("resuming after " + std::to_string(done.size()) + " finished stages in " + dir.string());
  } else {
    trainer::writeParams(dir / "params.xml", p);
  }

  trainer::TrainCallbacks cb;
  cb.log = log;
  if (flags.given("--more-negatives")) {
    const std::filesystem::path specFile = flags.text("--more-negatives");
    const int frames = static_cast<int>(flags.integer("--more-negatives-frames"));
    const int rounds = static_cast<int>(flags.integer("--more-negatives-rounds"));
    const std::filesystem::path moreDir = dir / "more-negatives";
    const std::filesystem::path derived = moreDir / "spec.json";
    const std::string text = moreNegativesSpec(specFile, frames).dump(2) + "\n";
    // The rounds already rendered here came from this spec and frame count, or
    // the cascade would mix two bootstrappings.
    if (std::filesystem::exists(derived) && readFile(derived) != text)
      throwInputError(derived.string(), "",
                      "this directory's --more-negatives rounds were rendered from another spec or "
                      "--more-negatives-frames: use the same flags to resume, or a new -data "
                      "directory");
    std::filesystem::create_directories(moreDir);
    if (!std::filesystem::exists(derived)) writeFileAtomic(derived, text);
    const std::uint64_t seed = p.projmark.seed;
    const std::string threads = std::to_string(flags.integer("-numThreads"));
    cb.moreBackgrounds = [=](int round) -> std::vector<cv::Mat> {
      if (round > rounds) {
        log("more negatives: the " + std::to_string(rounds) +
            " rounds of --more-negatives-rounds are used up");
        return {};
      }
      const std::filesystem::path out = moreDir / ("round-" + std::to_string(round));
      const std::filesystem::path roundLog = moreDir / ("round-" + std::to_string(round) + ".log");
      const bool complete = std::filesystem::exists(out / "manifest.json");
      const std::uint64_t roundSeed = moreNegativesSeed(seed, round);
      const auto t0 = std::chrono::steady_clock::now();
      // The same executable (not the file it names), as `projmark experiment`
      // runs its steps: the trainer links no generator. generate resumes a
      // round a killed run left half done and only checks a complete one.
      const std::vector<std::string> args = {
          "generate",   derived.string(), "-o",
          out.string(), "--seed",         std::to_string(roundSeed),
          "--threads",  threads,          "--quiet"};
      const int rc = runSubprocess("/proc/self/exe", "projmark", args, roundLog);
      if (rc != 0) {
        const std::string msg = "--more-negatives round " + std::to_string(round) +
                                ": projmark generate " + derived.string() + " exited with " +
                                std::to_string(rc) + "; log " + roundLog.string() + ":\n" +
                                tailOfFile(roundLog, 8);
        if (rc == kExitBadInput) throw InputError(msg);
        throw std::runtime_error(msg);
      }
      // Any centred crops of the round's frames, then its whole frames.
      const std::vector<cv::Mat> images =
          readBackgroundImages(roundBackgrounds(out, frames), out / "train" / "bg.txt");
      const double secs =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const cv::Mat& frame = images.back();
      log("more negatives round " + std::to_string(round) + ": " + std::to_string(frames) +
          " frames" +
          (images.size() > static_cast<std::size_t>(frames)
               ? " + " + std::to_string(images.size() - frames) + " centred crops"
               : std::string()) +
          " " + (complete ? "reused from " : "rendered into ") + out.string() + " (seed " +
          std::to_string(roundSeed) + ", " + std::to_string(frame.cols) + "x" +
          std::to_string(frame.rows) + ", " + std::to_string(secs) + " s)");
      return images;
    };
  }
  cb.weak = [&](int, const trainer::StageProgress& pr) {
    if (quiet) return;
    char line[96];
    std::snprintf(line, sizeof line, "|%4d|%9.6g|%9.6g|", pr.weakCount, pr.hitRate, pr.falseAlarm);
    if (pr.weakCount == 1)
      std::cout
          << "+----+---------+---------+\n|  N |    HR   |    FA   |\n+----+---------+---------+\n";
    std::cout << line << std::endl;
  };
  cb.stageDone = [&](const trainer::StageReport& rep, const std::vector<trainer::Stage>& stages) {
    trainer::writeStage(dir / ("stage" + std::to_string(rep.index) + ".xml"), stages.back(),
                        rep.index);
    trainer::writeCascade(dir / "cascade.xml", {p, stages}, format);
  };
  const auto t0 = std::chrono::steady_clock::now();
  trainer::TrainResult r =
      trainer::trainCascade(positives, backgrounds, p, options, std::move(done), cb);
  if (r.stages.empty()) {
    std::cerr << "error: no stage trained: " << r.message << "\n";
    return kExitFailure;
  }
  trainer::writeCascade(dir / "cascade.xml", {p, r.stages}, format);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cerr << (r.reason == trainer::StopReason::Completed ? "" : "stopped early: ") << r.message
            << "\n";
  std::cout << "wrote " << (dir / "cascade.xml").string() << " (" << r.stages.size() << " stages, "
            << trainer::stopReasonName(r.reason) << ", " << secs << " s)" << std::endl;
  return kExitOk;
}

}  // namespace projmark
