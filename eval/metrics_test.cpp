#include "eval/metrics.h"

#include <limits>
#include <sstream>

#include <gtest/gtest.h>

#include "core/json_reader.h"
#include "eval/tables.h"

namespace projmark {
namespace {

// A hand-made set with known answers (worked out in the comments).
const char* kTruth = R"({
  "categories": [{"id": 1, "name": "square"}],
  "images": [
    {"id": 1, "file_name": "1.png", "width": 640, "height": 480,
     "attributes": {"tilt_deg": 0, "sensor": "zeiss"}},
    {"id": 2, "file_name": "2.png", "width": 640, "height": 480,
     "attributes": {"tilt_deg": 10, "sensor": "dslr"}},
    {"id": 3, "file_name": "3.png", "width": 640, "height": 480,
     "attributes": {"tilt_deg": 10, "sensor": "zeiss"}}],
  "annotations": [
    {"id": 1, "image_id": 1, "bbox": [10, 10, 20, 20], "attributes": {"exposure": "normal"}},
    {"id": 2, "image_id": 1, "bbox": [100, 10, 20, 20], "attributes": {"exposure": "underexposed"}},
    {"id": 3, "image_id": 1, "bbox": [200, 10, 20, 20], "attributes": {"exposure": "overexposed"}},
    {"id": 4, "image_id": 1, "bbox": [300, 10, 20, 20], "attributes": {"exposure": "excluded"}},
    {"id": 5, "image_id": 2, "bbox": [10, 10, 20, 20]},
    {"id": 6, "image_id": 2, "bbox": [40, 10, 20, 20], "attributes": {"exposure": "normal"}},
    {"id": 7, "image_id": 3, "bbox": [50, 50, 40, 40], "attributes": {"exposure": "underexposed"}}]
})";

const char* kResults = R"([
  {"image_id": 1, "category_id": 1, "bbox": [5, 5, 30, 30], "score": 10},
  {"image_id": 1, "category_id": 1, "bbox": [4, 4, 32, 32], "score": 5},
  {"image_id": 1, "category_id": 1, "bbox": [195, 5, 30, 30], "score": 5},
  {"image_id": 1, "category_id": 1, "bbox": [295, 5, 30, 30], "score": 5},
  {"image_id": 1, "category_id": 1, "bbox": [500, 400, 20, 20], "score": 5},
  {"image_id": 2, "category_id": 1, "bbox": [5, 5, 60, 30], "score": 5},
  {"image_id": 2, "category_id": 1, "bbox": [35, 5, 30, 30], "score": 5},
  {"image_id": 3, "category_id": 1, "bbox": [50, 50, 20, 40], "score": 5}
])";
// Image 1: TP (marker 1), duplicate of 1, TP (3), ignored (on excluded 4),
//          background FP; marker 2 missed -> TP 2, FP 2, FN 1, ignored 1.
// Image 2: both markers in one box (several, FP), TP (6); 5 missed -> 1, 1, 1.
// Image 3: half of marker 7 (partial FP); 7 missed -> 0, 1, 1.
// Total TP 3, FP 4, FN 3: recall 1/2, precision 3/7, F1 6/13.

struct Fixture {
  CocoDataset truth = parseCoco(JsonDocument::parse(kTruth, "truth.json"), ".");
  std::vector<Detection> det = parseDetections(JsonDocument::parse(kResults, "r.json"), &truth);
  std::vector<ImageEvaluation> evals = matchDataset(truth, det, ContainmentRule{});
  Metrics m = accumulate(evals);
};

TEST(Metrics, HandMadeSetGivesTheKnownAnswers) {
  Fixture f;
  const Metrics& m = f.m;
  EXPECT_EQ(m.images, 3);
  EXPECT_EQ(m.overall, (Counts{3, 4, 3, 1}));
  EXPECT_DOUBLE_EQ(*m.overall.recall(), 0.5);
  EXPECT_DOUBLE_EQ(*m.overall.precision(), 3.0 / 7.0);
  EXPECT_DOUBLE_EQ(*m.overall.f1(), 6.0 / 13.0);
  double r = 0.5, p = 3.0 / 7.0;
  EXPECT_NEAR(*m.overall.f1(), 2 * r * p / (r + p), 1e-15);
  EXPECT_EQ(m.excludedMarkers, 1);
  EXPECT_EQ(m.falsePositives.duplicate, 1);
  EXPECT_EQ(m.falsePositives.several, 1);
  EXPECT_EQ(m.falsePositives.partial, 1);
  EXPECT_EQ(m.falsePositives.background, 1);

  EXPECT_EQ(m.byExposure.at(ExposureClass::Normal).tp, 2);
  EXPECT_EQ(m.byExposure.at(ExposureClass::Normal).fn, 1);
  EXPECT_EQ(m.byExposure.at(ExposureClass::Underexposed).tp, 0);
  EXPECT_EQ(m.byExposure.at(ExposureClass::Underexposed).fn, 2);
  EXPECT_EQ(m.byExposure.at(ExposureClass::Overexposed).tp, 1);
  EXPECT_EQ(m.byExposure.at(ExposureClass::Overexposed).fn, 0);
  EXPECT_DOUBLE_EQ(*m.byExposure.at(ExposureClass::Normal).recall(), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(*m.byExposure.at(ExposureClass::Underexposed).recall(), 0.0);

  ASSERT_EQ(m.byAttribute.size(), 2u);
  EXPECT_EQ(m.byAttribute[0].key, "sensor");
  ASSERT_EQ(m.byAttribute[0].rows.size(), 2u);
  EXPECT_EQ(m.byAttribute[0].rows[0].value.text(), "dslr");
  EXPECT_EQ(m.byAttribute[0].rows[0].counts, (Counts{1, 1, 1, 0}));
  EXPECT_EQ(m.byAttribute[0].rows[1].counts, (Counts{2, 3, 2, 1}));
  EXPECT_EQ(m.byAttribute[1].key, "tilt_deg");
  EXPECT_EQ(m.byAttribute[1].rows[0].value.text(), "0");
  EXPECT_EQ(m.byAttribute[1].rows[0].counts, (Counts{2, 2, 1, 1}));
  EXPECT_EQ(m.byAttribute[1].rows[1].value.text(), "10");
  EXPECT_EQ(m.byAttribute[1].rows[1].images, 2);
  EXPECT_EQ(m.byAttribute[1].rows[1].counts, (Counts{1, 2, 2, 0}));
}

TEST(Metrics, RecallByMarkerSizeBinsTheLongerSideAndSkipsEmptyBins) {
  Fixture f;
  // Markers 1, 2, 3, 5, 6 are 20 px (TP 1, 3, 6; FN 2, 5), marker 7 is 40 px
  // (FN), marker 4 is excluded: bins [16, 24) and [32, 48) only.
  const std::vector<SizeRow>& s = f.m.byMarkerSize;
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].minPx, 16);
  EXPECT_EQ(s[0].maxPx, 24);
  EXPECT_EQ(s[0].counts, (Counts{3, 0, 2, 0}));
  EXPECT_EQ(markerSizeLabel(s[0]), "16-24");
  EXPECT_EQ(s[1].counts, (Counts{0, 0, 1, 0}));
  EXPECT_EQ(markerSizeLabel(s[1]), "32-48");
  EXPECT_EQ(markerSizeLabel({128, std::numeric_limits<double>::infinity(), {}}), "128+");
  // A box exactly on an edge belongs to the bin above it; a 7 x 30 box to 24-32.
  CocoDataset truth = parseCoco(JsonDocument::parse(R"({
    "categories": [{"id": 1, "name": "square"}],
    "images": [{"id": 1, "file_name": "1.png", "width": 640, "height": 480}],
    "annotations": [{"id": 1, "image_id": 1, "bbox": [10, 10, 12, 12]},
                    {"id": 2, "image_id": 1, "bbox": [100, 10, 7, 30]},
                    {"id": 3, "image_id": 1, "bbox": [200, 10, 200, 200]}]})",
                                                    "t.json"),
                                ".");
  Metrics m = accumulate(matchDataset(truth, {}, ContainmentRule{}));
  ASSERT_EQ(m.byMarkerSize.size(), 3u);
  EXPECT_EQ(markerSizeLabel(m.byMarkerSize[0]), "12-16");
  EXPECT_EQ(markerSizeLabel(m.byMarkerSize[1]), "24-32");
  EXPECT_EQ(markerSizeLabel(m.byMarkerSize[2]), "128+");
  EXPECT_NE(metricsToMarkdown(f.m, ContainmentRule{}, "t").find("| 16-24 | 5 | 3 | 2 | 60.0 % |"),
            std::string::npos);
  EXPECT_NE(metricsToCsv(f.m).find("marker_size_px,32-48,,0,,1,,0,,\n"), std::string::npos);
}

// Window contrast bins are (lo, hi]: a window std of exactly 10 is in the
// gated 5-10 bin (the Haar detector skips it), 10.5 in 10-15; unmeasured
// markers (NaN) and excluded ones are in no bin; no measured marker, no table.
TEST(Metrics, RecallByWindowContrastBinsAtTheGate) {
  CocoDataset truth = parseCoco(JsonDocument::parse(R"({
    "categories": [{"id": 1, "name": "square"}],
    "images": [{"id": 1, "file_name": "1.png", "width": 640, "height": 480}],
    "annotations": [{"id": 1, "image_id": 1, "bbox": [10, 10, 20, 20]},
                    {"id": 2, "image_id": 1, "bbox": [100, 10, 20, 20]},
                    {"id": 3, "image_id": 1, "bbox": [200, 10, 20, 20]},
                    {"id": 4, "image_id": 1, "bbox": [300, 10, 20, 20]},
                    {"id": 5, "image_id": 1, "bbox": [400, 10, 20, 20],
                     "attributes": {"exposure": "excluded"}}]})",
                                                    "t.json"),
                                ".");
  std::vector<Detection> found = {{1, 1, {98, 8, 24, 24}, 3}};  // finds marker 2
  std::vector<ImageEvaluation> evals = matchDataset(truth, found, ContainmentRule{});
  EXPECT_TRUE(accumulate(evals).byWindowContrast.empty());
  const double stds[] = {10, 10.5, 0, std::numeric_limits<double>::quiet_NaN(), 3};
  for (std::size_t k = 0; k < 5; ++k) evals[0].truth[k].windowStd = stds[k];
  const Metrics m = accumulate(evals);
  ASSERT_EQ(m.byWindowContrast.size(), 3u);
  EXPECT_EQ(windowStdLabel(m.byWindowContrast[0]), "0-5");
  EXPECT_EQ(m.byWindowContrast[0].counts, (Counts{0, 0, 1, 0}));
  EXPECT_TRUE(m.byWindowContrast[0].gated());
  EXPECT_EQ(windowStdLabel(m.byWindowContrast[1]), "5-10");
  EXPECT_EQ(m.byWindowContrast[1].counts, (Counts{0, 0, 1, 0}));
  EXPECT_TRUE(m.byWindowContrast[1].gated());
  EXPECT_EQ(windowStdLabel(m.byWindowContrast[2]), "10-15");
  EXPECT_EQ(m.byWindowContrast[2].counts, (Counts{1, 0, 0, 0}));
  EXPECT_FALSE(m.byWindowContrast[2].gated());
  const std::string md = metricsToMarkdown(m, ContainmentRule{}, "t");
  EXPECT_NE(md.find("Markers at or below it: 2 (0 found at another scale or position); recall "
                    "of the markers above it: 100.0 %."),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| 5-10 (skipped) | 1 | 0 | 1 | 0.0 % |"), std::string::npos) << md;
  EXPECT_NE(metricsToCsv(m).find("window_std,10-15,,1,,0,,1,,\n"), std::string::npos);
}

TEST(Metrics, BreakdownsSumToTheTotal) {
  Fixture f;
  Counts ex;
  for (const auto& [c, k] : f.m.byExposure) ex += k;
  EXPECT_EQ(ex.tp, f.m.overall.tp);
  EXPECT_EQ(ex.fn, f.m.overall.fn);
  EXPECT_EQ(f.m.falsePositives.total(), f.m.overall.fp);
  Counts sizes;
  for (const SizeRow& r : f.m.byMarkerSize) sizes += r.counts;
  EXPECT_EQ(sizes.tp, f.m.overall.tp);
  EXPECT_EQ(sizes.fn, f.m.overall.fn);
  for (const AttributeBreakdown& b : f.m.byAttribute) {
    Counts sum;
    std::int64_t images = 0;
    for (const GroupRow& r : b.rows) sum += r.counts, images += r.images;
    EXPECT_EQ(sum, f.m.overall) << b.key;
    EXPECT_EQ(images, f.m.images) << b.key;
  }
}

TEST(Metrics, ImagesMissingAnAttributeAreGroupedAsNone) {
  Fixture f;
  f.truth.images[2].attributes.erase("sensor");
  Metrics m = accumulate(matchDataset(f.truth, f.det, ContainmentRule{}));
  ASSERT_EQ(m.byAttribute[0].rows.size(), 3u);
  EXPECT_EQ(m.byAttribute[0].rows[2].value.text(), kMissingAttribute);
  EXPECT_EQ(m.byAttribute[0].rows[2].counts, (Counts{0, 1, 1, 0}));
}

TEST(Metrics, UndefinedRatiosAreEmpty) {
  Counts none;
  EXPECT_FALSE(none.recall());
  EXPECT_FALSE(none.precision());
  EXPECT_FALSE(none.f1());
  Counts onlyFp{0, 3, 0, 0};
  EXPECT_FALSE(onlyFp.recall());
  EXPECT_DOUBLE_EQ(*onlyFp.precision(), 0.0);
}

TEST(Metrics, CategoriesAreMatchedSeparately) {
  Fixture f;
  for (Detection& d : f.det) d.categoryId = 2;  // a category with no markers
  Metrics m = accumulate(matchDataset(f.truth, f.det, ContainmentRule{}));
  EXPECT_EQ(m.overall.tp, 0);
  EXPECT_EQ(m.overall.fn, 6);
  EXPECT_EQ(m.overall.fp, 8);
}

TEST(Tables, JsonCsvAndMarkdownCarryTheSameNumbers) {
  Fixture f;
  nlohmann::ordered_json j = metricsToJson(f.m, ContainmentRule{});
  EXPECT_EQ(j["overall"]["tp"], 3);
  EXPECT_EQ(j["overall"]["fp"], 4);
  EXPECT_DOUBLE_EQ(j["overall"]["precision"].get<double>(), 3.0 / 7.0);
  EXPECT_TRUE(j["by_exposure"][0]["precision"].is_null());
  EXPECT_EQ(j["by_exposure"][0]["exposure"], "underexposed");
  EXPECT_EQ(j["by_attribute"]["tilt_deg"][1]["value"], 10);
  EXPECT_EQ(j["rule"]["match"], "contain");

  std::string csv = metricsToCsv(f.m);
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "group,value,images,tp,fp,fn,ignored,recall,precision,f1");
  std::getline(in, line);
  EXPECT_EQ(line, "overall,all,3,3,4,3,1,0.5," + formatNumber(3.0 / 7.0) + "," +
                      formatNumber(6.0 / 13.0));
  std::getline(in, line);
  EXPECT_EQ(line, "exposure,underexposed,,0,,2,,0,,");
  EXPECT_NE(csv.find("tilt_deg,10,2,1,2,2,0,"), std::string::npos) << csv;

  std::string md = metricsToMarkdown(f.m, ContainmentRule{}, "T");
  EXPECT_NE(md.find("| **overall** | 3 | 4 | 3 | 50.0 % | 42.9 % | 46.2 % |"), std::string::npos)
      << md;
  EXPECT_NE(md.find("| normal | 3 | 2 | 1 | 66.7 % |"), std::string::npos) << md;
}

}  // namespace
}  // namespace projmark
