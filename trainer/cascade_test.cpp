#include "trainer/cascade.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <tuple>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "trainer/mining.h"
#include "trainer/test_data.h"
#include "trainer/train.h"

namespace projmark::trainer {
namespace {

using testing::outDir;
using testing::smallParams;

struct SmallSet {
  std::vector<cv::Mat> positives, backgrounds;
};

const SmallSet& smallSet() {
  static SmallSet s{testing::drawnPositives(DrawnShape::Square, {16, 16}, 270),
                    testing::drawnBackgrounds(DrawnShape::Square, {200, 150}, 8)};
  return s;
}

const TrainResult& smallCascade() {
  static TrainResult r = [] {
    TrainOptions o;
    o.numStages = 20;
    o.maxNewStages = 3;
    return trainCascade(smallSet().positives, smallSet().backgrounds,
                        smallParams({16, 16}, HaarMode::All), o);
  }();
  return r;
}

TEST(Cascade, XmlLoadsInOpenCvAndDecidesLikeOurEvaluator) {
  const TrainResult& r = smallCascade();
  ASSERT_EQ(r.stages.size(), 3u) << r.message;
  Cascade c{smallParams({16, 16}, HaarMode::All), r.stages};
  auto dir = outDir("xml");
  writeCascade(dir / "cascade.xml", c);
  cv::CascadeClassifier fromFile((dir / "cascade.xml").string());
  ASSERT_FALSE(fromFile.empty());
  cv::FileStorage fs(cascadeXml(c), cv::FileStorage::READ | cv::FileStorage::MEMORY);
  cv::CascadeClassifier viaRead;
  ASSERT_TRUE(viaRead.read(fs["cascade"]));
  EXPECT_EQ(fromFile.getOriginalWindowSize(), cv::Size(16, 16));

  // On window-sized images the detector evaluates exactly one window: its
  // verdict must equal ours for positives and negatives alike (this checks
  // the variance normalisation, the feature values, the tilted features and
  // the thresholds against OpenCV's own code).
  const auto features = enumerateHaarFeatures({16, 16}, HaarMode::All);
  CascadeEvaluator ours(r.stages, features, 17);
  std::vector<cv::Mat> probe = testing::drawnPositives(DrawnShape::Square, {16, 16}, 150, 99);
  for (const cv::Mat& n : testing::randomCrops(smallSet().backgrounds, {16, 16}, 300, 98))
    probe.push_back(n);
  int agree = 0, accepted = 0;
  for (const cv::Mat& w : probe) {
    IntegralImages ii = computeIntegrals(w);
    WindowNorm nf = windowNorm(ii, {16, 16});
    const bool mine = nf.passes && ours.accepts(ii.sum.ptr<int>(), ii.tilted.ptr<int>(), nf.factor);
    std::vector<cv::Rect> found;
    fromFile.detectMultiScale(w, found, 1.1, 0, 0, cv::Size(16, 16), cv::Size(16, 16));
    agree += mine == !found.empty();
    accepted += mine;
  }
  EXPECT_EQ(agree, static_cast<int>(probe.size()));
  EXPECT_GT(accepted, 100);                             // most positives pass
  EXPECT_LT(accepted, static_cast<int>(probe.size()));  // not everything does
}

// -baseFormatSave: the old opencv_haartraining format. Both files load in
// cv::CascadeClassifier and give the same detections on a scene neither saw;
// the second cascade has depth-2 trees (left_node/right_node in the old
// format) and tilted features.
TEST(Cascade, OldHaarFormatLoadsAndDetectsLikeTheCurrentFormat) {
  const TrainResult& r = smallCascade();
  ASSERT_EQ(r.stages.size(), 3u) << r.message;
  std::vector<Cascade> cascades{{smallParams({16, 16}, HaarMode::All), r.stages}};
  {
    // A depth-2 stage on the same data, added after the stump stages.
    CascadeParams p = smallParams({16, 16}, HaarMode::All);
    p.stage.maxDepth = 2;
    p.stage.maxWeakCount = 4;
    SampleSet set({16, 16});
    for (const cv::Mat& m : testing::drawnPositives(DrawnShape::Square, {16, 16}, 150, 5))
      set.add(m, 1);
    for (const cv::Mat& n : testing::randomCrops(smallSet().backgrounds, {16, 16}, 300, 6))
      set.add(n, -1);
    std::vector<CompiledFeature> compiled;
    for (const HaarFeature& f : enumerateHaarFeatures({16, 16}, HaarMode::All))
      compiled.push_back(compileFeature(f, 17));
    Cascade deep{p, r.stages};
    deep.stages.push_back(trainStage(set, compiled, p.stage));
    bool internalChild = false;
    for (const WeakTree& t : deep.stages.back().weak)
      for (const TreeNode& n : t.nodes) internalChild |= n.left > 0 || n.right > 0;
    ASSERT_TRUE(internalChild) << "expected depth-2 trees";
    cascades.push_back(deep);
  }
  auto dir = outDir("haar_format");
  DrawnScene scene = drawScene(DrawnShape::Square, {320, 240}, 6, 12, 40, 3, 77);
  for (std::size_t k = 0; k < cascades.size(); ++k) {
    const auto cur = dir / ("current" + std::to_string(k) + ".xml");
    const auto old = dir / ("haar" + std::to_string(k) + ".xml");
    writeCascade(cur, cascades[k]);
    writeCascade(old, cascades[k], CascadeFormat::Haar);
    ASSERT_NE(haarCascadeXml(cascades[k]).find("type_id=\"opencv-haar-classifier\""),
              std::string::npos);
    cv::CascadeClassifier a(cur.string()), b(old.string());
    ASSERT_FALSE(a.empty());
    ASSERT_FALSE(b.empty()) << old;
    EXPECT_EQ(b.getOriginalWindowSize(), cv::Size(16, 16));
    for (int neighbours : {0, 3}) {
      std::vector<cv::Rect> fa, fb;
      a.detectMultiScale(scene.image, fa, 1.1, neighbours, 0, {16, 16});
      b.detectMultiScale(scene.image, fb, 1.1, neighbours, 0, {16, 16});
      // detectMultiScale runs in parallel: its order is not defined.
      auto key = [](const cv::Rect& q) { return std::tuple(q.y, q.x, q.width, q.height); };
      auto byKey = [&](const cv::Rect& l, const cv::Rect& r) { return key(l) < key(r); };
      std::sort(fa.begin(), fa.end(), byKey);
      std::sort(fb.begin(), fb.end(), byKey);
      EXPECT_FALSE(fa.empty());
      EXPECT_TRUE(fa == fb) << "cascade " << k << ", minNeighbors " << neighbours << ": "
                            << fa.size() << " vs " << fb.size() << " detections";
    }
  }
}

TEST(Cascade, StagesMeetTheirHitRateAndFalseAlarmsFall) {
  const TrainResult& r = smallCascade();
  ASSERT_EQ(r.reports.size(), 3u);
  for (const StageReport& s : r.reports) {
    EXPECT_GE(s.hitRate, 0.995);
    EXPECT_LE(s.falseAlarm, 0.5);
  }
  EXPECT_DOUBLE_EQ(r.reports[0].acceptanceRatio,
                   1.0 * r.reports[0].negWindowsAccepted / r.reports[0].negWindowsScanned);
  EXPECT_LT(r.reports[2].acceptanceRatio, r.reports[1].acceptanceRatio);
  EXPECT_LT(r.reports[1].acceptanceRatio, 0.6 * r.reports[0].acceptanceRatio);
}

TEST(Cascade, StageFilesRoundTrip) {
  const TrainResult& r = smallCascade();
  auto dir = outDir("stages");
  const int nf = static_cast<int>(enumerateHaarFeatures({16, 16}, HaarMode::All).size());
  for (int s = 0; s < 3; ++s) {
    writeStage(dir / ("stage" + std::to_string(s) + ".xml"), r.stages[s], s);
    Stage back = readStage(dir / ("stage" + std::to_string(s) + ".xml"), s, nf);
    EXPECT_EQ(stageXml(back, s), stageXml(r.stages[s], s));
  }
  CascadeParams p = smallParams({16, 16}, HaarMode::All);
  writeParams(dir / "params.xml", p);
  EXPECT_TRUE(paramDifferences(readParams(dir / "params.xml"), p).empty());
  CascadeParams q = p;
  q.projmark.seed = 8;
  q.mode = HaarMode::Basic;
  EXPECT_EQ(paramDifferences(p, q), (std::vector<std::string>{"mode", "--seed"}));
  writeFileAtomic(dir / "bad.xml",
                  "<?xml "
                  "version=\"1.0\"?>\n<opencv_storage><stage0><stageThreshold>x</stageThreshold></"
                  "stage0></opencv_storage>\n");
  EXPECT_THROW(readStage(dir / "bad.xml", 0, nf), InputError);
}

TEST(Cascade, ResumeAfterAStopBetweenStagesGivesTheSameCascade) {
  const CascadeParams p = smallParams({16, 16}, HaarMode::All);
  auto dir = outDir("resume");
  const int nf = static_cast<int>(enumerateHaarFeatures({16, 16}, HaarMode::All).size());
  struct Killed {};
  TrainCallbacks cb;
  cb.stageDone = [&](const StageReport& rep, const std::vector<Stage>& stages) {
    writeStage(dir / ("stage" + std::to_string(rep.index) + ".xml"), stages.back(), rep.index);
    if (rep.index == 1) throw Killed{};  // the process dies after writing stage1.xml
  };
  TrainOptions o;
  o.numStages = 20;
  o.maxNewStages = 3;
  EXPECT_THROW(trainCascade(smallSet().positives, smallSet().backgrounds, p, o, {}, cb), Killed);
  ASSERT_TRUE(std::filesystem::exists(dir / "stage1.xml"));
  ASSERT_FALSE(std::filesystem::exists(dir / "stage2.xml"));
  std::vector<Stage> done = {readStage(dir / "stage0.xml", 0, nf),
                             readStage(dir / "stage1.xml", 1, nf)};
  o.maxNewStages = 1;
  TrainResult resumed = trainCascade(smallSet().positives, smallSet().backgrounds, p, o, done);
  ASSERT_EQ(resumed.stages.size(), 3u);
  EXPECT_EQ(cascadeXml({p, resumed.stages}), cascadeXml({p, smallCascade().stages}));
}

// --neg-sampling traincascade: stage 0 takes the reader's first windows, the
// low-variance ones too (traincascade's reader has no variance check), later
// stages continue the stream, a resumed run takes the earlier stages' windows
// again and so trains the same cascade.
TEST(Cascade, TraincascadeNegativesFollowTheReadersStreamAndResume) {
  CascadeParams p = smallParams({16, 16}, HaarMode::All);
  p.projmark.negSampling = NegSampling::Traincascade;
  const auto& bgs = smallSet().backgrounds;
  SequentialNegatives stream(bgs, {16, 16});
  const auto features = enumerateHaarFeatures({16, 16}, HaarMode::All);
  MinedNegatives first = stream.take({}, features, 500, 1u << 30);
  ASSERT_EQ(first.windows.size(), 500u);
  BackgroundWindowReader reader(bgs, {16, 16}, BackgroundWindowReader::Order::Sequential);
  cv::Mat w;
  int lowVariance = 0;
  for (std::size_t k = 0; k < 500; ++k) {
    ASSERT_TRUE(reader.next(w));
    cv::Scalar mean, sd;
    cv::meanStdDev(w(cv::Rect(1, 1, 14, 14)), mean, sd);
    lowVariance += sd[0] <= 10.0;  // the detector's variance check (inner rectangle)
    ASSERT_EQ(cv::norm(w, first.windows[k], cv::NORM_INF), 0) << k;
  }
  EXPECT_GT(lowVariance, 0);  // the drawn clutter has them: taken, not skipped
  EXPECT_EQ(first.flat, 0u);
  EXPECT_EQ(first.scanned, 500u);

  TrainOptions o;
  o.numStages = 20;
  o.maxNewStages = 3;
  TrainResult whole = trainCascade(smallSet().positives, bgs, p, o);
  ASSERT_EQ(whole.stages.size(), 3u) << whole.message;
  EXPECT_EQ(whole.reports[0].negWindowsScanned, 500u);
  EXPECT_GT(whole.reports[2].negWindowsScanned, whole.reports[1].negWindowsScanned);
  o.maxNewStages = 1;
  TrainResult resumed =
      trainCascade(smallSet().positives, bgs, p, o, {whole.stages[0], whole.stages[1]});
  ASSERT_EQ(resumed.stages.size(), 3u);
  EXPECT_EQ(cascadeXml({p, resumed.stages}), cascadeXml({p, whole.stages}));
  // And it is not the dense sampler's cascade (same flags otherwise).
  EXPECT_NE(cascadeXml({p, whole.stages}), cascadeXml({p, smallCascade().stages}));
  // params.xml records the choice; a dense params.xml does not name it.
  EXPECT_NE(paramsXml(p).find("<negSampling>traincascade</negSampling>"), std::string::npos);
  auto dir = outDir("negsampling");
  writeParams(dir / "params.xml", p);
  EXPECT_EQ(readParams(dir / "params.xml").projmark.negSampling, NegSampling::Traincascade);
  EXPECT_EQ(paramsXml(smallParams({16, 16}, HaarMode::Basic)).find("negSampling"),
            std::string::npos);
}

// traincascade's test in fillPassedSamples: before each window, stop once
// (accepted + 1) / consumed <= the false alarm target. A cascade that refuses
// every window stops after ceil(1 / target) windows with none taken, a stage
// that accepts everything never stops early, and a continued take counts the
// earlier take's windows.
TEST(Cascade, TraincascadeStreamStopsAtTheFalseAlarmTarget) {
  const auto& bgs = smallSet().backgrounds;
  const auto features = enumerateHaarFeatures({16, 16}, HaarMode::All);
  Stage refuse;
  refuse.weak.push_back({{{0, -1, 0, 0.f}}, {-1.f, -1.f}, {}});
  refuse.threshold = 0.f;
  const std::vector<Stage> none = {refuse};
  StreamStop stop;
  stop.ratio = 1.0 / 64;
  SequentialNegatives stream(bgs, {16, 16});
  MinedNegatives r = stream.take(none, features, 500, 1u << 30, stop);
  EXPECT_EQ(r.windows.size(), 0u);
  EXPECT_EQ(r.scanned, 64u);  // (0 + 1) / 64 <= 1/64: the 65th window is not read
  // The same cascade without the test reads on (to maxScanned here).
  SequentialNegatives unlimited(bgs, {16, 16});
  EXPECT_EQ(unlimited.take(none, features, 500, 1000).scanned, 1000u);
  // Accepting everything: (k + 1) / k never falls to the target.
  SequentialNegatives all(bgs, {16, 16});
  EXPECT_EQ(all.take({}, features, 300, 1u << 30, stop).windows.size(), 300u);
  // A continued take: 10 accepted of 320 before, so (10 + 1) / n <= 1/32 at n = 352.
  StreamStop more;
  more.ratio = 1.0 / 32;
  more.acceptedBefore = 10;
  more.scannedBefore = 320;
  SequentialNegatives cont(bgs, {16, 16});
  EXPECT_EQ(cont.take(none, features, 500, 1u << 30, more).scanned, 32u);
}

TEST(Cascade, OutOfNegativesStopsWithTheAcceptanceRatio) {
  CascadeParams p = smallParams({16, 16}, HaarMode::Basic);
  p.projmark.numNeg = 5000;  // far more than two small backgrounds hold
  std::vector<cv::Mat> bgs(smallSet().backgrounds.begin(), smallSet().backgrounds.begin() + 2);
  TrainOptions o;
  o.numStages = 5;
  const auto t0 = std::chrono::steady_clock::now();
  TrainResult r = trainCascade(smallSet().positives, bgs, p, o);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 60.0);
  EXPECT_EQ(r.reason, StopReason::OutOfNegatives);
  EXPECT_NE(r.message.find("acceptance ratio"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("the false alarm target was not reached"), std::string::npos)
      << r.message;
  EXPECT_LT(r.stages.size(), 5u);
}

TEST(Cascade, AcceptanceRatioBreakValueStops) {
  TrainOptions o;
  o.numStages = 5;
  o.acceptanceRatioBreakValue = 0.9;  // the first cascade stage already drops below it
  TrainResult r = trainCascade(smallSet().positives, smallSet().backgrounds,
                               smallParams({16, 16}, HaarMode::Basic), o);
  EXPECT_EQ(r.reason, StopReason::AcceptanceRatioBreak) << r.message;
  EXPECT_EQ(r.stages.size(), 1u);
}

TEST(Cascade, RotationAugmentationAddsRotatedCopies) {
  auto pos = testing::drawnPositives(DrawnShape::Cross, {20, 20}, 4);
  auto aug = augmentWithRotations(pos, 30, 2, 5);
  ASSERT_EQ(aug.size(), 12u);
  EXPECT_EQ(cv::norm(aug[0], pos[0], cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(aug[1], pos[0], cv::NORM_L1), 0.0);
  EXPECT_EQ(cv::norm(augmentWithRotations(pos, 30, 2, 5)[1], aug[1], cv::NORM_INF),
            0.0);  // same seed, same pixels
  // Angles stay within the bound: tiny rotations change a sample far less than large ones.
  const double small = cv::norm(augmentWithRotations(pos, 1, 1, 5)[1], pos[0], cv::NORM_L1);
  const double large = cv::norm(augmentWithRotations(pos, 45, 1, 5)[1], pos[0], cv::NORM_L1);
  EXPECT_LT(small, 0.5 * large);
  EXPECT_EQ(augmentWithRotations(pos, 0, 2, 5).size(), 4u);
}

// The test the issue asks for: a cascade trained on drawn markers finds
// markers in scenes it never saw, through cv::CascadeClassifier.
TEST(Cascade, TrainedOnDrawnMarkersDetectsThemInUnseenScenes) {
  const cv::Size win(20, 20);
  CascadeParams p = smallParams(win, HaarMode::Basic);
  p.projmark.numPos = 400;
  p.projmark.numNeg = 600;
  p.projmark.negStride = 1;
  p.projmark.negScaleFactor = 1.1;
  const testing::DrawnDetection d = testing::detectUnseenDrawnSquares(p, outDir("detect"), 0.4);
  const TrainResult& r = d.result;
  const DetectionScore& total = d.total;
  std::printf("%s\n", r.message.c_str());
  ASSERT_GE(r.stages.size(), 6u) << r.message;
  ASSERT_TRUE(d.loaded);
  std::printf("drawn squares: %d stages, recall %.3f, precision %.3f (TP %d FP %d FN %d)\n",
              static_cast<int>(r.stages.size()), total.recall(), total.precision(),
              total.truePositives, total.falsePositives, total.falseNegatives);
  // Measured (deterministic for the seeds here): 10 stages (then out of
  // negatives), recall 0.944, precision 0.756 over 36 markers in 12 scenes.
  EXPECT_GE(total.recall(), 0.85);
  EXPECT_GE(total.precision(), 0.75);
}

}  // namespace
}  // namespace projmark::trainer
