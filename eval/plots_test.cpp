#include "eval/plots.h"

#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "core/json_reader.h"
#include "eval/tables.h"

namespace projmark {
namespace {

std::vector<std::vector<std::string>> readCsv(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream s(line);
    std::string c;
    while (std::getline(s, c, ',')) cells.push_back(c);
    if (!line.empty() && line.back() == ',') cells.push_back("");
    rows.push_back(cells);
  }
  return rows;
}

Metrics sampleMetrics() {
  Metrics m;
  m.images = 4;
  m.byExposure[ExposureClass::Underexposed] = {1, 0, 3, 0};
  m.byExposure[ExposureClass::Normal] = {9, 0, 1, 0};
  m.byExposure[ExposureClass::Overexposed] = {0, 0, 0, 0};  // undefined recall
  AttributeBreakdown tilt{"tilt_deg", {}};
  tilt.rows.push_back({AttributeValue(std::int64_t{0}), 2, {5, 1, 1, 0}});
  tilt.rows.push_back({AttributeValue(30.0), 2, {5, 2, 3, 0}});
  m.byAttribute.push_back(tilt);
  AttributeBreakdown sensor{"sensor", {}};
  sensor.rows.push_back({AttributeValue(std::string("zeiss")), 4, {10, 3, 4, 0}});
  m.byAttribute.push_back(sensor);
  for (auto& [c, k] : m.byExposure) m.overall += k;
  return m;
}

TEST(Plots, PngWrittenAndCsvNumbersEqualMetricsJson) {
  std::filesystem::path dir = std::filesystem::path(PROJMARK_TEST_OUTPUT_DIR) / "eval_plots";
  std::filesystem::remove_all(dir);
  Metrics m = sampleMetrics();
  auto stems = writeStandardPlots(dir, m);
  ASSERT_EQ(stems.size(), 3u);
  nlohmann::ordered_json j = metricsToJson(m, ContainmentRule{});

  for (const auto& stem : stems) {
    cv::Mat png = cv::imread(stem.string() + ".png");
    ASSERT_FALSE(png.empty()) << stem;
    EXPECT_GT(png.cols, 200);
  }
  auto ex = readCsv(dir / "recall_by_exposure.csv");
  ASSERT_EQ(ex.size(), 4u);
  EXPECT_EQ(ex[0], (std::vector<std::string>{"exposure", "tp", "fn", "recall"}));
  for (std::size_t i = 0; i < 3; ++i) {
    const auto& row = j["by_exposure"][i];
    EXPECT_EQ(ex[i + 1][0], row["exposure"].get<std::string>());
    EXPECT_EQ(std::stoll(ex[i + 1][1]), row["tp"].get<long long>());
    EXPECT_EQ(std::stoll(ex[i + 1][2]), row["fn"].get<long long>());
    if (row["recall"].is_null())
      EXPECT_EQ(ex[i + 1][3], "");
    else
      EXPECT_EQ(std::stod(ex[i + 1][3]), row["recall"].get<double>());
  }
  auto tilt = readCsv(dir / "recall_by_tilt_deg.csv");
  ASSERT_EQ(tilt.size(), 3u);
  for (std::size_t i = 0; i < 2; ++i) {
    const auto& row = j["by_attribute"]["tilt_deg"][i];
    EXPECT_EQ(std::stod(tilt[i + 1][0]), row["value"].get<double>());
    EXPECT_EQ(std::stod(tilt[i + 1][3]), row["recall"].get<double>());
  }
  EXPECT_TRUE(std::filesystem::exists(dir / "recall_by_sensor.png"));
}

TEST(Plots, BarHeightsFollowRecall) {
  std::vector<BarDatum> d = {{"a", 1, 3, 0.25}, {"b", 3, 1, 0.75}, {"c", 0, 0, std::nullopt}};
  cv::Mat img = drawRecallBars("t", "x", d);
  // Layout of drawRecallBars: plot top 50, height 300, bars 60 wide from x = 100 every 90.
  auto isBar = [&](int x, int y) {
    cv::Vec3b p = img.at<cv::Vec3b>(y, x);
    return p == cv::Vec3b(180, 119, 31);
  };
  int base = 50 + 300;
  EXPECT_TRUE(isBar(130, base - 70));   // inside bar a (height 75 px)
  EXPECT_FALSE(isBar(130, base - 80));  // above it
  EXPECT_TRUE(isBar(220, base - 220));  // inside bar b (height 225 px)
  EXPECT_FALSE(isBar(220, base - 230));
  EXPECT_FALSE(isBar(310, base - 2));  // no bar for undefined recall
  if (testing::Test::HasFailure())
    cv::imwrite(std::string(PROJMARK_TEST_OUTPUT_DIR) + "/eval_bar_heights.png", img);
}

}  // namespace
}  // namespace projmark
