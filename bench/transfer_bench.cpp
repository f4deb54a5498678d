// bench_transfer: whether a cascade trained only on projmark's rendered data
// transfers. For each shape's Full set (scenes/datasets/SHAPE_full.json), in
// one run:
//   1. generates the dataset into OUT/SHAPE (seed 1, as `projmark generate`;
//      resumable: a complete dataset there is reused, a partial one finished);
//   2. trains the paper's configuration on OUT/SHAPE/train/positives.vec and
//      train/bg.txt (-numStages 17 -w 24 -h 24 -featureType HAAR -mode ALL
//      -minHitRate 0.995 and, from the paper's Table 2 "Full" row of the
//      shape, -maxFalseAlarmRate and -numNeg, with -numPos 90 % of its
//      positives so that the ones the stages drop are in the .vec: square
//      0.5, 900 / 1000; circle 0.4, 450 / 500; cross 0.5, 450 / 1000; coded
//      0.4, 900 / 1000; the other flags at `projmark train`'s defaults) and
//      records per stage the weak classifiers, hit rate, false-alarm rate
//      reached and the backgrounds' acceptance ratio, the stages reached and
//      why it stopped;
//   3. runs the cascade (cv::CascadeClassifier::detectMultiScale, scale 1.1,
//      3 neighbours, min size 24x24) on every image of --photos DIR, a folder
//      of photographs with no marker in them: every detection is a false
//      positive; reports detections per megapixel and the images with any;
//   4. scores the cascade on the dataset's own test set (OUT/SHAPE/test,
//      the paper's containment rule, eval/matching.h): recall, precision and
//      recall per exposure class.
// The photographs are never used for training: the run stops (exit 2) if any
// of them appears in train/bg.txt or train/info.dat.
// Prints the machine, then one Markdown table with the goals beside
// the figures, and writes into OUT: transfer.md (the table and the per-stage
// tables), transfer.csv (one row per shape), transfer_stages.csv,
// transfer_photos.csv (detections per photograph), transfer_acceptance.csv
// (the windows the first k stages accept on the rendered backgrounds and on
// the photographs, k = 0 .. stages) and SHAPE-cascade.xml
// (with --quick: SHAPE-quick for the dataset, transfer-quick* for the files,
// so a smoke run never meets a full run's dataset).
//
//   bench_transfer --photos DIR [--shapes square,circle,cross] [--out DIR]
//                  [--threads T] [--quick] [--variant NAME]
//                  [--more-negatives-rounds R [--more-negatives-frames N]]
//                  [--stretch P] [--neg-transforms N] [--depth-curve]
//
// --depth-curve also scores the cascade cut to each depth 1..N on the test
// set (`projmark eval --depth-curve`, one detection pass per depth): the
// recall a shallower cascade keeps and the precision it gives up, in
// transfer.md and transfer_depth.csv.
//
// --neg-transforms N mines the negatives of every stage from each background
// and its first N - 1 mirror images and turns (trainer/mining.h
// dihedralTransform); the files are then named transfer*-neg-transforms-N.
//
// --stretch P detects on images scaled so that their P-th grey-level
// percentile is 255 (eval/detector.h, not the paper's protocol); the files
// are then named transfer*-stretch.
//
// --more-negatives-rounds R bootstraps hard negatives as `projmark train
// --more-negatives SPEC` does: when a stage's mining runs short, N (8) more
// whole negative frames of the spec are rendered into
// OUT/SHAPE-more-negatives/round-K (seeds from core/more_negatives.h,
// reused when complete), at most R times over the training.
//
// --variant NAME measures scenes/datasets/SHAPE_full_NAME.json instead (e.g.
// clutter: distractors and varied positives), into OUT/SHAPE_NAME and
// transfer-NAME.md.
//
// --quick is a smoke run of the whole pipeline: the first shape only, 200
// positive and 200 negative crops, 4 whole negative frames, one pose of each
// test session at its first tilt, no validation set; 180 positives and 200
// negatives per stage, the first 6 of the 17 stages (the false alarm target
// still that of 17).
//
// Photographs used while developing (the real photographs, not the drawings,
// logos, renders, paintings or synthetic test images, that Debian's opencv-doc
// ships; ela_modified.jpg, a retouched copy of ela_original.jpg, left out):
//   apt-get install -y opencv-doc; mkdir -p /work/photos; cd
//   /usr/share/doc/opencv-doc/examples/data && cp aero1.jpg aero3.jpg
//   aloeL.jpg aloeR.jpg apple.jpg baboon.jpg board.jpg building.jpg
//   butterfly.jpg ela_original.jpg fruits.jpg home.jpg left.jpg right.jpg
//   leuvenA.jpg leuvenB.jpg licenseplate_motion.jpg messi5.jpg orange.jpg
//   pca_test1.jpg squirrel_cls.jpg stuff.jpg text_defocus.jpg text_motion.jpg
//   basketball1.png basketball2.png box.png box_in_scene.png chicky_512.png
//   graf1.png graf3.png rubberwhale1.png rubberwhale2.png smarties.png
//   sudoku.png left0[1-9].jpg left1[1-4].jpg right0[1-9].jpg right1[1-4].jpg
//   /work/photos/
// (61 images, 20.9 MPix; 26 of them the stereo calibration chessboards.)
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/objdetect.hpp>

#include "core/atomic_file.h"
#include "core/cli.h"
#include "core/coco.h"
#include "core/error.h"
#include "core/more_negatives.h"
#include "core/vec_file.h"
#include "eval/detector.h"
#include "eval/matching.h"
#include "eval/metrics.h"
#include "eval/tables.h"
#include "generator/generate.h"
#include "trainer/mining.h"
#include "trainer/train.h"

namespace fs = std::filesystem;
using namespace projmark;

namespace {

// The goals for a Full set trained with the paper's configuration.
constexpr int kGoalStages = 17;
constexpr int kGoalHardStages = 10;        // the first stages whose FA must stay high
constexpr double kGoalStageFa = 0.3;       // at least, in each of them
constexpr double kGoalFpPerMpix = 1.0;     // at most, on the photographs
constexpr double kGoalRecall = 0.95;       // at least, and precision alike
constexpr double kGoalClassRecall = 0.90;  // at least, in every exposure class

double since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

std::string cpuModel() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) {
      auto p = line.find(':');
      if (p != std::string::npos) return line.substr(line.find_first_not_of(' ', p + 1));
    }
  return "unknown CPU";
}

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string cell(const std::optional<double>& v, const char* f = "%.3f") {
  return v ? fmt(f, *v) : "–";
}

std::string csvCell(const std::optional<double>& v) {
  return v ? fmt("%.6g", *v) : "";
}

struct PhotoResult {
  fs::path file;
  int width = 0, height = 0;
  int detections = 0;
};

// The first k stages' acceptance on the rendered backgrounds and on the
// photographs, windows as the trainer mines them (its pyramid and stride, the
// detector's variance check): how much easier the rendered negatives are
// than the world, stage by stage.
struct AcceptancePrefix {
  int stages = 0;
  double rendered = 0, photos = 0;
  double renderedFlat = 0, photosFlat = 0;  // share of windows the variance check skips
};

struct ShapeResult {
  std::string shape;
  double generateSeconds = 0, trainSeconds = 0;
  int itemsRun = 0, itemsSkipped = 0;
  int positives = 0, backgrounds = 0;
  double maxFalseAlarm = 0;  // the training configuration
  int numPos = 0, numNeg = 0;
  std::vector<trainer::StageReport> stages;
  trainer::StopReason reason = trainer::StopReason::Completed;
  std::string stopMessage;
  // The backgrounds' acceptance ratio at the last mining: before the stage
  // that was not trained when training stopped early.
  double lastAcceptanceRatio = 1;
  // Photographs (nullopt: no cascade to run).
  std::optional<double> fpPerMpix;
  int photosWithFp = 0, photoCount = 0;
  std::int64_t photoDetections = 0;
  double photoMpix = 0;
  std::vector<PhotoResult> photos;
  std::vector<AcceptancePrefix> acceptance;  // k = 0 .. stages trained
  int rounds = 0;                            // bootstrapping rounds used
  double moreNegativesSeconds = 0;           // rendering them (part of trainSeconds)
  // Test set.
  std::optional<Metrics> metrics;
  std::vector<DepthPoint> depth;  // --depth-curve: the cascade cut to 1..N stages

  std::optional<double> stageFa(int k) const {
    if (k < static_cast<int>(stages.size())) return stages[k].falseAlarm;
    return std::nullopt;
  }
  std::optional<double> recall() const {
    return metrics ? metrics->overall.recall() : std::nullopt;
  }
  std::optional<double> precision() const {
    return metrics ? metrics->overall.precision() : std::nullopt;
  }
  std::optional<double> classRecall(ExposureClass c) const {
    if (!metrics) return std::nullopt;
    auto it = metrics->byExposure.find(c);
    return it == metrics->byExposure.end() ? std::nullopt : it->second.recall();
  }
};

bool isImageFile(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e == ".jpg" || e == ".jpeg" || e == ".png" || e == ".bmp" || e == ".tif" || e == ".tiff" ||
         e == ".pgm" || e == ".ppm" || e == ".webp";
}

std::vector<fs::path> listPhotos(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && isImageFile(e.path())) out.push_back(fs::canonical(e.path()));
  std::sort(out.begin(), out.end());
  if (out.empty())
    throwInputError(dir.string(), "--photos",
                    "expected image files (.jpg, .png, .bmp, .tif, .pgm, .ppm, .webp), found none");
  return out;
}

// Whether `p` is `dir` or lies below it (both canonical).
bool below(const fs::path& p, const fs::path& dir) {
  auto [d, q] = std::mismatch(dir.begin(), dir.end(), p.begin(), p.end());
  return d == dir.end();
}

// The benchmark must never train on the photographs it measures on.
void assertPhotosNotInTraining(const fs::path& list, const std::vector<fs::path>& trainingImages,
                               const std::set<fs::path>& photos, const fs::path& photoDir) {
  for (const fs::path& img : trainingImages) {
    std::error_code ec;
    const fs::path c = fs::weakly_canonical(img, ec);
    if (photos.count(c) || below(c, photoDir))
      throwInputError(list.string(), "",
                      "training image '" + img.string() + "' is one of the --photos (" +
                          photoDir.string() +
                          "): the photographs are for measuring only, never for training");
  }
}

void reduceForQuickRun(DatasetSpec& s) {
  s.positives.count = 200;
  s.negatives.count = 200;
  s.negatives.fullFrames = std::min(s.negatives.fullFrames, 4);
  s.validation.clear();
  for (FrameSession& t : s.test) {
    t.poses = 1;
    t.tiltDeg.resize(1);
  }
}

// Table 2's "Full" row per shape: stage max. FAR, # pos, # neg.
struct TableTwoRow {
  const char* shape;
  double maxFalseAlarm;
  int positives, negatives;
};
constexpr TableTwoRow kTableTwoFull[] = {
    {"square", 0.5, 1000, 1000},
    {"circle", 0.4, 500, 500},
    {"cross", 0.5, 500, 1000},
    {"coded", 0.4, 1000, 1000},
};

trainer::CascadeParams paperParams(const std::string& shape, bool quick) {
  const TableTwoRow* row = nullptr;
  for (const TableTwoRow& t : kTableTwoFull)
    if (shape == t.shape) row = &t;
  if (!row)
    throwInputError("", "--shapes",
                    "no Table 2 training row for shape '" + shape +
                        "' (expected square, circle, cross or coded)");
  trainer::CascadeParams p;
  p.window = cv::Size(24, 24);
  p.mode = trainer::HaarMode::All;
  p.stage.boost = trainer::BoostType::Gentle;
  p.stage.minHitRate = 0.995;
  p.stage.maxFalseAlarm = row->maxFalseAlarm;
  p.stage.weightTrimRate = 0.95;
  p.stage.maxDepth = 1;
  p.stage.maxWeakCount = 100;
  p.stage.bufferBytes = std::size_t{2048} << 20;  // -precalcValBufSize + -precalcIdxBufSize
  p.projmark.numPos = quick ? 180 : row->positives * 9 / 10;
  p.projmark.numNeg = quick ? 200 : row->negatives;
  return p;
}

// Hard-negative bootstrapping (--more-negatives-rounds): when a stage's
// mining runs short, render `frames` more whole negative frames of the set's
// spec (its negatives only, core/more_negatives.h) into
// OUT/TAG-more-negatives/round-K, at most `rounds` times.
struct Bootstrapping {
  int rounds = 0;  // 0: off
  int frames = 8;
};

// photoImages: the photographs' grey images, in the order of `photos`.
ShapeResult runShape(const std::string& shape, const fs::path& out,
                     const std::vector<fs::path>& photos, const std::vector<cv::Mat>& photoImages,
                     const fs::path& photoDir, int threads, bool quick, const std::string& variant,
                     const Bootstrapping& more, double stretch, int negTransforms,
                     bool depthCurve) {
  ShapeResult r;
  r.shape = shape;
  const std::string stem = shape + "_full" + (variant.empty() ? "" : "_" + variant);
  const fs::path specFile =
      fs::path(PROJMARK_SOURCE_DIR) / "scenes" / "datasets" / (stem + ".json");
  if (!fs::exists(specFile))
    throwInputError(
        specFile.string(), variant.empty() ? "--shapes" : "--variant",
        "no Full set for shape '" + shape + "' (expected scenes/datasets/" + stem + ".json)");
  trainer::CascadeParams params = paperParams(shape, quick);
  params.projmark.negTransforms = negTransforms;
  r.maxFalseAlarm = params.stage.maxFalseAlarm;
  r.numPos = params.projmark.numPos;
  r.numNeg = params.projmark.numNeg;
  DatasetSpec spec = loadDatasetSpec(specFile);
  if (quick) reduceForQuickRun(spec);
  const std::string named = variant.empty() ? shape : shape + "_" + variant;
  const std::string tag = quick ? named + "-quick" : named;
  const fs::path dataDir = out / tag;

  std::printf("== %s: generate %s into %s\n", shape.c_str(), specFile.string().c_str(),
              dataDir.string().c_str());
  std::fflush(stdout);
  {
    GenerateOptions o;
    o.seed = 1;
    o.threads = threads;
    ProgressBar bar(false);
    o.progress = bar.callback();
    const auto t0 = std::chrono::steady_clock::now();
    GenerateReport g = generateDataset(spec, dataDir, o);
    bar.finish();
    r.generateSeconds = since(t0);
    r.itemsRun = g.itemsRun;
    r.itemsSkipped = g.itemsSkipped;
    if (!g.merged)
      throw std::runtime_error(dataDir.string() + ": the dataset is not complete after generating");
    std::printf("%d items generated, %d reused, %.1f s\n", g.itemsRun, g.itemsSkipped,
                r.generateSeconds);
  }

  const fs::path bgList = dataDir / "train" / "bg.txt";
  const fs::path infoList = dataDir / "train" / "info.dat";
  const std::set<fs::path> photoSet(photos.begin(), photos.end());
  const std::vector<fs::path> bgPaths = readBackgroundList(bgList);
  assertPhotosNotInTraining(bgList, bgPaths, photoSet, photoDir);
  std::vector<fs::path> infoPaths;
  for (const InfoEntry& e : readInfoFile(infoList)) infoPaths.push_back(e.image);
  assertPhotosNotInTraining(infoList, infoPaths, photoSet, photoDir);

  const std::vector<cv::Mat> positives =
      readVecFile(dataDir / "train" / "positives.vec", params.window.width, params.window.height);
  const std::vector<cv::Mat> backgrounds = readBackgroundImages(bgPaths, bgList);
  r.positives = static_cast<int>(positives.size());
  r.backgrounds = static_cast<int>(backgrounds.size());
  // A smoke run's 200 planned crops may come out fewer (markers that fall
  // off curved parts): it trains on 90 % of what it got, as a full run does.
  if (quick) {
    params.projmark.numPos = std::min(params.projmark.numPos, r.positives * 9 / 10);
    r.numPos = params.projmark.numPos;
  }
  trainer::TrainOptions topt;
  topt.numStages = kGoalStages;
  // The smoke run stops after 6 stages but keeps the 17-stage false alarm
  // target, so that it stops early where the full run would.
  if (quick) topt.maxNewStages = 6;
  std::printf(
      "== %s: train %d stages%s, ALL, 24x24, %d pos / %d neg per stage, minHitRate 0.995, "
      "maxFalseAlarmRate %.2g (%d positives, %d background images)\n",
      shape.c_str(), topt.numStages, quick ? " (the first 6)" : "", params.projmark.numPos,
      params.projmark.numNeg, params.stage.maxFalseAlarm, r.positives, r.backgrounds);
  std::printf("stage | weak | hit rate | false alarm | acceptance ratio | s\n");
  std::fflush(stdout);
  trainer::TrainCallbacks cb;
  cb.log = [](const std::string& line) { std::printf("  %s\n", line.c_str()); };
  cb.stageDone = [&](const trainer::StageReport& s, const std::vector<trainer::Stage>&) {
    std::printf("%5d | %4d | %8.4f | %11.4g | %16.4g | %.1f\n", s.index, s.weakCount, s.hitRate,
                s.falseAlarm, s.acceptanceRatio, s.seconds);
    std::fflush(stdout);
  };
  if (more.rounds > 0) {
    const fs::path moreDir = out / (tag + "-more-negatives");
    const fs::path derivedFile = moreDir / "spec.json";
    fs::create_directories(moreDir);
    writeFileAtomic(derivedFile, moreNegativesSpec(specFile, more.frames).dump(2) + "\n");
    const DatasetSpec derived = loadDatasetSpec(derivedFile);
    cb.moreBackgrounds = [&, derived, moreDir](int round) -> std::vector<cv::Mat> {
      if (round > more.rounds) return {};
      const fs::path roundDir = moreDir / ("round-" + std::to_string(round));
      GenerateOptions o;
      o.seed = moreNegativesSeed(1, round);
      o.threads = threads;
      const auto t = std::chrono::steady_clock::now();
      const GenerateReport g = generateDataset(derived, roundDir, o);
      if (!g.merged) throw std::runtime_error(roundDir.string() + ": the round is not complete");
      const std::vector<fs::path> list = roundBackgrounds(roundDir, more.frames);
      assertPhotosNotInTraining(roundDir / "train" / "bg.txt", list, photoSet, photoDir);
      // Any centred crops of the round's frames, then its whole frames.
      std::vector<cv::Mat> images = readBackgroundImages(list, roundDir / "train" / "bg.txt");
      r.moreNegativesSeconds += since(t);
      std::printf("  more negatives: round %d, %zu backgrounds (%d whole frames) in %.1f s\n",
                  round, images.size(), more.frames, since(t));
      return images;
    };
  }
  const auto t0 = std::chrono::steady_clock::now();
  trainer::TrainResult tr = trainer::trainCascade(positives, backgrounds, params, topt, {}, cb);
  r.rounds = static_cast<int>(tr.rounds.size());
  r.backgrounds = tr.backgrounds;
  r.trainSeconds = since(t0);
  r.stages = tr.reports;
  r.reason = tr.reason;
  r.stopMessage = tr.message;
  r.lastAcceptanceRatio = tr.lastAcceptanceRatio;
  std::printf("%zu stages in %.1f s, %s: %s\n", tr.stages.size(), r.trainSeconds,
              std::string(trainer::stopReasonName(tr.reason)).c_str(), tr.message.c_str());
  if (tr.stages.empty()) {
    std::printf("no stage trained: nothing to detect with\n");
    return r;
  }
  const fs::path cascadeXml =
      out / (tag + (negTransforms != 1 ? "-neg-transforms-" + std::to_string(negTransforms) : "") +
             "-cascade.xml");
  trainer::writeCascade(cascadeXml, {params, tr.stages});

  // The photographs: detectMultiScale exactly as the issue measured it.
  cv::CascadeClassifier cc;
  if (!cc.load(cascadeXml.string()))
    throw std::runtime_error(cascadeXml.string() + ": OpenCV cannot load the cascade just written");
  std::int64_t pixels = 0;
  for (std::size_t i = 0; i < photos.size(); ++i) {
    const fs::path& p = photos[i];
    DetectorOptions photoOptions;
    photoOptions.stretchPercentile = stretch;
    const cv::Mat grey = prepareForDetection(photoImages[i], photoOptions);
    std::vector<cv::Rect> found;
    cc.detectMultiScale(grey, found, 1.1, 3, 0, cv::Size(24, 24));
    r.photos.push_back({p, grey.cols, grey.rows, static_cast<int>(found.size())});
    pixels += std::int64_t(grey.cols) * grey.rows;
    r.photoDetections += static_cast<std::int64_t>(found.size());
    r.photosWithFp += found.empty() ? 0 : 1;
  }
  r.photoCount = static_cast<int>(photos.size());
  r.photoMpix = pixels * 1e-6;
  r.fpPerMpix = r.photoDetections / r.photoMpix;
  std::printf("photographs: %lld detections in %d of %d images, %.2f MPix: %.2f FP/MPix\n",
              static_cast<long long>(r.photoDetections), r.photosWithFp, r.photoCount, r.photoMpix,
              *r.fpPerMpix);

  // Stage by stage: the windows the cascade's first k stages accept, on the
  // rendered backgrounds and on the photographs (measured, never trained on).
  {
    const std::vector<trainer::HaarFeature> features =
        trainer::enumerateHaarFeatures(params.window, params.mode);
    const auto flatShare = [](const trainer::MinedNegatives& m) {
      const double all = static_cast<double>(m.scanned + m.flat);
      return all > 0 ? static_cast<double>(m.flat) / all : 0.0;
    };
    for (std::size_t k = 0; k <= tr.stages.size(); ++k) {
      const std::vector<trainer::Stage> prefix(tr.stages.begin(), tr.stages.begin() + k);
      const int stage = static_cast<int>(k);
      const auto mine = [&](const std::vector<cv::Mat>& images) {
        return trainer::mineNegatives(images, params.window, prefix, features, 0,
                                      params.projmark.negScaleFactor, params.projmark.negStride, 1,
                                      stage);
      };
      const trainer::MinedNegatives rendered = mine(backgrounds), real = mine(photoImages);
      // (`backgrounds`: the set's own, without the bootstrapping rounds.)
      r.acceptance.push_back({stage, rendered.acceptanceRatio(), real.acceptanceRatio(),
                              flatShare(rendered), flatShare(real)});
    }
    std::printf("acceptance of the first k stages, rendered backgrounds / photographs:");
    for (const AcceptancePrefix& a : r.acceptance)
      std::printf(" %d: %.3g / %.3g", a.stages, a.rendered, a.photos);
    std::printf("\n");
  }

  // projmark's own test set, as `projmark eval` scores it.
  const CocoDataset test = readCoco(dataDir / "test" / "annotations.json");
  DetectorOptions dopt;
  dopt.scaleFactor = 1.1;
  dopt.minNeighbors = 3;
  dopt.minSize = cv::Size(24, 24);
  dopt.stretchPercentile = stretch;
  CascadeDetector detector(cascadeXml, dopt);
  const std::int64_t category = test.categories.empty() ? 1 : test.categories.front().id;
  const std::vector<Detection> dets = detectDataset(detector, test, category);
  r.metrics = accumulate(matchDataset(test, dets, ContainmentRule{}));
  const Counts& c = r.metrics->overall;
  std::printf("test set: %lld images, TP %lld FP %lld FN %lld, recall %s, precision %s\n",
              static_cast<long long>(r.metrics->images), static_cast<long long>(c.tp),
              static_cast<long long>(c.fp), static_cast<long long>(c.fn), cell(c.recall()).c_str(),
              cell(c.precision()).c_str());
  if (depthCurve) {
    r.depth = scoreShallowerDepths(
        cascadeXml, dopt, detector.stages(), test, category, ContainmentRule{},
        [](const DepthPoint& p) {
          std::printf("test set, first %d stages: recall %s, precision %s\n", p.stages,
                      cell(p.counts.recall()).c_str(), cell(p.counts.precision()).c_str());
        });
    r.depth.push_back({detector.stages(), c});
  }
  std::fflush(stdout);
  return r;
}

std::string joinFirstStages(const ShapeResult& r, bool weak) {
  std::string s;
  const int n = std::min<int>(kGoalHardStages, static_cast<int>(r.stages.size()));
  for (int k = 0; k < n; ++k) {
    if (k) s += " / ";
    s += weak ? std::to_string(r.stages[k].weakCount) : fmt("%.3g", r.stages[k].falseAlarm);
  }
  if (static_cast<int>(r.stages.size()) > kGoalHardStages) s += " / …";
  return s.empty() ? "–" : s;
}

// The goals this row misses, in words ("" if it meets them all).
std::string missedGoals(const ShapeResult& r) {
  std::vector<std::string> miss;
  if (static_cast<int>(r.stages.size()) < kGoalStages)
    miss.push_back(std::to_string(r.stages.size()) + " of " + std::to_string(kGoalStages) +
                   " stages");
  int low = 0;
  for (int k = 0; k < kGoalHardStages; ++k)
    if (!r.stageFa(k) || *r.stageFa(k) < kGoalStageFa) ++low;
  if (low)
    miss.push_back(std::to_string(low) + " of the first " + std::to_string(kGoalHardStages) +
                   " stages below FA " + fmt("%.1f", kGoalStageFa) + " or not trained");
  if (!r.fpPerMpix || *r.fpPerMpix > kGoalFpPerMpix)
    miss.push_back("FP/MPix " + cell(r.fpPerMpix, "%.2f") + " > " + fmt("%.0f", kGoalFpPerMpix));
  if (!r.recall() || *r.recall() < kGoalRecall)
    miss.push_back("recall " + cell(r.recall()) + " < " + fmt("%.2f", kGoalRecall));
  if (!r.precision() || *r.precision() < kGoalRecall)
    miss.push_back("precision " + cell(r.precision()) + " < " + fmt("%.2f", kGoalRecall));
  for (ExposureClass e : kScoredExposureClasses) {
    auto v = r.classRecall(e);
    if (!v || *v < kGoalClassRecall)
      miss.push_back(std::string(exposureClassName(e)) + " recall " + cell(v) + " < " +
                     fmt("%.2f", kGoalClassRecall));
  }
  std::string s;
  for (const auto& m : miss) s += (s.empty() ? "" : "; ") + m;
  return s;
}

std::string markdown(const std::vector<ShapeResult>& rows, bool quick) {
  std::ostringstream md;
  md << "| shape | max FA, pos / neg | stages | stop | FA of stages 0–9 | weak classifiers per "
        "stage | FP/MPix | "
        "photos with FP | recall | precision | underexposed | normal | overexposed |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const ShapeResult& r : rows) {
    md << "| " << r.shape << " | " << fmt("%.2g", r.maxFalseAlarm) << ", " << r.numPos << " / "
       << r.numNeg << " | " << r.stages.size() << " | " << trainer::stopReasonName(r.reason)
       << " | " << joinFirstStages(r, false) << " | " << joinFirstStages(r, true) << " | "
       << cell(r.fpPerMpix, "%.2f") << " | "
       << (r.fpPerMpix ? std::to_string(r.photosWithFp) + " of " + std::to_string(r.photoCount)
                       : "–")
       << " | " << cell(r.recall()) << " | " << cell(r.precision());
    for (ExposureClass e : kScoredExposureClasses) md << " | " << cell(r.classRecall(e));
    md << " |\n";
  }
  md << "| **goal** | Table 2 | " << kGoalStages << " | "
     << trainer::stopReasonName(trainer::StopReason::Completed) << " | each ≥ "
     << fmt("%.1f", kGoalStageFa) << " | – | ≤ " << fmt("%.0f", kGoalFpPerMpix) << " | – | ≥ "
     << fmt("%.2f", kGoalRecall) << " | ≥ " << fmt("%.2f", kGoalRecall);
  for (int i = 0; i < 3; ++i) md << " | ≥ " << fmt("%.2f", kGoalClassRecall);
  md << " |\n\n";
  if (quick)
    md << "Smoke run (--quick: 200/200 crops, at most 6 stages); the goals are for the full "
          "run.\n\n";
  for (const ShapeResult& r : rows) {
    const std::string miss = missedGoals(r);
    md << "- " << r.shape << ": "
       << (miss.empty() ? "meets every goal" : "misses the goals: " + miss)
       << ". Stopped: " << r.stopMessage << "\n";
  }
  for (const ShapeResult& r : rows) {
    md << "\n"
       << r.shape << " (" << r.positives << " positives, " << r.backgrounds << " background images"
       << (r.rounds > 0 ? " with " + std::to_string(r.rounds) + " bootstrapping rounds (" +
                              fmt("%.0f", r.moreNegativesSeconds) + " s rendering)"
                        : std::string())
       << "; trained in " << fmt("%.0f", r.trainSeconds) << " s):\n\n"
       << "| stage | weak | hit rate | false alarm | acceptance ratio | negatives | s |\n"
       << "|---|---|---|---|---|---|---|\n";
    for (const auto& s : r.stages)
      md << "| " << s.index << " | " << s.weakCount << " | " << fmt("%.4f", s.hitRate) << " | "
         << fmt("%.4g", s.falseAlarm) << " | " << fmt("%.4g", s.acceptanceRatio) << " | "
         << s.negatives << " | " << fmt("%.1f", s.seconds) << " |\n";
    if (r.reason != trainer::StopReason::Completed)
      md << "| " << r.stages.size() << " | not trained (" << trainer::stopReasonName(r.reason)
         << ") | – | – | " << fmt("%.4g", r.lastAcceptanceRatio) << " | – | – |\n";
    if (r.acceptance.empty()) continue;
    md << "\nWindows the first k stages accept (the trainer's pyramid and stride; flat: "
          "skipped by the detector's variance check, share of all windows):\n\n"
       << "| k | rendered backgrounds | photographs | photographs / rendered |\n"
       << "|---|---|---|---|\n";
    for (const AcceptancePrefix& a : r.acceptance)
      md << "| " << a.stages << " | " << fmt("%.4g", a.rendered) << " | " << fmt("%.4g", a.photos)
         << " | " << (a.rendered > 0 ? fmt("%.3g", a.photos / a.rendered) : "–") << " |\n";
    md << "| flat | " << fmt("%.3f", r.acceptance.front().renderedFlat) << " | "
       << fmt("%.3f", r.acceptance.front().photosFlat) << " | – |\n";
  }
  for (const ShapeResult& r : rows) {
    if (r.depth.empty()) continue;
    md << "\n"
       << r.shape << ", the cascade cut to its first k stages on the test set:\n\n"
       << "| k | TP | FP | FN | recall | precision |\n|---|---|---|---|---|---|\n";
    for (const DepthPoint& p : r.depth)
      md << "| " << p.stages << " | " << p.counts.tp << " | " << p.counts.fp << " | " << p.counts.fn
         << " | " << cell(p.counts.recall()) << " | " << cell(p.counts.precision()) << " |\n";
  }
  return md.str();
}

std::string summaryCsv(const std::vector<ShapeResult>& rows) {
  std::ostringstream c;
  c << "shape,max_false_alarm,num_pos,num_neg,stages,stop_reason,last_acceptance_ratio,weak_total,";
  for (int k = 0; k < kGoalHardStages; ++k) c << "fa_stage" << k << ",";
  c << "photos,photo_mpix,photo_detections,fp_per_mpix,photos_with_fp,test_images,tp,fp,fn,"
       "recall,precision,recall_underexposed,recall_normal,recall_overexposed,generate_s,"
       "train_s\n";
  for (const ShapeResult& r : rows) {
    int weak = 0;
    for (const auto& s : r.stages) weak += s.weakCount;
    c << r.shape << "," << r.maxFalseAlarm << "," << r.numPos << "," << r.numNeg << ","
      << r.stages.size() << "," << trainer::stopReasonName(r.reason) << ","
      << fmt("%.6g", r.lastAcceptanceRatio) << "," << weak << ",";
    for (int k = 0; k < kGoalHardStages; ++k) c << csvCell(r.stageFa(k)) << ",";
    c << r.photoCount << "," << fmt("%.6g", r.photoMpix) << "," << r.photoDetections << ","
      << csvCell(r.fpPerMpix) << "," << r.photosWithFp << ",";
    if (r.metrics)
      c << r.metrics->images << "," << r.metrics->overall.tp << "," << r.metrics->overall.fp << ","
        << r.metrics->overall.fn << ",";
    else
      c << ",,,,";
    c << csvCell(r.recall()) << "," << csvCell(r.precision());
    for (ExposureClass e : kScoredExposureClasses) c << "," << csvCell(r.classRecall(e));
    c << "," << fmt("%.1f", r.generateSeconds) << "," << fmt("%.1f", r.trainSeconds) << "\n";
  }
  return c.str();
}

std::string stagesCsv(const std::vector<ShapeResult>& rows) {
  std::ostringstream c;
  c << "shape,stage,weak,hit_rate,false_alarm,acceptance_ratio,positives,negatives,"
       "neg_windows_scanned,neg_windows_accepted,seconds\n";
  for (const ShapeResult& r : rows)
    for (const auto& s : r.stages)
      c << r.shape << "," << s.index << "," << s.weakCount << "," << fmt("%.6g", s.hitRate) << ","
        << fmt("%.6g", s.falseAlarm) << "," << fmt("%.6g", s.acceptanceRatio) << "," << s.positives
        << "," << s.negatives << "," << s.negWindowsScanned << "," << s.negWindowsAccepted << ","
        << fmt("%.2f", s.seconds) << "\n";
  return c.str();
}

std::string acceptanceCsv(const std::vector<ShapeResult>& rows) {
  std::ostringstream c;
  c << "shape,stages,rendered_acceptance,photo_acceptance,rendered_flat,photo_flat\n";
  for (const ShapeResult& r : rows)
    for (const AcceptancePrefix& a : r.acceptance)
      c << r.shape << "," << a.stages << "," << fmt("%.6g", a.rendered) << ","
        << fmt("%.6g", a.photos) << "," << fmt("%.6g", a.renderedFlat) << ","
        << fmt("%.6g", a.photosFlat) << "\n";
  return c.str();
}

std::string depthCsv(const std::vector<ShapeResult>& rows) {
  std::ostringstream c;
  c << "shape,stages,tp,fp,fn,recall,precision\n";
  for (const ShapeResult& r : rows)
    for (const DepthPoint& p : r.depth)
      c << r.shape << "," << p.stages << "," << p.counts.tp << "," << p.counts.fp << ","
        << p.counts.fn << "," << csvCell(p.counts.recall()) << "," << csvCell(p.counts.precision())
        << "\n";
  return c.str();
}

std::string photosCsv(const std::vector<ShapeResult>& rows) {
  std::ostringstream c;
  c << "shape,photo,width,height,detections\n";
  for (const ShapeResult& r : rows)
    for (const PhotoResult& p : r.photos)
      c << r.shape << "," << p.file.filename().string() << "," << p.width << "," << p.height << ","
        << p.detections << "\n";
  return c.str();
}

std::vector<std::string> splitShapes(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

int run(int argc, char** argv) {
  CLI::App app(
      "Transfer benchmark: per shape's Full set, generate, train the paper's configuration, "
      "count false positives on marker-free photographs and score projmark's test set.");
  std::string shapesText = "square,circle,cross", photosDir, out = "out/bench/transfer";
  int threads = 0;
  bool quick = false;
  std::string variant;
  app.add_option("--shapes", shapesText, "comma-separated shapes (scenes/datasets/SHAPE_full.json)")
      ->capture_default_str();
  app.add_option("--photos", photosDir,
                 "folder of photographs with no marker in them (measured on, never trained on)")
      ->required();
  app.add_option("--out", out,
                 "datasets (OUT/SHAPE, reused if complete; OUT/SHAPE-quick with --quick), "
                 "cascades and tables")
      ->capture_default_str();
  app.add_option("--threads", threads, "threads for generating and training, 0 = all")
      ->capture_default_str();
  app.add_flag("--quick", quick,
               "smoke run: the first shape, 200/200 crops, a reduced test set, at most 6 stages");
  Bootstrapping more;
  app.add_option("--more-negatives-rounds", more.rounds,
                 "hard-negative bootstrapping: when a stage runs short of negatives, render more "
                 "whole negative frames of the spec, at most this many times (0: off)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000));
  app.add_option("--more-negatives-frames", more.frames,
                 "whole negative frames per bootstrapping round")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  app.add_option("--variant", variant,
                 "a variant of the Full sets: scenes/datasets/SHAPE_full_VARIANT.json into "
                 "OUT/SHAPE_VARIANT (e.g. clutter)");
  int negTransforms = 1;
  app.add_option("--neg-transforms", negTransforms,
                 "negatives also mined from each background mirrored and turned (`projmark train "
                 "--neg-transforms`): 1, 2, 4 or 8 images per background")
      ->capture_default_str()
      ->check(CLI::IsMember({1, 2, 4, 8}));
  double stretch = 0;
  app.add_option("--stretch", stretch,
                 "detect on images whose grey levels are scaled so that this percentile is 255 "
                 "(gain 1-16; `projmark eval --stretch`), 0: off, the paper's protocol")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 100.0));
  bool depthCurve = false;
  app.add_flag("--depth-curve", depthCurve,
               "also score the cascade cut to each depth 1..N on the test set (one detection "
               "pass per depth; OUT/transfer*_depth.csv)");
  if (auto code = parseCommandLine(app, argc, argv)) return *code;
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // a long run, followed in a log file
  std::vector<std::string> shapes = splitShapes(shapesText);
  if (shapes.empty()) throwInputError("", "--shapes", "expected at least one shape");
  if (quick) shapes.resize(1);
  const int nThreads = resolveThreads(threads);
  tbb::global_control parallelism(tbb::global_control::max_allowed_parallelism,
                                  static_cast<std::size_t>(nThreads));

  std::printf("machine: %s, %u cores\n", cpuModel().c_str(),
              std::max(1u, std::thread::hardware_concurrency()));
  if (!fs::is_directory(photosDir))
    throwInputError(photosDir, "--photos", "expected a folder of marker-free photographs");
  const fs::path photoDir = fs::canonical(photosDir);
  const std::vector<fs::path> photos = listPhotos(photoDir);
  std::printf("photographs: %zu images in %s\n", photos.size(), photoDir.string().c_str());
  // Read once, for every shape's detections and acceptance table.
  std::vector<cv::Mat> photoImages;
  for (const fs::path& p : photos) photoImages.push_back(loadGrey8(p));
  fs::create_directories(out);

  std::vector<ShapeResult> rows;
  for (const std::string& shape : shapes)
    rows.push_back(runShape(shape, out, photos, photoImages, photoDir, nThreads, quick, variant,
                            more, stretch, negTransforms, depthCurve));

  std::string md = markdown(rows, quick);
  if (negTransforms != 1)
    md += "\nNegatives mined from each background and " + std::to_string(negTransforms - 1) +
          " of its mirror images and turns (`--neg-transforms " + std::to_string(negTransforms) +
          "`, trainer/mining.h).\n";
  if (stretch > 0)
    md += "\nDetections on the photographs and the test set with `--stretch " + fmt("%g", stretch) +
          "` (docs/eval.md): each image's grey levels scaled so that this percentile is 255.\n";
  std::printf("\n%s", md.c_str());
  const std::string name =
      std::string(quick ? "transfer-quick" : "transfer") + (variant.empty() ? "" : "-" + variant) +
      (negTransforms != 1 ? "-neg-transforms-" + std::to_string(negTransforms) : "") +
      (stretch > 0 ? "-stretch" : "");
  const fs::path dir(out);
  writeFileAtomic(dir / (name + ".md"), md);
  writeFileAtomic(dir / (name + ".csv"), summaryCsv(rows));
  writeFileAtomic(dir / (name + "_stages.csv"), stagesCsv(rows));
  writeFileAtomic(dir / (name + "_photos.csv"), photosCsv(rows));
  writeFileAtomic(dir / (name + "_acceptance.csv"), acceptanceCsv(rows));
  if (depthCurve) writeFileAtomic(dir / (name + "_depth.csv"), depthCsv(rows));
  std::printf("\nwrote %s/%s.md, .csv, _stages.csv, _photos.csv, _acceptance.csv%s\n", out.c_str(),
              name.c_str(), depthCurve ? ", _depth.csv" : "");
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return kExitFailure;
  }
}
