// End-to-end: `projmark experiment scenes/experiments/tiny.json` runs the whole
// grid (shared negatives, two training sets, two cascades, two test sets, four
// evaluations) as a program, writes every table and plot and the report, and
// a second run skips every step (resume) and rewrites the same report bytes. Bad specs exit 2
// naming the field.
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace fs = std::filesystem;

#include "cli_support.h"

namespace {

using pmtest::CmdResult;
using pmtest::slurp;

const fs::path kSpec = fs::path(PROJMARK_SOURCE_DIR) / "scenes/experiments/tiny.json";
const fs::path kOut = fs::path(PROJMARK_TEST_OUTPUT_DIR) / "experiment_e2e";

CmdResult projmark(const std::string& args, const std::string& tag) {
  return pmtest::runProjmark(args, kOut, tag);
}

std::map<std::string, std::string> doneFiles(const fs::path& dir) {
  std::map<std::string, std::string> m;
  for (const auto& e : fs::directory_iterator(dir / "steps"))
    if (fs::exists(e.path() / "DONE.json"))
      m[e.path().filename().string()] = slurp(e.path() / "DONE.json");
  return m;
}

TEST(ExperimentE2E, TinyGridWritesEveryTableAndPlotAndResumes) {
  const fs::path dir = kOut / "tiny";
  fs::remove_all(dir);
  CmdResult first =
      projmark("experiment " + kSpec.string() + " -o " + dir.string() + " --seed 1", "first");
  ASSERT_EQ(first.code, 0) << first.out << first.err;

  // 1 negatives + 2 training sets + 2 cascades + 2 test sets + 4 evaluations.
  const auto done = doneFiles(dir);
  EXPECT_EQ(done.size(), 11u);
  for (const char* id :
       {"generate_negatives", "generate_train_square_minimal", "generate_train_square_full",
        "train_square_minimal", "train_square_full", "generate_test_door_square",
        "generate_test_bpillar_square", "eval_square_minimal_on_door", "eval_square_full_on_door",
        "eval_square_minimal_on_bpillar", "eval_square_full_on_bpillar"})
    EXPECT_TRUE(done.count(id)) << id;
  EXPECT_TRUE(fs::exists(dir / "steps/train_square_full/out/cascade.xml"));

  for (const char* t : {"table3", "table5"}) {
    for (const char* ext : {".md", ".csv", ".json"})
      EXPECT_TRUE(fs::exists(dir / "tables" / (std::string(t) + ext))) << t << ext;
    const auto js = nlohmann::json::parse(slurp(dir / "tables" / (std::string(t) + ".json")));
    ASSERT_EQ(js["rows"].size(), 2u);
    for (const auto& row : js["rows"]) {
      EXPECT_TRUE(row["evaluated"].get<bool>());
      EXPECT_FALSE(row["paper"].is_null());
      // Our counts are the evaluation's, recomputed here from TP/FP/FN.
      const double tp = row["tp"], fn = row["fn"];
      ASSERT_GT(tp + fn, 0);
      EXPECT_DOUBLE_EQ(row["recall"].get<double>(), tp / (tp + fn));
      const auto metrics = nlohmann::json::parse(slurp(
          dir / "steps" /
          ("eval_" + row["model"].get<std::string>() + "_on_" + js["test_set"].get<std::string>()) /
          "out/metrics.json"));
      EXPECT_EQ(metrics["overall"]["tp"], row["tp"]);
      EXPECT_EQ(metrics["overall"]["fp"], row["fp"]);
    }
  }
  // The paper's own figures stand beside ours (Table 3 square Minimal/Full,
  // Table 5 square Minimal).
  const std::string t3 = slurp(dir / "tables/table3.md");
  EXPECT_NE(t3.find("| \"Minimal\" |"), std::string::npos) << t3;
  EXPECT_NE(t3.find("0.9500 | 0.8338 | 0.8881"), std::string::npos) << t3;
  EXPECT_NE(t3.find("0.9949 | 0.9058 | 0.9483"), std::string::npos) << t3;
  EXPECT_NE(slurp(dir / "tables/table5.md").find("0.9243 | 0.8959 | 0.9099"), std::string::npos);

  // Plots: per exposure class (Fig. 9) and per tilt (Fig. 15) for the door,
  // per exposure class and camera for the B-pillar; PNG + CSV each.
  for (const char* stem :
       {"door_square_recall_by_exposure", "door_square_recall_by_tilt_deg",
        "door_square_recall_by_exposure_ms", "door_square_recall_by_sensor",
        "bpillar_square_recall_by_exposure", "bpillar_square_recall_by_sensor"}) {
    EXPECT_GT(fs::file_size(dir / "plots" / (std::string(stem) + ".png")), 1000u) << stem;
    const std::string csv = slurp(dir / "plots" / (std::string(stem) + ".csv"));
    EXPECT_NE(csv.find("Min "), std::string::npos) << stem << "\n" << csv;
    EXPECT_NE(csv.find("Full "), std::string::npos) << stem << "\n" << csv;
  }
  // Feature extraction after predetection on the rendered test sets (Fig. 11):
  // one row per model, test set and exposure class, an "all" row whose region
  // count is the evaluation's TP count (every TP proposal is measured), IoUs
  // in [0, 1], and a grouped bar plot per model and test set.
  const auto fe = nlohmann::json::parse(slurp(dir / "tables/feature_extraction.json"));
  int allRows = 0;
  for (const auto& row : fe) {
    for (const char* k :
         {"iou_otsu_local", "iou_otsu_global", "iou_canny_local", "iou_canny_global"})
      if (!row[k].is_null()) {
        EXPECT_GE(row[k].get<double>(), 0.0);
        EXPECT_LE(row[k].get<double>(), 1.0);
      }
    if (row["exposure"] != "all") continue;
    ++allRows;
    const auto metrics = nlohmann::json::parse(slurp(
        dir / "steps" /
        ("eval_" + row["model"].get<std::string>() + "_on_" + row["test_set"].get<std::string>()) /
        "out/metrics.json"));
    EXPECT_EQ(row["regions"], metrics["overall"]["tp"]) << row.dump();
  }
  EXPECT_EQ(allRows, 4);
  EXPECT_NE(slurp(dir / "tables/feature_extraction.md").find("| door | square_full | normal |"),
            std::string::npos);
  for (const char* stem :
       {"door_square_full_feature_extraction", "bpillar_square_minimal_feature_extraction"}) {
    EXPECT_GT(fs::file_size(dir / "plots" / (std::string(stem) + ".png")), 1000u) << stem;
    EXPECT_NE(slurp(dir / "plots" / (std::string(stem) + ".csv"))
                  .find("exposure,Otsu local,Otsu global,Canny local,Canny global\n"),
              std::string::npos);
  }

  const std::string report = slurp(dir / "report.md");
  EXPECT_NE(report.find("(tables/table3.md)"), std::string::npos);
  EXPECT_NE(report.find("(tables/feature_extraction.md)"), std::string::npos);
  EXPECT_NE(report.find("plots/door_square_recall_by_exposure.png"), std::string::npos);
  EXPECT_NE(report.find("| train_square_full | [log](steps/train_square_full/log.txt) |"),
            std::string::npos)
      << report;
  // The run's states and times are in timings.md, not in the report.
  EXPECT_NE(slurp(dir / "timings.md").find("| train_square_full | ran |"), std::string::npos);
  EXPECT_EQ(report.find("Wall time"), std::string::npos) << report;

  // Second run: every step is complete and skipped; DONE.json untouched.
  CmdResult second =
      projmark("experiment " + kSpec.string() + " -o " + dir.string() + " --seed 1", "second");
  ASSERT_EQ(second.code, 0) << second.out << second.err;
  EXPECT_NE(second.out.find("11 steps (11 skipped as complete)"), std::string::npos) << second.out;
  EXPECT_EQ(second.out.find(": running"), std::string::npos) << second.out;
  EXPECT_EQ(doneFiles(dir), done);
  EXPECT_NE(slurp(dir / "timings.md").find("| train_square_full | skipped (complete) |"),
            std::string::npos);
  // The report depends on the steps' outputs only: a resumed run (or one as
  // Slurm jobs, tests/slurm/run.sh) writes the same bytes.
  EXPECT_EQ(slurp(dir / "report.md"), report);
  EXPECT_EQ(slurp(dir / "tables/table3.md"), t3);

  CmdResult dry =
      projmark("experiment " + kSpec.string() + " -o " + dir.string() + " --dry-run", "dry");
  ASSERT_EQ(dry.code, 0) << dry.err;
  EXPECT_NE(dry.out.find("11 steps, 11 complete, 0 to run"), std::string::npos) << dry.out;
}

// The ablation's createsamples arm (scenes/experiments/ablation_tiny.json):
// positives made by `projmark createsamples -img` from the marker template on
// the shared negatives' windows, trained and scored on the same test frames as
// the rendered arm; the comparison table holds both; a rerun skips all.
TEST(ExperimentE2E, CreateSamplesArmTrainsOnTheTemplateAndIsScoredBesideTheRenderedOne) {
  const fs::path spec = fs::path(PROJMARK_SOURCE_DIR) / "scenes/experiments/ablation_tiny.json";
  const fs::path dir = kOut / "ablation_tiny";
  fs::remove_all(dir);
  CmdResult first =
      projmark("experiment " + spec.string() + " -o " + dir.string() + " --seed 1", "ablation");
  ASSERT_EQ(first.code, 0) << first.out << first.err;
  // negatives, one rendered training set, one createsamples, 2 cascades, 1 test set, 2 evals.
  const auto done = doneFiles(dir);
  EXPECT_EQ(done.size(), 8u);
  EXPECT_FALSE(done.count("generate_train_square_full_createsamples"));
  const fs::path vec = dir / "steps/createsamples_square_createsamples/out/positives.vec";
  ASSERT_TRUE(fs::exists(vec));
  // A .vec: 12-byte header (count, sample area), then 35 samples of 24 x 24
  // (numPos 30 + 10 % + 2), each a 0 byte and 576 16-bit values.
  EXPECT_EQ(fs::file_size(vec), 12u + 35u * (1u + 2u * 576u));
  const std::string log = slurp(dir / "steps/createsamples_square_createsamples/log.txt");
  EXPECT_NE(log.find("-img " + (fs::path(PROJMARK_SOURCE_DIR) / "assets/markers/square.png")
                                   .lexically_normal()
                                   .string()),
            std::string::npos)
      << log;
  EXPECT_NE(
      slurp(dir / "steps/train_square_full_createsamples/log.txt").find("-vec " + vec.string()),
      std::string::npos);
  const auto table = nlohmann::json::parse(slurp(dir / "tables/comparison.json"));
  std::string rows = table.dump();
  EXPECT_NE(rows.find("square_full_createsamples"), std::string::npos) << rows;
  EXPECT_NE(rows.find("square_full_rendered"), std::string::npos) << rows;
  for (const char* m : {"square_full_createsamples", "square_full_rendered"}) {
    const auto metrics = nlohmann::json::parse(
        slurp(dir / "steps" / ("eval_" + std::string(m) + "_on_door") / "out/metrics.json"));
    EXPECT_GT(metrics["overall"]["tp"].get<int>() + metrics["overall"]["fn"].get<int>(), 0) << m;
  }
  CmdResult second =
      projmark("experiment " + spec.string() + " -o " + dir.string() + " --seed 1", "ablation2");
  ASSERT_EQ(second.code, 0) << second.out << second.err;
  EXPECT_NE(second.out.find("8 steps (8 skipped as complete)"), std::string::npos) << second.out;
  EXPECT_EQ(doneFiles(dir), done);
}

// The refinement mode (paper Sect. 3.3): base + one candidate per factor
// value, each trained and scored on the validation set; every decision in the
// table follows the rule (recomputed here from the table's own numbers), the
// plot and report are written, and a rerun takes the same path skipping all.
TEST(ExperimentE2E, TinyRefinementFollowsTheRuleAndResumes) {
  const fs::path spec = fs::path(PROJMARK_SOURCE_DIR) / "scenes/experiments/refine_tiny.json";
  const fs::path dir = kOut / "refine_tiny";
  fs::remove_all(dir);
  CmdResult first =
      projmark("experiment " + spec.string() + " -o " + dir.string() + " --seed 1", "refine1");
  ASSERT_EQ(first.code, 0) << first.out << first.err;
  const auto table = nlohmann::json::parse(slurp(dir / "tables/refinement.json"));
  const auto& rows = table["rows"];
  ASSERT_EQ(rows.size(), 6u);  // base + BASIC, ALL, OFAR 0.4, 1:1, fewer samples
  EXPECT_EQ(rows[0]["decision"], "base");
  nlohmann::json current = rows[0];
  std::size_t finalRow = 0;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const auto& r = rows[i];
    const double dr = r["recall"].get<double>() - current["recall"].get<double>();
    const double dp = r["precision"].get<double>() - current["precision"].get<double>();
    std::string expect = "rejected";
    if (r["decision"] == "same as current") {
      EXPECT_EQ(r["training"], current["training"]) << i;
      continue;
    }
    if (dr > 1e-9 && dp >= -0.02 - 1e-9)
      expect = "kept";
    else if (dr <= 1e-9 && dr >= -0.01 - 1e-9 && dp > 0.02 + 1e-9)
      expect = "kept (precision)";
    EXPECT_EQ(r["decision"], expect) << "row " << i << ": " << r.dump();
    if (expect != "rejected") current = r, finalRow = i;
    // Each candidate differs from the configuration in force in its factor only.
    const auto metrics = nlohmann::json::parse(
        slurp(dir / "steps" / r["eval_step"].get<std::string>() / "out/metrics.json"));
    EXPECT_EQ(metrics["overall"]["tp"], r["tp"]);
    EXPECT_TRUE(fs::exists(dir / "steps" / r["train_step"].get<std::string>() / "out/cascade.xml"));
  }
  EXPECT_EQ(table["final_row"], finalRow);
  EXPECT_EQ(rows[1]["training"]["mode"], "BASIC");
  EXPECT_EQ(rows[4]["training"]["numNeg"], 30);
  EXPECT_TRUE(fs::exists(dir / "tables/refinement.md"));
  EXPECT_NE(slurp(dir / "tables/refinement.csv").find("row,factor,value,mode"), std::string::npos);
  EXPECT_GT(fs::file_size(dir / "plots/refinement.png"), 1000u);
  EXPECT_NE(slurp(dir / "report.md").find("Final configuration (row " + std::to_string(finalRow)),
            std::string::npos);

  const auto done = doneFiles(dir);
  CmdResult second =
      projmark("experiment " + spec.string() + " -o " + dir.string() + " --seed 1", "refine2");
  ASSERT_EQ(second.code, 0) << second.out << second.err;
  EXPECT_EQ(second.out.find(": running"), std::string::npos) << second.out;
  EXPECT_EQ(doneFiles(dir), done);
  EXPECT_EQ(nlohmann::json::parse(slurp(dir / "tables/refinement.json")), table);
}

TEST(ExperimentE2E, BadSpecExitsTwoNamingFileAndField) {
  fs::create_directories(kOut);
  const fs::path spec = kOut / "bad.json";
  auto base = nlohmann::json::parse(slurp(kSpec));
  base["training_set"] = (fs::path(PROJMARK_SOURCE_DIR) / "scenes/datasets/tiny.json").string();

  auto unknown = base;
  unknown["training"]["numStagez"] = 3;
  std::ofstream(spec) << unknown.dump(2);
  CmdResult r =
      projmark("experiment " + spec.string() + " -o " + (kOut / "bad_out").string(), "bad1");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("bad.json"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("numStagez"), std::string::npos) << r.err;

  auto preset = base;
  preset["presets"] = {"minimal", "huge"};
  std::ofstream(spec) << preset.dump(2);
  r = projmark("experiment " + spec.string() + " -o " + (kOut / "bad_out").string(), "bad2");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("/presets/1"), std::string::npos) << r.err;

  auto model = base;
  model["models"] = {{"circle_full", {{"training", {{"numPos", 10}}}}}};
  std::ofstream(spec) << model.dump(2);
  r = projmark("experiment " + spec.string() + " -o " + (kOut / "bad_out").string(), "bad3");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("/models/circle_full"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(kOut / "bad_out"));
}

// `--farm slurm` checks its options and the spec before anything is
// submitted (no Slurm needed: these all stop before sbatch), and the job
// entry points refuse what they cannot do. tests/slurm/run.sh runs it for real.
TEST(ExperimentE2E, FarmOptionsAreCheckedBeforeAnythingIsSubmitted) {
  const fs::path spec = fs::path(PROJMARK_SOURCE_DIR) / "tests/slurm/experiment.json";
  const fs::path dir = kOut / "farm_checks";
  fs::remove_all(dir);
  const std::string base = "experiment " + spec.string() + " -o " + dir.string();

  CmdResult r = projmark(base + " --farm slurm --threads 3", "farm1");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--threads"), std::string::npos) << r.err;
  r = projmark(base + " --cpus 2", "farm2");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--cpus: only applies with --farm slurm"), std::string::npos) << r.err;
  r = projmark(base + " --farm pbs", "farm3");
  EXPECT_EQ(r.code, 2);
  const fs::path refine = fs::path(PROJMARK_SOURCE_DIR) / "scenes/experiments/refine_tiny.json";
  r = projmark("experiment " + refine.string() + " -o " + dir.string() + " --farm slurm", "farm4");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("refine_tiny.json: /mode: a refinement spec cannot run as Slurm jobs"),
            std::string::npos)
      << r.err;
  r = projmark("experiment --status " + dir.string(), "farm5");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find((dir / "slurm/jobs.json").string() + ": not found"), std::string::npos)
      << r.err;
  r = projmark("experiment --cancel " + dir.string(), "farm5c");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find((dir / "slurm/jobs.json").string() + ": not found: --cancel reads"),
            std::string::npos)
      << r.err;
  r = projmark(base + " --cancel " + dir.string(), "farm5d");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--cancel: takes only DIR"), std::string::npos) << r.err;
  r = projmark(base + " --step train_square_ful", "farm6");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--step: no step 'train_square_ful'"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir));

  // The dry run prints every job's script and submits and writes nothing.
  r = projmark(base + " --farm slurm --cpus 1 --shards 2 --dry-run", "farm7");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("eval_square_full_on_door                     would submit (afterok:"
                       "DRY-train_square_full:DRY-generate_test_door_square)"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find(" --seed 1 --threads 1 --step train_square_full\n"), std::string::npos);
  EXPECT_NE(r.out.find("#SBATCH --array=0-1\n"), std::string::npos);
  EXPECT_NE(r.out.find(" --report\n"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir));

  // The report job's entry point fails, naming the steps, until all are complete.
  r = projmark(base + " --threads 1 --report", "farm8");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("steps not complete: generate_negatives generate_train_square_full"),
            std::string::npos)
      << r.err;
}

}  // namespace
