// Tables (paper layout, Tables 3 and 5, with the paper's figures beside ours),
// combined recall plots (Figs. 9/13/14 per exposure class, Fig. 15 per tilt,
// Fig. 10 per camera) and DIR/report.md, from the evaluation steps' metrics.json.
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "core/atomic_file.h"
#include "eval/experiment.h"
#include "eval/plots.h"

namespace projmark {
namespace {

namespace fs = std::filesystem;

std::optional<double> optNumber(const nlohmann::json& j, const char* key) {
  if (!j.contains(key) || j[key].is_null()) return std::nullopt;
  return j[key].get<double>();
}

std::string cell(const std::optional<double>& v) {
  if (!v) return "–";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4f", *v);
  return buf;
}

std::string csvCell(const std::optional<double>& v) {
  if (!v) return "";
  std::ostringstream s;
  s.precision(17);
  s << *v;
  return s.str();
}

std::string presetLabel(const std::string& p) {
  std::string s = p;
  if (!s.empty()) s[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(s[0])));
  return s;
}

std::string shortPreset(const std::string& p) {
  return p == "full" ? "Full" : presetLabel(p.substr(0, 3));
}

std::string shortExposure(const std::string& e) {
  if (e == "underexposed") return "under";
  if (e == "overexposed") return "over";
  return e;
}

std::string valueLabel(const nlohmann::json& v) {
  if (v.is_string()) return v.get<std::string>();
  const double d = v.get<double>();
  if (std::floor(d) == d && std::abs(d) < 1e15) return std::to_string(static_cast<long long>(d));
  std::ostringstream s;
  s << d;
  return s.str();
}

BarDatum bar(const std::string& label, const nlohmann::json& row) {
  BarDatum b;
  b.label = label;
  b.tp = row.value("tp", std::int64_t{0});
  b.fn = row.value("fn", std::int64_t{0});
  b.recall = optNumber(row, "recall");
  return b;
}

struct Row {
  const ExperimentModel* model;
  nlohmann::json metrics;  // null when the evaluation is missing
};

}  // namespace

std::string writeExperimentReport(const ExperimentSpec& spec, const ExperimentRunOptions& options,
                                  const std::vector<ExperimentStep>& steps,
                                  const std::vector<StepOutcome>& outcomes, double wallSeconds) {
  const fs::path& dir = options.outDir;
  std::string allTables;
  std::vector<std::pair<std::string, fs::path>> plots;  // caption, path relative to DIR
  std::vector<std::string> tableFiles;
  // tables/NAME.{md,csv,json}, listed in the report and appended to its text.
  auto writeTable = [&](const std::string& name, const std::string& md, const std::string& csv,
                        const nlohmann::ordered_json& json) {
    const fs::path stem = dir / "tables" / name;
    writeFileAtomic(stem.string() + ".md", md);
    writeFileAtomic(stem.string() + ".csv", csv);
    writeFileAtomic(stem.string() + ".json", json.dump(2) + "\n");
    tableFiles.push_back(name);
    allTables += md;
  };

  for (const ExperimentTestSet& t : spec.testSets) {
    std::vector<Row> rows;
    for (const ExperimentModel& m : spec.models) {
      if (std::find(t.markers.begin(), t.markers.end(), m.marker) == t.markers.end()) continue;
      const fs::path metrics =
          dir / "steps" / ("eval_" + m.name + "_on_" + t.name) / "out" / "metrics.json";
      Row r{&m, nullptr};
      if (fs::exists(metrics)) r.metrics = nlohmann::json::parse(readFile(metrics));
      rows.push_back(r);
    }
    const bool paperTable = t.table == "table3" || t.table == "table5";
    std::ostringstream md, csv;
    nlohmann::ordered_json js;
    md << "## " << t.title << "\n\n";
    if (paperTable)
      md << "Ours beside the paper's " << (t.table == "table3" ? "Table 3" : "Table 5")
         << " (paper = the published figures, reference data).\n\n";
    md << "| Model | Recall | Precision | F1 | Paper recall | Paper precision | Paper F1 | TP | FP "
          "| FN |\n|---|---|---|---|---|---|---|---|---|---|\n";
    csv << "test_set,marker,preset,model,tp,fp,fn,recall,precision,f1,paper_recall,paper_"
           "precision,paper_f1\n";
    js["table"] = t.table;
    js["title"] = t.title;
    js["test_set"] = t.name;
    js["rows"] = nlohmann::ordered_json::array();
    std::string lastMarker;
    for (const Row& r : rows) {
      const ExperimentModel& m = *r.model;
      if (m.marker != lastMarker) {
        md << "| *Model of dataset " << m.marker << "* | | | | | | | | | |\n";
        lastMarker = m.marker;
      }
      std::optional<PaperResult> p = findPaperResult(t.table, m.marker, m.preset);
      std::optional<double> pr, pp, pf;
      if (p) pr = p->recall, pp = p->precision, pf = p->f1;
      std::optional<double> rec, prec, f1;
      std::int64_t tp = 0, fp = 0, fn = 0;
      const bool have = !r.metrics.is_null();
      if (have) {
        const auto& o = r.metrics["overall"];
        rec = optNumber(o, "recall"), prec = optNumber(o, "precision"), f1 = optNumber(o, "f1");
        tp = o.value("tp", std::int64_t{0}), fp = o.value("fp", std::int64_t{0});
        fn = o.value("fn", std::int64_t{0});
      }
      md << "| \"" << presetLabel(m.preset) << "\"" << (m.variant.empty() ? "" : " " + m.variant)
         << " | " << cell(rec) << " | " << cell(prec) << " | " << cell(f1) << " | " << cell(pr)
         << " | " << cell(pp) << " | " << cell(pf) << " | " << (have ? std::to_string(tp) : "–")
         << " | " << (have ? std::to_string(fp) : "–") << " | " << (have ? std::to_string(fn) : "–")
         << " |\n";
      csv << t.name << ',' << m.marker << ',' << m.preset << ',' << m.name << ','
          << (have ? std::to_string(tp) : "") << ',' << (have ? std::to_string(fp) : "") << ','
          << (have ? std::to_string(fn) : "") << ',' << csvCell(rec) << ',' << csvCell(prec) << ','
          << csvCell(f1) << ',' << csvCell(pr) << ',' << csvCell(pp) << ',' << csvCell(pf) << '\n';
      auto opt = [](const std::optional<double>& v) {
        return v ? nlohmann::ordered_json(*v) : nlohmann::ordered_json(nullptr);
      };
      nlohmann::ordered_json row;
      row["marker"] = m.marker;
      row["preset"] = m.preset;
      row["model"] = m.name;
      row["variant"] = m.variant;
      row["evaluated"] = have;
      row["tp"] = tp;
      row["fp"] = fp;
      row["fn"] = fn;
      row["recall"] = opt(rec);
      row["precision"] = opt(prec);
      row["f1"] = opt(f1);
      row["paper"] = p ? nlohmann::ordered_json{{"recall", p->recall},
                                                {"precision", p->precision},
                                                {"f1", p->f1}}
                       : nlohmann::ordered_json(nullptr);
      js["rows"].push_back(row);
    }
    md << "\n";
    writeTable(t.table, md.str(), csv.str(), js);

    // One chart per test set and marker kind with every preset's bars, as the
    // paper's Figs. 9, 13, 14 (exposure), 15 (tilt) and 10 (camera).
    for (const std::string& marker : t.markers) {
      struct Kind {
        std::string key, file, title, axis;
      };
      const std::vector<Kind> kinds = {
          {"exposure", "recall_by_exposure", "recall per exposure class", "preset: exposure class"},
          {"tilt_deg", "recall_by_tilt_deg", "recall per sensor tilt", "preset: tilt (deg)"},
          {"sensor", "recall_by_sensor", "recall per camera", "preset: camera"},
          {"exposure_ms", "recall_by_exposure_ms", "recall per exposure time",
           "preset: exposure time (ms)"}};
      for (const Kind& k : kinds) {
        std::vector<BarDatum> bars;
        for (const Row& r : rows) {
          if (r.model->marker != marker || r.metrics.is_null()) continue;
          // Short labels: the chart gives each bar about 12 characters.
          const std::string prefix =
              shortPreset(r.model->preset) +
              (r.model->variant.empty() ? "" : "/" + r.model->variant.substr(0, 4)) + " ";
          if (k.key == "exposure") {
            for (const auto& e : r.metrics["by_exposure"])
              bars.push_back(bar(prefix + shortExposure(e["exposure"].get<std::string>()), e));
          } else if (r.metrics["by_attribute"].contains(k.key)) {
            for (const auto& e : r.metrics["by_attribute"][k.key])
              bars.push_back(bar(prefix + valueLabel(e["value"]), e));
          }
        }
        if (bars.empty() || bars.size() > kMaxPlotBars) continue;
        const fs::path rel = fs::path("plots") / (t.name + "_" + marker + "_" + k.file);
        writeRecallPlot(dir / rel, t.name + " / " + marker + ": " + k.title, k.axis, bars);
        plots.push_back({t.title + ", " + marker + ": " + k.title, rel});
      }
    }
  }

  // Feature extraction after predetection (Fig. 11), when the eval steps ran
  // it: mean IoU per exposure class, local vs global Otsu and Canny.
  if (spec.evaluation.featureExtraction) {
    const std::vector<std::string> methods = {"otsu_local", "otsu_global", "canny_local",
                                              "canny_global"};
    const std::vector<std::string> classes = {"underexposed", "normal", "overexposed"};
    std::ostringstream md, csv;
    md << "## Feature extraction after predetection (Fig. 11)\n\n"
          "Mean IoU of the region extracted inside each true-positive proposal with the true "
          "marker (COCO mask if the set has one, else its box), per exposure class. Local = "
          "Otsu level / Canny thresholds from the proposed region; global = from the whole "
          "image.\n\n| Test set | Model | Exposure | Regions | Otsu local | Otsu global | Canny "
          "local | Canny global |\n|---|---|---|---:|---:|---:|---:|---:|\n";
    csv << "test_set,model,exposure,regions,iou_otsu_local,iou_otsu_global,iou_canny_local,"
           "iou_canny_global\n";
    bool any = false;
    nlohmann::ordered_json fj = nlohmann::ordered_json::array();
    for (const ExperimentTestSet& t : spec.testSets) {
      for (const ExperimentModel& m : spec.models) {
        if (std::find(t.markers.begin(), t.markers.end(), m.marker) == t.markers.end()) continue;
        const fs::path fe = dir / "steps" / ("eval_" + m.name + "_on_" + t.name) / "out" /
                            "feature_extraction.json";
        if (!fs::exists(fe)) continue;
        any = true;
        const nlohmann::json j = nlohmann::json::parse(readFile(fe));
        std::vector<std::string> groups;
        std::vector<std::vector<std::optional<double>>> values;
        auto row = [&](const std::string& label, const nlohmann::json& r) {
          md << "| " << t.name << " | " << m.name << " | " << label << " | "
             << r.value("regions", std::int64_t{0});
          csv << t.name << ',' << m.name << ',' << label << ','
              << r.value("regions", std::int64_t{0});
          std::vector<std::optional<double>> v;
          nlohmann::ordered_json jr = {{"test_set", t.name},
                                       {"model", m.name},
                                       {"exposure", label},
                                       {"regions", r.value("regions", std::int64_t{0})}};
          for (const auto& k : methods)
            jr["iou_" + k] = r.contains("iou_" + k) ? r["iou_" + k] : nullptr;
          fj.push_back(jr);
          for (const auto& k : methods) {
            const auto x = optNumber(r, ("iou_" + k).c_str());
            md << " | " << (x ? cell(x).substr(0, 5) : std::string("–"));
            csv << ',' << csvCell(x);
            v.push_back(x);
          }
          md << " |\n";
          csv << '\n';
          groups.push_back(label);
          values.push_back(v);
        };
        for (const auto& c : classes)
          if (j.contains("by_exposure") && j["by_exposure"].contains(c))
            row(c, j["by_exposure"][c]);
        if (j.contains("overall")) row("all", j["overall"]);
        const fs::path rel = fs::path("plots") / (t.name + "_" + m.name + "_feature_extraction");
        writeGroupedBarPlot(dir / rel, t.name + " / " + m.name + ": feature extraction IoU",
                            "mean IoU", "exposure", groups,
                            {"Otsu local", "Otsu global", "Canny local", "Canny global"}, values);
        plots.push_back({t.title + ", " + m.name + ": feature extraction (mean IoU)", rel});
      }
    }
    if (any) {
      md << "\n";
      writeTable("feature_extraction", md.str(), csv.str(), fj);
    }
  }

  // With variants (e.g. with / without rotation augmentation): one row per
  // model, recall / precision / F1 on every test set side by side, so that
  // test sets that are bins of one factor (rotation 0, 15, 30 deg ...) read
  // as a curve per model.
  bool hasVariants = false;
  for (const auto& m : spec.models) hasVariants |= !m.variant.empty();
  if (hasVariants) {
    std::ostringstream md, csv;
    nlohmann::ordered_json cj = nlohmann::ordered_json::array();
    md << "## Models side by side (recall / precision / F1 per test set)\n\n| Model |";
    csv << "model,marker,preset,variant,test_set,tp,fp,fn,recall,precision,f1\n";
    std::string sep = "|---|";
    for (const auto& t : spec.testSets) {
      md << " " << t.name << " |";
      sep += "---|";
    }
    md << "\n" << sep << "\n";
    for (const auto& m : spec.models) {
      md << "| " << m.name << " |";
      for (const auto& t : spec.testSets) {
        const fs::path metrics =
            dir / "steps" / ("eval_" + m.name + "_on_" + t.name) / "out" / "metrics.json";
        if (std::find(t.markers.begin(), t.markers.end(), m.marker) == t.markers.end() ||
            !fs::exists(metrics)) {
          md << " – |";
          continue;
        }
        const nlohmann::json o = nlohmann::json::parse(readFile(metrics))["overall"];
        const auto rec = optNumber(o, "recall"), prec = optNumber(o, "precision"),
                   f1 = optNumber(o, "f1");
        md << " " << cell(rec) << " / " << cell(prec) << " / " << cell(f1) << " |";
        csv << m.name << ',' << m.marker << ',' << m.preset << ',' << m.variant << ',' << t.name
            << ',' << o.value("tp", std::int64_t{0}) << ',' << o.value("fp", std::int64_t{0}) << ','
            << o.value("fn", std::int64_t{0}) << ',' << csvCell(rec) << ',' << csvCell(prec) << ','
            << csvCell(f1) << '\n';
        auto opt = [](const std::optional<double>& v) {
          return v ? nlohmann::ordered_json(*v) : nlohmann::ordered_json(nullptr);
        };
        cj.push_back({{"model", m.name},
                      {"variant", m.variant},
                      {"test_set", t.name},
                      {"tp", o.value("tp", std::int64_t{0})},
                      {"fp", o.value("fp", std::int64_t{0})},
                      {"fn", o.value("fn", std::int64_t{0})},
                      {"recall", opt(rec)},
                      {"precision", opt(prec)},
                      {"f1", opt(f1)}});
      }
      md << "\n";
    }
    md << "\n";
    writeTable("comparison", md.str(), csv.str(), cj);
  }

  // report.md depends only on the spec, the options and the steps' outputs, so
  // the same experiment run locally, resumed, or as Slurm jobs gives the same
  // bytes; what differs from run to run (this run's states, wall times) goes
  // to timings.md.
  std::ostringstream rep;
  rep << "# Experiment " << spec.name << "\n\n"
      << "Seed " << options.seed << "; " << spec.models.size() << " models (" << spec.markers.size()
      << " marker kinds x " << spec.presets.size() << " presets), " << spec.testSets.size()
      << " test sets, " << steps.size() << " steps. Step states and wall times: "
      << "[timings.md](timings.md).\n\n";
  rep << "Tables: ";
  for (std::size_t i = 0; i < tableFiles.size(); ++i)
    rep << (i ? ", " : "") << "[" << tableFiles[i] << "](tables/" << tableFiles[i]
        << ".md) ([csv](tables/" << tableFiles[i] << ".csv), [json](tables/" << tableFiles[i]
        << ".json))";
  rep << "\n\n" << allTables;
  rep << "## Plots\n\n";
  for (const auto& [caption, rel] : plots)
    rep << "### " << caption << "\n\n![" << caption << "](" << rel.generic_string()
        << ".png) ([csv](" << rel.generic_string() << ".csv))\n\n";
  rep << "## Steps\n\nEach step's command is in `steps/ID/STEP.json`, its output in "
         "`steps/ID/out/`, its log in `steps/ID/log.txt`; `DONE.json` marks it complete.\n\n"
         "| # | step | details |\n|---|---|---|\n";
  std::ostringstream tim;
  char wall[32];
  std::snprintf(wall, sizeof wall, "%.1f", wallSeconds);
  tim << "# Experiment " << spec.name << ": step times\n\n"
      << (wallSeconds < 0
              ? std::string("Written from the complete steps (`--report`); no step ran.")
              : std::string("Wall time of this run: ") + wall + " s.")
      << " Seconds are those of the run that completed the step.\n\n"
         "| # | step | this run | seconds |\n|---|---|---|---|\n";
  double total = 0;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const ExperimentStep& s = steps[i];
    const StepOutcome* o = i < outcomes.size() ? &outcomes[i] : nullptr;
    char secs[32];
    std::snprintf(secs, sizeof secs, "%.1f", o ? o->seconds : 0.0);
    if (o) total += o->seconds;
    std::string details = "[log](steps/" + s.id + "/log.txt)";
    if (s.kind == StepKind::Evaluate) details += ", [metrics](steps/" + s.id + "/out/metrics.md)";
    if (s.kind == StepKind::Generate) {
      details += ", [spec](specs/" + s.id + ".json)";
      if (fs::exists(dir / s.stepDir() / "out" / "contact_sheet.png"))
        details += ", [contact sheet](steps/" + s.id + "/out/contact_sheet.png)";
    }
    rep << "| " << i + 1 << " | " << s.id << " | " << details << " |\n";
    tim << "| " << i + 1 << " | " << s.id << " | "
        << (o ? (o->skipped ? "skipped (complete)" : "ran") : "not run") << " | " << secs << " |\n";
  }
  char tot[32];
  std::snprintf(tot, sizeof tot, "%.1f", total);
  tim << "\nSum of step times: " << tot << " s.\n";
  writeFileAtomic(dir / "timings.md", tim.str());
  writeFileAtomic(dir / "report.md", rep.str());
  return allTables;
}

}  // namespace projmark
