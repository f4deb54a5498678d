#include "trainer/boost.h"

#include <gtest/gtest.h>

#include <algorithm>

#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "trainer/test_data.h"

namespace projmark::trainer {
namespace {

struct Data {
  SampleSet samples{cv::Size(16, 16)};
  std::vector<CompiledFeature> features;
  Data() {
    const cv::Size win(16, 16);
    for (const HaarFeature& f : enumerateHaarFeatures(win, HaarMode::Basic))
      features.push_back(compileFeature(f, 17));
    for (const cv::Mat& p : testing::drawnPositives(DrawnShape::Square, win, 300))
      samples.add(p, 1);
    auto bgs = testing::drawnBackgrounds(DrawnShape::Square, {160, 120}, 6);
    for (const cv::Mat& n : testing::randomCrops(bgs, win, 500)) samples.add(n, -1);
  }
};

const Data& data() {
  static Data d;
  return d;
}

class BoostTypes : public ::testing::TestWithParam<BoostType> {};

TEST_P(BoostTypes, TrainingErrorFallsAndTheStageKeepsItsHitRate) {
  const Data& d = data();
  StageParams p;
  p.boost = GetParam();
  p.maxFalseAlarm = -1;  // never satisfied: run all weak classifiers
  p.maxWeakCount = 25;
  p.minHitRate = 0.99;
  StageTrace trace;
  Stage s = trainStage(d.samples, d.features, p, &trace);
  ASSERT_EQ(s.weak.size(), 25u);
  ASSERT_EQ(trace.trainingError.size(), 25u);
  EXPECT_LT(trace.trainingError.back(), trace.trainingError.front());
  EXPECT_LT(trace.trainingError.back(), 0.05) << boostTypeName(GetParam());
  EXPECT_LT(trace.falseAlarm.back(), trace.falseAlarm.front());
  for (double hr : trace.hitRate) EXPECT_GE(hr, 0.99);
  // Recompute the hit rate from the float feature values and the thresholds as
  // the detector evaluates them (not through the quantised bins).
  int pos = 0, hits = 0;
  for (int i = 0; i < d.samples.size(); ++i) {
    if (d.samples.label(i) < 0) continue;
    ++pos;
    hits += stageScore(s, d.features, d.samples, i) >= s.threshold;
  }
  EXPECT_GE(static_cast<double>(hits) / pos, 0.99);
}

INSTANTIATE_TEST_SUITE_P(All, BoostTypes,
                         ::testing::Values(BoostType::Gentle, BoostType::Discrete, BoostType::Real,
                                           BoostType::Logit),
                         [](const auto& info) { return std::string(boostTypeName(info.param)); });

// StageParams::exactCandidates re-scores the best binned candidates exactly:
// with every feature a candidate, the first stump is the exact optimum of
// S_L^2/W_L + S_R^2/W_R over every cut between distinct values of every
// feature (lowest index on ties), as traincascade's search finds it.
TEST(Boost, ExactCandidatesFindTheExactBestStump) {
  const Data& d = data();
  const int n = d.samples.size();
  int bestFeature = -1;
  float bestThreshold = 0;
  double best = -1;
  for (int f = 0; f < static_cast<int>(d.features.size()); ++f) {
    std::vector<std::pair<float, int>> v(n);
    double S = 0;
    for (int i = 0; i < n; ++i) {
      v[i] = {d.samples.value(d.features[f], i), d.samples.label(i)};
      S += v[i].second;
    }
    std::sort(v.begin(), v.end());
    double L = 0;
    for (int i = 0; i + 1 < n; ++i) {
      L += v[i].second;
      if (v[i].first == v[i + 1].first) continue;
      const double q = L * L / (i + 1) + (S - L) * (S - L) / (n - i - 1);
      if (q > best + 1e-12) {
        best = q;
        bestFeature = f;
        bestThreshold = 0.5f * (v[i].first + v[i + 1].first);
      }
    }
  }
  StageParams p;
  p.maxFalseAlarm = -1;
  p.maxWeakCount = 1;
  p.exactCandidates = static_cast<int>(d.features.size());
  Stage s = trainStage(d.samples, d.features, p);
  ASSERT_EQ(s.weak.size(), 1u);
  EXPECT_EQ(s.weak[0].nodes[0].feature, bestFeature);
  EXPECT_FLOAT_EQ(s.weak[0].nodes[0].threshold, bestThreshold);
}

TEST(Boost, GentleExponentialLossDecreases) {
  // Gentle AdaBoost takes Newton steps on the exponential loss: it falls
  // (weakly) with every weak classifier added.
  StageParams p;
  p.maxFalseAlarm = -1;
  p.maxWeakCount = 20;
  p.weightTrimRate = 1.0;  // trimming would make it a property of a subset
  StageTrace trace;
  trainStage(data().samples, data().features, p, &trace);
  for (std::size_t k = 1; k < trace.exponentialLoss.size(); ++k)
    EXPECT_LE(trace.exponentialLoss[k], trace.exponentialLoss[k - 1] * (1 + 1e-9)) << k;
  EXPECT_LT(trace.exponentialLoss.back(), 0.5 * trace.exponentialLoss.front());
}

TEST(Boost, StopsAtTheFalseAlarmTarget) {
  StageParams p;
  p.maxFalseAlarm = 0.5;
  StageTrace trace;
  Stage s = trainStage(data().samples, data().features, p, &trace);
  EXPECT_LE(trace.falseAlarm.back(), 0.5);
  if (s.weak.size() > 1) {
    EXPECT_GT(trace.falseAlarm[trace.falseAlarm.size() - 2], 0.5);
  }
  EXPECT_GE(trace.hitRate.back(), 0.995);
}

TEST(Boost, TreesOfDepthTwo) {
  StageParams p;
  p.maxDepth = 2;
  p.maxFalseAlarm = -1;
  p.maxWeakCount = 10;
  StageTrace trace;
  Stage s = trainStage(data().samples, data().features, p, &trace);
  ASSERT_FALSE(s.weak.empty());
  for (const WeakTree& t : s.weak) {
    EXPECT_LE(t.nodes.size(), 3u);
    EXPECT_EQ(t.leaves.size(), t.nodes.size() + 1);
  }
  EXPECT_GT(s.weak[0].nodes.size(), 1u);
  EXPECT_LT(trace.trainingError.back(), 0.05);
}

TEST(Boost, BufferLimitIsAClearError) {
  StageParams p;
  p.bufferBytes = 1 << 20;
  try {
    trainStage(data().samples, data().features, p);
    FAIL();
  } catch (const LimitError& e) {
    EXPECT_NE(std::string(e.what()).find("-precalcValBufSize"), std::string::npos);
  }
}

}  // namespace
}  // namespace projmark::trainer
