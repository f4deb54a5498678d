// The refinement mode (eval/refinement.h): parsing, the decision rule, the
// greedy one-factor-at-a-time run and its report.
#include "eval/refinement.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/sha256.h"
#include "eval/plots.h"
#include "eval/tables.h"

namespace projmark {
namespace {

namespace fs = std::filesystem;

// Metrics come from JSON with ~17 digits; a rise or drop smaller than this is
// rounding, not a change.
constexpr double kEps = 1e-9;

const std::vector<std::string> kMarkerNames = {"square", "circle", "cross", "coded"};
const std::vector<std::string> kPresetNames = {"minimal", "reduced", "extended", "full"};

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string pct(double v) {
  return fixed(100.0 * v, 1);
}

std::string signedPoints(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%+.1f", 100.0 * v);
  return buf;
}

bool sameConfig(const TrainingParams& a, const TrainingParams& b) {
  return a.mode == b.mode && a.maxFalseAlarmRate == b.maxFalseAlarmRate &&
         a.minHitRate == b.minHitRate && a.numPos == b.numPos && a.numNeg == b.numNeg &&
         a.numStages == b.numStages && a.w == b.w && a.h == b.h &&
         a.maxWeakCount == b.maxWeakCount && a.rotateDeg == b.rotateDeg &&
         a.rotateCopies == b.rotateCopies;
}

std::string ofarText(const TrainingParams& t) {
  return fixed(t.maxFalseAlarmRate, 2) + "^" + std::to_string(t.numStages);
}

}  // namespace

RefinementDecision decideRefinement(const RefinementScore& current,
                                    const RefinementScore& candidate, const RefinementRule& rule) {
  const double dRecall = candidate.recall - current.recall;
  const double dPrecision = candidate.precision - current.precision;
  if (dRecall > kEps && dPrecision >= -rule.maxPrecisionDrop - kEps)
    return RefinementDecision::Kept;
  if (dRecall >= -rule.maxRecallDrop - kEps && dRecall <= kEps &&
      dPrecision > rule.minPrecisionGain + kEps)
    return RefinementDecision::KeptForPrecision;
  return RefinementDecision::Rejected;
}

bool isRefinementSpec(const JsonDocument& doc) {
  const nlohmann::json& j = doc.json();
  return j.is_object() && j.contains("mode") && j["mode"] == "refinement";
}

TrainingParams applyTrainingPatch(const TrainingParams& current, const nlohmann::json& patch) {
  // The patch was checked by parseRefinementSpec; parsing it again here keeps
  // one reader of the training field names (parseTrainingParams).
  const JsonDocument doc = JsonDocument::parse(patch.dump(), "training patch");
  return parseTrainingParams(doc.root(), current);
}

RefinementSpec parseRefinementSpec(const JsonDocument& doc) {
  JsonReader r = doc.root();
  if (!r.isObject()) throwInputError(r.file(), "", "expected a JSON object");
  RefinementSpec s;
  s.file = doc.name();
  r.choice("mode", {"refinement"});
  s.name = r.string("name", fs::path(doc.name()).stem().string());
  s.marker = r.choice("marker", kMarkerNames);
  s.preset = r.choice("preset", kPresetNames);
  const nlohmann::json base = readDatasetSpecMember(r, "training_set");
  const bool shared = r.boolean("shared_negatives", true);
  if (auto t = r.optionalObject("training")) s.base = parseTrainingParams(*t, s.base);

  int maxPos = s.base.numPos, maxNeg = s.base.numNeg;
  JsonReader factors = r.array("factors");
  if (factors.size() == 0) throwInputError(factors.file(), factors.path(), "expected a factor");
  for (std::size_t i = 0; i < factors.size(); ++i) {
    JsonReader f = factors[i];
    RefinementFactor factor;
    factor.name = f.string("name");
    JsonReader values = f.array("values");
    if (values.size() == 0)
      throwInputError(values.file(), values.path(), "expected at least one value");
    for (std::size_t k = 0; k < values.size(); ++k) {
      JsonReader v = values[k];
      RefinementVariant variant;
      if (auto t = v.optionalObject("training")) {
        // Checked against the base now, so that a bad field fails before
        // anything runs; applied to the then-current configuration later.
        const TrainingParams p = parseTrainingParams(*t, s.base);
        variant.training = t->json();
        if (t->has("numPos")) maxPos = std::max(maxPos, p.numPos);
        if (t->has("numNeg")) maxNeg = std::max(maxNeg, p.numNeg);
      }
      if (auto d = v.optionalObject("dataset")) {
        for (auto it = d->json().begin(); it != d->json().end(); ++it) d->markUsed(it.key());
        variant.dataset = d->json();
      }
      if (variant.training.empty() && variant.dataset.empty())
        throwInputError(v.file(), v.path(), "expected `training` and/or `dataset`");
      variant.label = v.string(
          "label", variant.training.empty() ? variant.dataset.dump() : variant.training.dump());
      v.finish();
      factor.values.push_back(std::move(variant));
    }
    f.finish();
    s.factors.push_back(std::move(factor));
  }
  s.positivesFor = maxPos;

  s.baseDataset = trainingSetSpec(base, s.name + "_train", s.marker, s.preset, maxPos, shared);
  if (shared) s.negatives = negativesSpec(base, s.name + "_negatives", s.marker, maxNeg);

  // The validation set is drawn from the generator's validation stream (not
  // the test stream), so refining on it does not tune to any test set.
  nlohmann::json val = base;
  val.erase("positives");
  val.erase("negatives");
  val.erase("test");
  val["name"] = s.name + "_validation";
  val["marker"] = s.baseDataset["marker"];
  if (auto v = r.optionalArray("validation")) {
    if (v->size() == 0) throwInputError(v->file(), v->path(), "expected at least one session");
    val["validation"] = v->json();
  } else if (!val.contains("validation") || !val["validation"].is_array() ||
             val["validation"].empty()) {
    throwInputError(r.file(), "/validation",
                    "expected validation sessions (the training set has none)");
  }
  s.validation = val;

  if (auto rule = r.optionalObject("rule")) {
    s.rule.maxPrecisionDrop = rule->number("max_precision_drop", 0.02, {0.0, 1.0});
    s.rule.maxRecallDrop = rule->number("max_recall_drop", 0.01, {0.0, 1.0});
    s.rule.minPrecisionGain = rule->number("min_precision_gain", 0.02, {0.0, 1.0});
    rule->finish();
  }
  if (auto e = r.optionalObject("evaluation")) s.evaluation = parseEvaluation(*e);
  r.finish();
  return s;
}

RefinementScore readRefinementScore(const fs::path& metricsJson) {
  const JsonDocument doc = JsonDocument::load(metricsJson);
  const nlohmann::json& o = doc.json().at("overall");
  RefinementScore s;
  auto real = [&](const char* k) {
    return o.contains(k) && o[k].is_number() ? o[k].get<double>() : 0.0;
  };
  s.recall = real("recall");
  s.precision = real("precision");
  s.f1 = real("f1");
  s.tp = o.value("tp", std::int64_t{0});
  s.fp = o.value("fp", std::int64_t{0});
  s.fn = o.value("fn", std::int64_t{0});
  return s;
}

RefinementResult runRefinement(const RefinementSpec& spec, const ExperimentRunOptions& options,
                               const RefinementObserver& observer) {
  const fs::path& dir = options.outDir;
  RefinementResult result;
  auto run = [&](const ExperimentStep& step) {
    for (const StepOutcome& earlier : result.steps)
      if (earlier.id == step.id) return earlier;  // a shared training set, already run
    const bool complete = stepComplete(step, options);
    if (observer && !complete) observer(step.id, "running");
    StepOutcome o = runExperimentStep(step, options);
    if (observer) {
      char secs[48];
      std::snprintf(secs, sizeof secs, "done in %.1f s", o.seconds);
      observer(step.id, o.skipped ? std::string("skipped (complete)") : secs);
    }
    result.steps.push_back(o);
    return o;
  };

  std::optional<fs::path> negatives;
  if (spec.negatives) {
    run(makeGenerateStep(dir, "generate_negatives", *spec.negatives, options));
    negatives = stepOutDir(dir, "generate_negatives");
  }
  const std::string valId = "generate_validation";
  run(makeGenerateStep(dir, valId, spec.validation, options));
  const fs::path valDir = stepOutDir(dir, valId);

  // One training set per distinct dataset patch (most factors only change
  // training flags and share the base set).
  auto trainingSet = [&](const nlohmann::json& patch, double& seconds) {
    nlohmann::json d = spec.baseDataset;
    d.merge_patch(patch);
    // Named by content: a patch that restates the base (e.g. vec_size 24x24)
    // is the base set.
    const std::string id = d == spec.baseDataset
                               ? std::string("generate_train_base")
                               : "generate_train_" + sha256Hex(d.dump()).substr(0, 10);
    const StepOutcome o = run(makeGenerateStep(dir, id, d, options));
    seconds += o.seconds;
    return stepOutDir(dir, id);
  };

  auto evaluate = [&](RefinementRow& row) {
    double seconds = 0;
    const fs::path data = trainingSet(row.datasetPatch, seconds);
    char id[32];
    std::snprintf(id, sizeof id, "%02d", row.index);
    row.trainStep = std::string("train_") + id;
    row.evalStep = std::string("eval_") + id;
    const StepOutcome t = run(makeTrainStep(dir, row.trainStep, data / "train" / "positives.vec",
                                            data / "manifest.json", negatives ? *negatives : data,
                                            row.training, options));
    const fs::path cascade = stepOutDir(dir, row.trainStep) / "cascade.xml";
    const StepOutcome e =
        run(makeEvalStep(dir, row.evalStep, cascade, valDir / "val" / "annotations.json",
                         valDir / "manifest.json", spec.evaluation));
    row.seconds = seconds + t.seconds + e.seconds;
    row.skipped = t.skipped && e.skipped;
    row.score = readRefinementScore(stepOutDir(dir, row.evalStep) / "metrics.json");
  };

  RefinementRow current;
  current.index = 0;
  current.factor = "base";
  current.value = "initial parameterization";
  current.training = spec.base;
  current.datasetPatch = nlohmann::json::object();
  current.decision = RefinementDecision::Base;
  evaluate(current);
  result.rows.push_back(current);
  int next = 1;
  for (const RefinementFactor& f : spec.factors) {
    for (const RefinementVariant& v : f.values) {
      RefinementRow row;
      row.factor = f.name;
      row.value = v.label;
      row.training =
          v.training.empty() ? current.training : applyTrainingPatch(current.training, v.training);
      row.datasetPatch = current.datasetPatch;
      if (!v.dataset.empty()) row.datasetPatch.merge_patch(v.dataset);
      nlohmann::json rowSet = spec.baseDataset, currentSet = spec.baseDataset;
      rowSet.merge_patch(row.datasetPatch);
      currentSet.merge_patch(current.datasetPatch);
      if (sameConfig(row.training, current.training) && rowSet == currentSet) {
        // Same flags, same data: training again would give the same bytes.
        row.index = current.index;
        row.trainStep = current.trainStep;
        row.evalStep = current.evalStep;
        row.score = current.score;
        row.decision = RefinementDecision::Unchanged;
        row.skipped = true;
        result.rows.push_back(row);
        continue;
      }
      row.index = next++;
      evaluate(row);
      row.decision = decideRefinement(current.score, row.score, spec.rule);
      result.rows.push_back(row);
      if (row.decision == RefinementDecision::Kept ||
          row.decision == RefinementDecision::KeptForPrecision) {
        current = row;
        result.finalRow = result.rows.size() - 1;
      }
    }
  }
  return result;
}

namespace {

cv::Mat drawRefinementPlot(const std::string& title, const std::vector<RefinementRow>& rows,
                           std::size_t finalRow) {
  const int n = static_cast<int>(rows.size());
  const int left = 60, right = 20, top = 50, bottom = 110;
  const int step = std::max(40, std::min(90, 900 / std::max(1, n)));
  const int width = left + right + step * std::max(1, n);
  const int height = 420;
  const int plotH = height - top - bottom;
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Scalar black(0, 0, 0), grey(200, 200, 200);
  const cv::Scalar recallColour(180, 90, 20), precisionColour(30, 120, 230);
  cv::putText(img, title, {left, 25}, cv::FONT_HERSHEY_SIMPLEX, 0.55, black, 1, cv::LINE_AA);
  auto yOf = [&](double v) { return top + static_cast<int>(std::lround((1.0 - v) * plotH)); };
  for (int p = 0; p <= 100; p += 20) {
    const int y = yOf(p / 100.0);
    cv::line(img, {left, y}, {width - right, y}, grey, 1);
    cv::putText(img, std::to_string(p) + "%", {5, y + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4, black, 1,
                cv::LINE_AA);
  }
  cv::rectangle(img, {left, top}, {width - right, top + plotH}, black, 1);
  auto xOf = [&](int i) { return left + step / 2 + i * step; };
  for (int k = 0; k < 2; ++k) {
    const cv::Scalar colour = k == 0 ? recallColour : precisionColour;
    for (int i = 0; i < n; ++i) {
      const double v = k == 0 ? rows[i].score.recall : rows[i].score.precision;
      const cv::Point p(xOf(i), yOf(v));
      if (i > 0) {
        const double u = k == 0 ? rows[i - 1].score.recall : rows[i - 1].score.precision;
        cv::line(img, {xOf(i - 1), yOf(u)}, p, colour, 1, cv::LINE_AA);
      }
      const bool kept = rows[i].decision != RefinementDecision::Rejected;
      cv::circle(img, p, 5, colour, kept ? cv::FILLED : 2, cv::LINE_AA);
    }
  }
  for (int i = 0; i < n; ++i) {
    std::string label = rows[i].value;
    if (label.size() > 12) label = label.substr(0, 11) + ".";
    const cv::Scalar c = static_cast<std::size_t>(i) == finalRow ? cv::Scalar(0, 140, 0) : black;
    // Labels written at an angle would need a rotated canvas; two short lines do.
    cv::putText(img, std::to_string(i), {xOf(i) - 6, top + plotH + 16}, cv::FONT_HERSHEY_SIMPLEX,
                0.4, c, 1, cv::LINE_AA);
    cv::putText(img, label, {xOf(i) - step / 2 + 2, top + plotH + 32 + 14 * (i % 2)},
                cv::FONT_HERSHEY_SIMPLEX, 0.33, c, 1, cv::LINE_AA);
  }
  cv::putText(img, "recall", {left, height - 30}, cv::FONT_HERSHEY_SIMPLEX, 0.45, recallColour, 1,
              cv::LINE_AA);
  cv::putText(img, "precision", {left + 70, height - 30}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
              precisionColour, 1, cv::LINE_AA);
  cv::putText(img, "filled = kept/base, ring = rejected, green = final", {left + 170, height - 30},
              cv::FONT_HERSHEY_SIMPLEX, 0.4, black, 1, cv::LINE_AA);
  return img;
}

}  // namespace

std::string writeRefinementReport(const RefinementSpec& spec, const ExperimentRunOptions& options,
                                  const RefinementResult& result, double wallSeconds) {
  const fs::path& dir = options.outDir;
  std::ostringstream md, csv;
  nlohmann::json json = nlohmann::json::array();
  md << "| # | factor | value | feature set | OFAR | #pos | #neg | size | recall % | precision % "
        "| F1 % | d recall | d precision | decision | step |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  csv << "row,factor,value,mode,maxFalseAlarmRate,numStages,numPos,numNeg,w,h,recall,precision,"
         "f1,tp,fp,fn,delta_recall,delta_precision,decision,train_step\n";
  RefinementScore current;
  for (std::size_t i = 0; i < result.rows.size(); ++i) {
    const RefinementRow& r = result.rows[i];
    const TrainingParams& t = r.training;
    const bool isBase = r.decision == RefinementDecision::Base;
    const double dr = isBase ? 0.0 : r.score.recall - current.recall;
    const double dp = isBase ? 0.0 : r.score.precision - current.precision;
    std::string decision = refinementDecisionName(r.decision);
    if (i == result.finalRow) decision += " **(final)**";
    md << "| " << i << " | " << r.factor << " | " << r.value << " | " << t.mode << " | "
       << ofarText(t) << " | " << t.numPos << " | " << t.numNeg << " | " << t.w << "x" << t.h
       << " | " << pct(r.score.recall) << " | " << pct(r.score.precision) << " | "
       << pct(r.score.f1) << " | " << (isBase ? "" : signedPoints(dr)) << " | "
       << (isBase ? "" : signedPoints(dp)) << " | " << decision << " | " << r.trainStep << " |\n";
    csv << i << "," << csvField(r.factor) << "," << csvField(r.value) << "," << t.mode << ","
        << t.maxFalseAlarmRate << "," << t.numStages << "," << t.numPos << "," << t.numNeg << ","
        << t.w << "," << t.h << "," << fixed(r.score.recall, 6) << ","
        << fixed(r.score.precision, 6) << "," << fixed(r.score.f1, 6) << "," << r.score.tp << ","
        << r.score.fp << "," << r.score.fn << "," << fixed(dr, 6) << "," << fixed(dp, 6) << ","
        << refinementDecisionName(r.decision) << "," << r.trainStep << "\n";
    json.push_back({{"row", i},
                    {"factor", r.factor},
                    {"value", r.value},
                    {"training",
                     {{"mode", t.mode},
                      {"maxFalseAlarmRate", t.maxFalseAlarmRate},
                      {"numStages", t.numStages},
                      {"numPos", t.numPos},
                      {"numNeg", t.numNeg},
                      {"w", t.w},
                      {"h", t.h},
                      {"rotateDeg", t.rotateDeg},
                      {"rotateCopies", t.rotateCopies}}},
                    {"dataset_patch", r.datasetPatch},
                    {"recall", r.score.recall},
                    {"precision", r.score.precision},
                    {"f1", r.score.f1},
                    {"tp", r.score.tp},
                    {"fp", r.score.fp},
                    {"fn", r.score.fn},
                    {"decision", refinementDecisionName(r.decision)},
                    {"final", i == result.finalRow},
                    {"train_step", r.trainStep},
                    {"eval_step", r.evalStep}});
    // The reference for the next row's deltas is the configuration in force.
    if (r.decision == RefinementDecision::Base || r.decision == RefinementDecision::Kept ||
        r.decision == RefinementDecision::KeptForPrecision)
      current = r.score;
  }
  const std::string table = md.str();
  writeFileAtomic(dir / "tables" / "refinement.md", table);
  writeFileAtomic(dir / "tables" / "refinement.csv", csv.str());
  nlohmann::json doc = {{"name", spec.name},
                        {"marker", spec.marker},
                        {"preset", spec.preset},
                        {"rule",
                         {{"max_precision_drop", spec.rule.maxPrecisionDrop},
                          {"max_recall_drop", spec.rule.maxRecallDrop},
                          {"min_precision_gain", spec.rule.minPrecisionGain}}},
                        {"rows", json},
                        {"final_row", result.finalRow}};
  writeFileAtomic(dir / "tables" / "refinement.json", doc.dump(2) + "\n");

  const std::string title = spec.name + ": recall and precision per refinement step (validation)";
  writePngImage(dir / "plots" / "refinement.png",
                drawRefinementPlot(title, result.rows, result.finalRow));
  std::ostringstream pcsv;
  pcsv << "row,value,recall,precision,decision\n";
  for (std::size_t i = 0; i < result.rows.size(); ++i)
    pcsv << i << "," << csvField(result.rows[i].value) << ","
         << fixed(result.rows[i].score.recall, 6) << "," << fixed(result.rows[i].score.precision, 6)
         << "," << refinementDecisionName(result.rows[i].decision) << "\n";
  writeFileAtomic(dir / "plots" / "refinement.csv", pcsv.str());

  const RefinementRow& fin = result.rows[result.finalRow];
  std::ostringstream rep;
  rep << "# " << spec.name << ": training refinement (paper Sect. 3.3, Fig. 12)\n\n"
      << "Marker `" << spec.marker << "`, preset `" << spec.preset
      << "`. Each row varies one factor of the configuration in force and is trained and scored "
         "on the validation set (`steps/generate_validation/out/val/`). Rule: a candidate is "
         "**kept** when its recall rises and its precision falls by at most "
      << pct(spec.rule.maxPrecisionDrop)
      << " points; it is **kept (precision)** when its recall falls by at most "
      << pct(spec.rule.maxRecallDrop) << " points and its precision rises by more than "
      << pct(spec.rule.minPrecisionGain)
      << " points; otherwise rejected. Deltas are against the configuration in force.\n\n"
      << table << "\n"
      << "Final configuration (row " << result.finalRow << "): feature set " << fin.training.mode
      << ", OFAR " << ofarText(fin.training) << ", #pos " << fin.training.numPos << ", #neg "
      << fin.training.numNeg << ", size " << fin.training.w << "x" << fin.training.h << ": recall "
      << pct(fin.score.recall) << " %, precision " << pct(fin.score.precision) << " %, F1 "
      << pct(fin.score.f1) << " % (cascade `steps/" << fin.trainStep << "/out/cascade.xml`).\n\n"
      << "![refinement path](plots/refinement.png) ([csv](plots/refinement.csv)); tables: "
         "[md](tables/refinement.md), [csv](tables/refinement.csv), "
         "[json](tables/refinement.json).\n\n"
      << "## Steps\n\n| step | this run | seconds |\n|---|---|---|\n";
  double sum = 0;
  for (const StepOutcome& o : result.steps) {
    rep << "| " << o.id << " | " << (o.skipped ? "skipped (complete)" : "ran") << " | "
        << fixed(o.seconds, 1) << " |\n";
    sum += o.seconds;
  }
  rep << "\nSum of step times: " << fixed(sum, 1)
      << " s; this run's wall time: " << fixed(wallSeconds, 1) << " s.\n";
  writeFileAtomic(dir / "report.md", rep.str());
  return table;
}

}  // namespace projmark
