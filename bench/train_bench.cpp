// bench_train: the trainer on the paper's configuration (Table 2 "Full":
// mode ALL, maxFalseAlarmRate 0.5, 17 stages, minHitRate 0.995, 1000
// positives, 1000 negatives, 24x24, GAB stumps). Reports wall time, peak RSS
// (VmHWM) and per stage the weak classifiers and the time split into negative
// mining, feature precalculation and boosting, plus two figures comparable
// with opencv_traincascade's (17 s to precalculate 261,600 ALL features of
// 1,500 windows; 6 s per weak classifier; 3.1 GB peak):
//   - precalc: the feature matrix of 1,500 windows x 261,600 features, timed
//     against a baseline in the same run: the same values by the detector's
//     per-window CompiledFeature::eval, one thread, on a slice of the features
//     (extrapolated);
//   - seconds per weak classifier: boosting time without precalc / weak count.
//
//   bench_train [--dataset DIR] [--bg FILE] [--stages N] [--threads N]
//               [--backgrounds N] [--out DIR] [--compare-thresholds] [--precalc-only]
//               [--feature-type HAAR|LBP] [--neg-sampling dense|traincascade]
//               [--compare-features] [--num-pos N] [--num-neg N] [--num-stages N]
//               [--test-coco FILE] [--write-drawn DIR] [--score-cascade XML]
//               [--exact-candidates K]
//
// --feature-type LBP trains multi-block LBP features instead (the precalc
// figure and --compare-thresholds are Haar's and are skipped); --neg-sampling
// as `projmark train`'s. --compare-features trains HAAR and then LBP on the
// same data, each in its own child process (so each has its own peak RSS),
// and prints one row per feature type (wall, CPU, peak RSS, recall,
// precision) and the LBP / HAAR ratios. --num-pos/--num-neg/--num-stages
// replace the paper's 1000/1000/17 (e.g. the demo's 150/300/8 for a brief
// run). Recall and precision: on 20 unseen drawn scenes for drawn data; for
// --dataset DIR on DIR/test/annotations.json (or --test-coco FILE) with
// `projmark eval`'s defaults (containment rule, detectMultiScale(1.1, 3)).
// --out DIR writes DIR/cascade.xml (for `projmark eval`); --bg takes the
// background list from another dataset; --compare-thresholds trains stage 0
// twice on the same samples, with thresholds refined exactly and with the
// 256-bin boundaries, and prints the training error per weak classifier.
// --write-drawn DIR writes the drawn training data as files (DIR/positives.vec,
// DIR/bg/NNN.png, DIR/bg.txt, paths relative to DIR) for another trainer (e.g.
// opencv_traincascade run in DIR) and exits; --score-cascade XML scores any
// cascade on the drawn test scenes exactly as a drawn run scores its own.
// --exact-candidates K re-scores the K features with the best 256-bin gains
// exactly at every split and takes the best (StageParams::exactCandidates):
// what the binned feature choice costs against traincascade's exact search.
//
// Data: drawn markers (trainer/drawn_markers.h) by default; --dataset takes a
// `projmark generate` directory (DIR/train/positives.vec or DIR/positives.vec,
// DIR/train/bg.txt or DIR/bg.txt). --stages limits how many stages this run
// trains (the false alarm target still derives from 17), for a brief run.
#include <sys/resource.h>
#include <sys/wait.h>
#include <tbb/global_control.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <thread>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/objdetect.hpp>

#include "core/coco.h"
#include "core/error.h"
#include "core/vec_file.h"
#include "eval/detector.h"
#include "eval/metrics.h"
#include "trainer/drawn_markers.h"
#include "trainer/train.h"

using namespace projmark;
using namespace projmark::trainer;
namespace fs = std::filesystem;

namespace {

// Peak resident set (VmHWM of /proc/self/status), MiB.
double peakRssMiB() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;  // KiB on Linux
}

double clockSeconds(clockid_t id) {
  timespec t{};
  clock_gettime(id, &t);
  return t.tv_sec + t.tv_nsec * 1e-9;
}

double since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// The precalc figure: 1,500 windows (1,000 positives + 500 background crops)
// x every ALL feature of 24x24, as a stage computes it, against the per-window
// evaluation of a slice of the features on one thread.
void benchPrecalc(const std::vector<cv::Mat>& pos, const std::vector<cv::Mat>& bgs) {
  const cv::Size win(24, 24);
  SampleSet set(win);
  for (int i = 0; i < 1000 && i < static_cast<int>(pos.size()); ++i) set.add(pos[i], 1);
  for (int k = 0; set.size() < 1500 && !bgs.empty(); ++k) {
    const cv::Mat& b = bgs[k % bgs.size()];
    if (b.cols < 24 || b.rows < 24) continue;
    const int x = (k * 7919) % (b.cols - 23), y = (k * 104729) % (b.rows - 23);
    set.add(b(cv::Rect(x, y, 24, 24)).clone(), -1);
  }
  std::vector<CompiledFeature> compiled;
  for (const HaarFeature& f : enumerateHaarFeatures(win, HaarMode::All))
    compiled.push_back(compileFeature(f, 25));
  FeatureMatrix m;
  m.compute(set, compiled, std::size_t{1} << 31);  // first call allocates
  // Wall time and CPU time (all threads): on a shared machine the CPU time
  // divided by the cores is what a quiet machine's wall time would be.
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = clockSeconds(CLOCK_PROCESS_CPUTIME_ID);
  m.compute(set, compiled, std::size_t{1} << 31);
  const double ours = since(t0);
  const double oursCpu = clockSeconds(CLOCK_PROCESS_CPUTIME_ID) - c0;
  const int slice = 8192;
  std::vector<float> v(set.size());
  const double c1 = clockSeconds(CLOCK_THREAD_CPUTIME_ID);
  double sink = 0;
  for (int f = 0; f < slice; ++f) {
    for (int i = 0; i < set.size(); ++i) v[i] = set.value(compiled[f], i);
    sink += v[f % v.size()];
  }
  const double naive =
      (clockSeconds(CLOCK_THREAD_CPUTIME_ID) - c1) * static_cast<double>(compiled.size()) / slice;
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  std::printf(
      "precalc: %d windows x %zu features: wall %.3f s, CPU %.3f s (%.2f CPU-ns per value, "
      "values + quantisation); baseline in the same run, per-window eval on 1 thread, values "
      "only: CPU %.3f s -> %.2fx less CPU; vs the reference 17 s: %.1fx by wall, %.1fx by "
      "CPU / %u cores (checksum %g)\n",
      set.size(), compiled.size(), ours, oursCpu,
      oursCpu * 1e9 / (double(set.size()) * compiled.size()), naive, naive / oursCpu, 17.0 / ours,
      17.0 / (oursCpu / cores), cores, sink);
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

struct Args {
  std::string dataset, bgList, outDir, testCoco, writeDrawn, scoreCascade;
  bool compareThresholds = false, precalcOnly = false, compareFeatures = false;
  std::string featureType = "HAAR", negSampling = "dense";
  int stages = -1, threads = 0, numBackgrounds = 40;
  int numPos = 1000, numNeg = 1000, numStages = 17;
  int exactCandidates = 0;
};

// What one training run reports to --compare-features (a plain struct: it
// crosses a pipe from the child process).
struct RunSummary {
  double wallSeconds = 0, cpuSeconds = 0, peakMiB = 0;
  int stages = 0, weak = 0;
  int scores = 0;            // valid entries of score[]
  double cover[2] = {0, 0};  // drawn: the minCover of score[k]; rendered: 0
  int tp[2] = {0, 0}, fp[2] = {0, 0}, fn[2] = {0, 0};
};

double ratio(int a, int b) {
  return a + b ? double(a) / (a + b) : 0.0;
}

int runOne(const Args& a, RunSummary& summary);
int compareFeatures(Args a);
int writeDrawn(const Args& a);
int scoreCascadeFile(const std::string& xml, RunSummary& summary);

// The drawn training data: 1,100 positives (room for the stages' rejections
// at numPos 1000) and `backgrounds` cluttered 816 x 544 frames.
void drawTrainingData(int backgrounds, std::vector<cv::Mat>& pos, std::vector<cv::Mat>& bgs) {
  for (int i = 0; i < 1100; ++i) pos.push_back(drawPositive(DrawnShape::Square, {24, 24}, 1, i));
  for (int i = 0; i < backgrounds; ++i)
    bgs.push_back(drawBackground(DrawnShape::Square, {816, 544}, 2, i));
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  std::string& dataset = a.dataset;
  std::string &bgList = a.bgList, &outDir = a.outDir;
  bool &compareThresholds = a.compareThresholds, &precalcOnly = a.precalcOnly;
  std::string &featureType = a.featureType, &negSampling = a.negSampling;
  int &stages = a.stages, &threads = a.threads, &numBackgrounds = a.numBackgrounds;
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
    else if (!std::strcmp(argv[i], "--bg"))
      bgList = next("--bg");
    else if (!std::strcmp(argv[i], "--out"))
      outDir = next("--out");
    else if (!std::strcmp(argv[i], "--compare-thresholds"))
      compareThresholds = true;
    else if (!std::strcmp(argv[i], "--precalc-only"))
      precalcOnly = true;
    else if (!std::strcmp(argv[i], "--feature-type"))
      featureType = next("--feature-type");
    else if (!std::strcmp(argv[i], "--neg-sampling"))
      negSampling = next("--neg-sampling");
    else if (!std::strcmp(argv[i], "--compare-features"))
      a.compareFeatures = true;
    else if (!std::strcmp(argv[i], "--num-pos"))
      a.numPos = std::stoi(next("--num-pos"));
    else if (!std::strcmp(argv[i], "--num-neg"))
      a.numNeg = std::stoi(next("--num-neg"));
    else if (!std::strcmp(argv[i], "--num-stages"))
      a.numStages = std::stoi(next("--num-stages"));
    else if (!std::strcmp(argv[i], "--test-coco"))
      a.testCoco = next("--test-coco");
    else if (!std::strcmp(argv[i], "--write-drawn"))
      a.writeDrawn = next("--write-drawn");
    else if (!std::strcmp(argv[i], "--score-cascade"))
      a.scoreCascade = next("--score-cascade");
    else if (!std::strcmp(argv[i], "--exact-candidates"))
      a.exactCandidates = std::stoi(next("--exact-candidates"));
    else {
      std::fprintf(stderr,
                   "usage: bench_train [--dataset DIR] [--bg FILE] [--stages N] [--threads N] "
                   "[--backgrounds N] [--out DIR] [--compare-thresholds] [--precalc-only] "
                   "[--feature-type HAAR|LBP] [--neg-sampling dense|traincascade] "
                   "[--compare-features] [--num-pos N] [--num-neg N] [--num-stages N] "
                   "[--test-coco FILE] [--write-drawn DIR] [--score-cascade XML] "
                   "[--exact-candidates K]\n");
      return 2;
    }
  }
  if (a.numPos < 1 || a.numNeg < 1 || a.numStages < 1) {
    std::fprintf(stderr, "error: --num-pos, --num-neg and --num-stages must be >= 1\n");
    return 2;
  }
  if (!a.writeDrawn.empty()) return writeDrawn(a);
  if (!a.scoreCascade.empty()) {
    RunSummary summary;
    return scoreCascadeFile(a.scoreCascade, summary);
  }
  if (a.compareFeatures) return compareFeatures(a);
  RunSummary summary;
  return runOne(a, summary);
}

namespace {

// Trains HAAR, then LBP, each in a child process of its own: both see the
// same data (drawn or read the same way), and VmHWM is each run's own peak.
int compareFeatures(Args a) {
  if (!a.outDir.empty()) {
    std::fprintf(stderr, "error: --compare-features writes no cascade; drop --out\n");
    return 2;
  }
  std::fflush(stdout);
  const char* types[2] = {"HAAR", "LBP"};
  RunSummary rows[2];
  for (int k = 0; k < 2; ++k) {
    int fd[2];
    if (pipe(fd) != 0) {
      std::perror("pipe");
      return 1;
    }
    const pid_t pid = fork();
    if (pid < 0) {
      std::perror("fork");
      return 1;
    }
    if (pid == 0) {
      close(fd[0]);
      Args c = a;  // keeps compareFeatures: no precalc figure in the rows' peak RSS
      c.featureType = types[k];
      c.compareThresholds = false;
      c.precalcOnly = false;
      std::printf("== %s\n", types[k]);
      RunSummary s;
      const int rc = runOne(c, s);
      std::fflush(stdout);
      if (rc == 0 && write(fd[1], &s, sizeof s) != static_cast<ssize_t>(sizeof s)) _exit(1);
      close(fd[1]);
      _exit(rc);
    }
    close(fd[1]);
    const ssize_t got = read(fd[0], &rows[k], sizeof rows[k]);
    close(fd[0]);
    int status = 0;
    waitpid(pid, &status, 0);
    if (got != static_cast<ssize_t>(sizeof rows[k]) || !WIFEXITED(status) ||
        WEXITSTATUS(status) != 0) {
      std::fprintf(stderr, "error: the %s run failed\n", types[k]);
      return 1;
    }
  }
  std::printf(
      "\ncompare-features (%s, %s negatives, numPos %d, numNeg %d, numStages %d):\n"
      "| features | stages | weak | wall s | CPU s | peak RSS MiB | recall | precision | TP FP FN "
      "|\n|---|---:|---:|---:|---:|---:|---:|---:|---|\n",
      a.dataset.empty() ? "drawn squares" : a.dataset.c_str(), a.negSampling.c_str(), a.numPos,
      a.numNeg, a.numStages);
  for (int k = 0; k < 2; ++k) {
    const RunSummary& r = rows[k];
    for (int j = 0; j < std::max(1, r.scores); ++j) {
      std::string label = types[k];
      if (r.cover[j] > 0) label += " (minCover " + formatNumber(r.cover[j]) + ")";
      std::printf("| %s | %d | %d | %.1f | %.1f | %.0f | %.3f | %.3f | %d %d %d |\n", label.c_str(),
                  r.stages, r.weak, r.wallSeconds, r.cpuSeconds, r.peakMiB, ratio(r.tp[j], r.fn[j]),
                  ratio(r.tp[j], r.fp[j]), r.tp[j], r.fp[j], r.fn[j]);
    }
  }
  const RunSummary &h = rows[0], &l = rows[1];
  std::printf("LBP / HAAR: wall %.3f, CPU %.3f, peak RSS %.3f, weak classifiers %.3f\n",
              h.wallSeconds > 0 ? l.wallSeconds / h.wallSeconds : 0.0,
              h.cpuSeconds > 0 ? l.cpuSeconds / h.cpuSeconds : 0.0,
              h.peakMiB > 0 ? l.peakMiB / h.peakMiB : 0.0, h.weak ? double(l.weak) / h.weak : 0.0);
  return 0;
}

// Recall and precision of `xml` on a COCO test set, as `projmark eval`
// scores by default (containment rule, detectMultiScale(1.1, 3)).
Counts scoreOnCoco(const fs::path& xml, const fs::path& coco) {
  CocoDataset d = readCoco(coco);
  CascadeDetector det(xml, DetectorOptions{});
  const std::int64_t category = d.categories.empty() ? 1 : d.categories.front().id;
  std::vector<Detection> found = detectDataset(det, d, category);
  return accumulate(matchDataset(d, found, ContainmentRule{})).overall;
}

// Recall / precision on the 20 unseen drawn test scenes (120 markers) through
// cv::CascadeClassifier, at minCover 0.4 and 0.25.
void scoreDrawn(cv::CascadeClassifier& det, RunSummary& summary) {
  // minCover 0.4 asks for boxes tighter than the training window (its
  // cover is 0.36); 0.25 accepts boxes up to 1.2x its side (LBP's run larger).
  DetectionScore total, loose;
  for (int k = 0; k < 20; ++k) {
    DrawnScene sc = drawScene(DrawnShape::Square, {640, 480}, 6, 16, 60, 3, k);
    std::vector<cv::Rect> found;
    det.detectMultiScale(sc.image, found, 1.1, 3, 0, {24, 24});
    for (auto [score, cover] : {std::pair{&total, 0.4}, std::pair{&loose, 0.25}}) {
      DetectionScore s = scoreDetections(sc.markers, found, cover);
      score->truePositives += s.truePositives;
      score->falsePositives += s.falsePositives;
      score->falseNegatives += s.falseNegatives;
    }
  }
  int k = 0;
  for (auto [score, cover] : {std::pair{&total, 0.4}, std::pair{&loose, 0.25}}) {
    std::printf(
        "drawn test scenes (minCover %.2f): recall %.3f, precision %.3f (TP %d FP %d FN %d)\n",
        cover, score->recall(), score->precision(), score->truePositives, score->falsePositives,
        score->falseNegatives);
    summary.cover[k] = cover;
    summary.tp[k] = score->truePositives;
    summary.fp[k] = score->falsePositives;
    summary.fn[k] = score->falseNegatives;
    summary.scores = ++k;
  }
}

int scoreCascadeFile(const std::string& xml, RunSummary& summary) {
  cv::CascadeClassifier det;
  if (!fs::exists(xml) || !det.load(xml)) {
    std::fprintf(stderr, "error: --score-cascade %s: not a cascade cv::CascadeClassifier loads\n",
                 xml.c_str());
    return 2;
  }
  std::printf("cascade: %s\n", xml.c_str());
  scoreDrawn(det, summary);
  return 0;
}

int writeDrawn(const Args& a) {
  std::vector<cv::Mat> pos, bgs;
  drawTrainingData(a.numBackgrounds, pos, bgs);
  const fs::path dir = a.writeDrawn;
  fs::create_directories(dir / "bg");
  writeVecFile(dir / "positives.vec", pos);
  std::vector<fs::path> images;
  for (std::size_t i = 0; i < bgs.size(); ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "%03zu.png", i);
    images.push_back(dir / "bg" / name);
    if (!cv::imwrite(images.back().string(), bgs[i])) {
      std::fprintf(stderr, "error: --write-drawn: cannot write %s\n", images.back().c_str());
      return 1;
    }
  }
  writeBackgroundList(dir / "bg.txt", images);
  std::printf("wrote %s: positives.vec (%zu drawn positives, 24x24), bg.txt (%zu backgrounds)\n",
              dir.c_str(), pos.size(), bgs.size());
  return 0;
}

int runOne(const Args& a, RunSummary& summary) {
  const std::string &dataset = a.dataset, &bgList = a.bgList, &outDir = a.outDir;
  const bool compareThresholds = a.compareThresholds, precalcOnly = a.precalcOnly;
  const std::string &featureType = a.featureType, &negSampling = a.negSampling;
  const int stages = a.stages, threads = a.threads, numBackgrounds = a.numBackgrounds;
  std::optional<tbb::global_control> limit;
  if (threads > 0) limit.emplace(tbb::global_control::max_allowed_parallelism, threads);

  CascadeParams p;
  p.window = {24, 24};
  p.mode = HaarMode::All;
  p.stage.maxFalseAlarm = 0.5;
  p.stage.minHitRate = 0.995;
  p.stage.exactCandidates = a.exactCandidates;
  p.projmark.numPos = a.numPos;
  p.projmark.numNeg = a.numNeg;
  try {
    p.featureType = parseFeatureType(featureType, "", "--feature-type");
    p.projmark.negSampling = parseNegSampling(negSampling, "", "--neg-sampling");
  } catch (const InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
  const bool lbp = p.featureType == FeatureType::Lbp;
  TrainOptions o;
  o.numStages = a.numStages;
  o.maxNewStages = stages;

  const auto t0 = std::chrono::steady_clock::now();
  std::vector<cv::Mat> pos, bgs;
  if (!dataset.empty()) {
    pos = readVecFile(pick(dataset, "train/positives.vec", "positives.vec"), 24, 24);
    const fs::path list =
        bgList.empty() ? pick(dataset, "train/bg.txt", "bg.txt") : fs::path(bgList);
    for (const auto& f : readBackgroundList(list))
      bgs.push_back(cv::imread(f.string(), cv::IMREAD_GRAYSCALE));
  } else {
    drawTrainingData(numBackgrounds, pos, bgs);
  }
  const double loadSeconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf(
      "data: %s, %zu positives, %zu backgrounds (%.1f s to load/draw); %s features, %s "
      "negatives\n",
      dataset.empty() ? "drawn squares" : dataset.c_str(), pos.size(), bgs.size(), loadSeconds,
      featureType.c_str(), negSampling.c_str());

  if (compareThresholds && !lbp) {
    // Stage 0's samples: the first 1000 positives, 1000 background crops.
    SampleSet set(p.window);
    for (int i = 0; i < 1000 && i < static_cast<int>(pos.size()); ++i) set.add(pos[i], 1);
    for (int k = 0; set.size() < 2000; ++k) {
      const cv::Mat& b = bgs[k % bgs.size()];
      const int x = (k * 7919) % (b.cols - 23), y = (k * 104729) % (b.rows - 23);
      set.add(b(cv::Rect(x, y, 24, 24)).clone(), -1);
    }
    std::vector<CompiledFeature> compiled;
    for (const HaarFeature& f : enumerateHaarFeatures(p.window, p.mode))
      compiled.push_back(compileFeature(f, 25));
    StageParams sp = p.stage;
    sp.maxFalseAlarm = -1;  // a fixed number of weak classifiers for both
    sp.maxWeakCount = 20;
    StageTrace exact, binned;
    FeatureMatrix m;
    trainStage(set, compiled, sp, &exact, {}, &m);
    sp.exactThresholds = false;
    trainStage(set, compiled, sp, &binned, {}, &m);
    std::printf(
        "thresholds (stage 0 samples, GAB stumps): weak | weighted error exact / binned | "
        "training error of the stage exact / binned\n");
    for (std::size_t k = 0; k < exact.weightedError.size() && k < binned.weightedError.size(); ++k)
      std::printf("  %2zu | %.5f / %.5f | %.4f / %.4f\n", k + 1, exact.weightedError[k],
                  binned.weightedError[k], exact.trainingError[k], binned.trainingError[k]);
  }
  // Not in --compare-features: its 1,500 x 261,600 matrix would be the HAAR
  // row's peak RSS instead of the training's.
  if (!lbp && !a.compareFeatures) {
    benchPrecalc(pos, bgs);
    std::printf("peak RSS after the precalc figure: %.0f MiB\n", peakRssMiB());
  }
  if (precalcOnly) return 0;

  TrainCallbacks cb;
  double boostNoPrecalc = 0, precalcTotal = 0, lastCpu = cpuSeconds();
  int weakTotal = 0;
  // CPU and wall time between consecutive weak classifiers of a stage: one
  // boosting round (split search over all features + weight update) alone.
  double weakCpu = 0, weakWall = 0, prevCpu = 0;
  int weakRounds = 0;
  auto prevWall = std::chrono::steady_clock::now();
  cb.weak = [&](int, const StageProgress& pr) {
    const double c = cpuSeconds();
    const auto w = std::chrono::steady_clock::now();
    if (pr.weakCount > 1) {
      weakCpu += c - prevCpu;
      weakWall += std::chrono::duration<double>(w - prevWall).count();
      ++weakRounds;
    }
    prevCpu = c;
    prevWall = w;
  };
  cb.stageDone = [&](const StageReport& r, const std::vector<Stage>&) {
    const double boost = r.boostSeconds - r.precalcSeconds;
    boostNoPrecalc += boost;
    precalcTotal += r.precalcSeconds;
    weakTotal += r.weakCount;
    std::printf(
        "stage %2d: %3d weak, HR %.4f FA %.4f, acceptance %.3g, %.2f s (mining %.2f, precalc "
        "%.2f, boosting %.2f = %.3f s/weak), CPU %.1f s, peak RSS %.0f MiB\n",
        r.index, r.weakCount, r.hitRate, r.falseAlarm, r.acceptanceRatio, r.seconds,
        r.miningSeconds, r.precalcSeconds, boost, r.weakCount ? boost / r.weakCount : 0.0,
        cpuSeconds() - lastCpu, peakRssMiB());
    lastCpu = cpuSeconds();
    std::fflush(stdout);
  };
  const auto t1 = std::chrono::steady_clock::now();
  const double cpu1 = cpuSeconds();
  TrainResult r = trainCascade(pos, bgs, p, o, {}, cb);
  const double trainSeconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  int weak = 0;
  for (const Stage& s : r.stages) weak += static_cast<int>(s.weak.size());
  summary.wallSeconds = trainSeconds;
  summary.cpuSeconds = cpuSeconds() - cpu1;
  summary.peakMiB = peakRssMiB();
  summary.stages = static_cast<int>(r.stages.size());
  summary.weak = weak;
  std::printf("result: %zu stages, %d weak classifiers, %s: %s\n", r.stages.size(), weak,
              std::string(stopReasonName(r.reason)).c_str(), r.message.c_str());
  std::printf(
      "wall %.2f s training, %.2f s per weak classifier overall, peak RSS %.0f MiB, CPU %.1f s\n",
      trainSeconds, weak ? trainSeconds / weak : 0.0, peakRssMiB(), cpuSeconds());
  // The reference figures are Haar ALL's; an LBP run prints its own times only.
  if (weakTotal > 0 && !lbp)
    std::printf(
        "vs opencv_traincascade's reference (6 s per weak classifier, 3.1 GB): %.3f s per weak "
        "classifier in boosting = %.1fx faster; precalc %.2f s per stage of %d+%d windows; peak "
        "%.0f MiB = %.2f of 3.1 GB\n",
        boostNoPrecalc / weakTotal, 6.0 / (boostNoPrecalc / weakTotal),
        precalcTotal / r.reports.size(), p.projmark.numPos, p.projmark.numNeg, peakRssMiB(),
        peakRssMiB() / (3.1 * 1024));
  if (weakRounds > 0 && lbp)
    std::printf("one boosting round (%d rounds): wall %.3f s, CPU %.3f s\n", weakRounds,
                weakWall / weakRounds, weakCpu / weakRounds);
  if (weakRounds > 0 && !lbp) {
    const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
    std::printf(
        "one boosting round (2nd and later weak classifiers of a stage, %d rounds): wall %.3f s, "
        "CPU %.3f s; vs the reference 6 s: %.1fx by wall, %.1fx by CPU / %u cores\n",
        weakRounds, weakWall / weakRounds, weakCpu / weakRounds, 6.0 / (weakWall / weakRounds),
        6.0 / (weakCpu / weakRounds / cores), cores);
  }
  if (!outDir.empty() && !r.stages.empty()) {
    fs::create_directories(outDir);
    writeCascade(fs::path(outDir) / "cascade.xml", {p, r.stages});
    std::printf("wrote %s\n", (fs::path(outDir) / "cascade.xml").c_str());
  }

  if (dataset.empty() && !r.stages.empty()) {
    const fs::path xml =
        fs::temp_directory_path() / ("bench_train_" + std::to_string(::getpid()) + ".xml");
    writeCascade(xml, {p, r.stages});
    cv::CascadeClassifier det(xml.string());
    fs::remove(xml);
    scoreDrawn(det, summary);
  }
  const fs::path testCoco = !a.testCoco.empty() ? fs::path(a.testCoco)
                            : !dataset.empty()  ? fs::path(dataset) / "test/annotations.json"
                                                : fs::path();
  if (!testCoco.empty() && fs::exists(testCoco) && !r.stages.empty()) {
    const fs::path xml =
        fs::temp_directory_path() / ("bench_train_" + std::to_string(::getpid()) + ".xml");
    writeCascade(xml, {p, r.stages});
    Counts c;
    try {
      c = scoreOnCoco(xml, testCoco);
    } catch (const InputError& e) {
      fs::remove(xml);
      std::fprintf(stderr, "error: %s\n", e.what());
      return 2;
    }
    fs::remove(xml);
    std::printf(
        "%s (projmark eval's containment rule, detectMultiScale(1.1, 3)): recall %.3f, "
        "precision %.3f (TP %lld FP %lld FN %lld)\n",
        testCoco.c_str(), c.recall().value_or(0), c.precision().value_or(0),
        static_cast<long long>(c.tp), static_cast<long long>(c.fp), static_cast<long long>(c.fn));
    summary.scores = 1;
    summary.tp[0] = static_cast<int>(c.tp);
    summary.fp[0] = static_cast<int>(c.fp);
    summary.fn[0] = static_cast<int>(c.fn);
  }
  return 0;
}

}  // namespace
