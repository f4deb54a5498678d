// Metrics as tables: JSON (machine-readable, every number), CSV (one row per
// group, long format) and Markdown (for reports). Pure string builders plus
// one function that writes all three atomically.
//
// CSV columns: group,value,images,tp,fp,fn,ignored,recall,precision,f1
//   group "overall" (value "all"), "exposure" (value = class), or an image
//   attribute key (value = its value). Undefined metrics are empty cells.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "eval/matching.h"
#include "eval/metrics.h"

namespace projmark {

nlohmann::ordered_json ruleToJson(const MatchRule& rule);
std::string describeRule(const MatchRule& rule);

// `context` (inputs, options) is stored under "run" in the JSON.
nlohmann::ordered_json metricsToJson(const Metrics& m, const MatchRule& rule,
                                     const nlohmann::ordered_json& context = {});
std::string metricsToCsv(const Metrics& m);
std::string metricsToMarkdown(const Metrics& m, const MatchRule& rule, const std::string& title);

// Writes DIR/metrics.json, DIR/metrics.csv, DIR/metrics.md.
void writeMetricsTables(const std::filesystem::path& dir, const Metrics& m, const MatchRule& rule,
                        const nlohmann::ordered_json& context = {});

// The depth curve (eval/metrics.h DepthPoint) as tables. CSV columns:
// stages,tp,fp,fn,recall,precision,f1,fp_per_mpix (undefined metrics empty); `megapixels` is the
// images' total area.
std::string depthCurveToCsv(const std::vector<DepthPoint>& curve, double megapixels);
std::string depthCurveToMarkdown(const std::vector<DepthPoint>& curve, double megapixels);
// Writes STEM.csv, STEM.md and STEM.png (recall and precision bars by depth).
void writeDepthCurve(const std::filesystem::path& stem, const std::vector<DepthPoint>& curve,
                     const CocoDataset& dataset);

// A text CSV cell: quoted (with "" for ") when it holds a comma, quote or
// newline, as RFC 4180 asks; unchanged otherwise.
std::string csvField(const std::string& s);
// "0.9375" style (shortest round trip) or "" when undefined: the CSV cell.
std::string csvNumber(const std::optional<double>& v);
// "93.8 %" or "–": the Markdown cell.
std::string percentCell(const std::optional<double>& v);

}  // namespace projmark
