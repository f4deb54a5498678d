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

}  // namespace
}  // namespace projmark
