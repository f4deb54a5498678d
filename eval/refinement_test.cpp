#include "eval/refinement.h"

#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "core/atomic_file.h"
#include "core/error.h"

namespace projmark {
namespace {

namespace fs = std::filesystem;

RefinementScore score(double recall, double precision) {
  RefinementScore s;
  s.recall = recall;
  s.precision = precision;
  s.f1 = recall + precision > 0 ? 2 * recall * precision / (recall + precision) : 0;
  return s;
}

TEST(RefinementRule, RecallUpWithoutSignificantPrecisionDropIsKept) {
  const RefinementRule rule;  // 2 points precision, 1 point recall, 2 points gain
  const RefinementScore cur = score(0.80, 0.90);
  EXPECT_EQ(decideRefinement(cur, score(0.85, 0.90), rule), RefinementDecision::Kept);
  EXPECT_EQ(decideRefinement(cur, score(0.85, 0.95), rule), RefinementDecision::Kept);
  // A drop of exactly 2 points is not significant; 2.1 points is.
  EXPECT_EQ(decideRefinement(cur, score(0.85, 0.88), rule), RefinementDecision::Kept);
  EXPECT_EQ(decideRefinement(cur, score(0.85, 0.879), rule), RefinementDecision::Rejected);
  EXPECT_EQ(decideRefinement(cur, score(0.99, 0.70), rule), RefinementDecision::Rejected);
}

TEST(RefinementRule, EqualOrLowerRecallIsRejectedUnlessPrecisionGainsSignificantly) {
  const RefinementRule rule;
  const RefinementScore cur = score(0.80, 0.90);
  EXPECT_EQ(decideRefinement(cur, cur, rule), RefinementDecision::Rejected);
  EXPECT_EQ(decideRefinement(cur, score(0.75, 0.99), rule), RefinementDecision::Rejected);
  // Slight recall drop (<= 1 point) with > 2 points precision: kept for precision.
  EXPECT_EQ(decideRefinement(cur, score(0.79, 0.93), rule), RefinementDecision::KeptForPrecision);
  EXPECT_EQ(decideRefinement(cur, score(0.80, 0.93), rule), RefinementDecision::KeptForPrecision);
  EXPECT_EQ(decideRefinement(cur, score(0.79, 0.92), rule), RefinementDecision::Rejected);
  EXPECT_EQ(decideRefinement(cur, score(0.789, 0.99), rule), RefinementDecision::Rejected);
}

TEST(RefinementRule, ThresholdsComeFromTheRule) {
  RefinementRule strict;
  strict.maxPrecisionDrop = 0;
  strict.maxRecallDrop = 0;
  strict.minPrecisionGain = 0.10;
  const RefinementScore cur = score(0.80, 0.90);
  EXPECT_EQ(decideRefinement(cur, score(0.81, 0.899), strict), RefinementDecision::Rejected);
  EXPECT_EQ(decideRefinement(cur, score(0.81, 0.90), strict), RefinementDecision::Kept);
  EXPECT_EQ(decideRefinement(cur, score(0.80, 0.95), strict), RefinementDecision::Rejected);
  EXPECT_EQ(decideRefinement(score(0.8, 0.8), score(0.80, 0.91), strict),
            RefinementDecision::KeptForPrecision);
}

JsonDocument doc(const std::string& text) {
  return JsonDocument::parse(text, "refine.json");
}

const char* kSpec = R"({
  "mode": "refinement", "marker": "square", "preset": "full",
  "training_set": {"marker": "square", "positives": {"count": 10},
                   "negatives": {"count": 50},
                   "validation": [{"part": "plate", "poses": 1}]},
  "training": {"numPos": 30, "numNeg": 60, "numStages": 3},
  "factors": [
    {"name": "feature set", "values": [{"label": "BASIC", "training": {"mode": "BASIC"}}]},
    {"name": "pos:neg", "values": [{"label": "1:4", "training": {"numPos": 40, "numNeg": 160}}]},
    {"name": "size", "values": [{"label": "20x20", "training": {"w": 20, "h": 20},
                                 "dataset": {"vec_size": [20, 20]}}]}
  ]
})";

TEST(RefinementSpec, ParsesFactorsSizesAndValidation) {
  EXPECT_TRUE(isRefinementSpec(doc(kSpec)));
  EXPECT_FALSE(isRefinementSpec(doc(R"({"markers": ["square"]})")));
  const RefinementSpec s = parseRefinementSpec(doc(kSpec));
  EXPECT_EQ(s.name, "refine");
  EXPECT_EQ(s.base.numPos, 30);
  ASSERT_EQ(s.factors.size(), 3u);
  EXPECT_EQ(s.factors[1].values[0].label, "1:4");
  // The training set holds enough positives for the largest numPos.
  EXPECT_EQ(s.positivesFor, 40);
  EXPECT_EQ(s.baseDataset["positives"]["count"], 40 + 4 + 2);
  EXPECT_EQ(s.baseDataset["effects"], "full");
  EXPECT_FALSE(s.baseDataset.contains("negatives"));  // shared
  ASSERT_TRUE(s.negatives);
  EXPECT_EQ((*s.negatives)["negatives"]["count"], 160);
  EXPECT_EQ(s.validation["validation"].size(), 1u);
  EXPECT_FALSE(s.validation.contains("positives"));
  const TrainingParams p = applyTrainingPatch(s.base, s.factors[0].values[0].training);
  EXPECT_EQ(p.mode, "BASIC");
  EXPECT_EQ(p.numPos, 30);  // untouched fields stay the current ones
}

std::string errorOf(const std::string& text) {
  try {
    parseRefinementSpec(doc(text));
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(RefinementSpec, BadSpecsNameFileAndPath) {
  std::string bad = kSpec;
  bad.replace(bad.find("\"BASIC\"}"), 8, "\"HUGE\"}");
  EXPECT_NE(errorOf(bad).find("refine.json: /factors/0/values/0/training/mode"), std::string::npos)
      << errorOf(bad);
  bad = kSpec;
  bad.replace(bad.find("\"numStages\": 3"), 14, "\"numStagez\": 3");
  EXPECT_NE(errorOf(bad).find("/training/numStagez"), std::string::npos) << errorOf(bad);
  bad = kSpec;
  bad.replace(bad.find("{\"label\": \"1:4\""), 15, "{\"labl\": \"1:4\"");
  EXPECT_NE(errorOf(bad).find("/factors/1/values/0/labl"), std::string::npos) << errorOf(bad);
  EXPECT_NE(errorOf(R"({"mode": "refinement", "marker": "square", "preset": "full",
                        "training_set": {"marker": "square"},
                        "factors": [{"name": "x", "values": [{"training": {"mode": "ALL"}}]}]})")
                .find("refine.json: /validation"),
            std::string::npos);
  EXPECT_NE(errorOf(R"({"mode": "refinement", "marker": "square", "preset": "full",
                        "training_set": {"marker": "square", "validation": [{"part": "plate"}]},
                        "factors": [{"name": "x", "values": [{"label": "empty"}]}]})")
                .find("/factors/0/values/0"),
            std::string::npos);
  EXPECT_NE(
      errorOf(R"({"mode": "refinement", "marker": "sqaure", "preset": "full"})").find("/marker"),
      std::string::npos);
}

TEST(RefinementReport, TableAndPlotFollowTheRows) {
  const fs::path dir = fs::path(PROJMARK_TEST_OUTPUT_DIR) / "refinement_report";
  fs::remove_all(dir);
  RefinementSpec spec = parseRefinementSpec(doc(kSpec));
  ExperimentRunOptions opt;
  opt.outDir = dir;
  RefinementResult r;
  RefinementRow base;
  base.factor = "base";
  base.value = "initial";
  base.training = spec.base;
  base.score = score(0.5, 0.8);
  base.trainStep = "train_00";
  RefinementRow basic = base;
  basic.index = 1;
  basic.factor = "feature set";
  basic.value = "BASIC";
  basic.training.mode = "BASIC";
  basic.score = score(0.6, 0.79);
  basic.decision = RefinementDecision::Kept;
  basic.trainStep = "train_01";
  RefinementRow ratio = basic;
  ratio.index = 2;
  ratio.value = "1:4";
  ratio.score = score(0.9, 0.5);
  ratio.decision = RefinementDecision::Rejected;
  ratio.trainStep = "train_02";
  r.rows = {base, basic, ratio};
  r.finalRow = 1;
  const std::string table = writeRefinementReport(spec, opt, r, 1.0);
  EXPECT_NE(table.find("| 1 | feature set | BASIC | BASIC | 0.50^3 | 30 | 60 | 24x24 | 60.0 | "
                       "79.0 |"),
            std::string::npos)
      << table;
  EXPECT_NE(table.find("+10.0 | -1.0 | kept **(final)**"), std::string::npos) << table;
  // Deltas of a rejected row are against the configuration in force (row 1).
  EXPECT_NE(table.find("+30.0 | -29.0 | rejected"), std::string::npos) << table;
  const std::string csv = readFile(dir / "tables" / "refinement.csv");
  EXPECT_NE(csv.find("2,feature set,1:4,BASIC,0.5,3,30,60,24,24,0.900000,0.500000"),
            std::string::npos)
      << csv;
  const nlohmann::json j = nlohmann::json::parse(readFile(dir / "tables" / "refinement.json"));
  EXPECT_EQ(j["final_row"], 1);
  EXPECT_EQ(j["rows"].size(), 3u);
  EXPECT_EQ(readFile(dir / "plots" / "refinement.csv"),
            "row,value,recall,precision,decision\n0,initial,0.500000,0.800000,base\n"
            "1,BASIC,0.600000,0.790000,kept\n2,1:4,0.900000,0.500000,rejected\n");
  const cv::Mat png = cv::imread((dir / "plots" / "refinement.png").string());
  ASSERT_FALSE(png.empty());
  EXPECT_GT(png.cols, 100);
  EXPECT_NE(readFile(dir / "report.md").find("Final configuration (row 1): feature set BASIC"),
            std::string::npos);
}

TEST(RefinementScore, ReadsOverallMetricsAndNullPrecision) {
  const fs::path dir = fs::path(PROJMARK_TEST_OUTPUT_DIR) / "refinement_score";
  fs::create_directories(dir);
  writeFileAtomic(dir / "metrics.json",
                  R"({"overall": {"tp": 3, "fp": 1, "fn": 1, "recall": 0.75, "precision": 0.75,
                      "f1": 0.75}})");
  RefinementScore s = readRefinementScore(dir / "metrics.json");
  EXPECT_EQ(s.tp, 3);
  EXPECT_DOUBLE_EQ(s.recall, 0.75);
  writeFileAtomic(dir / "metrics.json",
                  R"({"overall": {"tp": 0, "fp": 0, "fn": 4, "recall": 0, "precision": null,
                      "f1": null}})");
  s = readRefinementScore(dir / "metrics.json");
  EXPECT_EQ(s.precision, 0.0);
  EXPECT_EQ(s.fn, 4);
}

}  // namespace
}  // namespace projmark
