#include "eval/tables.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/atomic_file.h"
#include "eval/plots.h"

namespace projmark {

namespace {

nlohmann::ordered_json optionalNumber(const std::optional<double>& v) {
  return v ? nlohmann::ordered_json(*v) : nlohmann::ordered_json(nullptr);
}

nlohmann::ordered_json countsToJson(const Counts& c, bool withPrecision) {
  nlohmann::ordered_json j;
  j["tp"] = c.tp;
  if (withPrecision) j["fp"] = c.fp;
  j["fn"] = c.fn;
  if (withPrecision) j["ignored"] = c.ignored;
  j["recall"] = optionalNumber(c.recall());
  j["precision"] = withPrecision ? optionalNumber(c.precision()) : nullptr;
  j["f1"] = withPrecision ? optionalNumber(c.f1()) : nullptr;
  return j;
}

// A per-marker row's tail: "markers", then the recall-only counts.
void appendMarkerCounts(nlohmann::ordered_json& row, const Counts& c) {
  row["markers"] = c.tp + c.fn;
  // Named: items() refers to the object, which a temporary would not outlive.
  const nlohmann::ordered_json counts = countsToJson(c, false);
  for (auto& [key, v] : counts.items()) row[key] = v;
}

// A bin's edges under `minKey` / `maxKey`, null for the open last bin's top.
void appendBinEdges(nlohmann::ordered_json& row, const char* minKey, const char* maxKey, double lo,
                    double hi) {
  row[minKey] = lo;
  if (std::isfinite(hi))
    row[maxKey] = hi;
  else
    row[maxKey] = nullptr;
}

std::string mdEscape(const std::string& s) {
  std::string out;
  for (char c : s) out += c == '|' ? std::string("\\|") : std::string(1, c);
  return out;
}

}  // namespace

std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string csvNumber(const std::optional<double>& v) {
  return v ? formatNumber(*v) : "";
}

std::string percentCell(const std::optional<double>& v) {
  if (!v) return "–";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f %%", *v * 100.0);
  return buf;
}

nlohmann::ordered_json ruleToJson(const MatchRule& rule) {
  nlohmann::ordered_json j;
  if (const auto* c = std::get_if<ContainmentRule>(&rule)) {
    j["match"] = "contain";
    j["tolerance_px"] = c->tolerancePx;
    j["tolerance_fraction"] = c->toleranceFraction;
  } else {
    j["match"] = "iou";
    j["iou"] = std::get<IouRule>(rule).threshold;
  }
  return j;
}

std::string describeRule(const MatchRule& rule) {
  if (const auto* c = std::get_if<ContainmentRule>(&rule))
    return "containment (paper Sect. 3.4): TP = exactly one complete marker, slack max(" +
           formatNumber(c->tolerancePx) + " px, " + formatNumber(c->toleranceFraction) +
           " x marker side) per side";
  return "IoU >= " + formatNumber(std::get<IouRule>(rule).threshold);
}

nlohmann::ordered_json metricsToJson(const Metrics& m, const MatchRule& rule,
                                     const nlohmann::ordered_json& context) {
  nlohmann::ordered_json j;
  j["rule"] = ruleToJson(rule);
  if (!context.is_null()) j["run"] = context;
  j["images"] = m.images;
  j["overall"] = countsToJson(m.overall, true);
  j["false_positives"] = {{"duplicate", m.falsePositives.duplicate},
                          {"several", m.falsePositives.several},
                          {"partial", m.falsePositives.partial},
                          {"background", m.falsePositives.background}};
  j["excluded_markers"] = m.excludedMarkers;
  nlohmann::ordered_json ex = nlohmann::ordered_json::array();
  for (ExposureClass c : kScoredExposureClasses) {
    nlohmann::ordered_json row;
    row["exposure"] = std::string(exposureClassName(c));
    appendMarkerCounts(row, m.byExposure.at(c));
    ex.push_back(row);
  }
  j["by_exposure"] = ex;
  nlohmann::ordered_json sizes = nlohmann::ordered_json::array();
  for (const SizeRow& r : m.byMarkerSize) {
    nlohmann::ordered_json row;
    appendBinEdges(row, "min_px", "max_px", r.minPx, r.maxPx);
    appendMarkerCounts(row, r.counts);
    sizes.push_back(row);
  }
  j["by_marker_size"] = sizes;
  if (!m.byWindowContrast.empty()) {
    nlohmann::ordered_json contrast = nlohmann::ordered_json::array();
    for (const ContrastRow& r : m.byWindowContrast) {
      nlohmann::ordered_json row;
      appendBinEdges(row, "min_std", "max_std", r.minStd, r.maxStd);
      row["below_haar_variance_gate"] = r.gated();
      appendMarkerCounts(row, r.counts);
      contrast.push_back(row);
    }
    j["by_window_contrast"] = contrast;
  }
  nlohmann::ordered_json attrs = nlohmann::ordered_json::object();
  for (const AttributeBreakdown& b : m.byAttribute) {
    nlohmann::ordered_json rows = nlohmann::ordered_json::array();
    for (const GroupRow& r : b.rows) {
      nlohmann::ordered_json row;
      if (r.value.number())
        row["value"] = *r.value.number();
      else
        row["value"] = r.value.text();
      row["images"] = r.images;
      nlohmann::ordered_json counts = countsToJson(r.counts, true);
      for (auto& [key, v] : counts.items()) row[key] = v;
      rows.push_back(row);
    }
    attrs[b.key] = rows;
  }
  j["by_attribute"] = attrs;
  return j;
}

std::string metricsToCsv(const Metrics& m) {
  std::ostringstream s;
  s << "group,value,images,tp,fp,fn,ignored,recall,precision,f1\n";
  auto row = [&](const std::string& group, const std::string& value, const std::string& images,
                 const Counts& c, bool withPrecision) {
    s << csvField(group) << ',' << csvField(value) << ',' << images << ',' << c.tp << ','
      << (withPrecision ? std::to_string(c.fp) : "") << ',' << c.fn << ','
      << (withPrecision ? std::to_string(c.ignored) : "") << ',' << csvNumber(c.recall()) << ','
      << (withPrecision ? csvNumber(c.precision()) : "") << ','
      << (withPrecision ? csvNumber(c.f1()) : "") << '\n';
  };
  row("overall", "all", std::to_string(m.images), m.overall, true);
  for (ExposureClass c : kScoredExposureClasses)
    row("exposure", std::string(exposureClassName(c)), "", m.byExposure.at(c), false);
  for (const SizeRow& r : m.byMarkerSize)
    row("marker_size_px", markerSizeLabel(r), "", r.counts, false);
  for (const ContrastRow& r : m.byWindowContrast)
    row("window_std", windowStdLabel(r), "", r.counts, false);
  for (const AttributeBreakdown& b : m.byAttribute)
    for (const GroupRow& r : b.rows)
      row(b.key, r.value.text(), std::to_string(r.images), r.counts, true);
  return s.str();
}

std::string metricsToMarkdown(const Metrics& m, const MatchRule& rule, const std::string& title) {
  std::ostringstream s;
  s << "# " << title << "\n\n";
  s << "Matching: " << describeRule(rule) << ". Images: " << m.images
    << ". Excluded markers (not counted): " << m.excludedMarkers << ".\n\n";
  s << "| | TP | FP | FN | Recall | Precision | F1 |\n|---|---:|---:|---:|---:|---:|---:|\n";
  s << "| **overall** | " << m.overall.tp << " | " << m.overall.fp << " | " << m.overall.fn << " | "
    << percentCell(m.overall.recall()) << " | " << percentCell(m.overall.precision()) << " | "
    << percentCell(m.overall.f1()) << " |\n\n";
  s << "False positives by kind: duplicate " << m.falsePositives.duplicate << ", several markers "
    << m.falsePositives.several << ", partial marker " << m.falsePositives.partial
    << ", background " << m.falsePositives.background << "; proposals ignored on excluded markers "
    << m.overall.ignored << ".\n\n";
  s << "## Recall per exposure class\n\n"
       "Precision is not defined per class: a false positive on the background belongs to no "
       "marker and so to no class.\n\n"
       "| Exposure | Markers | TP | FN | Recall |\n|---|---:|---:|---:|---:|\n";
  for (ExposureClass c : kScoredExposureClasses) {
    const Counts& k = m.byExposure.at(c);
    s << "| " << exposureClassName(c) << " | " << k.tp + k.fn << " | " << k.tp << " | " << k.fn
      << " | " << percentCell(k.recall()) << " |\n";
  }
  s << "\n## Recall by marker size\n\n"
       "The marker box's longer side, px. A cascade finds no marker smaller than its window "
       "holds one at the smallest scan (24 px window, 2:1 context: 12 px), and few just "
       "above.\n\n"
       "| Size (px) | Markers | TP | FN | Recall |\n|---|---:|---:|---:|---:|\n";
  for (const SizeRow& r : m.byMarkerSize)
    s << "| " << markerSizeLabel(r) << " | " << r.counts.tp + r.counts.fn << " | " << r.counts.tp
      << " | " << r.counts.fn << " | " << percentCell(r.counts.recall()) << " |\n";
  if (!m.byWindowContrast.empty()) {
    Counts gated, seen;
    for (const ContrastRow& r : m.byWindowContrast) (r.gated() ? gated : seen) += r.counts;
    s << "\n## Recall by window contrast\n\n"
         "The grey-level standard deviation of the marker's detector window (its box's longer "
         "side x the context, at the cascade's window size). OpenCV's Haar detector skips a "
         "window whose standard deviation is at most "
      << static_cast<int>(kHaarVarianceGate)
      << " before its first stage: a marker whose every window is that flat cannot be found "
         "by any Haar cascade. Markers at or below it: "
      << gated.tp + gated.fn << " (" << gated.tp << " found at another scale or position); "
      << "recall of the markers above it: " << percentCell(seen.recall()) << ".\n\n"
      << "| Window std | Markers | TP | FN | Recall |\n|---|---:|---:|---:|---:|\n";
    for (const ContrastRow& r : m.byWindowContrast)
      s << "| " << windowStdLabel(r) << (r.gated() ? " (skipped)" : "") << " | "
        << r.counts.tp + r.counts.fn << " | " << r.counts.tp << " | " << r.counts.fn << " | "
        << percentCell(r.counts.recall()) << " |\n";
  }
  for (const AttributeBreakdown& b : m.byAttribute) {
    s << "\n## By " << mdEscape(b.key) << "\n\n| " << mdEscape(b.key)
      << " | Images | TP | FP | FN | Recall | Precision | F1 |\n"
         "|---|---:|---:|---:|---:|---:|---:|---:|\n";
    for (const GroupRow& r : b.rows)
      s << "| " << mdEscape(r.value.text()) << " | " << r.images << " | " << r.counts.tp << " | "
        << r.counts.fp << " | " << r.counts.fn << " | " << percentCell(r.counts.recall()) << " | "
        << percentCell(r.counts.precision()) << " | " << percentCell(r.counts.f1()) << " |\n";
  }
  return s.str();
}

void writeMetricsTables(const std::filesystem::path& dir, const Metrics& m, const MatchRule& rule,
                        const nlohmann::ordered_json& context) {
  writeFileAtomic(dir / "metrics.json", metricsToJson(m, rule, context).dump(2) + "\n");
  writeFileAtomic(dir / "metrics.csv", metricsToCsv(m));
  writeFileAtomic(dir / "metrics.md", metricsToMarkdown(m, rule, "Detection metrics"));
}

std::string depthCurveToCsv(const std::vector<DepthPoint>& curve, double megapixels) {
  std::ostringstream out;
  out << "stages,tp,fp,fn,recall,precision,f1,fp_per_mpix\n";
  for (const DepthPoint& p : curve) {
    const Counts& c = p.counts;
    out << p.stages << ',' << c.tp << ',' << c.fp << ',' << c.fn << ',' << csvNumber(c.recall())
        << ',' << csvNumber(c.precision()) << ',' << csvNumber(c.f1()) << ','
        << csvNumber(megapixels > 0 ? std::optional<double>(c.fp / megapixels) : std::nullopt)
        << '\n';
  }
  return out.str();
}

std::string depthCurveToMarkdown(const std::vector<DepthPoint>& curve, double megapixels) {
  std::ostringstream out;
  out << "# Recall and precision by cascade depth\n\n"
      << "The cascade cut to its first K stages (`projmark eval --depth-curve`); "
      << "false positives per megapixel over " << formatNumber(megapixels) << " MPix.\n\n"
      << "| stages | TP | FP | FN | recall | precision | F1 | FP/MPix |\n"
      << "|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const DepthPoint& p : curve) {
    const Counts& c = p.counts;
    char fpm[32] = "–";
    if (megapixels > 0) std::snprintf(fpm, sizeof fpm, "%.2f", c.fp / megapixels);
    out << "| " << p.stages << " | " << c.tp << " | " << c.fp << " | " << c.fn << " | "
        << percentCell(c.recall()) << " | " << percentCell(c.precision()) << " | "
        << percentCell(c.f1()) << " | " << fpm << " |\n";
  }
  return out.str();
}

void writeDepthCurve(const std::filesystem::path& stem, const std::vector<DepthPoint>& curve,
                     const CocoDataset& dataset) {
  double pixels = 0;
  for (const CocoImage& image : dataset.images)
    pixels += static_cast<double>(image.width) * image.height;
  const double megapixels = pixels / 1e6;
  std::vector<std::string> groups;
  std::vector<std::vector<std::optional<double>>> values;
  for (const DepthPoint& p : curve) {
    groups.push_back(std::to_string(p.stages));
    values.push_back({p.counts.recall(), p.counts.precision()});
  }
  writeFileAtomic(stem.string() + ".csv", depthCurveToCsv(curve, megapixels));
  writeFileAtomic(stem.string() + ".md", depthCurveToMarkdown(curve, megapixels));
  writePngImage(stem.string() + ".png",
                drawGroupedBars("Recall and precision by cascade depth (stages)", "fraction",
                                groups, {"recall", "precision"}, values));
}

}  // namespace projmark
