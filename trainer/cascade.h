// A trained cascade, its evaluation at a window of an image (the detector's
// arithmetic: variance check, float feature values, stage sums in double,
// "score < stageThreshold" rejects), and its files in OpenCV's formats:
//
//   cascade.xml  opencv_storage/cascade: stageType BOOST, featureType HAAR or LBP,
//                height, width, stageParams, featureParams, stageNum, stages
//                (maxWeakCount, stageThreshold, weakClassifiers with
//                internalNodes "left right featureIdx threshold" and
//                leafValues), features (rects "x y w h weight", tilted). Only
//                the features the stages use are written, renumbered.
//                Loadable by cv::CascadeClassifier(file) and ::read(FileNode).
//                LBP: featureParams maxCatCount 256, internalNodes "left right
//                featureIdx s0 .. s7" (the 256-bit subset as eight int32),
//                features (rect "x y w h": one block of the 3 x 3 grid).
//   cascade.xml with -baseFormatSave (Haar only): the old opencv_haartraining format,
//                <NAME type_id="opencv-haar-classifier"> with size, stages
//                (trees of nodes: feature rects/tilted, threshold,
//                left_val|left_node, right_val|right_node; stage_threshold,
//                parent, next). cv::CascadeClassifier(file) loads it (it
//                converts it on load); CascadeClassifier::read(FileNode)
//                does not.
//   params.xml   opencv_storage/params as traincascade writes it, plus a
//                "projmark" node with our own options (OpenCV ignores it).
//   stageN.xml   opencv_storage/stageN: one finished stage, feature indices
//                into the full enumeration of the window and mode (as
//                traincascade writes them), for resuming.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "core/enum_names.h"
#include "trainer/boost.h"
#include "trainer/haar_features.h"
#include "trainer/lbp_features.h"

namespace projmark::trainer {

// -featureType: Haar (ordered features, threshold nodes) or LBP (categorical
// codes, subset nodes; trainer/lbp_features.h).
enum class FeatureType { Haar, Lbp };
inline constexpr EnumNames<FeatureType, 2> kFeatureTypeNames{
    "feature type", {{{FeatureType::Haar, "HAAR"}, {FeatureType::Lbp, "LBP"}}}};
inline std::string_view featureTypeName(FeatureType t) {
  return kFeatureTypeNames.name(t);
}
// InputError naming `file` and `path` for another name.
inline FeatureType parseFeatureType(std::string_view s, std::string_view file = {},
                                    std::string_view path = {}) {
  return kFeatureTypeNames.parse(s, file, path);
}

// How negatives are drawn from the backgrounds (trainer/mining.h):
//   Dense         every window of a 1/negScaleFactor pyramid at negStride, a
//                 uniform random sample of those the cascade accepts
//   Traincascade  mined as opencv_traincascade mines: its reader (sqrt(2)
//                 pyramid, half-window grid), windows taken in order with the
//                 low-variance ones, its stop test (SequentialNegatives)
enum class NegSampling { Dense, Traincascade };
inline constexpr EnumNames<NegSampling, 2> kNegSamplingNames{
    "negative sampling",
    {{{NegSampling::Dense, "dense"}, {NegSampling::Traincascade, "traincascade"}}}};
inline std::string_view negSamplingName(NegSampling n) {
  return kNegSamplingNames.name(n);
}
// InputError naming `file` and `path` for another name.
inline NegSampling parseNegSampling(std::string_view s, std::string_view file = {},
                                    std::string_view path = {}) {
  return kNegSamplingNames.parse(s, file, path);
}

// Options of ours that change the result; recorded in params.xml so that a
// resumed run continues exactly the run it resumes.
struct ProjmarkOptions {
  std::uint64_t seed = 0;
  double rotateDeg = 0;
  int rotateCopies = 1;
  double negScaleFactor = 1.1;
  int negStride = 1;
  int numPos = 2000;
  int numNeg = 1000;
  NegSampling negSampling = NegSampling::Dense;
  // --neg-transforms: each background also mined under the first N of the
  // square's symmetries (1, 2, 4 or 8; trainer/mining.h dihedralTransform).
  int negTransforms = 1;
};

// The counts --neg-transforms takes: the first 1, 2, 4 or 8 of the square's
// symmetries, the prefixes of dihedralTransform's order that are groups.
constexpr bool isNegTransformCount(int n) {
  return n == 1 || n == 2 || n == 4 || n == 8;
}

struct CascadeParams {
  cv::Size window{24, 24};
  FeatureType featureType = FeatureType::Haar;
  HaarMode mode = HaarMode::Basic;  // Haar only
  StageParams stage;
  ProjmarkOptions projmark;
};

struct Cascade {
  CascadeParams params;
  // Feature indices into enumerateHaarFeatures(window, mode), or
  // enumerateLbpFeatures(window) for LBP.
  std::vector<Stage> stages;
};

// How many features the window (and mode) enumerate for the feature type.
int featureCount(const CascadeParams& params);

// The cascade compiled for integral tables of a given row stride.
class CascadeEvaluator {
 public:
  CascadeEvaluator(const std::vector<Stage>& stages, const std::vector<HaarFeature>& features,
                   int stride);
  // Whether every stage accepts the window whose top-left corner is at `sum`
  // / `tilted` (pointers into the tables), with the window's norm factor.
  bool accepts(const int* sum, const int* tilted, float norm) const;
  int stages() const { return static_cast<int>(stageEnd_.size()); }

 private:
  struct Node {
    CompiledFeature feature;
    float threshold;
    int left, right;
  };
  std::vector<Node> nodes_;
  std::vector<float> leaves_;
  std::vector<int> treeNode_, treeLeaf_;  // first node / leaf of each tree
  std::vector<int> stageEnd_;             // one past the last tree of each stage
  std::vector<float> stageThreshold_;
};

// The same for LBP cascades: the detector's LBP stage sums on an integral sum
// table (no variance normalisation, no window skipped).
class LbpCascadeEvaluator {
 public:
  LbpCascadeEvaluator(const std::vector<Stage>& stages, const std::vector<LbpFeature>& features,
                      int stride);
  bool accepts(const int* sum) const;

 private:
  struct Node {
    CompiledLbp feature;
    CodeSubset subset;
    int left, right;
  };
  std::vector<Node> nodes_;
  std::vector<float> leaves_;
  std::vector<int> treeNode_, treeLeaf_;
  std::vector<int> stageEnd_;
  std::vector<float> stageThreshold_;
};

enum class CascadeFormat { Current, Haar };

std::string cascadeXml(const Cascade& cascade);
std::string haarCascadeXml(const Cascade& cascade);  // the old format
std::string paramsXml(const CascadeParams& params);
std::string stageXml(const Stage& stage, int index);

void writeCascade(const std::filesystem::path& file, const Cascade& cascade,
                  CascadeFormat format = CascadeFormat::Current);
void writeParams(const std::filesystem::path& file, const CascadeParams& params);
void writeStage(const std::filesystem::path& file, const Stage& stage, int index);

// Readers for resuming; InputError names the file and node on bad content.
CascadeParams readParams(const std::filesystem::path& file);
// `categorical`: LBP nodes ("left right featureIdx" + 8 subset words).
Stage readStage(const std::filesystem::path& file, int index, int numFeatures,
                bool categorical = false);

// Fields of `a` and `b` that differ (empty if none; numStages is not part of it).
std::vector<std::string> paramDifferences(const CascadeParams& a, const CascadeParams& b);

}  // namespace projmark::trainer
