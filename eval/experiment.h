// `projmark experiment`: the paper's experiment grid (Sect. 3.3, 5, Tables
// 2-5) as one spec. Marker kinds x effect presets give the models; each model
// gets a training set (generator), a cascade (trainer) and is scored (eval) on
// every test set of its marker kind. Tables 3 and 5 are written in the paper's
// layout with the paper's published figures beside ours.
//
// Spec fields (scenes/experiments/*.json, docs/experiment.md):
//
// | name              | type            | default        | meaning |
// |-------------------|-----------------|----------------|---------|
// | `name`            | string          | file stem      | experiment name (report title) |
// | `markers`         | [string]        | required       | marker shapes: square, circle, cross,
// coded | | `presets`         | [string]        | required       | effect presets: minimal,
// reduced, extended, full | | `training_set`    | path / object   | required       | base dataset
// spec (generator): its marker and effects are set per model, its validation and test sessions
// dropped | | `shared_negatives`| bool            | true           | generate the negatives once
// and train every model on them | | `training`        | object          | Table 2 "Full" | training
// parameters for every model (below) | | `models`          | {MARKER_PRESET: {training, dataset}} |
// {} | per model: training parameters and a JSON merge patch (RFC 7386) on its dataset spec | |
// `test_sets`       | [object]        | required       | `name`, `table` (e.g. table3), `title`,
// `markers` (default all), `sessions` (generator test sessions), `dataset` (merge patch on the test
// spec) | | `evaluation`      | object          | below          | `scale_factor` 1.1,
// `min_neighbors` 3, `min_size_px` 0 (none), `match` contain, `iou` 0.5 |
//
// Training parameters (traincascade flags): `mode` ALL (BASIC = the paper's
// "Basic", ALL = "Large"), `maxFalseAlarmRate` 0.5, `minHitRate` 0.995,
// `numPos` 1000, `numNeg` 1000, `numStages` 17, `w` 24, `h` 24,
// `maxWeakCount` 100. The training set's positives.count defaults to numPos +
// 10 % (+2) unless the model's dataset patch sets it; with shared negatives
// the negatives step generates max(training set's negatives.count, largest
// numNeg) crops.
#pragma once

#include <chrono>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/json_reader.h"

namespace projmark {

struct TrainingParams {
  std::string mode = "ALL";
  double maxFalseAlarmRate = 0.5;
  double minHitRate = 0.995;
  int numPos = 1000;
  int numNeg = 1000;
  int numStages = 17;
  int w = 24;
  int h = 24;
  int maxWeakCount = 100;
  // projmark train's augmentation (--rotate-deg / --rotate-copies); 0 = off,
  // and then the flags are not passed at all (earlier signatures unchanged).
  double rotateDeg = 0;
  int rotateCopies = 1;
};

// Reads the training parameter fields present in `r` over `defaults`
// (names as traincascade's flags, plus rotateDeg / rotateCopies); finish()es r.
TrainingParams parseTrainingParams(const JsonReader& r, TrainingParams defaults);

// Positives made the way most OpenCV users make them: `projmark createsamples
// -img TEMPLATE -bg NEGATIVES` (2-D distortions of the marker template
// composited onto windows of the shared negatives) instead of rendered. A
// variant's `createsamples` object; flags as the tool's (docs/trainer.md).
struct CreateSamplesPositives {
  std::filesystem::path templateFile;  // the marker template, per marker ({marker} replaced)
  int num = 0;                         // samples: numPos + 10 % + 2
  double maxXAngle = 1.1, maxYAngle = 1.1, maxZAngle = 0.5;  // radians
  int maxIDev = 40;
  int bgColor = 0, bgThresh = 80;
  bool randInv = false;
  // The template padded to this x its size (createsamples --context): the
  // marker at 1/context of each sample, as the rendered 2:1 positives and
  // the evaluation's matching expect.
  double context = 2;
};

struct ExperimentModel {
  std::string name;  // MARKER_PRESET, or MARKER_PRESET_VARIANT with `variants`
  std::string marker, preset;
  std::string variant;  // "" without `variants`
  std::string
      trainingSet;  // generate step suffix: train_MARKER_PRESET[_VARIANT]; "" with createsamples
  TrainingParams training;
  nlohmann::json dataset;  // full dataset spec of its training set (unused with createsamples)
  // Set: the positives come from a createsamples step (createsamples_MARKER_VARIANT,
  // shared by the presets: the effect presets do not apply to it).
  std::optional<CreateSamplesPositives> createsamples;
  std::string createsamplesStep;
};

struct ExperimentTestSet {
  std::string name;   // door, bpillar, ...
  std::string table;  // output table stem: table3, table5, ...
  std::string title;
  std::vector<std::string> markers;
  std::vector<nlohmann::json> datasets;  // full test dataset spec, parallel to markers
};

struct ExperimentEvaluation {
  double scaleFactor = 1.1;
  int minNeighbors = 3;
  int minSizePx = 0;
  std::string match = "contain";
  double iou = 0.5;
  // Otsu / Canny local vs global in each TP proposal (paper Fig. 11), per eval step.
  bool featureExtraction = false;
};

struct ExperimentSpec {
  std::string name;
  std::vector<std::string> markers, presets;
  std::vector<ExperimentModel> models;      // markers x presets, marker-major
  std::optional<nlohmann::json> negatives;  // shared negatives dataset spec
  std::vector<ExperimentTestSet> testSets;
  ExperimentEvaluation evaluation;
};

// The only code reading experiment JSON keys. Errors name file and JSON path.
ExperimentSpec parseExperimentSpec(const JsonDocument& doc);

// The `evaluation` object (finish()es e).
ExperimentEvaluation parseEvaluation(const JsonReader& e);

// A dataset spec given as a path (relative to the spec file) or inline object.
nlohmann::json readDatasetSpecMember(const JsonReader& r, const std::string& key);

// A model's training-set spec from the base dataset spec: its marker shape
// (other marker fields kept), effect preset, numPos + 10 % + 2 positives, no
// validation/test sessions, no negatives when they are shared.
nlohmann::json trainingSetSpec(const nlohmann::json& base, const std::string& name,
                               const std::string& marker, const std::string& preset, int numPos,
                               bool sharedNegatives);
// The shared negatives' spec: the base without positives, at least numNeg crops.
nlohmann::json negativesSpec(const nlohmann::json& base, const std::string& name,
                             const std::string& marker, int numNeg);
ExperimentSpec loadExperimentSpec(const std::filesystem::path& file);

enum class StepKind { Generate, CreateSamples, Train, Evaluate };

// One unit of work: a `projmark` subcommand writing into DIR/steps/ID/out.
struct ExperimentStep {
  std::string id;  // folder name under DIR/steps
  StepKind kind = StepKind::Generate;
  std::string model, testSet, marker;         // what the step belongs to (may be empty)
  std::vector<std::string> args;              // after "projmark"
  std::optional<nlohmann::json> specToWrite;  // generate: DIR/specs/ID.json
  std::vector<std::filesystem::path> inputs;  // checksummed into DONE.json
  std::filesystem::path stepDir() const;      // relative to DIR
};

struct ExperimentRunOptions {
  std::filesystem::path outDir;
  std::uint64_t seed = 1;
  int threads = 0;                   // 0 = all cores
  std::filesystem::path executable;  // default /proc/self/exe
};

// Steps in dependency order: negatives, training sets, createsamples
// positives, cascades, test sets, evaluations. Pure: writes nothing.
std::vector<ExperimentStep> planExperiment(const ExperimentSpec& spec,
                                           const ExperimentRunOptions& options);

// The step's signature: its command and the SHA-256 of its inputs (which
// must exist). A step whose DONE.json carries the same signature is complete.
nlohmann::json stepSignature(const ExperimentStep& step, const ExperimentRunOptions& options);
bool stepComplete(const ExperimentStep& step, const ExperimentRunOptions& options);

// Indices of the earlier steps of `steps` whose output (DIR/steps/ID/out) holds
// one of step `i`'s inputs: what it must wait for (a farm's afterok jobs).
std::vector<std::size_t> stepDependencies(const std::vector<ExperimentStep>& steps, std::size_t i,
                                          const std::filesystem::path& dir);

// What a step's tool needs in place before it runs (runExperimentStep, and a
// farm before the shard tasks of a generate step write into its folder):
// writeStepSpec writes DIR/specs/ID.json for a step with a spec (unchanged
// bytes are not rewritten); clearStaleStepFolder removes the step's folder
// when its STEP.json holds another signature (spec, parameters or inputs
// changed: the tools refuse to mix runs in one folder) and returns the
// step's signature.
void writeStepSpec(const ExperimentStep& step, const std::filesystem::path& dir);
nlohmann::json clearStaleStepFolder(const ExperimentStep& step,
                                    const ExperimentRunOptions& options);

struct StepOutcome {
  std::string id;
  bool skipped = false;
  double seconds = 0;  // of the run that completed it
};

// The steps the grid and the refinement mode share. `dir` is the experiment's
// output folder; ids name DIR/steps/ID.
ExperimentStep makeGenerateStep(const std::filesystem::path& dir, const std::string& id,
                                const nlohmann::json& dataset, const ExperimentRunOptions& options);
// `vec` the positives, `vecInput` the file whose checksum stands for them (a
// training set's manifest.json, or the .vec itself), `negatives` the dataset
// whose train/bg.txt the cascade mines (the training set itself when the
// negatives are not shared).
ExperimentStep makeTrainStep(const std::filesystem::path& dir, const std::string& id,
                             const std::filesystem::path& vec,
                             const std::filesystem::path& vecInput,
                             const std::filesystem::path& negatives, const TrainingParams& t,
                             const ExperimentRunOptions& options);
// `annotations` is the COCO file to score, `datasetManifest` its dataset's manifest.
ExperimentStep makeEvalStep(const std::filesystem::path& dir, const std::string& id,
                            const std::filesystem::path& cascade,
                            const std::filesystem::path& annotations,
                            const std::filesystem::path& datasetManifest,
                            const ExperimentEvaluation& e);
// The folder a step writes its tool's output into: DIR/steps/ID/out.
std::filesystem::path stepOutDir(const std::filesystem::path& dir, const std::string& id);
// The dataset spec a generate step writes and runs: DIR/specs/ID.json.
std::filesystem::path stepSpecFile(const std::filesystem::path& dir, const std::string& id);

using StepObserver = std::function<void(std::size_t index, std::size_t total,
                                        const ExperimentStep& step, const std::string& state)>;

// Runs (or skips) every step as a subprocess, in plan order. Throws InputError if a step rejected
// its input (exit 2), std::runtime_error if a step failed otherwise; the step's log is named.
std::vector<StepOutcome> runExperiment(const ExperimentSpec& spec,
                                       const ExperimentRunOptions& options,
                                       const StepObserver& observer);

// Runs (or skips, when complete) one step; the same rules as runExperiment.
// `exe` empty = /proc/self/exe.
StepOutcome runExperimentStep(const ExperimentStep& step, const ExperimentRunOptions& options);

// The paper's published detection results (Tables 3 and 5): reference data,
// not our results.
struct PaperResult {
  const char* table;  // "table3" (side door) or "table5" (B-pillar)
  const char* marker;
  const char* preset;
  double recall, precision, f1;
};
const std::vector<PaperResult>& paperResults();
std::optional<PaperResult> findPaperResult(const std::string& table, const std::string& marker,
                                           const std::string& preset);

// Writes DIR/tables/*, DIR/plots/* and DIR/report.md from the completed
// evaluation steps, and DIR/timings.md (this run's step states and times;
// wallSeconds < 0: no step ran, the report was written from complete steps).
// report.md depends on the steps' outputs only. Returns the Markdown of the
// tables (for the terminal).
std::string writeExperimentReport(const ExperimentSpec& spec, const ExperimentRunOptions& options,
                                  const std::vector<ExperimentStep>& steps,
                                  const std::vector<StepOutcome>& outcomes, double wallSeconds);

}  // namespace projmark
