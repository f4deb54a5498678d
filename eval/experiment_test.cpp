// Experiment specs and plans: the shipped specs parse into the paper's grid
// (Table 2 parameters per model), the plan orders steps by dependency, and
// bad specs name the file and JSON path.
#include "eval/experiment.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "core/error.h"

namespace projmark {
namespace {

const std::filesystem::path kSource = PROJMARK_SOURCE_DIR;

const ExperimentModel& model(const ExperimentSpec& s, const std::string& name) {
  auto it = std::find_if(s.models.begin(), s.models.end(),
                         [&](const ExperimentModel& m) { return m.name == name; });
  if (it == s.models.end()) throw std::runtime_error("no model " + name);
  return *it;
}

std::string argAfter(const ExperimentStep& s, const std::string& flag) {
  auto it = std::find(s.args.begin(), s.args.end(), flag);
  return it == s.args.end() || it + 1 == s.args.end() ? "" : *(it + 1);
}

TEST(ExperimentSpec, PaperGridHasTable2Parameters) {
  const ExperimentSpec s = loadExperimentSpec(kSource / "scenes/experiments/paper.json");
  ASSERT_EQ(s.models.size(), 12u);
  const ExperimentModel& crossMin = model(s, "cross_minimal");
  EXPECT_EQ(crossMin.training.mode, "BASIC");
  EXPECT_EQ(crossMin.training.numPos, 40);
  EXPECT_EQ(crossMin.training.numNeg, 160);
  EXPECT_EQ(model(s, "circle_full").training.maxFalseAlarmRate, 0.4);
  EXPECT_EQ(model(s, "square_reduced").training.numNeg, 320);
  // The training set: the marker and preset of the model, Table 2's count
  // (+10 % +2 spare), no negatives (shared), no validation or test frames.
  const nlohmann::json& d = model(s, "circle_extended").dataset;
  EXPECT_EQ(d["marker"]["shape"], "circle");
  EXPECT_EQ(d["effects"], "extended");
  EXPECT_EQ(d["positives"]["count"], 240 + 24 + 2);
  EXPECT_FALSE(d.contains("negatives"));
  EXPECT_FALSE(d.contains("test"));
  ASSERT_TRUE(s.negatives.has_value());
  EXPECT_EQ((*s.negatives)["negatives"]["count"], 1500);  // cross_extended's numNeg
  EXPECT_FALSE(s.negatives->contains("positives"));

  ASSERT_EQ(s.testSets.size(), 4u);
  EXPECT_EQ(s.testSets[0].table, "table3");
  EXPECT_EQ(s.testSets[1].table, "table5");
  EXPECT_EQ(s.testSets[3].markers, std::vector<std::string>{"square"});
  EXPECT_EQ(s.testSets[0].datasets[1]["marker"]["shape"], "circle");
  EXPECT_EQ(s.testSets[0].datasets[1]["test"].size(), 2u);

  ExperimentRunOptions opt;
  opt.outDir = "/nonexistent/out";
  const auto steps = planExperiment(s, opt);
  // 1 negatives + 12 training sets + 12 cascades + (3 + 3 + 3 + 1) test sets
  // + (12 + 12 + 12 + 4) evaluations.
  EXPECT_EQ(steps.size(), 75u);
  EXPECT_FALSE(stepComplete(steps.front(), opt));
}

TEST(ExperimentSpec, PlanOrdersStepsByDependency) {
  const ExperimentSpec s = loadExperimentSpec(kSource / "scenes/experiments/tiny.json");
  ExperimentRunOptions opt;
  opt.outDir = "/tmp/x";
  opt.seed = 7;
  opt.threads = 2;
  const auto steps = planExperiment(s, opt);
  std::vector<std::string> ids;
  for (const auto& st : steps) ids.push_back(st.id);
  const std::vector<std::string> expected = {"generate_negatives",
                                             "generate_train_square_minimal",
                                             "generate_train_square_full",
                                             "train_square_minimal",
                                             "train_square_full",
                                             "generate_test_door_square",
                                             "generate_test_bpillar_square",
                                             "eval_square_minimal_on_door",
                                             "eval_square_full_on_door",
                                             "eval_square_minimal_on_bpillar",
                                             "eval_square_full_on_bpillar"};
  EXPECT_EQ(ids, expected);
  const ExperimentStep& train = steps[3];
  EXPECT_EQ(train.args.front(), "train");
  EXPECT_EQ(argAfter(train, "-mode"), "BASIC");  // the model's override
  EXPECT_EQ(argAfter(steps[4], "-mode"), "ALL");
  EXPECT_EQ(argAfter(train, "-numPos"), "30");
  EXPECT_EQ(argAfter(train, "--seed"), "7");
  EXPECT_EQ(argAfter(train, "-numThreads"), "2");
  EXPECT_EQ(argAfter(train, "-bg"), "/tmp/x/steps/generate_negatives/out/train/bg.txt");
  EXPECT_EQ(argAfter(train, "-vec"),
            "/tmp/x/steps/generate_train_square_minimal/out/train/positives.vec");
  const ExperimentStep& ev = steps[7];
  EXPECT_EQ(argAfter(ev, "--cascade"), "/tmp/x/steps/train_square_minimal/out/cascade.xml");
  EXPECT_EQ(argAfter(ev, "--coco"),
            "/tmp/x/steps/generate_test_door_square/out/test/annotations.json");
  EXPECT_EQ(argAfter(steps[1], "--seed"), "7");
}

TEST(ExperimentSpec, PaperFiguresAreTheTables) {
  auto p = findPaperResult("table3", "cross", "minimal");
  ASSERT_TRUE(p);
  EXPECT_DOUBLE_EQ(p->recall, 0.9333);
  EXPECT_DOUBLE_EQ(p->precision, 0.5796);
  EXPECT_DOUBLE_EQ(p->f1, 0.7151);
  p = findPaperResult("table5", "circle", "full");
  ASSERT_TRUE(p);
  EXPECT_DOUBLE_EQ(p->f1, 0.9928);
  EXPECT_FALSE(findPaperResult("table3", "coded", "full"));
  EXPECT_EQ(paperResults().size(), 24u);
  // F1 = 2rp/(r+p) holds for every published row to the 4 printed decimals.
  for (const PaperResult& r : paperResults())
    EXPECT_NEAR(r.f1, 2 * r.recall * r.precision / (r.recall + r.precision), 1.5e-4)
        << r.table << " " << r.marker << " " << r.preset;
}

void expectError(const std::string& text, const std::string& fragment) {
  try {
    parseExperimentSpec(JsonDocument::parse(text, "spec.json"));
    ADD_FAILURE() << "no error for " << text;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("spec.json"), std::string::npos) << e.what();
  }
}

TEST(ExperimentSpec, BadSpecsNameTheField) {
  const std::string ok =
      R"("training_set": {"marker": "square"}, "test_sets": [{"name": "door", "sessions": [{"part": "door"}]}])";
  expectError(R"({"markers": ["square"], "presets": ["full"], "trainnig": {}, )" + ok + "}",
              "trainnig");
  expectError(R"({"markers": ["hexagon"], "presets": ["full"], )" + ok + "}", "/markers/0");
  expectError(R"({"markers": ["square"], "presets": ["full", "full"], )" + ok + "}", "/presets/1");
  expectError(
      R"({"markers": ["square"], "presets": ["full"], "training": {"maxFalseAlarmRate": 0}, )" +
          ok + "}",
      "/training/maxFalseAlarmRate");
  expectError(
      R"({"markers": ["square"], "presets": ["full"], "models": {"circle_full": {}}, )" + ok + "}",
      "/models/circle_full");
  expectError(
      R"({"markers": ["square"], "presets": ["full"], "training_set": {}, "test_sets": []})",
      "/test_sets");
}

TEST(ExperimentSpec, RotationVariantsShareOrOwnTheirTrainingSets) {
  const ExperimentSpec s = loadExperimentSpec(kSource / "scenes/experiments/rotation.json");
  ASSERT_EQ(s.models.size(), 6u);  // square, cross x full x 3 variants
  const ExperimentModel& up = model(s, "square_full_upright");
  const ExperimentModel& aug = model(s, "square_full_augtrain");
  const ExperimentModel& ren = model(s, "square_full_augrender");
  EXPECT_EQ(up.variant, "upright");
  EXPECT_EQ(up.training.rotateDeg, 0);
  EXPECT_EQ(aug.training.rotateDeg, 45);
  EXPECT_EQ(aug.training.rotateCopies, 2);
  // Trainer augmentation reuses the upright training set; rendered rotation
  // needs its own, with the positives' rotation range patched in.
  EXPECT_EQ(up.trainingSet, "train_square_full");
  EXPECT_EQ(aug.trainingSet, "train_square_full");
  EXPECT_EQ(ren.trainingSet, "train_square_full_augrender");
  EXPECT_EQ(ren.dataset["positives"]["rotation_deg"], nlohmann::json::array({-45, 45}));
  EXPECT_FALSE(up.dataset["positives"].contains("rotation_deg"));
  EXPECT_EQ(s.testSets[2].datasets[0]["test"][0]["rotation_deg"], nlohmann::json::array({25, 35}));

  ExperimentRunOptions opt;
  opt.outDir = "/nonexistent/out";
  const auto steps = planExperiment(s, opt);
  // 1 negatives + 4 training sets + 6 cascades + 6 test sets (square: 4 bins,
  // cross: rot0 and rot15 only) + 18 evaluations.
  EXPECT_EQ(steps.size(), 1u + 4u + 6u + 6u + 18u);
  auto find = [&](const std::string& id) {
    auto it = std::find_if(steps.begin(), steps.end(),
                           [&](const ExperimentStep& x) { return x.id == id; });
    if (it == steps.end()) throw std::runtime_error("no step " + id);
    return *it;
  };
  const ExperimentStep train = find("train_square_full_augtrain");
  EXPECT_EQ(argAfter(train, "--rotate-deg"), "45");
  EXPECT_EQ(argAfter(train, "--rotate-copies"), "2");
  EXPECT_NE(argAfter(train, "-vec").find("generate_train_square_full/out"), std::string::npos);
  // Without augmentation the flags are absent (older signatures unchanged).
  const ExperimentStep plain = find("train_square_full_upright");
  EXPECT_EQ(std::find(plain.args.begin(), plain.args.end(), "--rotate-deg"), plain.args.end());
  EXPECT_NE(argAfter(find("train_square_full_augrender"), "-vec")
                .find("generate_train_square_full_augrender/out"),
            std::string::npos);
  find("eval_cross_full_augrender_on_rot15");
  find("eval_square_full_augrender_on_rot45");
  EXPECT_THROW(find("eval_cross_full_augrender_on_rot45"), std::runtime_error);
}

TEST(ExperimentSpec, BadVariantsNameThePath) {
  auto err = [](const std::string& variants) {
    const std::string text =
        R"({"markers": ["square"], "presets": ["full"], "training_set": {"marker": "square"},
            "test_sets": [{"name": "t", "sessions": [{"part": "plate"}]}], "variants": )" +
        variants + "}";
    try {
      parseExperimentSpec(JsonDocument::parse(text, "v.json"));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(err(R"([{"name": "a"}, {"name": "a"}])").find("v.json: /variants/1/name"),
            std::string::npos);
  EXPECT_NE(err(R"([{"name": "A_b"}])").find("/variants/0/name"), std::string::npos);
  EXPECT_NE(err(R"([{"name": "a", "training": {"rotateDeg": 500}}])")
                .find("/variants/0/training/rotateDeg"),
            std::string::npos);
  EXPECT_NE(err(R"([{"name": "a", "trainng": {}}])").find("/variants/0/trainng"),
            std::string::npos);
  EXPECT_NE(err("[]").find("/variants"), std::string::npos);
}

TEST(ExperimentSpec, CreateSamplesVariantTrainsOnTheTemplateCompositedOntoTheSharedNegatives) {
  const ExperimentSpec s = loadExperimentSpec(kSource / "scenes/experiments/ablation.json");
  ASSERT_EQ(s.models.size(), 30u);  // 3 markers x 1 preset x 10 variants
  const ExperimentModel& cs = model(s, "circle_full_createsamples");
  ASSERT_TRUE(cs.createsamples.has_value());
  EXPECT_EQ(cs.createsamples->templateFile,
            std::filesystem::absolute(kSource / "assets/markers/circle.png").lexically_normal());
  EXPECT_EQ(cs.createsamples->num, 1000 + 100 + 2);
  EXPECT_EQ(cs.createsamples->maxZAngle, 0.3);
  EXPECT_EQ(cs.trainingSet, "");
  EXPECT_FALSE(model(s, "circle_full_rendered").createsamples.has_value());
  // An effect-off arm renders its own training set with that effect off.
  EXPECT_EQ(model(s, "cross_full_noblur").dataset["effects"]["blur"], false);
  EXPECT_EQ(model(s, "cross_full_noblur").trainingSet, "train_cross_full_noblur");

  ExperimentRunOptions opt;
  opt.outDir = "/tmp/ablation";
  opt.seed = 5;
  const auto steps = planExperiment(s, opt);
  auto index = [&](const std::string& id) {
    for (std::size_t i = 0; i < steps.size(); ++i)
      if (steps[i].id == id) return i;
    throw std::runtime_error("no step " + id);
  };
  // No training set is rendered for a createsamples arm; one createsamples
  // step per marker, after the negatives it composites onto.
  EXPECT_THROW(index("generate_train_circle_full_createsamples"), std::runtime_error);
  const ExperimentStep& c = steps[index("createsamples_circle_createsamples")];
  EXPECT_EQ(c.kind, StepKind::CreateSamples);
  EXPECT_EQ(c.args.front(), "createsamples");
  EXPECT_EQ(argAfter(c, "-img"), cs.createsamples->templateFile.string());
  EXPECT_EQ(argAfter(c, "-bg"), "/tmp/ablation/steps/generate_negatives/out/train/bg.txt");
  EXPECT_EQ(argAfter(c, "-vec"),
            "/tmp/ablation/steps/createsamples_circle_createsamples/out/positives.vec");
  EXPECT_EQ(argAfter(c, "-num"), "1102");
  EXPECT_EQ(argAfter(c, "-maxxangle"), "0.5");
  EXPECT_EQ(argAfter(c, "-rngseed"), "5");
  // The marker at half the sample, as in the rendered 2:1 positives.
  EXPECT_EQ(cs.createsamples->context, 2);
  EXPECT_EQ(argAfter(c, "--context"), "2");
  EXPECT_EQ(std::count(c.args.begin(), c.args.end(), "-randinv"), 0);
  const std::size_t train = index("train_circle_full_createsamples");
  EXPECT_EQ(argAfter(steps[train], "-vec"), argAfter(c, "-vec"));
  EXPECT_EQ(argAfter(steps[train], "-bg"), argAfter(c, "-bg"));
  // What the step waits for (a farm's afterok): the negatives, then the samples.
  EXPECT_EQ(stepDependencies(steps, index("createsamples_circle_createsamples"), opt.outDir),
            std::vector<std::size_t>{index("generate_negatives")});
  const std::vector<std::size_t> deps = stepDependencies(steps, train, opt.outDir);
  EXPECT_EQ(deps, (std::vector<std::size_t>{index("generate_negatives"),
                                            index("createsamples_circle_createsamples")}));
  // Every arm is scored on the same test frames of its marker.
  EXPECT_EQ(argAfter(steps[index("eval_circle_full_createsamples_on_door")], "--coco"),
            argAfter(steps[index("eval_circle_full_nonoise_on_door")], "--coco"));
  // 1 negatives + 3 x 9 rendered training sets + 3 createsamples + 30 cascades
  // + 3 x 2 test sets + 30 x 2 evaluations.
  EXPECT_EQ(steps.size(), 1u + 27u + 3u + 30u + 6u + 60u);
}

TEST(ExperimentSpec, BadCreateSamplesVariantsNameThePath) {
  auto err = [](const std::string& variant, const std::string& shared = "true") {
    const std::string text =
        R"({"markers": ["square"], "presets": ["full"], "training_set": {"marker": "square"},
            "shared_negatives": )" +
        shared + R"(, "test_sets": [{"name": "t", "sessions": [{"part": "plate"}]}],
            "variants": [)" +
        variant + "]}";
    try {
      parseExperimentSpec(
          JsonDocument::parse(text, (kSource / "scenes/experiments/v.json").string()));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  const std::string ok =
      R"({"name": "cs", "createsamples": {"template": "../../assets/markers/{marker}.png"}})";
  EXPECT_EQ(err(ok), "(no error)");
  // Presets share the marker's createsamples step: it makes enough samples
  // for the largest numPos among them.
  const ExperimentSpec two = parseExperimentSpec(JsonDocument::parse(
      R"({"markers": ["square"], "presets": ["minimal", "full"], "training_set": {"marker": "square"},
          "models": {"square_full": {"training": {"numPos": 1500}}},
          "test_sets": [{"name": "t", "sessions": [{"part": "plate"}]}], "variants": [)" +
          ok + "]}",
      (kSource / "scenes/experiments/v.json").string()));
  ASSERT_EQ(two.models.size(), 2u);
  for (const auto& m : two.models) {
    EXPECT_EQ(m.createsamplesStep, "createsamples_square_cs");
    EXPECT_EQ(m.createsamples->num, 1500 + 150 + 2) << m.name;  // minimal: 1000
  }
  EXPECT_NE(err(ok, "false").find("/variants/0/createsamples: needs shared_negatives"),
            std::string::npos)
      << err(ok, "false");
  EXPECT_NE(err(R"({"name": "cs", "createsamples": {"template": "nothere/{marker}.png"}})")
                .find("/variants/0/createsamples/template: marker template '"),
            std::string::npos);
  EXPECT_NE(
      err(R"({"name": "cs", "createsamples": {"template": "../../assets/markers/{marker}.png", "maxzangle": 9}})")
          .find("/variants/0/createsamples/maxzangle"),
      std::string::npos);
  EXPECT_NE(
      err(R"({"name": "cs", "createsamples": {"template": "../../assets/markers/{marker}.png", "randinvv": true}})")
          .find("/variants/0/createsamples/randinvv"),
      std::string::npos);
  EXPECT_NE(
      err(R"({"name": "cs", "dataset": {"effects": "full"}, "createsamples": {"template": "../../assets/markers/{marker}.png"}})")
          .find("/variants/0/dataset: a createsamples variant renders no training set"),
      std::string::npos);
  EXPECT_NE(
      err(R"({"name": "cs", "createsamples": {"template": "../../assets/markers/{marker}.png", "context": 0.5}})")
          .find("/variants/0/createsamples/context"),
      std::string::npos);
  EXPECT_NE(
      err(R"({"name": "cs", "createsamples": {}})").find("/variants/0/createsamples/template"),
      std::string::npos);
}

TEST(ExperimentSpec, EveryShippedGridSpecParsesAndPlans) {
  int grids = 0;
  for (const auto& e : std::filesystem::directory_iterator(kSource / "scenes/experiments")) {
    if (e.path().extension() != ".json") continue;
    if (JsonDocument::load(e.path()).json().contains("mode")) continue;  // refinement specs
    const ExperimentSpec s = loadExperimentSpec(e.path());
    ExperimentRunOptions opt;
    opt.outDir = "/nonexistent/out";
    EXPECT_FALSE(planExperiment(s, opt).empty()) << e.path();
    ++grids;
  }
  EXPECT_GE(grids, 8);  // tiny, paper, paper_fraction, rotation(_tiny), ablation(_small, _tiny)
}

TEST(ExperimentSpec, FeatureExtractionFlagReachesTheEvalSteps) {
  const ExperimentSpec s = loadExperimentSpec(kSource / "scenes/experiments/tiny.json");
  EXPECT_TRUE(s.evaluation.featureExtraction);
  ExperimentRunOptions opt;
  opt.outDir = "/nonexistent/out";
  for (const auto& step : planExperiment(s, opt))
    EXPECT_EQ(std::count(step.args.begin(), step.args.end(), "--feature-extraction"),
              step.kind == StepKind::Evaluate ? 1 : 0)
        << step.id;
}

}  // namespace
}  // namespace projmark
