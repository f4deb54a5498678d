// bench_train: the trainer on the paper's configuration (Table 2 "Full":
// mode ALL, maxFalseAlarmRate 0.5, 17 stages, minHitRate 0.995, 1000
// positives, 1000 negatives, 24x24, GAB stumps). Reports wall time, peak RSS
// (getrusage) and the time per stage (negative mining vs boosting, which
// includes the feature precalculation).
//
//   bench_train [--dataset DIR] [--stages N] [--threads N] [--backgrounds N]
//
// Data: drawn markers (trainer/drawn_markers.h) by default; --dataset takes a
// `projmark generate` directory (DIR/train/positives.vec or DIR/positives.vec,
// DIR/train/bg.txt or DIR/bg.txt). --stages limits how many stages this run
// trains (the false alarm target still derives from 17), for a brief run.
#include <sys/resource.h>
#include <tbb/global_control.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>
#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/objdetect.hpp>

#include "core/vec_file.h"
#include "trainer/drawn_markers.h"
#include "trainer/train.h"

using namespace projmark;
using namespace projmark::trainer;
namespace fs = std::filesystem;

namespace {

double peakRssMiB() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;  // ru_maxrss is in KiB on Linux
}

fs::path pick(const fs::path& dir, const char* a, const char* b) {
  return fs::exists(dir / a) ? dir / a : dir / b;
}

// CPU seconds of the process so far (user + system): on a shared machine a
// fairer figure than wall time.
double cpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_utime.tv_usec * 1e-6 + u.ru_stime.tv_sec +
         u.ru_stime.tv_usec * 1e-6;
}

}  // namespace

int main(int argc, char** argv) {
  std::string dataset;
  int stages = -1, threads = 0, numBackgrounds = 40;
  for (int i = 1; i < argc; ++i) {
    auto next = [&](const char* name) {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "error: %s needs a value\n", name);
        std::exit(2);
      }
      return std::string(argv[++i]);
    };
    if (!std::strcmp(argv[i], "--dataset"))
      dataset = next("--dataset");
    else if (!std::strcmp(argv[i], "--stages"))
      stages = std::stoi(next("--stages"));
    else if (!std::strcmp(argv[i], "--threads"))
      threads = std::stoi(next("--threads"));
    else if (!std::strcmp(argv[i], "--backgrounds"))
      numBackgrounds = std::stoi(next("--backgrounds"));
    else {
      std::fprintf(
          stderr,
          "usage: bench_train [--dataset DIR] [--stages N] [--threads N] [--backgrounds N]\n");
      return 2;
    }
  }
  std::optional<tbb::global_control> limit;
  if (threads > 0) limit.emplace(tbb::global_control::max_allowed_parallelism, threads);

  CascadeParams p;
  p.window = {24, 24};
  p.mode = HaarMode::All;
  p.stage.maxFalseAlarm = 0.5;
  p.stage.minHitRate = 0.995;
  p.projmark.numPos = 1000;
  p.projmark.numNeg = 1000;
  TrainOptions o;
  o.numStages = 17;
  o.maxNewStages = stages;

  const auto t0 = std::chrono::steady_clock::now();
  std::vector<cv::Mat> pos, bgs;
  if (!dataset.empty()) {
    pos = readVecFile(pick(dataset, "train/positives.vec", "positives.vec"), 24, 24);
    for (const auto& f : readBackgroundList(pick(dataset, "train/bg.txt", "bg.txt")))
      bgs.push_back(cv::imread(f.string(), cv::IMREAD_GRAYSCALE));
  } else {
    for (int i = 0; i < 1100; ++i) pos.push_back(drawPositive(DrawnShape::Square, {24, 24}, 1, i));
    for (int i = 0; i < numBackgrounds; ++i)
      bgs.push_back(drawBackground(DrawnShape::Square, {816, 544}, 2, i));
  }
  const double loadSeconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("data: %s, %zu positives, %zu backgrounds (%.1f s to load/draw)\n",
              dataset.empty() ? "drawn squares" : dataset.c_str(), pos.size(), bgs.size(),
              loadSeconds);

  TrainCallbacks cb;
  cb.stageDone = [](const StageReport& r, const std::vector<Stage>&) {
    std::printf(
        "stage %2d: %3d weak, HR %.4f FA %.4f, acceptance %.3g, %.2f s (mining %.2f, boosting "
        "%.2f), "
        "peak RSS %.0f MiB, process CPU %.1f s\n",
        r.index, r.weakCount, r.hitRate, r.falseAlarm, r.acceptanceRatio, r.seconds,
        r.miningSeconds, r.boostSeconds, peakRssMiB(), cpuSeconds());
    std::fflush(stdout);
  };
  const auto t1 = std::chrono::steady_clock::now();
  TrainResult r = trainCascade(pos, bgs, p, o, {}, cb);
  const double trainSeconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  int weak = 0;
  for (const Stage& s : r.stages) weak += static_cast<int>(s.weak.size());
  std::printf("result: %zu stages, %d weak classifiers, %s: %s\n", r.stages.size(), weak,
              std::string(stopReasonName(r.reason)).c_str(), r.message.c_str());
  std::printf(
      "wall %.2f s training, %.2f s per weak classifier overall, peak RSS %.0f MiB, CPU %.1f s\n",
      trainSeconds, weak ? trainSeconds / weak : 0.0, peakRssMiB(), cpuSeconds());

  if (dataset.empty() && !r.stages.empty()) {
    // Recall / precision on unseen drawn scenes through cv::CascadeClassifier.
    const fs::path xml =
        fs::temp_directory_path() / ("bench_train_" + std::to_string(::getpid()) + ".xml");
    writeCascade(xml, {p, r.stages});
    cv::CascadeClassifier det(xml.string());
    fs::remove(xml);
    DetectionScore total;
    for (int k = 0; k < 20; ++k) {
      DrawnScene sc = drawScene(DrawnShape::Square, {640, 480}, 6, 16, 60, 3, k);
      std::vector<cv::Rect> found;
      det.detectMultiScale(sc.image, found, 1.1, 3, 0, {24, 24});
      DetectionScore s = scoreDetections(sc.markers, found);
      total.truePositives += s.truePositives;
      total.falsePositives += s.falsePositives;
      total.falseNegatives += s.falseNegatives;
    }
    std::printf("drawn test scenes: recall %.3f, precision %.3f (TP %d FP %d FN %d)\n",
                total.recall(), total.precision(), total.truePositives, total.falsePositives,
                total.falseNegatives);
  }
  return 0;
}
