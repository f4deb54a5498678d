// Boosted stage classifiers (one cascade stage) on Haar features:
// Discrete, Real, Logit and Gentle AdaBoost (Friedman, Hastie & Tibshirani
// 2000) on regression/classification trees of depth maxDepth, with weight
// trimming, the stage threshold that keeps minHitRate of the positives, and
// weak classifiers added until the false alarm rate is at most
// maxFalseAlarmRate or maxWeakCount is reached -- the stage training of
// opencv_traincascade.
//
// Parameters (StageParams):
//   name            type    default  meaning
//   boost           enum    Gentle   DAB | RAB | LB | GAB
//   minHitRate      double  0.995    fraction of the stage's positives it must accept
//   maxFalseAlarm   double  0.5      stop adding weak classifiers at this negative acceptance
//   weightTrimRate  double  0.95     train each weak classifier on the heaviest samples
//                                    holding this fraction of the weight (1 = all)
//   maxDepth        int     1        depth of each tree (1 = stump)
//   maxWeakCount    int     100      weak classifiers per stage at most
//   minSplitSamples int     10       a node with fewer samples is not split (CvDTree's
//                                    min_sample_count)
//   bufferBytes     size    2 GiB    the quantised feature matrix (features x samples
//                                    bytes) must fit (-precalcValBufSize + -precalcIdxBufSize)
//   exactThresholds bool    true     after the 256-bin search picks a node's feature,
//                                    search that feature's exact sorted values for the
//                                    best threshold (false: the bin boundary as chosen)
//
// Speed: every feature's values on the current samples are computed once per
// stage and quantised to 256 equal-frequency bins (one byte per value); a
// split search is then a 256-bin weighted histogram per feature, run in
// parallel over features with TBB. The chosen feature's threshold is then
// searched exactly over its sorted float values (exactThresholds), so the
// partition of the training samples is the one the detector computes and no
// accuracy is lost to the bins on the feature that was picked.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string_view>
#include <vector>

#include "trainer/haar_features.h"
#include "trainer/samples.h"

namespace projmark::trainer {

enum class BoostType { Discrete, Real, Logit, Gentle };
inline constexpr EnumNames<BoostType, 4> kBoostTypeNames{"boost type",
                                                         {{{BoostType::Discrete, "DAB"},
                                                           {BoostType::Real, "RAB"},
                                                           {BoostType::Logit, "LB"},
                                                           {BoostType::Gentle, "GAB"}}}};
inline std::string_view boostTypeName(BoostType b) {
  return kBoostTypeNames.name(b);
}
// InputError naming `file` and `path` for another name.
inline BoostType parseBoostType(std::string_view s, std::string_view file = {},
                                std::string_view path = {}) {
  return kBoostTypeNames.parse(s, file, path);
}

// A node of a weak tree as cv::CascadeClassifier reads it: go left if
// value < threshold; a child > 0 is an internal node index, a child <= 0 is
// -(leaf index).
struct TreeNode {
  int left = 0, right = 0;
  int feature = 0;  // index into the feature list the stage was trained with
  float threshold = 0;
};

// Categorical (LBP) trees: node k goes left if the sample's code c has bit
// c % 32 of subsets[k][c / 32] set (cv::CascadeClassifier's subset layout);
// ordered (Haar) trees leave `subsets` empty and compare thresholds.
using CodeSubset = std::array<int, 8>;
inline bool inSubset(const CodeSubset& s, int code) {
  return (static_cast<unsigned>(s[code >> 5]) >> (code & 31)) & 1u;
}

struct WeakTree {
  std::vector<TreeNode> nodes;
  std::vector<float> leaves;
  std::vector<CodeSubset> subsets;  // one per node for categorical trees
};

struct Stage {
  std::vector<WeakTree> weak;
  float threshold = 0;
};

struct StageParams {
  BoostType boost = BoostType::Gentle;
  double minHitRate = 0.995;
  double maxFalseAlarm = 0.5;
  double weightTrimRate = 0.95;
  int maxDepth = 1;
  int maxWeakCount = 100;
  int minSplitSamples = 10;
  bool exactThresholds = true;
  // > 0: re-score the features with the K best binned gains exactly (every
  // cut between distinct values, as traincascade searches) and split on the
  // best of them (lowest index on ties). 0: the binned choice. For measuring
  // what the bins cost (bench_train --exact-candidates).
  int exactCandidates = 0;
  std::size_t bufferBytes = std::size_t{2048} << 20;
};

// What training a stage measured, per weak classifier added.
struct StageTrace {
  std::vector<double> hitRate, falseAlarm;  // at the stage threshold
  std::vector<double> trainingError;        // fraction misclassified by sign(F)
  std::vector<double> exponentialLoss;      // mean exp(-y F)
  std::vector<double> weightedError;        // of each weak classifier alone: weighted
                                            // fraction on the wrong side of its leaves
  double precalcSeconds = 0;                // computing + quantising the feature matrix
};

struct StageProgress {
  int weakCount = 0;
  double hitRate = 0, falseAlarm = 0;
};

// Quantised values of every feature on every sample (feature-major). One
// object can be recomputed stage after stage: its buffer is kept (not zeroed,
// not given back to the system), so later stages pay no allocation and no page
// faults for the ~half a gigabyte of the paper's configuration.
class FeatureMatrix {
 public:
  FeatureMatrix() = default;
  FeatureMatrix(const SampleSet& samples, const std::vector<CompiledFeature>& features,
                std::size_t bufferBytes) {
    compute(samples, features, bufferBytes);
  }
  void compute(const SampleSet& samples, const std::vector<CompiledFeature>& features,
               std::size_t bufferBytes);
  int features() const { return numFeatures_; }
  int samples() const { return numSamples_; }
  const std::uint8_t* row(int f) const {
    return bins_.get() + static_cast<std::size_t>(f) * numSamples_;
  }

 private:
  int numFeatures_ = 0, numSamples_ = 0;
  std::unique_ptr<std::uint8_t[]> bins_;
  std::size_t capacity_ = 0;
};

// Trains one stage on `samples` (labels +1/-1). `workspace`, if given, holds
// the feature matrix (reused across calls); otherwise a temporary one is made.
Stage trainStage(const SampleSet& samples, const std::vector<CompiledFeature>& features,
                 const StageParams& params, StageTrace* trace = nullptr,
                 const std::function<void(const StageProgress&)>& progress = {},
                 FeatureMatrix* workspace = nullptr);

// The codes of every categorical feature on every sample, feature-major.
struct CodeMatrix {
  int features = 0, samples = 0;
  std::vector<std::uint8_t> codes;
  const std::uint8_t* row(int f) const {
    return codes.data() + static_cast<std::size_t>(f) * samples;
  }
};

// Trains one stage on categorical features with 256 values (LBP codes;
// labels +1/-1): the same boosting as trainStage, with trees whose nodes split
// the codes into two subsets. A node's best subset for one feature is found
// exactly: codes sorted by their weighted mean target, the best of the 255
// prefix splits (Breiman et al. 1984, optimal for two classes and for least
// squares); codes no sample of the node has go right.
Stage trainCategoricalStage(const CodeMatrix& codes, const std::vector<int>& labels,
                            const StageParams& params, StageTrace* trace = nullptr,
                            const std::function<void(const StageProgress&)>& progress = {});

// The stage's sum of leaf values for sample i (double, as the detector sums).
double stageScore(const Stage& stage, const std::vector<CompiledFeature>& features,
                  const SampleSet& samples, int i);

}  // namespace projmark::trainer
