// The paper's training refinement (Sect. 3.3, Table 1, Fig. 12) as an
// experiment mode: from a base training configuration, vary one factor at a
// time (feature set, OFAR = stage max. FAR ^ stages, pos:neg ratio, sample
// count, sample size), train and score each candidate on the validation set,
// and keep a candidate when the decision rule says it improves on the current
// configuration. The path taken is written as a table, a plot and a report.
//
// Spec fields (`"mode": "refinement"`, scenes/experiments/refine_*.json,
// docs/experiment.md):
//
// | name               | type          | default          | meaning |
// |--------------------|---------------|------------------|---------|
// | `mode`             | string        | required         | `refinement` |
// | `name`             | string        | file stem        | report title |
// | `marker`           | string        | required         | marker shape: square, circle, cross,
// coded | | `preset`           | string        | required         | effect preset of the positives
// | | `training_set`     | path / object | required         | base dataset spec (generator) | |
// `shared_negatives` | bool          | true             | one negatives set for every candidate |
// | `training`         | object        | grid defaults    | the base configuration (traincascade
// flag names) | | `validation`       | [session]     | training set's   | generator validation
// sessions scored for every candidate | | `factors`          | [object]      | required         |
// in order: `name` and `values`, each value `label`, `training` (fields over the current
// configuration) and/or `dataset` (merge patch on the training-set spec, e.g. `vec_size` for the
// sample size) | | `rule`             | object        | below            | `max_precision_drop`
// 0.02, `max_recall_drop` 0.01, `min_precision_gain` 0.02 (fractions, i.e. 2 / 1 / 2 points) | |
// `evaluation`       | object        | grid's           | detection and matching options, as in the
// grid |
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/enum_names.h"
#include "core/json_reader.h"
#include "eval/experiment.h"

namespace projmark {

// "Significant" as docs/experiment.md defines it, in fractions (0.02 = 2
// points of precision).
struct RefinementRule {
  double maxPrecisionDrop = 0.02;  // a larger precision drop is significant
  double maxRecallDrop = 0.01;     // a recall drop at most this large is "slight"
  double minPrecisionGain = 0.02;  // a larger precision gain is significant
};

struct RefinementScore {
  double recall = 0, precision = 0, f1 = 0;  // precision 0 when nothing was proposed
  std::int64_t tp = 0, fp = 0, fn = 0;
};

enum class RefinementDecision {
  Base,              // the starting configuration
  Kept,              // recall rose, precision fell by at most maxPrecisionDrop
  KeptForPrecision,  // recall fell by at most maxRecallDrop, precision rose by more than
                     // minPrecisionGain
  Rejected,
  Unchanged,  // the variant equals the current configuration: not trained again
};
inline constexpr EnumNames<RefinementDecision, 5> kRefinementDecisionNames{
    "refinement decision",
    {{{RefinementDecision::Base, "base"},
      {RefinementDecision::Kept, "kept"},
      {RefinementDecision::KeptForPrecision, "kept (precision)"},
      {RefinementDecision::Rejected, "rejected"},
      {RefinementDecision::Unchanged, "same as current"}}}};
inline const char* refinementDecisionName(RefinementDecision d) {
  return kRefinementDecisionNames.name(d);
}

// The rule of Sect. 3.3: "when [the recall] increased, with no significant
// drop in the precision, did we move on ... In the case that the recall
// decreased only slightly but the precision improved significantly, we
// adapted this parameterization."
RefinementDecision decideRefinement(const RefinementScore& current,
                                    const RefinementScore& candidate, const RefinementRule& rule);

struct RefinementVariant {
  std::string label;
  nlohmann::json training = nlohmann::json::object();  // fields over the current params
  nlohmann::json dataset = nlohmann::json::object();   // merge patch on the training set
};

struct RefinementFactor {
  std::string name;
  std::vector<RefinementVariant> values;
};

struct RefinementSpec {
  std::string name;
  std::string file;  // the spec file (names variant errors)
  std::string marker, preset;
  nlohmann::json baseDataset;  // training-set spec before patches
  std::optional<nlohmann::json> negatives;
  nlohmann::json validation;  // dataset spec whose validation sessions are scored
  TrainingParams base;
  std::vector<RefinementFactor> factors;
  RefinementRule rule;
  ExperimentEvaluation evaluation;
  int positivesFor = 0;  // the largest numPos of any configuration (training-set size)
};

// Whether a JSON spec is a refinement spec (`"mode": "refinement"`).
bool isRefinementSpec(const JsonDocument& doc);
// The only code reading refinement JSON keys. Errors name file and JSON path.
RefinementSpec parseRefinementSpec(const JsonDocument& doc);

// Applies a variant's training fields to `current`.
TrainingParams applyTrainingPatch(const TrainingParams& current, const nlohmann::json& patch);

struct RefinementRow {
  int index = 0;  // 0 = base
  std::string factor, value;
  TrainingParams training;
  nlohmann::json datasetPatch;  // cumulative patch of this candidate
  std::string trainStep, evalStep;
  RefinementScore score;
  RefinementDecision decision = RefinementDecision::Base;
  double seconds = 0;  // train + eval (+ generate) of the run that completed them
  bool skipped = false;
};

struct RefinementResult {
  std::vector<RefinementRow> rows;
  std::size_t finalRow = 0;  // the configuration the procedure ends with
  std::vector<StepOutcome> steps;
};

using RefinementObserver = std::function<void(const std::string& step, const std::string& state)>;

// Runs the procedure (each step as in runExperiment, so it resumes the same
// way: a rerun skips completed steps and takes the same path).
RefinementResult runRefinement(const RefinementSpec& spec, const ExperimentRunOptions& options,
                               const RefinementObserver& observer);

// Reads eval's metrics.json "overall".
RefinementScore readRefinementScore(const std::filesystem::path& metricsJson);

// DIR/tables/refinement.{md,csv,json}, DIR/plots/refinement.{png,csv},
// DIR/report.md. Returns the Markdown table.
std::string writeRefinementReport(const RefinementSpec& spec, const ExperimentRunOptions& options,
                                  const RefinementResult& result, double wallSeconds);

}  // namespace projmark
