// Planning and running the experiment grid. Each step is a `projmark`
// subcommand run as a subprocess of this same binary (/proc/self/exe): the
// experiment then depends on no generator/trainer library (eval stays
// renderer-free), a crash or a limit in one step cannot take the driver down,
// every step has a plain command line a farm could send as a job, and the
// tools' own resume (generator item records, trainer stage files) carries over
// unchanged when a run is killed in the middle of a step.
//
// Completion: DIR/steps/ID/STEP.json holds the step's signature (command +
// SHA-256 of its inputs) when it starts; DIR/steps/ID/DONE.json holds the same
// signature plus the duration, written atomically last. A step is skipped when
// DONE.json's signature equals the current one; a step whose STEP.json differs
// (spec, parameters or inputs changed) starts over from an empty folder; an
// incomplete step with the same signature is rerun in place and resumes.
#include "eval/experiment.h"

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <set>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/sha256.h"
#include "core/subprocess.h"

namespace projmark {
namespace {

namespace fs = std::filesystem;

std::string num(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

fs::path outOf(const std::string& id) {
  return fs::path("steps") / id / "out";
}

std::string generateId(const std::string& what) {
  return "generate_" + what;
}

std::optional<nlohmann::json> readJsonIfAny(const fs::path& file) {
  std::error_code ec;
  if (!fs::exists(file, ec)) return std::nullopt;
  try {
    return nlohmann::json::parse(readFile(file));
  } catch (const std::exception&) {
    return std::nullopt;  // a torn or foreign file: the step is not complete
  }
}

std::string utcNow() {
  std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

}  // namespace

fs::path ExperimentStep::stepDir() const {
  return fs::path("steps") / id;
}

fs::path stepOutDir(const fs::path& dir, const std::string& id) {
  return dir / outOf(id);
}

fs::path stepSpecFile(const fs::path& dir, const std::string& id) {
  return dir / "specs" / (id + ".json");
}

ExperimentStep makeGenerateStep(const fs::path& dir, const std::string& id,
                                const nlohmann::json& dataset,
                                const ExperimentRunOptions& options) {
  ExperimentStep s;
  s.id = id;
  s.kind = StepKind::Generate;
  s.specToWrite = dataset;
  const fs::path specFile = stepSpecFile(dir, s.id);
  s.args = {"generate",  specFile.string(),
            "-o",        (dir / outOf(s.id)).string(),
            "--seed",    std::to_string(options.seed),
            "--threads", std::to_string(options.threads),
            "--quiet"};
  s.inputs = {specFile};
  return s;
}

ExperimentStep makeTrainStep(const fs::path& dir, const std::string& id, const fs::path& vec,
                             const fs::path& vecInput, const fs::path& negatives,
                             const TrainingParams& t, const ExperimentRunOptions& options) {
  ExperimentStep s;
  s.id = id;
  s.kind = StepKind::Train;
  const fs::path& neg = negatives;
  const std::string threads = std::to_string(options.threads);
  s.args = {"train",
            "-data",
            (dir / outOf(s.id)).string(),
            "-vec",
            vec.string(),
            "-bg",
            (neg / "train" / "bg.txt").string(),
            "-numPos",
            std::to_string(t.numPos),
            "-numNeg",
            std::to_string(t.numNeg),
            "-numStages",
            std::to_string(t.numStages),
            "-w",
            std::to_string(t.w),
            "-h",
            std::to_string(t.h),
            "-mode",
            t.mode,
            "-maxFalseAlarmRate",
            num(t.maxFalseAlarmRate),
            "-minHitRate",
            num(t.minHitRate),
            "-maxWeakCount",
            std::to_string(t.maxWeakCount),
            "-numThreads",
            threads,
            "--seed",
            std::to_string(options.seed),
            "--quiet"};
  // Only with augmentation on, so that the signatures (and completed steps)
  // of specs without it stay what they were.
  if (t.rotateDeg > 0)
    s.args.insert(s.args.end(), {"--rotate-deg", num(t.rotateDeg), "--rotate-copies",
                                 std::to_string(t.rotateCopies)});
  // The manifests list the SHA-256 of every dataset file, so they stand
  // for the whole dataset.
  s.inputs = {vecInput};
  if (neg / "manifest.json" != vecInput) s.inputs.push_back(neg / "manifest.json");
  return s;
}

// `projmark createsamples -img TEMPLATE -bg NEGATIVES -vec OUT/positives.vec`:
// the template distorted in 2-D onto windows of the shared negatives.
ExperimentStep makeCreateSamplesStep(const fs::path& dir, const std::string& id,
                                     const CreateSamplesPositives& c, const fs::path& negatives,
                                     const TrainingParams& t, const ExperimentRunOptions& options) {
  ExperimentStep s;
  s.id = id;
  s.kind = StepKind::CreateSamples;
  s.args = {"createsamples",
            "-img",
            c.templateFile.string(),
            "-bg",
            (negatives / "train" / "bg.txt").string(),
            "-vec",
            (dir / outOf(s.id) / "positives.vec").string(),
            "-num",
            std::to_string(c.num),
            "-w",
            std::to_string(t.w),
            "-h",
            std::to_string(t.h),
            "-maxxangle",
            num(c.maxXAngle),
            "-maxyangle",
            num(c.maxYAngle),
            "-maxzangle",
            num(c.maxZAngle),
            "-maxidev",
            std::to_string(c.maxIDev),
            "-bgcolor",
            std::to_string(c.bgColor),
            "-bgthresh",
            std::to_string(c.bgThresh),
            "-rngseed",
            std::to_string(options.seed)};
  if (c.randInv) s.args.push_back("-randinv");
  if (c.context != 1) {
    s.args.push_back("--context");
    s.args.push_back(num(c.context));
  }
  s.inputs = {c.templateFile, negatives / "manifest.json"};
  return s;
}

ExperimentStep makeEvalStep(const fs::path& dir, const std::string& id, const fs::path& cascade,
                            const fs::path& annotations, const fs::path& datasetManifest,
                            const ExperimentEvaluation& e) {
  ExperimentStep s;
  s.id = id;
  s.kind = StepKind::Evaluate;
  s.args = {"eval",
            "--cascade",
            cascade.string(),
            "--coco",
            annotations.string(),
            "-o",
            (dir / outOf(s.id)).string(),
            "--scale-factor",
            num(e.scaleFactor),
            "--min-neighbors",
            std::to_string(e.minNeighbors),
            "--match",
            e.match,
            "--overlays",
            "errors"};
  if (e.match == "iou") s.args.insert(s.args.end(), {"--iou", num(e.iou)});
  if (e.minSizePx > 0) s.args.insert(s.args.end(), {"--min-size", std::to_string(e.minSizePx)});
  if (e.featureExtraction) s.args.push_back("--feature-extraction");
  s.inputs = {cascade, datasetManifest};
  return s;
}

std::vector<ExperimentStep> planExperiment(const ExperimentSpec& spec,
                                           const ExperimentRunOptions& options) {
  const fs::path& dir = options.outDir;
  std::vector<ExperimentStep> steps;
  if (spec.negatives)
    steps.push_back(makeGenerateStep(dir, generateId("negatives"), *spec.negatives, options));
  std::set<std::string> sets;
  for (const auto& m : spec.models) {
    if (m.createsamples || !sets.insert(m.trainingSet).second) continue;  // shared by variants
    ExperimentStep s = makeGenerateStep(dir, generateId(m.trainingSet), m.dataset, options);
    s.model = m.name;
    s.marker = m.marker;
    steps.push_back(s);
  }
  const fs::path sharedNeg = dir / outOf(generateId("negatives"));
  std::set<std::string> made;
  for (const auto& m : spec.models) {
    if (!m.createsamples || !made.insert(m.createsamplesStep).second) continue;  // one per marker
    ExperimentStep s = makeCreateSamplesStep(dir, m.createsamplesStep, *m.createsamples, sharedNeg,
                                             m.training, options);
    s.model = m.name;
    s.marker = m.marker;
    steps.push_back(s);
  }
  for (const auto& m : spec.models) {
    const fs::path data = dir / outOf(generateId(m.trainingSet));
    const fs::path neg = spec.negatives ? sharedNeg : data;
    // A training set's manifest stands for its .vec; a createsamples .vec for itself.
    fs::path vec = data / "train" / "positives.vec", vecInput = data / "manifest.json";
    if (m.createsamples) vec = vecInput = dir / outOf(m.createsamplesStep) / "positives.vec";
    ExperimentStep s =
        makeTrainStep(dir, "train_" + m.name, vec, vecInput, neg, m.training, options);
    s.model = m.name;
    s.marker = m.marker;
    steps.push_back(s);
  }
  for (const auto& t : spec.testSets) {
    for (std::size_t i = 0; i < t.markers.size(); ++i) {
      ExperimentStep s = makeGenerateStep(dir, generateId("test_" + t.name + "_" + t.markers[i]),
                                          t.datasets[i], options);
      s.testSet = t.name;
      s.marker = t.markers[i];
      steps.push_back(s);
    }
  }
  for (const auto& t : spec.testSets) {
    for (const auto& m : spec.models) {
      if (std::find(t.markers.begin(), t.markers.end(), m.marker) == t.markers.end()) continue;
      const fs::path test = dir / outOf(generateId("test_" + t.name + "_" + m.marker));
      const fs::path cascade = dir / outOf("train_" + m.name) / "cascade.xml";
      ExperimentStep s =
          makeEvalStep(dir, "eval_" + m.name + "_on_" + t.name, cascade,
                       test / "test" / "annotations.json", test / "manifest.json", spec.evaluation);
      s.model = m.name;
      s.marker = m.marker;
      s.testSet = t.name;
      steps.push_back(s);
    }
  }
  return steps;
}

nlohmann::json stepSignature(const ExperimentStep& step, const ExperimentRunOptions& options) {
  nlohmann::json j;
  j["command"] = step.args;
  nlohmann::json inputs = nlohmann::json::object();
  for (const auto& in : step.inputs) {
    std::error_code ec;
    inputs[fs::relative(in, options.outDir, ec).generic_string()] =
        fs::exists(in) ? sha256File(in) : std::string("missing");
  }
  j["inputs"] = inputs;
  return j;
}

bool stepComplete(const ExperimentStep& step, const ExperimentRunOptions& options) {
  auto done = readJsonIfAny(options.outDir / step.stepDir() / "DONE.json");
  if (!done || !done->contains("signature")) return false;
  if (step.specToWrite) {
    // The spec file is an input: compare what we would write, not the file.
    const fs::path specFile = stepSpecFile(options.outDir, step.id);
    if (!fs::exists(specFile) || readFile(specFile) != step.specToWrite->dump(2) + "\n")
      return false;
  }
  for (const auto& in : step.inputs)
    if (!fs::exists(in)) return false;
  return (*done)["signature"] == stepSignature(step, options);
}

std::vector<std::size_t> stepDependencies(const std::vector<ExperimentStep>& steps, std::size_t i,
                                          const fs::path& dir) {
  std::vector<std::size_t> deps;
  for (std::size_t j = 0; j < i && j < steps.size(); ++j) {
    const fs::path out = stepOutDir(dir, steps[j].id);
    for (const auto& in : steps[i].inputs) {
      // Component-wise prefix: steps/generate_a/out is not a prefix of steps/generate_ab/out.
      if (std::mismatch(out.begin(), out.end(), in.begin(), in.end()).first == out.end()) {
        deps.push_back(j);
        break;
      }
    }
  }
  return deps;
}

void writeStepSpec(const ExperimentStep& step, const fs::path& dir) {
  if (!step.specToWrite) return;
  fs::create_directories(dir / "specs");
  const fs::path specFile = stepSpecFile(dir, step.id);
  const std::string text = step.specToWrite->dump(2) + "\n";
  if (!fs::exists(specFile) || readFile(specFile) != text) writeFileAtomic(specFile, text);
}

nlohmann::json clearStaleStepFolder(const ExperimentStep& step,
                                    const ExperimentRunOptions& options) {
  const fs::path stepDir = options.outDir / step.stepDir();
  nlohmann::json signature = stepSignature(step, options);
  auto started = readJsonIfAny(stepDir / "STEP.json");
  if (started && (*started)["signature"] != signature) fs::remove_all(stepDir);
  return signature;
}

StepOutcome runExperimentStep(const ExperimentStep& s, const ExperimentRunOptions& options) {
  // /proc/self/exe itself, not the file it names: a rebuild that replaces the
  // binary mid-run cannot switch the remaining steps to another version.
  const fs::path exe = options.executable.empty() ? fs::path("/proc/self/exe") : options.executable;
  fs::create_directories(options.outDir / "specs");
  const fs::path stepDir = options.outDir / s.stepDir();
  StepOutcome o;
  o.id = s.id;
  if (stepComplete(s, options)) {
    auto done = readJsonIfAny(stepDir / "DONE.json");
    o.skipped = true;
    o.seconds = done->value("seconds", 0.0);
    return o;
  }
  writeStepSpec(s, options.outDir);
  for (const auto& in : s.inputs)
    if (!fs::exists(in))
      throw std::runtime_error("step " + s.id + ": input " + in.string() +
                               " is missing (did an earlier step fail to write it?)");
  const nlohmann::json signature = clearStaleStepFolder(s, options);
  fs::create_directories(stepDir);
  fs::remove(stepDir / "DONE.json");
  writeFileAtomic(stepDir / "STEP.json", nlohmann::json{{"signature", signature}}.dump(2) + "\n");
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path log = stepDir / "log.txt";
  {
    std::ofstream l(log, std::ios::app);
    l << "$ projmark";
    for (const auto& a : s.args) l << ' ' << a;
    l << "\n";
  }
  const int rc = runSubprocess(exe, "projmark", s.args, log);
  o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (rc != 0) {
    std::string msg = "step " + s.id + " failed with exit code " + std::to_string(rc) + "; log " +
                      log.string() + ":\n" + tailOfFile(log, 8);
    if (rc == kExitBadInput) throw InputError(msg);
    throw std::runtime_error(msg);
  }
  nlohmann::json done = {{"signature", signature},
                         {"seconds", o.seconds},
                         {"finished_utc", utcNow()},
                         {"log", "log.txt"}};
  writeFileAtomic(stepDir / "DONE.json", done.dump(2) + "\n");
  return o;
}

std::vector<StepOutcome> runExperiment(const ExperimentSpec& spec,
                                       const ExperimentRunOptions& options,
                                       const StepObserver& observer) {
  const std::vector<ExperimentStep> steps = planExperiment(spec, options);
  std::vector<StepOutcome> outcomes;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const ExperimentStep& s = steps[i];
    const bool complete = stepComplete(s, options);
    if (observer && !complete) observer(i, steps.size(), s, "running");
    StepOutcome o = runExperimentStep(s, options);
    if (observer) {
      char secs[32];
      std::snprintf(secs, sizeof secs, "done in %.1f s", o.seconds);
      observer(i, steps.size(), s, o.skipped ? std::string("skipped (complete)") : secs);
    }
    outcomes.push_back(o);
  }
  return outcomes;
}

}  // namespace projmark
