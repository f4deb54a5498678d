#include "eval/plots.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "eval/tables.h"

namespace projmark {

std::vector<BarDatum> recallByExposure(const Metrics& m) {
  std::vector<BarDatum> out;
  for (ExposureClass c : kScoredExposureClasses) {
    const Counts& k = m.byExposure.at(c);
    out.push_back({std::string(exposureClassName(c)), k.tp, k.fn, k.recall()});
  }
  return out;
}

std::vector<BarDatum> recallByMarkerSize(const Metrics& m) {
  std::vector<BarDatum> out;
  for (const SizeRow& r : m.byMarkerSize)
    out.push_back({markerSizeLabel(r), r.counts.tp, r.counts.fn, r.counts.recall()});
  return out;
}

std::vector<BarDatum> recallByWindowContrast(const Metrics& m) {
  std::vector<BarDatum> out;
  for (const ContrastRow& r : m.byWindowContrast)
    out.push_back({windowStdLabel(r), r.counts.tp, r.counts.fn, r.counts.recall()});
  return out;
}

std::vector<BarDatum> recallByAttribute(const AttributeBreakdown& b) {
  std::vector<BarDatum> out;
  for (const GroupRow& r : b.rows)
    out.push_back({r.value.text(), r.counts.tp, r.counts.fn, r.counts.recall()});
  return out;
}

cv::Mat drawRecallBars(const std::string& title, const std::string& xLabel,
                       const std::vector<BarDatum>& data) {
  const int left = 70, right = 20, top = 50, bottom = 70, plotH = 300;
  const int barW = 60, gap = 30;
  int n = static_cast<int>(data.size());
  int plotW = std::max(200, n * (barW + gap) + gap);
  cv::Mat img(top + plotH + bottom, left + plotW + right, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Scalar black(0, 0, 0), grid(220, 220, 220), bar(180, 119, 31);
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  auto yOf = [&](double r) { return top + plotH - static_cast<int>(std::lround(r * plotH)); };
  for (int p = 0; p <= 100; p += 20) {
    int y = yOf(p / 100.0);
    cv::line(img, {left, y}, {left + plotW, y}, grid, 1);
    cv::putText(img, std::to_string(p), {left - 40, y + 5}, font, 0.45, black, 1, cv::LINE_AA);
  }
  cv::line(img, {left, top}, {left, top + plotH}, black, 1);
  cv::line(img, {left, top + plotH}, {left + plotW, top + plotH}, black, 1);
  cv::putText(img, title, {left, 30}, font, 0.6, black, 1, cv::LINE_AA);
  cv::putText(img, "recall %", {5, top - 10}, font, 0.45, black, 1, cv::LINE_AA);
  cv::putText(img, xLabel, {left + plotW / 2 - 30, top + plotH + 60}, font, 0.5, black, 1,
              cv::LINE_AA);
  for (int i = 0; i < n; ++i) {
    const BarDatum& d = data[i];
    int x0 = left + gap + i * (barW + gap);
    char value[48];
    if (d.recall) {
      int y = yOf(*d.recall);
      cv::rectangle(img, cv::Rect(x0, y, barW, top + plotH - y), bar, cv::FILLED);
      std::snprintf(value, sizeof value, "%.1f", *d.recall * 100.0);
      cv::putText(img, value, {x0 + 8, y - 20}, font, 0.45, black, 1, cv::LINE_AA);
      std::snprintf(value, sizeof value, "%lld/%lld", static_cast<long long>(d.tp),
                    static_cast<long long>(d.tp + d.fn));
      cv::putText(img, value, {x0 + 4, y - 5}, font, 0.35, black, 1, cv::LINE_AA);
    } else {
      cv::putText(img, "n/a", {x0 + 15, top + plotH - 5}, font, 0.45, black, 1, cv::LINE_AA);
    }
    std::string label = d.label.size() > 12 ? d.label.substr(0, 11) + "." : d.label;
    cv::putText(img, label, {x0, top + plotH + 20}, font, 0.4, black, 1, cv::LINE_AA);
  }
  return img;
}

std::string barsToCsv(const std::string& labelName, const std::vector<BarDatum>& data) {
  std::ostringstream s;
  s << labelName << ",tp,fn,recall\n";
  for (const BarDatum& d : data) {
    s << csvField(d.label) << ',' << d.tp << ',' << d.fn << ',' << csvNumber(d.recall) << '\n';
  }
  return s.str();
}

void writePngImage(const std::filesystem::path& path, const cv::Mat& image) {
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", image, bytes))
    throw std::runtime_error(path.string() + ": PNG encoding failed");
  writeFileAtomic(path,
                  std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

void writeRecallPlot(const std::filesystem::path& stem, const std::string& title,
                     const std::string& xLabel, const std::vector<BarDatum>& data) {
  writePngImage(stem.string() + ".png", drawRecallBars(title, xLabel, data));
  writeFileAtomic(stem.string() + ".csv", barsToCsv(xLabel, data));
}

std::vector<std::filesystem::path> writeStandardPlots(const std::filesystem::path& dir,
                                                      const Metrics& m) {
  std::vector<std::filesystem::path> stems;
  stems.push_back(dir / "recall_by_exposure");
  writeRecallPlot(stems.back(), "Recall per exposure class", "exposure", recallByExposure(m));
  if (!m.byMarkerSize.empty()) {
    stems.push_back(dir / "recall_by_marker_size");
    writeRecallPlot(stems.back(), "Recall per marker size", "marker box side, px",
                    recallByMarkerSize(m));
  }
  if (!m.byWindowContrast.empty()) {
    stems.push_back(dir / "recall_by_window_contrast");
    writeRecallPlot(stems.back(), "Recall per window contrast (Haar gate: std <= 10)",
                    "window std, grey levels", recallByWindowContrast(m));
  }
  for (const AttributeBreakdown& b : m.byAttribute) {
    // An identifier-like attribute (pose, session) has a value per image: a
    // bar per value would not be a readable chart; its rows stay in the tables.
    if (b.rows.size() > kMaxPlotBars) continue;
    std::string safe;
    for (char c : b.key) safe += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
    stems.push_back(dir / ("recall_by_" + safe));
    writeRecallPlot(stems.back(), "Recall per " + b.key, b.key, recallByAttribute(b));
  }
  return stems;
}

cv::Mat drawGroupedBars(const std::string& title, const std::string& yLabel,
                        const std::vector<std::string>& groups,
                        const std::vector<std::string>& series,
                        const std::vector<std::vector<std::optional<double>>>& values) {
  const int left = 70, right = 20, top = 50, bottom = 90, plotH = 300;
  const int barW = 28, gap = 30;
  const int ng = static_cast<int>(groups.size()), ns = static_cast<int>(series.size());
  const int groupW = ns * barW;
  const int plotW = std::max(300, ng * (groupW + gap) + gap);
  cv::Mat img(top + plotH + bottom, left + plotW + right, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Scalar black(0, 0, 0), grid(220, 220, 220);
  // Distinct hues, light/dark pairs so local/global of one method read together.
  const std::vector<cv::Scalar> colours = {{180, 119, 31},  {232, 199, 174}, {14, 127, 255},
                                           {120, 187, 255}, {44, 160, 44},   {138, 223, 152}};
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  auto yOf = [&](double r) { return top + plotH - static_cast<int>(std::lround(r * plotH)); };
  for (int p = 0; p <= 100; p += 20) {
    const int y = yOf(p / 100.0);
    cv::line(img, {left, y}, {left + plotW, y}, grid, 1);
    char t[16];
    std::snprintf(t, sizeof t, "%.1f", p / 100.0);
    cv::putText(img, t, {left - 40, y + 5}, font, 0.45, black, 1, cv::LINE_AA);
  }
  cv::line(img, {left, top}, {left, top + plotH}, black, 1);
  cv::line(img, {left, top + plotH}, {left + plotW, top + plotH}, black, 1);
  cv::putText(img, title, {left, 30}, font, 0.6, black, 1, cv::LINE_AA);
  cv::putText(img, yLabel, {5, top - 10}, font, 0.45, black, 1, cv::LINE_AA);
  for (int g = 0; g < ng; ++g) {
    const int x0 = left + gap + g * (groupW + gap);
    for (int k = 0; k < ns; ++k) {
      const int x = x0 + k * barW;
      const std::optional<double> v =
          g < static_cast<int>(values.size()) && k < static_cast<int>(values[g].size())
              ? values[g][k]
              : std::nullopt;
      if (v) {
        const int y = yOf(std::clamp(*v, 0.0, 1.0));
        cv::rectangle(img, cv::Rect(x, y, barW - 2, top + plotH - y),
                      colours[static_cast<std::size_t>(k) % colours.size()], cv::FILLED);
        char t[16];
        std::snprintf(t, sizeof t, "%.2f", *v);
        cv::putText(img, t, {x - 2, y - 4}, font, 0.32, black, 1, cv::LINE_AA);
      } else {
        cv::putText(img, "n/a", {x, top + plotH - 5}, font, 0.3, black, 1, cv::LINE_AA);
      }
    }
    std::string label = groups[g].size() > 16 ? groups[g].substr(0, 15) + "." : groups[g];
    cv::putText(img, label, {x0, top + plotH + 18}, font, 0.4, black, 1, cv::LINE_AA);
  }
  for (int k = 0; k < ns; ++k) {
    const int x = left + k * 140, y = top + plotH + 50;
    cv::rectangle(img, cv::Rect(x, y - 10, 12, 12),
                  colours[static_cast<std::size_t>(k) % colours.size()], cv::FILLED);
    cv::putText(img, series[k], {x + 16, y}, font, 0.4, black, 1, cv::LINE_AA);
  }
  return img;
}

void writeGroupedBarPlot(const std::filesystem::path& stem, const std::string& title,
                         const std::string& yLabel, const std::string& groupName,
                         const std::vector<std::string>& groups,
                         const std::vector<std::string>& series,
                         const std::vector<std::vector<std::optional<double>>>& values) {
  std::ostringstream csv;
  csv << groupName;
  for (const auto& s : series) csv << ',' << s;
  csv << '\n';
  for (std::size_t g = 0; g < groups.size(); ++g) {
    csv << groups[g];
    for (std::size_t k = 0; k < series.size(); ++k)
      csv << ',' << (g < values.size() && k < values[g].size() ? csvNumber(values[g][k]) : "");
    csv << '\n';
  }
  writePngImage(stem.string() + ".png", drawGroupedBars(title, yLabel, groups, series, values));
  writeFileAtomic(stem.string() + ".csv", csv.str());
}

}  // namespace projmark
