// Bar charts of recall (paper Figs. 9, 10, 15) drawn with OpenCV, each PNG
// written beside a CSV holding exactly the numbers drawn, so a plot can be
// checked against metrics.json and re-plotted elsewhere.
//
// CSV columns: LABEL_NAME,tp,fn,recall (recall empty when undefined).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "eval/metrics.h"

namespace projmark {

struct BarDatum {
  std::string label;
  std::int64_t tp = 0, fn = 0;
  std::optional<double> recall;  // drawn as "n/a" when undefined
};

std::vector<BarDatum> recallByExposure(const Metrics& m);
std::vector<BarDatum> recallByMarkerSize(const Metrics& m);
std::vector<BarDatum> recallByWindowContrast(const Metrics& m);
std::vector<BarDatum> recallByAttribute(const AttributeBreakdown& b);

// An 8-bit BGR chart: one bar per datum, recall axis 0..100 %, the value and
// TP/(TP+FN) written above each bar.
cv::Mat drawRecallBars(const std::string& title, const std::string& xLabel,
                       const std::vector<BarDatum>& data);
std::string barsToCsv(const std::string& labelName, const std::vector<BarDatum>& data);

// Writes STEM.png and STEM.csv atomically.
void writeRecallPlot(const std::filesystem::path& stem, const std::string& title,
                     const std::string& xLabel, const std::vector<BarDatum>& data);

inline constexpr std::size_t kMaxPlotBars = 40;

// Grouped bars of values in [0, 1] (e.g. mean IoU per exposure class, one bar
// per method): values[g][k] for group g and series k, nullopt drawn as "n/a".
// The CSV: GROUP_NAME,series...,  one row per group, the numbers drawn.
cv::Mat drawGroupedBars(const std::string& title, const std::string& yLabel,
                        const std::vector<std::string>& groups,
                        const std::vector<std::string>& series,
                        const std::vector<std::vector<std::optional<double>>>& values);
void writeGroupedBarPlot(const std::filesystem::path& stem, const std::string& title,
                         const std::string& yLabel, const std::string& groupName,
                         const std::vector<std::string>& groups,
                         const std::vector<std::string>& series,
                         const std::vector<std::vector<std::optional<double>>>& values);

// DIR/recall_by_exposure.{png,csv} (Fig. 9), DIR/recall_by_marker_size.{png,csv}
// (when any marker is scored) and DIR/recall_by_KEY.{png,csv}
// for every image attribute KEY (tilt_deg: Fig. 15, sensor: Fig. 10, ...)
// with at most kMaxPlotBars values.
// Returns the stems written.
std::vector<std::filesystem::path> writeStandardPlots(const std::filesystem::path& dir,
                                                      const Metrics& m);

// Encodes `image` as PNG and writes it atomically.
void writePngImage(const std::filesystem::path& path, const cv::Mat& image);

}  // namespace projmark
