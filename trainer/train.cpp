#include "trainer/train.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <sstream>

#include <opencv2/imgproc.hpp>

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

// Every LBP feature's code on every window (feature-major), one byte each,
// within the precalculation buffers as for Haar features.
CodeMatrix lbpCodeMatrix(const std::vector<const cv::Mat*>& windows,
                         const std::vector<CompiledLbp>& features, std::size_t bufferBytes) {
  CodeMatrix m;
  m.features = static_cast<int>(features.size());
  m.samples = static_cast<int>(windows.size());
  const std::size_t need = static_cast<std::size_t>(m.features) * m.samples;
  if (need > bufferBytes)
    throw LimitError("the LBP code matrix needs " + std::to_string((need >> 20) + 1) + " MB (" +
                     std::to_string(m.features) + " features x " + std::to_string(m.samples) +
                     " samples) but the buffers allow " + std::to_string(bufferBytes >> 20) +
                     " MB: raise -precalcValBufSize/-precalcIdxBufSize or lower -numPos/-numNeg");
  m.codes.resize(need);
  tbb::parallel_for(0, m.samples, [&](int i) {
    cv::Mat sum;
    cv::integral(*windows[i], sum, CV_32S);
    const int* p = sum.ptr<int>();
    for (int f = 0; f < m.features; ++f)
      m.codes[static_cast<std::size_t>(f) * m.samples + i] = features[f].eval(p);
  });
  return m;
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
  const bool lbp = params.featureType == FeatureType::Lbp;
  const std::vector<HaarFeature> features =
      lbp ? std::vector<HaarFeature>{} : enumerateHaarFeatures(win, params.mode);
  std::vector<CompiledFeature> compiled;
  compiled.reserve(features.size());
  for (const HaarFeature& f : features) compiled.push_back(compileFeature(f, win.width + 1));
  const std::vector<LbpFeature> lbpFeatures =
      lbp ? enumerateLbpFeatures(win) : std::vector<LbpFeature>{};
  std::vector<CompiledLbp> compiledLbp;
  for (const LbpFeature& f : lbpFeatures) compiledLbp.push_back(compileLbp(f, win.width + 1));
  const std::vector<cv::Mat> pool =
      augmentWithRotations(positives, pm.rotateDeg, pm.rotateCopies, pm.seed);
  if (static_cast<int>(pool.size()) < pm.numPos)
    throw InputError("there are " + std::to_string(pool.size()) +
                     " positive samples (after rotation augmentation) but -numPos is " +
                     std::to_string(pm.numPos) + ": lower -numPos or supply more samples");
  log("features: " + std::to_string(lbp ? lbpFeatures.size() : features.size()) + " (" +
      std::string(lbp ? "LBP" : haarModeName(params.mode)) + " " + std::to_string(win.width) + "x" +
      std::to_string(win.height) + "), positive pool " + std::to_string(pool.size()) +
      ", backgrounds " + std::to_string(backgrounds.size()));

  TrainResult result;
  result.stages = std::move(done);
  // The backgrounds, and after them the bootstrapping rounds' (the stream
  // below reads this vector, so it sees them too).
  std::vector<cv::Mat> bgs = backgrounds;
  result.backgrounds = static_cast<int>(bgs.size());
  FeatureMatrix workspace;  // one buffer for every stage's feature matrix
  const double requiredLeafFar =
      std::pow(params.stage.maxFalseAlarm, options.numStages) / params.stage.maxDepth;
  const int first = static_cast<int>(result.stages.size());
  int last = options.numStages;
  if (options.maxNewStages >= 0) last = std::min(last, first + options.maxNewStages);
  // traincascade's reader: a stream that runs on from stage to stage. A
  // resumed run first takes the earlier stages' negatives again (with the
  // cascades they were taken with), so it continues the same stream.
  std::optional<SequentialNegatives> stream;
  // Scanning more than numNeg / target windows cannot change the outcome:
  // the acceptance ratio is then at or below the false alarm target.
  const auto maxScanned = static_cast<std::uint64_t>(
      std::min(1e15, std::ceil(pm.numNeg / std::max(requiredLeafFar, 1e-15)) + 1));
  if (pm.negSampling == NegSampling::Traincascade) stream.emplace(bgs, win);
  // `count` windows for stage s of the cascade `stages`, at most `budget`
  // scanned (the stream's limit; dense mining scans everything).
  auto mineOnce = [&](const std::vector<Stage>& stages, int s, int count, std::uint64_t budget,
                      const StreamStop& stop) -> MinedNegatives {
    if (stream && lbp) return stream->take(stages, lbpFeatures, count, budget, stop);
    if (stream) return stream->take(stages, features, count, budget, stop);
    if (lbp)
      return mineNegatives(bgs, win, stages, lbpFeatures, count, pm.negScaleFactor, pm.negStride,
                           pm.seed, s, pm.negTransforms);
    return mineNegatives(bgs, win, stages, features, count, pm.negScaleFactor, pm.negStride,
                         pm.seed, s, pm.negTransforms);
  };
  bool moreSupply = static_cast<bool>(cb.moreBackgrounds);
  // The stage's negatives, with bootstrapping rounds while it runs short.
  auto mine = [&](const std::vector<Stage>& stages, int s) -> MinedNegatives {
    // The stream stops as traincascade's reader does, once the ratio is at the
    // false alarm target (then no round can change the outcome either).
    StreamStop stop;
    if (stream) stop.ratio = requiredLeafFar;
    auto settled = [&](const MinedNegatives& n) {
      return n.scanned >= maxScanned ||
             (stream && n.scanned > 0 &&
              static_cast<double>(n.accepted + 1) / static_cast<double>(n.scanned) <=
                  requiredLeafFar);
    };
    MinedNegatives neg = mineOnce(stages, s, pm.numNeg, maxScanned, stop);
    while (moreSupply && static_cast<int>(neg.windows.size()) < pm.numNeg && !settled(neg)) {
      const int round = static_cast<int>(result.rounds.size()) + 1;
      std::vector<cv::Mat> more = cb.moreBackgrounds(round);
      if (more.empty()) {
        moreSupply = false;
        log("more backgrounds: none for round " + std::to_string(round) + ", mining stays at " +
            std::to_string(neg.windows.size()) + " windows");
        break;
      }
      for (const cv::Mat& m : more)
        if (m.empty() || m.type() != CV_8UC1)
          throw std::invalid_argument(
              "trainCascade: moreBackgrounds must return non-empty CV_8UC1 images");
      BackgroundRound r;
      r.round = round;
      r.stage = s;
      r.images = static_cast<int>(more.size());
      r.negativesBefore = static_cast<int>(neg.windows.size());
      r.acceptedBefore = neg.accepted;
      r.scannedBefore = neg.scanned;
      r.ratioBefore = neg.acceptanceRatio();
      bgs.insert(bgs.end(), more.begin(), more.end());
      if (stream) {
        // The stream runs on into the new images for the windows still missing.
        stream->backgroundsAdded();
        StreamStop more = stop;
        more.acceptedBefore = neg.accepted;
        more.scannedBefore = neg.scanned;
        MinedNegatives rest =
            mineOnce(stages, s, pm.numNeg - r.negativesBefore, maxScanned - neg.scanned, more);
        for (cv::Mat& w : rest.windows) neg.windows.push_back(std::move(w));
        neg.scanned += rest.scanned;
        neg.accepted += rest.accepted;
        neg.flat += rest.flat;
      } else {
        neg = mineOnce(stages, s, pm.numNeg, maxScanned, stop);
      }
      r.negativesAfter = static_cast<int>(neg.windows.size());
      r.acceptedAfter = neg.accepted;
      r.scannedAfter = neg.scanned;
      r.ratioAfter = neg.acceptanceRatio();
      log("more backgrounds round " + std::to_string(round) + " (stage " + std::to_string(s) +
          "): +" + std::to_string(r.images) + " images (" + std::to_string(bgs.size()) +
          " in all); accepted windows " + std::to_string(r.acceptedBefore) + " of " +
          std::to_string(r.scannedBefore) + " -> " + std::to_string(r.acceptedAfter) + " of " +
          std::to_string(r.scannedAfter) + ", acceptance ratio " + fmt(r.ratioBefore) + " -> " +
          fmt(r.ratioAfter) + ", negatives " + std::to_string(r.negativesBefore) + " -> " +
          std::to_string(r.negativesAfter) + " of " + std::to_string(pm.numNeg));
      result.rounds.push_back(r);
      result.backgrounds = static_cast<int>(bgs.size());
    }
    return neg;
  };
  if (stream) {
    for (int s = 0; s < first; ++s)
      mine(std::vector<Stage>(result.stages.begin(), result.stages.begin() + s), s);
  }
  for (int s = first; s < last; ++s) {
    const auto t0 = std::chrono::steady_clock::now();
    StageReport rep;
    rep.index = s;
    log("===== TRAINING " + std::to_string(s) + "-stage =====");

    PickedPositives pos = lbp ? pickPositives(pool, result.stages, lbpFeatures, pm.numPos)
                              : pickPositives(pool, result.stages, features, pm.numPos,
                                              pm.negSampling != NegSampling::Traincascade);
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

    MinedNegatives neg = mine(result.stages, s);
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
          "out of negatives at stage " + std::to_string(s) + ": the " + std::to_string(bgs.size()) +
          " background images" +
          (result.rounds.empty() ? std::string()
                                 : " (with " + std::to_string(result.rounds.size()) +
                                       " rounds of more backgrounds)") +
          " supply only " + std::to_string(neg.accepted) + " windows that the " +
          std::to_string(s) + "-stage cascade accepts, of " + std::to_string(neg.scanned) +
          " scanned (acceptance ratio " + fmt(rep.acceptanceRatio) + "), but -numNeg is " +
          std::to_string(pm.numNeg) + ". Stopped with " + std::to_string(s) + " of " +
          std::to_string(options.numStages) +
          " stages; the false alarm target was not reached. Add marker-free background images, "
          "lower -numNeg, use a smaller --neg-stride/--neg-scale-factor" +
          (pm.negSampling == NegSampling::Dense && pm.negTransforms < 8
               ? std::string(", mine the images mirrored and turned (--neg-transforms 8)")
               : std::string()) +
          " or render more (--more-negatives SPEC).";
      log(result.message);
      return result;
    }

    auto t1 = std::chrono::steady_clock::now();
    StageTrace trace;
    auto progress = [&](const StageProgress& p) {
      if (cb.weak) cb.weak(s, p);
    };
    Stage stage;
    if (lbp) {
      std::vector<const cv::Mat*> windows;
      std::vector<int> labels;
      for (int i : pos.indices) {
        windows.push_back(&pool[i]);
        labels.push_back(1);
      }
      for (const cv::Mat& w : neg.windows) {
        windows.push_back(&w);
        labels.push_back(-1);
      }
      const CodeMatrix codes = lbpCodeMatrix(windows, compiledLbp, params.stage.bufferBytes);
      const double precalc = secondsSince(t1);
      stage = trainCategoricalStage(codes, labels, params.stage, &trace, progress);
      trace.precalcSeconds = precalc;
    } else {
      SampleSet samples(win);
      for (int i : pos.indices) samples.add(pool[i], 1);
      for (const cv::Mat& w : neg.windows) samples.add(w, -1);
      t1 = std::chrono::steady_clock::now();
      stage = trainStage(samples, compiled, params.stage, &trace, progress, &workspace);
    }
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
