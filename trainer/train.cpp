#include "trainer/train.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "core/error.h"
#include "trainer/mining.h"

namespace projmark::trainer {

namespace {

double secondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

}  // namespace

TrainResult trainCascade(const std::vector<cv::Mat>& positives,
                         const std::vector<cv::Mat>& backgrounds, const CascadeParams& params,
                         const TrainOptions& options, std::vector<Stage> done,
                         const TrainCallbacks& cb) {
  const cv::Size win = params.window;
  const auto& pm = params.projmark;
  auto log = [&](const std::string& s) {
    if (cb.log) cb.log(s);
  };
  for (const cv::Mat& p : positives)
    if (p.type() != CV_8UC1 || p.size() != win)
      throw std::invalid_argument("trainCascade: positives must be CV_8UC1 of the window size");
  const std::vector<HaarFeature> features = enumerateHaarFeatures(win, params.mode);
  std::vector<CompiledFeature> compiled;
  compiled.reserve(features.size());
  for (const HaarFeature& f : features) compiled.push_back(compileFeature(f, win.width + 1));
  const std::vector<cv::Mat> pool =
      augmentWithRotations(positives, pm.rotateDeg, pm.rotateCopies, pm.seed);
  if (static_cast<int>(pool.size()) < pm.numPos)
    throw InputError("there are " + std::to_string(pool.size()) +
                     " positive samples (after rotation augmentation) but -numPos is " +
                     std::to_string(pm.numPos) + ": lower -numPos or supply more samples");
  log("features: " + std::to_string(features.size()) + " (" +
      std::string(haarModeName(params.mode)) + " " + std::to_string(win.width) + "x" +
      std::to_string(win.height) + "), positive pool " + std::to_string(pool.size()) +
      ", backgrounds " + std::to_string(backgrounds.size()));

  TrainResult result;
  result.stages = std::move(done);
  FeatureMatrix workspace;  // one buffer for every stage's feature matrix
  const double requiredLeafFar =
      std::pow(params.stage.maxFalseAlarm, options.numStages) / params.stage.maxDepth;
  const int first = static_cast<int>(result.stages.size());
  int last = options.numStages;
  if (options.maxNewStages >= 0) last = std::min(last, first + options.maxNewStages);
  for (int s = first; s < last; ++s) {
    const auto t0 = std::chrono::steady_clock::now();
    StageReport rep;
    rep.index = s;
    log("===== TRAINING " + std::to_string(s) + "-stage =====");

    PickedPositives pos = pickPositives(pool, result.stages, features, pm.numPos);
    rep.positives = static_cast<int>(pos.indices.size());
    rep.positivesConsumed = pos.consumed;
    if (rep.positives < pm.numPos) {
      result.reason = StopReason::OutOfPositives;
      result.message =
          "stage " + std::to_string(s) + ": only " + std::to_string(rep.positives) + " of the " +
          std::to_string(pool.size()) + " positives pass the " + std::to_string(s) +
          " stages trained so far, -numPos is " + std::to_string(pm.numPos) +
          ": add positives (a .vec needs about numPos + (numStages-1)*(1-minHitRate)*numPos"
          " samples) or lower -numPos. Stopped with " +
          std::to_string(s) + " stages.";
      log(result.message);
      return result;
    }
    log("POS count : consumed   " + std::to_string(rep.positives) + " : " +
        std::to_string(rep.positivesConsumed));

    MinedNegatives neg = mineNegatives(backgrounds, win, result.stages, features, pm.numNeg,
                                       pm.negScaleFactor, pm.negStride, pm.seed, s);
    rep.negatives = static_cast<int>(neg.windows.size());
    rep.negWindowsScanned = neg.scanned;
    rep.negWindowsAccepted = neg.accepted;
    rep.acceptanceRatio = neg.acceptanceRatio();
    result.lastAcceptanceRatio = rep.acceptanceRatio;
    rep.miningSeconds = secondsSince(t0);
    log("NEG count : acceptanceRatio    " + std::to_string(rep.negatives) + " : " +
        fmt(rep.acceptanceRatio) + " (" + std::to_string(neg.accepted) + " of " +
        std::to_string(neg.scanned) + " background windows, " + fmt(rep.miningSeconds) + " s)");
    if (s > 0 && rep.acceptanceRatio <= requiredLeafFar) {
      result.reason = StopReason::FalseAlarmReached;
      result.message = "Required leaf false alarm rate achieved (acceptance ratio " +
                       fmt(rep.acceptanceRatio) + " <= " + fmt(requiredLeafFar) +
                       "). Branch training terminated after " + std::to_string(s) + " stages.";
      log(result.message);
      return result;
    }
    if (options.acceptanceRatioBreakValue >= 0 &&
        rep.acceptanceRatio < options.acceptanceRatioBreakValue) {
      result.reason = StopReason::AcceptanceRatioBreak;
      result.message = "acceptance ratio " + fmt(rep.acceptanceRatio) +
                       " is below -acceptanceRatioBreakValue " +
                       fmt(options.acceptanceRatioBreakValue) + ": stopped after " +
                       std::to_string(s) + " stages.";
      log(result.message);
      return result;
    }
    if (rep.negatives < pm.numNeg) {
      result.reason = StopReason::OutOfNegatives;
      result.message =
          "out of negatives at stage " + std::to_string(s) + ": the " +
          std::to_string(backgrounds.size()) + " background images supply only " +
          std::to_string(neg.accepted) + " windows that the " + std::to_string(s) +
          "-stage cascade accepts, of " + std::to_string(neg.scanned) +
          " scanned (acceptance ratio " + fmt(rep.acceptanceRatio) + "), but -numNeg is " +
          std::to_string(pm.numNeg) + ". Stopped with " + std::to_string(s) + " of " +
          std::to_string(options.numStages) +
          " stages; the false alarm target was not reached. Add marker-free background images, "
          "lower -numNeg, or use a smaller --neg-stride/--neg-scale-factor.";
      log(result.message);
      return result;
    }

    SampleSet samples(win);
    for (int i : pos.indices) samples.add(pool[i], 1);
    for (const cv::Mat& w : neg.windows) samples.add(w, -1);
    const auto t1 = std::chrono::steady_clock::now();
    StageTrace trace;
    Stage stage = trainStage(
        samples, compiled, params.stage, &trace,
        [&](const StageProgress& p) {
          if (cb.weak) cb.weak(s, p);
        },
        &workspace);
    rep.boostSeconds = secondsSince(t1);
    rep.precalcSeconds = trace.precalcSeconds;
    rep.weakCount = static_cast<int>(stage.weak.size());
    rep.hitRate = trace.hitRate.back();
    rep.falseAlarm = trace.falseAlarm.back();
    rep.seconds = secondsSince(t0);
    result.stages.push_back(std::move(stage));
    result.reports.push_back(rep);
    log("stage " + std::to_string(s) + ": " + std::to_string(rep.weakCount) +
        " weak classifiers, HR " + fmt(rep.hitRate) + ", FA " + fmt(rep.falseAlarm) + ", " +
        fmt(rep.seconds) + " s (mining " + fmt(rep.miningSeconds) + " s, precalc " +
        fmt(rep.precalcSeconds) + " s, boosting " + fmt(rep.boostSeconds - rep.precalcSeconds) +
        " s)");
    if (cb.stageDone) cb.stageDone(rep, result.stages);
  }
  result.reason = StopReason::Completed;
  result.message = "trained " + std::to_string(result.stages.size()) + " stages";
  return result;
}

}  // namespace projmark::trainer
