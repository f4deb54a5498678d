// Labels on rendered frames with known geometry: boxes hold their marker and
// nothing else, and frames built to be under-, normally and overexposed are
// labeled so. Small frames, few samples.
#include "generator/frame_builder.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include <opencv2/imgcodecs.hpp>

#include "core/json_reader.h"

namespace projmark {
namespace {

DatasetSpec tinySpec(const std::string& extra) {
  std::string text = R"({"name": "fb", "marker": {"shape": "square", "size_px": 26}, "spp": 4,
    "variation": {"lamps": 0},
    "positives": {"count": 6, "part": "plate", "markers_per_frame": 6, "resolution_scale": 0.3})" +
                     extra + "}";
  JsonDocument doc =
      JsonDocument::parse(text, std::string(PROJMARK_SOURCE_DIR) + "/scenes/datasets/fb.json");
  return parseDatasetSpec(doc.root());
}

void writeDebug(const std::string& name, const cv::Mat& img) {
  cv::imwrite(std::string(PROJMARK_TEST_OUTPUT_DIR) + "/frame_builder_" + name + ".png", img);
}

TEST(FrameBuilder, EveryBoxHoldsItsMarkerAndNothingElse) {
  DatasetSpec spec = tinySpec("");
  PartCache parts;
  WorkItem item{SetKind::Positives, 0, 0};
  RenderedFrame f = renderItemFrame(spec, item, 3, parts, {});
  writeDebug("positives", f.output);
  ASSERT_GE(f.labels.size(), 4u) << "markers missing from the positive frame";
  for (const MarkerLabel& l : f.labels) {
    const cv::Rect& b = l.region.box;
    int inside = 0, others = 0;
    for (int y = 0; y < f.aov.markerId.rows; ++y)
      for (int x = 0; x < f.aov.markerId.cols; ++x) {
        int id = f.aov.markerId.at<int>(y, x);
        if (id == l.region.id) {
          EXPECT_TRUE(b.contains({x, y})) << "marker pixel outside its box";
          ++inside;
        } else if (id >= 0 && b.contains({x, y})) {
          ++others;
        }
      }
    EXPECT_EQ(inside, l.region.pixels);
    EXPECT_EQ(others, 0) << "box of marker " << l.region.id << " holds another marker";
    // A 26-px square covers its box almost fully (tilt <= 30 deg, roll <= 5).
    EXPECT_GT(l.region.pixels, 0.6 * b.area()) << "box " << b;
    // The marker is brighter than its ring in the sensor image.
    EXPECT_GT(l.evidence.signalFraction, 0.0);
  }
}

TEST(FrameBuilder, ExposureClassesComeOutAsConstructed) {
  // The same view of the plate at three exposure times: 8 ms (a marker at
  // 0.7 x saturation at 250 ms is at ~2% of the range), 250 ms (nominal),
  // 4000 ms (16x: saturated, blooming into the background).
  DatasetSpec spec = tinySpec(R"(, "validation": [{"part": "plate", "poses": 1,
      "exposure_ms": [8, 250, 4000], "tilt_deg": [0], "markers_per_frame": 6, "resolution_scale": 0.15}])");
  PartCache parts;
  auto plan = buildPlan(spec);
  std::map<double, std::map<ExposureClass, int>> counts;
  for (const WorkItem& w : plan) {
    if (w.set != SetKind::Validation) continue;
    RenderedFrame f = renderItemFrame(spec, w, 5, parts, {});
    writeDebug("exposure_" + std::to_string(static_cast<int>(w.exposureMs)), f.output);
    ASSERT_FALSE(f.labels.empty());
    for (const MarkerLabel& l : f.labels) ++counts[w.exposureMs][l.exposure];
  }
  auto majority = [&](double e) {
    ExposureClass best = ExposureClass::Normal;
    int n = -1;
    for (auto [c, k] : counts[e])
      if (k > n) best = c, n = k;
    return best;
  };
  EXPECT_EQ(majority(8), ExposureClass::Underexposed);
  EXPECT_EQ(majority(250), ExposureClass::Normal);
  EXPECT_EQ(majority(4000), ExposureClass::Overexposed);
}

// A positive frame of upright 26-px squares, no tilt or roll, so a marker's
// box follows from its in-plane rotation alone.
DatasetSpec rotationSpec(const std::string& rotation) {
  std::string text = R"({"name": "rot", "marker": {"shape": "square", "size_px": 26}, "spp": 4,
    "variation": {"lamps": 0, "roll_deg": 0},
    "positives": {"count": 6, "part": "plate", "markers_per_frame": 6, "resolution_scale": 0.5,
                  "tilt_deg": 0)" +
                     rotation + "}}";
  JsonDocument doc =
      JsonDocument::parse(text, std::string(PROJMARK_SOURCE_DIR) + "/scenes/datasets/rot.json");
  return parseDatasetSpec(doc.root());
}

// Fraction of its tight box a square rotated by t covers: 1 / (|cos t| + |sin t|)^2.
double squareFill(double deg) {
  double t = deg * 3.14159265358979323846 / 180.0;
  double k = std::abs(std::cos(t)) + std::abs(std::sin(t));
  return 1.0 / (k * k);
}

TEST(FrameBuilder, RotationDegRotatesEachMarker) {
  PartCache parts;
  WorkItem item{SetKind::Positives, 0, 0};
  RenderedFrame upright = renderItemFrame(rotationSpec(""), item, 3, parts, {});
  RenderedFrame turned =
      renderItemFrame(rotationSpec(R"(, "rotation_deg": [45, 45])"), item, 3, parts, {});
  RenderedFrame random =
      renderItemFrame(rotationSpec(R"(, "rotation_deg": [0, 90])"), item, 3, parts, {});
  writeDebug("rotation_0", upright.output);
  writeDebug("rotation_45", turned.output);
  writeDebug("rotation_0_90", random.output);
  // The rotation has its own random stream: the markers land on the same sites.
  EXPECT_EQ(upright.parameters, turned.parameters);
  EXPECT_EQ(upright.parameters, random.parameters);
  ASSERT_GE(upright.labels.size(), 4u);
  ASSERT_EQ(upright.labels.size(), turned.labels.size());
  for (std::size_t i = 0; i < upright.labels.size(); ++i) {
    const MarkerLabel& a = upright.labels[i];
    const MarkerLabel& b = turned.labels[i];
    ASSERT_EQ(a.region.id, b.region.id);
    // Same square, same area; its box grows by sqrt(2) per side at 45 deg.
    EXPECT_NEAR(double(b.region.pixels) / a.region.pixels, 1.0, 0.12) << "marker " << a.region.id;
    EXPECT_NEAR(double(b.region.box.width) / a.region.box.width, std::sqrt(2.0), 0.15);
    EXPECT_NEAR(double(b.region.box.height) / a.region.box.height, std::sqrt(2.0), 0.15);
    EXPECT_GT(double(a.region.pixels) / a.region.box.area(), 0.8);
    EXPECT_NEAR(double(b.region.pixels) / b.region.box.area(), 0.5, 0.1);
  }
  // A range: each marker's recorded angle predicts how much of its box it fills.
  ASSERT_EQ(random.markerRotationDeg.size(), upright.labels.size());
  double lo = 90, hi = 0;
  for (const MarkerLabel& l : random.labels) {
    double deg = random.markerRotationDeg.at(l.region.id);
    lo = std::min(lo, deg);
    hi = std::max(hi, deg);
    EXPECT_NEAR(double(l.region.pixels) / l.region.box.area(), squareFill(deg), 0.12)
        << "marker " << l.region.id << " at " << deg << " deg";
  }
  EXPECT_GT(hi - lo, 10.0) << "every marker drew the same angle";
  EXPECT_TRUE(random.rotated);
  EXPECT_FALSE(upright.rotated);
}

TEST(FrameBuilder, ZeroRotationRangeChangesNoByte) {
  PartCache parts;
  WorkItem item{SetKind::Positives, 0, 0};
  RenderedFrame none = renderItemFrame(rotationSpec(""), item, 7, parts, {});
  RenderedFrame zero =
      renderItemFrame(rotationSpec(R"(, "rotation_deg": [0, 0])"), item, 7, parts, {});
  EXPECT_EQ(none.parameters, zero.parameters);
  ASSERT_EQ(none.output.size(), zero.output.size());
  EXPECT_EQ(cv::norm(none.output, zero.output, cv::NORM_INF), 0.0);
  EXPECT_FALSE(zero.rotated);
}

DatasetSpec negativeSpec(const std::string& lit) {
  std::string text = R"({"name": "neg", "marker": "square", "spp": 4,
    "negatives": {"count": 4, "parts": ["plate"], "resolution_scale": 0.1, "tilt_deg": 0,
                  "exposure_ms": 250)" +
                     lit + "}}";
  JsonDocument doc =
      JsonDocument::parse(text, std::string(PROJMARK_SOURCE_DIR) + "/scenes/datasets/neg.json");
  return parseDatasetSpec(doc.root());
}

TEST(FrameBuilder, LitNegativesShowTheProjectorsBlankLightAndNoMarker) {
  PartCache parts;
  WorkItem item{SetKind::Negatives, 0, 0};
  RenderedFrame dark = renderItemFrame(negativeSpec(""), item, 11, parts, {});
  RenderedFrame lit =
      renderItemFrame(negativeSpec(R"(, "lit_fraction": 1, "lit_level": {"range": [0.5, 0.6]})"),
                      item, 11, parts, {});
  writeDebug("negative_dark", dark.output);
  writeDebug("negative_lit", lit.output);
  for (const RenderedFrame* f : {&dark, &lit}) {
    EXPECT_TRUE(f->labels.empty());
    double lo, hi;
    cv::minMaxLoc(f->aov.markerId, &lo, &hi);
    EXPECT_LT(hi, 0) << "a marker id in a negative frame";
  }
  ASSERT_TRUE(lit.parameters.contains("panel_level"));
  const double level = lit.parameters["panel_level"].get<double>();
  EXPECT_GE(level, 0.5);
  EXPECT_LE(level, 0.6);
  EXPECT_FALSE(dark.parameters.contains("panel_level"));
  // Same view; the flat panel emits level / (1 / contrast) = ~1000x the black panel's light.
  const double pd = cv::mean(dark.aov.projectorLight)[0], pl = cv::mean(lit.aov.projectorLight)[0];
  EXPECT_GT(pl, 100 * pd) << "lit " << pl << " dark " << pd;
  EXPECT_GT(cv::mean(lit.output)[0], 2 * cv::mean(dark.output)[0]);
}

}  // namespace
}  // namespace projmark
