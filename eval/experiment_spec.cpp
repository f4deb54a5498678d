// Parsing of experiment specs (field table in eval/experiment.h) and the
// paper's published figures (Tables 3 and 5) used as reference columns.
#include <algorithm>
#include <cmath>
#include <set>

#include "core/error.h"
#include "eval/experiment.h"

namespace projmark {
namespace {

const std::vector<std::string> kMarkers = {"square", "circle", "cross", "coded"};
const std::vector<std::string> kPresets = {"minimal", "reduced", "extended", "full"};

std::vector<std::string> stringList(const JsonReader& r, const std::string& key,
                                    const std::vector<std::string>& allowed) {
  JsonReader a = r.array(key);
  if (a.size() == 0) throwInputError(a.file(), a.path(), "expected a non-empty array");
  std::vector<std::string> out;
  for (std::size_t i = 0; i < a.size(); ++i) {
    JsonReader e = a[i];
    std::string s = e.asString();
    if (std::find(allowed.begin(), allowed.end(), s) == allowed.end()) {
      std::string list;
      for (const auto& x : allowed) list += (list.empty() ? "" : ", ") + x;
      throwInputError(e.file(), e.path(), "expected one of " + list);
    }
    if (std::find(out.begin(), out.end(), s) != out.end())
      throwInputError(e.file(), e.path(), "'" + s + "' is listed twice");
    out.push_back(s);
  }
  return out;
}

nlohmann::json withMarker(const nlohmann::json& base, const std::string& marker) {
  nlohmann::json m = base.contains("marker") ? base["marker"] : nlohmann::json(marker);
  if (m.is_object())
    m["shape"] = marker;
  else
    m = marker;
  return m;
}

nlohmann::json patchObject(const JsonReader& r, const std::string& key) {
  auto m = r.optionalObject(key);
  if (!m) return nlohmann::json::object();
  // The generator validates the patched spec (and names its fields); here we
  // only take the object.
  for (auto it = m->json().begin(); it != m->json().end(); ++it) m->markUsed(it.key());
  return m->json();
}

// A variant's `createsamples` object (docs/experiment.md). The template path
// keeps "{marker}"; each model replaces it with its marker.
CreateSamplesPositives parseCreateSamples(const JsonReader& c) {
  CreateSamplesPositives p;
  p.templateFile = c.filePath("template");
  p.maxXAngle = c.number("maxxangle", p.maxXAngle, {0.0, 3.2});
  p.maxYAngle = c.number("maxyangle", p.maxYAngle, {0.0, 3.2});
  p.maxZAngle = c.number("maxzangle", p.maxZAngle, {0.0, 3.2});
  p.maxIDev = static_cast<int>(c.integer("maxidev", p.maxIDev, {0.0, 255.0}));
  p.bgColor = static_cast<int>(c.integer("bgcolor", p.bgColor, {0.0, 255.0}));
  p.bgThresh = static_cast<int>(c.integer("bgthresh", p.bgThresh, {0.0, 255.0}));
  p.randInv = c.boolean("randinv", p.randInv);
  p.context = c.number("context", p.context, {1.0, 16.0});
  c.finish();
  return p;
}

std::filesystem::path templateFor(const std::filesystem::path& pattern, const std::string& marker) {
  std::string s = pattern.string();
  for (std::size_t at; (at = s.find("{marker}")) != std::string::npos;) s.replace(at, 8, marker);
  return std::filesystem::absolute(s).lexically_normal();
}

}  // namespace

nlohmann::json trainingSetSpec(const nlohmann::json& base, const std::string& name,
                               const std::string& marker, const std::string& preset, int numPos,
                               bool sharedNegatives) {
  nlohmann::json d = base;
  d.erase("validation");
  d.erase("test");
  d["name"] = name;
  d["marker"] = withMarker(base, marker);
  d["effects"] = preset;
  if (!d.contains("positives") || !d["positives"].is_object())
    d["positives"] = nlohmann::json::object();
  d["positives"]["count"] = numPos + numPos / 10 + 2;
  if (sharedNegatives) d.erase("negatives");
  return d;
}

nlohmann::json negativesSpec(const nlohmann::json& base, const std::string& name,
                             const std::string& marker, int numNeg) {
  nlohmann::json n = base;
  n.erase("validation");
  n.erase("test");
  n["name"] = name;
  n["marker"] = withMarker(base, marker);
  n.erase("positives");
  if (!n.contains("negatives") || !n["negatives"].is_object())
    n["negatives"] = nlohmann::json::object();
  // Every model mines its numNeg windows per stage from these crops; at least
  // the largest numNeg crops keep the first stages from running dry.
  const std::int64_t have = n["negatives"].value("count", std::int64_t{0});
  n["negatives"]["count"] = std::max<std::int64_t>(have, numNeg);
  return n;
}

nlohmann::json readDatasetSpecMember(const JsonReader& r, const std::string& key) {
  JsonReader ts = r.member(key);
  if (ts.isString()) {
    std::filesystem::path p = r.filePath(key);
    if (!std::filesystem::exists(p))
      throwInputError(ts.file(), ts.path(), "dataset spec '" + p.string() + "' does not exist");
    nlohmann::json base = JsonDocument::load(p).json();
    if (!base.is_object()) throwInputError(p.string(), "", "expected a dataset spec object");
    return base;
  }
  if (ts.isObject()) {
    // The generator validates the dataset spec (and names its fields).
    for (auto it = ts.json().begin(); it != ts.json().end(); ++it) ts.markUsed(it.key());
    return ts.json();
  }
  throwInputError(ts.file(), ts.path(), "expected a dataset spec path or object");
}

ExperimentEvaluation parseEvaluation(const JsonReader& e) {
  ExperimentEvaluation v;
  v.scaleFactor = e.number("scale_factor", 1.1, {1.0, 10.0, true});
  v.minNeighbors = static_cast<int>(e.integer("min_neighbors", 3, {0.0, 1000.0}));
  v.minSizePx = static_cast<int>(e.integer("min_size_px", 0, {0.0, 100000.0}));
  v.match = e.choice("match", {"contain", "iou"}, "contain");
  v.iou = e.number("iou", 0.5, {0.0, 1.0});
  v.featureExtraction = e.boolean("feature_extraction", false);
  e.finish();
  return v;
}

TrainingParams parseTrainingParams(const JsonReader& r, TrainingParams p) {
  p.mode = r.choice("mode", {"BASIC", "CORE", "ALL"}, p.mode);
  p.maxFalseAlarmRate = r.number("maxFalseAlarmRate", p.maxFalseAlarmRate, {0.0, 1.0, true});
  p.minHitRate = r.number("minHitRate", p.minHitRate, {0.0, 1.0, true});
  p.numPos = static_cast<int>(r.integer("numPos", p.numPos, {1.0, 1e7}));
  p.numNeg = static_cast<int>(r.integer("numNeg", p.numNeg, {1.0, 1e7}));
  p.numStages = static_cast<int>(r.integer("numStages", p.numStages, {1.0, 100.0}));
  p.w = static_cast<int>(r.integer("w", p.w, {1.0, 1024.0}));
  p.h = static_cast<int>(r.integer("h", p.h, {1.0, 1024.0}));
  p.maxWeakCount = static_cast<int>(r.integer("maxWeakCount", p.maxWeakCount, {1.0, 10000.0}));
  p.rotateDeg = r.number("rotateDeg", p.rotateDeg, {0.0, 180.0});
  p.rotateCopies = static_cast<int>(r.integer("rotateCopies", p.rotateCopies, {1.0, 100.0}));
  r.finish();
  return p;
}

ExperimentSpec parseExperimentSpec(const JsonDocument& doc) {
  JsonReader r = doc.root();
  if (!r.isObject()) throwInputError(r.file(), "", "expected a JSON object");
  ExperimentSpec s;
  s.name = r.string("name", std::filesystem::path(doc.name()).stem().string());
  s.markers = stringList(r, "markers", kMarkers);
  s.presets = stringList(r, "presets", kPresets);

  nlohmann::json base = readDatasetSpecMember(r, "training_set");
  base.erase("validation");
  base.erase("test");
  const bool shared = r.boolean("shared_negatives", true);

  TrainingParams defaults;
  if (auto t = r.optionalObject("training")) defaults = parseTrainingParams(*t, defaults);

  // Variants multiply the grid: every marker x preset is trained once per
  // variant (e.g. with and without rotation augmentation).
  struct Variant {
    std::string name;
    std::optional<JsonReader> training;
    nlohmann::json dataset = nlohmann::json::object();
    std::optional<CreateSamplesPositives> createsamples;
    std::optional<JsonReader> createsamplesReader;  // for errors naming the field
  };
  std::vector<Variant> variants;
  if (auto va = r.optionalArray("variants")) {
    if (va->size() == 0) throwInputError(va->file(), va->path(), "expected at least one variant");
    std::set<std::string> names;
    for (std::size_t i = 0; i < va->size(); ++i) {
      JsonReader v = (*va)[i];
      Variant x;
      x.name = v.string("name");
      if (x.name.empty() ||
          x.name.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789") != std::string::npos)
        throwInputError(v.file(), v.path() + "/name", "expected lower-case letters and digits");
      if (!names.insert(x.name).second)
        throwInputError(v.file(), v.path() + "/name", "variant '" + x.name + "' is listed twice");
      x.training = v.optionalObject("training");
      if (x.training) parseTrainingParams(*x.training, defaults);  // checks fields now
      x.dataset = patchObject(v, "dataset");
      if ((x.createsamplesReader = v.optionalObject("createsamples"))) {
        x.createsamples = parseCreateSamples(*x.createsamplesReader);
        if (!x.dataset.empty())
          throwInputError(v.file(), v.path() + "/dataset",
                          "a createsamples variant renders no training set to patch");
        if (!shared)
          throwInputError(x.createsamplesReader->file(), x.createsamplesReader->path(),
                          "needs shared_negatives: the templates are composited onto the shared "
                          "negatives' windows, and the cascade is trained against them");
      }
      v.finish();
      variants.push_back(std::move(x));
    }
  } else {
    variants.push_back({});
  }

  std::optional<JsonReader> modelsReader = r.optionalObject("models");
  std::set<std::string> known;
  int maxNeg = 0;
  for (const auto& marker : s.markers) {
    for (const auto& preset : s.presets) {
      const std::string gridName = marker + "_" + preset;
      known.insert(gridName);
      TrainingParams gridTraining = defaults;
      nlohmann::json patch = nlohmann::json::object();
      if (modelsReader && modelsReader->has(gridName)) {
        JsonReader mr = modelsReader->object(gridName);
        if (auto t = mr.optionalObject("training"))
          gridTraining = parseTrainingParams(*t, defaults);
        patch = patchObject(mr, "dataset");
        mr.finish();
      }
      for (const Variant& v : variants) {
        ExperimentModel m;
        m.marker = marker;
        m.preset = preset;
        m.variant = v.name;
        m.name = v.name.empty() ? gridName : gridName + "_" + v.name;
        m.training = v.training ? parseTrainingParams(*v.training, gridTraining) : gridTraining;
        maxNeg = std::max(maxNeg, m.training.numNeg);
        if (v.createsamples) {
          m.createsamples = *v.createsamples;
          m.createsamples->templateFile = templateFor(v.createsamples->templateFile, marker);
          if (!std::filesystem::is_regular_file(m.createsamples->templateFile))
            throwInputError(
                v.createsamplesReader->file(), v.createsamplesReader->path() + "/template",
                "marker template '" + m.createsamples->templateFile.string() + "' does not exist");
          m.createsamples->num = m.training.numPos + m.training.numPos / 10 + 2;
          m.createsamplesStep = "createsamples_" + marker + "_" + v.name;
          s.models.push_back(std::move(m));
          continue;
        }
        // Variants that change only training flags share one training set.
        const bool ownSet = !v.dataset.empty();
        m.trainingSet = "train_" + (ownSet ? m.name : gridName);
        nlohmann::json d = trainingSetSpec(base, s.name + "_" + (ownSet ? m.name : gridName),
                                           marker, preset, m.training.numPos, shared);
        d.merge_patch(patch);
        d.merge_patch(v.dataset);
        m.dataset = d;
        s.models.push_back(std::move(m));
      }
    }
  }
  // Variants sharing a training set (presets sharing a createsamples step)
  // need it large enough for each of them.
  for (auto& m : s.models)
    for (const auto& o : s.models) {
      if (!m.trainingSet.empty() && o.trainingSet == m.trainingSet &&
          o.dataset["positives"]["count"] > m.dataset["positives"]["count"])
        m.dataset["positives"]["count"] = o.dataset["positives"]["count"];
      if (m.createsamples && o.createsamples && o.createsamplesStep == m.createsamplesStep)
        m.createsamples->num = std::max(m.createsamples->num, o.createsamples->num);
    }
  if (modelsReader) {
    for (auto it = modelsReader->json().begin(); it != modelsReader->json().end(); ++it)
      if (!known.count(it.key()))
        throwInputError(modelsReader->file(), modelsReader->path() + "/" + it.key(),
                        "not a model of this grid (expected MARKER_PRESET of markers x presets)");
  }
  if (shared) s.negatives = negativesSpec(base, s.name + "_negatives", s.markers.front(), maxNeg);

  JsonReader tsets = r.array("test_sets");
  if (tsets.size() == 0) throwInputError(tsets.file(), tsets.path(), "expected a test set");
  std::set<std::string> testNames;
  for (std::size_t i = 0; i < tsets.size(); ++i) {
    JsonReader t = tsets[i];
    ExperimentTestSet set;
    set.name = t.string("name");
    if (set.name.empty() || set.name.find_first_of("/\\ .") != std::string::npos)
      throwInputError(t.file(), t.path() + "/name", "expected a name without '/', '.' or spaces");
    if (!testNames.insert(set.name).second)
      throwInputError(t.file(), t.path() + "/name", "test set '" + set.name + "' is listed twice");
    set.table = t.string("table", set.name);
    set.title = t.string("title", set.name);
    set.markers = t.has("markers") ? stringList(t, "markers", s.markers) : s.markers;
    JsonReader sessions = t.array("sessions");
    if (sessions.size() == 0)
      throwInputError(sessions.file(), sessions.path(), "expected at least one test session");
    nlohmann::json patch = patchObject(t, "dataset");
    t.finish();
    for (const auto& marker : set.markers) {
      nlohmann::json d = base;
      d.erase("positives");
      d.erase("negatives");
      d["name"] = s.name + "_test_" + set.name + "_" + marker;
      d["marker"] = withMarker(base, marker);
      d["test"] = sessions.json();
      d.merge_patch(patch);
      set.datasets.push_back(d);
    }
    s.testSets.push_back(std::move(set));
  }

  if (auto e = r.optionalObject("evaluation")) s.evaluation = parseEvaluation(*e);
  r.finish();
  return s;
}

ExperimentSpec loadExperimentSpec(const std::filesystem::path& file) {
  if (!std::filesystem::exists(file))
    throw InputError(file.string() + ": experiment spec does not exist");
  return parseExperimentSpec(JsonDocument::load(file));
}

const std::vector<PaperResult>& paperResults() {
  // Transcribed from the paper's Table 3 (side door) and Table 5 (B-pillar).
  // The "Real samples" rows are left out: projmark has no real photographs.
  static const std::vector<PaperResult> kTable = {
      {"table3", "square", "minimal", 0.9500, 0.8338, 0.8881},
      {"table3", "square", "reduced", 0.9496, 0.9586, 0.9541},
      {"table3", "square", "extended", 0.9748, 0.9698, 0.9723},
      {"table3", "square", "full", 0.9949, 0.9058, 0.9483},
      {"table3", "circle", "minimal", 0.9697, 0.8905, 0.9284},
      {"table3", "circle", "reduced", 0.9692, 0.9570, 0.9631},
      {"table3", "circle", "extended", 0.9923, 0.9595, 0.9756},
      {"table3", "circle", "full", 0.9842, 0.9685, 0.9763},
      {"table3", "cross", "minimal", 0.9333, 0.5796, 0.7151},
      {"table3", "cross", "reduced", 0.9932, 0.9839, 0.9885},
      {"table3", "cross", "extended", 0.9885, 0.9889, 0.9887},
      {"table3", "cross", "full", 0.9962, 0.9881, 0.9921},
      {"table5", "square", "minimal", 0.9243, 0.8959, 0.9099},
      {"table5", "square", "reduced", 0.9806, 0.9786, 0.9796},
      {"table5", "square", "extended", 0.9949, 0.9868, 0.9908},
      {"table5", "square", "full", 0.9969, 0.9503, 0.9730},
      {"table5", "circle", "minimal", 0.9918, 0.9390, 0.9647},
      {"table5", "circle", "reduced", 0.9888, 0.9827, 0.9857},
      {"table5", "circle", "extended", 0.9918, 0.9908, 0.9913},
      {"table5", "circle", "full", 0.9918, 0.9939, 0.9928},
      {"table5", "cross", "minimal", 0.9601, 0.7039, 0.8123},
      {"table5", "cross", "reduced", 0.9918, 0.9969, 0.9943},
      {"table5", "cross", "extended", 0.9898, 0.9979, 0.9938},
      {"table5", "cross", "full", 0.9928, 0.9959, 0.9943},
  };
  return kTable;
}

std::optional<PaperResult> findPaperResult(const std::string& table, const std::string& marker,
                                           const std::string& preset) {
  for (const PaperResult& p : paperResults())
    if (table == p.table && marker == p.marker && preset == p.preset) return p;
  return std::nullopt;
}

}  // namespace projmark
