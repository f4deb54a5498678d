// Labels on rendered frames with known geometry: boxes hold their marker and
// nothing else, and frames built to be under-, normally and overexposed are
// labeled so. Small frames, few samples.
#include "generator/frame_builder.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace projmark
