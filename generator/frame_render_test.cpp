// Labels on rendered frames with known geometry: boxes hold their marker and
// nothing else, and frames built to be under-, normally and overexposed are
// labeled so. Small frames, few samples.
#include "generator/item_record.h"

#include <functional>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/json_reader.h"
#include "core/math.h"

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

// A frame as the generator renders it: planFrame, `edit` on the recipe (a
// measurement's change; none for the generated frame), renderFrame.
RenderedFrame frameOf(const DatasetSpec& spec, const WorkItem& item, std::uint64_t seed,
                      PartCache& parts, const FrameOptions& options = {},
                      const std::function<void(FrameRecipe&)>& edit = {}) {
  FrameRecipe recipe = planFrame(spec, item, seed, parts);
  if (edit) edit(recipe);
  return renderFrame(spec, recipe, options);
}

// Every window pixel at spp (no cap on the context).
void wholeWindow(FrameRecipe& r) {
  r.windowCap = cv::Mat();
}

void writeDebug(const std::string& name, const cv::Mat& img) {
  // A look for humans; failing to write it must not fail the test.
  try {
    cv::imwrite(std::string(PROJMARK_TEST_OUTPUT_DIR) + "/frame_render_" + name + ".png", img);
  } catch (const cv::Exception& e) {
    ADD_FAILURE() << "cannot write debug image " << name << " (" << img.cols << "x" << img.rows
                  << " type " << img.type() << "): " << e.what();
  }
}

TEST(Frame, EveryBoxHoldsItsMarkerAndNothingElse) {
  DatasetSpec spec = tinySpec("");
  PartCache parts;
  WorkItem item{SetKind::Positives, 0, 0};
  RenderedFrame f = frameOf(spec, item, 3, parts, {});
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

TEST(Frame, ExposureClassesComeOutAsConstructed) {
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
    RenderedFrame f = frameOf(spec, w, 5, parts, {});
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

// The full-resolution grid window (generator/frame_render.cpp) is skipped for a
// marker the frame's evidence makes excluded or overexposed: the window only
// replaces the grid evidence, which those rules do not read. Against
// FrameRecipe::gridWindowForEveryMarker (every marker windowed): the same
// image and the same boxes and classes, and the windowed markers' grid
// evidence is the same numbers.
TEST(Frame, GridWindowSkipsOnlyMarkersWhoseClassItCannotChange) {
  DatasetSpec spec = tinySpec(R"(, "validation": [{"part": "plate", "poses": 1,
      "exposure_ms": [250, 4000], "tilt_deg": [0], "markers_per_frame": 6, "resolution_scale": 0.15}])");
  PartCache parts;
  const auto every = [](FrameRecipe& r) { r.gridWindowForEveryMarker = true; };
  int skipped = 0, windowed = 0;
  for (const WorkItem& w : buildPlan(spec)) {
    if (w.set != SetKind::Validation) continue;
    const RenderedFrame a = frameOf(spec, w, 5, parts, {});
    const RenderedFrame b = frameOf(spec, w, 5, parts, {}, every);
    EXPECT_EQ(cv::norm(a.output, b.output, cv::NORM_INF), 0.0) << w.exposureMs << " ms";
    ASSERT_EQ(a.labels.size(), b.labels.size());
    for (std::size_t i = 0; i < a.labels.size(); ++i) {
      const MarkerLabel &la = a.labels[i], &lb = b.labels[i];
      EXPECT_EQ(la.region.box, lb.region.box);
      EXPECT_EQ(la.exposure, lb.exposure) << w.exposureMs << " ms, marker " << la.region.id;
      EXPECT_TRUE(lb.evidence.gridMeasuredAtSensorResolution);
      const bool settled =
          la.exposure == ExposureClass::Excluded || la.exposure == ExposureClass::Overexposed;
      EXPECT_EQ(la.evidence.gridMeasuredAtSensorResolution, !settled);
      if (settled) {
        ++skipped;
      } else {
        ++windowed;
        EXPECT_EQ(la.evidence.gridContrast, lb.evidence.gridContrast);
        EXPECT_EQ(la.evidence.gridZ, lb.evidence.gridZ);
      }
    }
  }
  // Both kinds occur: 250 ms is mostly normal, 4000 ms mostly overexposed.
  EXPECT_GT(skipped, 0);
  EXPECT_GT(windowed, 0);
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
  double t = deg * kDegToRad;
  double k = std::abs(std::cos(t)) + std::abs(std::sin(t));
  return 1.0 / (k * k);
}

TEST(Frame, RotationDegRotatesEachMarker) {
  PartCache parts;
  WorkItem item{SetKind::Positives, 0, 0};
  RenderedFrame upright = frameOf(rotationSpec(""), item, 3, parts, {});
  RenderedFrame turned = frameOf(rotationSpec(R"(, "rotation_deg": [45, 45])"), item, 3, parts, {});
  RenderedFrame random = frameOf(rotationSpec(R"(, "rotation_deg": [0, 90])"), item, 3, parts, {});
  writeDebug("rotation_0", upright.output);
  writeDebug("rotation_45", turned.output);
  writeDebug("rotation_0_90", random.output);
  // The rotation has its own random stream: every other draw is unchanged.
  // Only the grid's pitch (grid_spacing x the extent at the range's widest
  // rotation) and so the rendered window grow with the rotation.
  auto drawn = [](nlohmann::json p) {
    p.erase("window");
    return p;
  };
  EXPECT_EQ(drawn(upright.parameters), drawn(turned.parameters));
  EXPECT_EQ(drawn(upright.parameters), drawn(random.parameters));
  const auto area = [](const RenderedFrame& f) {
    return f.parameters["window"][2].get<double>() * f.parameters["window"][3].get<double>();
  };
  EXPECT_GT(area(turned), 1.5 * area(upright));  // sqrt(2)^2 = 2 in the limit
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

TEST(Frame, ZeroRotationRangeChangesNoByte) {
  PartCache parts;
  WorkItem item{SetKind::Positives, 0, 0};
  RenderedFrame none = frameOf(rotationSpec(""), item, 7, parts, {});
  RenderedFrame zero = frameOf(rotationSpec(R"(, "rotation_deg": [0, 0])"), item, 7, parts, {});
  EXPECT_EQ(none.parameters, zero.parameters);
  ASSERT_EQ(none.output.size(), zero.output.size());
  EXPECT_EQ(cv::norm(none.output, zero.output, cv::NORM_INF), 0.0);
  EXPECT_FALSE(zero.rotated);
}

DatasetSpec negativeSpec(const std::string& lit) {
  std::string text = R"({"name": "neg", "marker": "square", "spp": 4,
    "variation": {"ambient_radiance": 0.05},
    "negatives": {"count": 4, "parts": ["plate"], "resolution_scale": 0.1, "tilt_deg": 0,
                  "exposure_ms": 250)" +
                     lit + "}}";
  JsonDocument doc =
      JsonDocument::parse(text, std::string(PROJMARK_SOURCE_DIR) + "/scenes/datasets/neg.json");
  return parseDatasetSpec(doc.root());
}

TEST(Frame, LitNegativesShowTheProjectorsBlankLightAndNoMarker) {
  PartCache parts;
  WorkItem item{SetKind::Negatives, 0, 0};
  // With every AOV (FrameRecipe::render.aovs): the generator renders
  // negatives without them, so only these show whether a marker is lit.
  const auto withAovs = [](FrameRecipe& r) { r.render.aovs = true; };
  const DatasetSpec litSpec =
      negativeSpec(R"(, "lit_fraction": 1, "lit_level": {"range": [0.5, 0.6]})");
  RenderedFrame dark = frameOf(negativeSpec(""), item, 11, parts, {}, withAovs);
  RenderedFrame lit = frameOf(litSpec, item, 11, parts, {}, withAovs);
  writeDebug("negative_dark", dark.output);
  writeDebug("negative_lit", lit.output);
  for (const RenderedFrame* f : {&dark, &lit}) {
    EXPECT_TRUE(f->labels.empty());
    double lo, hi;
    cv::minMaxLoc(f->aov.markerId, &lo, &hi);
    EXPECT_LT(hi, 0) << "a marker id in a negative frame";
    // The AOVs had hits (the chief rays met the plate).
    EXPECT_GT(cv::countNonZero(f->aov.depth < 1e30), 0);
  }
  // As generated (no AOVs): the same radiance and output bytes, fewer rays.
  const RenderedFrame asGenerated = frameOf(litSpec, item, 11, parts, {});
  EXPECT_EQ(cv::norm(asGenerated.aov.radiance, lit.aov.radiance, cv::NORM_INF), 0);
  EXPECT_EQ(cv::norm(asGenerated.aov.projectorLight, lit.aov.projectorLight, cv::NORM_INF), 0);
  EXPECT_EQ(cv::norm(asGenerated.output, lit.output, cv::NORM_INF), 0);
  EXPECT_EQ(cv::countNonZero(asGenerated.aov.depth < 1e30), 0);
  EXPECT_LT(asGenerated.embreeRays, lit.embreeRays);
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

// One negative frame of the plate, straight on, lit by one lamp (or none)
// placed by its mirror image at the target (lamp_view_spread 0), with a
// nearly mirror-like specular layer: w = 0.8, alpha = 0.05, f0 = 0.6.
DatasetSpec lampSpec(int lamps, double lengthMm, double widthMm) {
  std::string text = R"({"name": "lamp", "marker": "square", "spp": 8,
    "effects": {"preset": "full", "ranges": {"specular_weight": [0.8, 0.8], "roughness": [0.05, 0.05],
                "lamp_power_scale": [1, 1], "ambient_gradient": [0, 0], "stray_light_fraction": [0, 0]}},
    "variation": {"lamps": )" +
                     std::to_string(lamps) +
                     R"(, "lamp_radiance": 1, "ambient_radiance": 0, "roll_deg": 0, "f0": 0.6,
                  "lamp_view_spread": 0, "lamp_distance_mm": 1000, "lamp_length_mm": )" +
                     std::to_string(lengthMm) + R"(, "lamp_width_mm": )" + std::to_string(widthMm) +
                     R"(},
    "negatives": {"count": 4, "parts": ["plate"], "resolution_scale": 0.1, "tilt_deg": 0,
                  "exposure_ms": 250}})";
  JsonDocument doc =
      JsonDocument::parse(text, std::string(PROJMARK_SOURCE_DIR) + "/scenes/datasets/lamp.json");
  return parseDatasetSpec(doc.root());
}

// Irradiance / radiance under a uniform rectangle of half sides a, b,
// parallel to the surface at height c and centred above the point: pi x the
// sum of four corner view factors (the standard parallel-rectangle formula).
double rectangleIrradianceFactor(double a, double b, double c) {
  const double x = a / c, y = b / c;
  const double sx = std::sqrt(1 + x * x), sy = std::sqrt(1 + y * y);
  const double corner = (x / sx * std::atan(y / sx) + y / sy * std::atan(x / sy)) / (2 * kPi);
  return kPi * 4 * corner;
}

TEST(Frame, LampAtTheSpecularAngleReflectsItsRadiance) {
  // A 1.6 m square lamp 1 m away on the mirror ray of the target covers the
  // whole alpha = 0.05 lobe at the image centre, so there the part reflects
  // w F L (Schlick F ~ f0 at normal incidence) plus the diffuse base's share
  // (1 - w) albedo / pi x E, E from the rectangle's view factor.
  PartCache parts;
  WorkItem item{SetKind::Negatives, 0, 0};
  RenderedFrame lit = frameOf(lampSpec(1, 1600, 1600), item, 13, parts, {});
  RenderedFrame dark = frameOf(lampSpec(0, 1600, 1600), item, 13, parts, {});
  writeDebug("lamp_mirror", lit.output);
  ASSERT_EQ(lit.parameters["lamps"].get<int>(), 1);
  const cv::Rect centre(lit.aov.radiance.cols / 2 - 5, lit.aov.radiance.rows / 2 - 5, 11, 11);
  const double gain =
      cv::mean(lit.aov.radiance(centre))[0] - cv::mean(dark.aov.radiance(centre))[0];
  ASSERT_EQ(lit.parameters["lamp"][0]["radiance_lsat"].get<double>(), 1.0);
  // lamp_radiance is in units of the zeiss preset's saturation radiance.
  const double lamp = SensorModel(sensorPreset("zeiss")).saturationRadiance();
  const double w = 0.8, f0 = 0.6, albedo = 0.35;
  const double diffuse = (1 - w) * albedo / kPi * rectangleIrradianceFactor(0.8, 0.8, 1.0) * lamp;
  const double expected = w * f0 * lamp + diffuse;
  EXPECT_NEAR(gain / expected, 1.0, 0.12) << "gain " << gain << " expected " << expected;
}

TEST(Frame, LampHighlightFallsAtItsMirrorPoint) {
  // A small lamp (0.25 x 0.25 m at 1 m): its reflection is a compact spot
  // centred on the mirror point, here the target at the image centre.
  PartCache parts;
  WorkItem item{SetKind::Negatives, 0, 0};
  RenderedFrame f = frameOf(lampSpec(1, 250, 250), item, 17, parts, {});
  writeDebug("lamp_spot", f.output);
  const cv::Mat& r = f.aov.radiance;
  double lo, hi;
  cv::minMaxLoc(r, &lo, &hi);
  double sx = 0, sy = 0, sw = 0;
  for (int y = 0; y < r.rows; ++y)
    for (int x = 0; x < r.cols; ++x) {
      const double v = r.at<float>(y, x);
      if (v < 0.5 * hi) continue;
      sx += v * (x + 0.5);
      sy += v * (y + 0.5);
      sw += v;
    }
  ASSERT_GT(sw, 0);
  EXPECT_NEAR(sx / sw, 0.5 * r.cols, 0.05 * r.cols);
  EXPECT_NEAR(sy / sw, 0.5 * r.rows, 0.05 * r.rows);
  // The spot is bright against a corner of the (ambient 0) plate.
  EXPECT_GT(hi, 5 * cv::mean(r(cv::Rect(0, 0, r.cols / 6, r.rows / 6)))[0]);
}

TEST(Frame, ValidationRecordsCarryTheTrueMaskOfEveryMarker) {
  // Circles on the plate, straight on: each record's COCO RLE decodes to
  // exactly the marker's AOV pixels, its box is the label's box, and a circle
  // (an axis-aligned ellipse after the projector's sideways obliquity) fills
  // pi/4 of its box.
  std::string text = R"({"name": "mask", "marker": {"shape": "circle", "size_px": 26}, "spp": 2,
    "variation": {"lamps": 0, "roll_deg": 0},
    "validation": [{"part": "plate", "poses": 1, "exposure_ms": [250], "tilt_deg": [0],
                    "markers_per_frame": 6, "resolution_scale": 0.35}]})";
  JsonDocument doc =
      JsonDocument::parse(text, std::string(PROJMARK_SOURCE_DIR) + "/scenes/datasets/mask.json");
  DatasetSpec spec = parseDatasetSpec(doc.root());
  PartCache parts;
  WorkItem item;
  for (const WorkItem& w : buildPlan(spec))
    if (w.set == SetKind::Validation) item = w;
  RenderedFrame f = frameOf(spec, item, 19, parts, {});
  const std::filesystem::path dir = std::filesystem::path(PROJMARK_TEST_OUTPUT_DIR) / "fb_mask";
  std::filesystem::remove_all(dir);
  nlohmann::json rec = runItem(spec, item, 19, parts, {}, dir);
  const auto& anns = rec.at("frame").at("annotations");
  ASSERT_GE(anns.size(), 3u);
  ASSERT_EQ(anns.size(), f.labels.size());
  for (std::size_t i = 0; i < anns.size(); ++i) {
    const auto& a = anns[i];
    const MarkerLabel& l = f.labels[i];
    const auto& seg = a.at("segmentation");
    ASSERT_EQ(seg.at("size"), nlohmann::json({f.aov.markerId.rows, f.aov.markerId.cols}));
    cv::Mat mask = cv::Mat::zeros(f.aov.markerId.size(), CV_8U);
    std::uint64_t k = 0, total = 0;
    const auto& counts = seg.at("counts");
    for (std::size_t r = 0; r < counts.size(); ++r) {
      const std::uint64_t n = counts[r].get<std::uint64_t>();
      for (std::uint64_t j = 0; j < n; ++j, ++k)
        if (r % 2 == 1)
          mask.at<std::uint8_t>(static_cast<int>(k % mask.rows), static_cast<int>(k / mask.rows)) =
              255;
      total += n;
    }
    EXPECT_EQ(total, f.aov.markerId.total());
    cv::Mat truth = f.aov.markerId == l.region.id;
    EXPECT_EQ(cv::countNonZero(mask != truth), 0) << "marker " << l.region.id;
    EXPECT_EQ(a.at("pixels").get<int>(), cv::countNonZero(mask));
    const cv::Rect box = cv::boundingRect(mask);
    EXPECT_EQ(a.at("bbox"), nlohmann::json({box.x, box.y, box.width, box.height}));
    EXPECT_NEAR(double(l.region.pixels) / box.area(), kPi / 4, 0.06)
        << "marker " << l.region.id << " box " << box;
  }
}

// Validation frames of the plate at 100 ms (no saturation), projector in
// focus and sharp, frames at resolution_scale 0.25 where a camera pixel spans
// about two projector pixels.
// Validation frames of the plate at 100 ms (no saturation), projector in
// focus with a small aperture (0.5 mm: every marker within its depth of
// field) and a sharp lens, frames at resolution_scale 0.25 where a camera
// pixel spans about two projector pixels. `fill` is the projector's fill
// factor (1: no dark grid between its pixels).
DatasetSpec gridSpec(double fill) {
  const std::string f = std::to_string(fill);
  std::string text = R"({"name": "grid", "marker": {"shape": "square", "size_px": 26}, "spp": 4,
    "projector": {"aperture_radius_mm": 0.5},
    "effects": {"preset": "full", "ranges": {"projector_focus_error_mm": [0, 0],
                "camera_focus_error_mm": [0, 0], "projector_lens_blur_px": [0.3, 0.3],
                "projector_fill_factor": [)" +
                     f + ", " + f + R"(], "projector_power_scale": [1, 1],
                "stray_light_fraction": [0, 0]}},
    "variation": {"lamps": 0, "ambient_radiance": 0.05},
    "validation": [{"part": "plate", "poses": 1, "exposure_ms": [100], "tilt_deg": [0],
                    "markers_per_frame": 6, "resolution_scale": 0.25}]})";
  JsonDocument doc =
      JsonDocument::parse(text, std::string(PROJMARK_SOURCE_DIR) + "/scenes/datasets/grid.json");
  return parseDatasetSpec(doc.root());
}

std::map<ExposureClass, int> classCounts(const RenderedFrame& f) {
  std::map<ExposureClass, int> c;
  for (const MarkerLabel& l : f.labels) ++c[l.exposure];
  return c;
}

TEST(Frame, PixelGridSeenAtSensorResolutionIsUnderexposed) {
  // The same frame with the projector's pixel grid (fill factor 0.55) and
  // without it (fill factor 1). The grid rule is measured on
  // each marker re-rendered at the full sensor resolution, where a sensor
  // pixel is about half a projector pixel: the grid shows, so the markers are
  // underexposed; without the grid they are normal.
  PartCache parts;
  RenderedFrame grid, flat;
  for (bool px : {true, false}) {
    DatasetSpec spec = gridSpec(px ? 0.55 : 1.0);
    for (const WorkItem& w : buildPlan(spec))
      if (w.set == SetKind::Validation) (px ? grid : flat) = frameOf(spec, w, 23, parts, {});
  }
  writeDebug("grid_on", grid.output);
  ASSERT_GE(grid.labels.size(), 3u);
  ASSERT_EQ(grid.labels.size(), flat.labels.size());
  auto g = classCounts(grid), f = classCounts(flat);
  EXPECT_GE(g[ExposureClass::Underexposed], static_cast<int>(grid.labels.size()) - 1);
  EXPECT_EQ(f[ExposureClass::Underexposed], 0);
  EXPECT_GE(f[ExposureClass::Normal], static_cast<int>(flat.labels.size()) - 1);
  for (const MarkerLabel& l : grid.labels) {
    // Excluded and overexposed markers get no window (their class is settled).
    EXPECT_EQ(l.evidence.gridMeasuredAtSensorResolution,
              l.exposure != ExposureClass::Excluded && l.exposure != ExposureClass::Overexposed);
    if (l.exposure == ExposureClass::Underexposed) {
      EXPECT_GE(l.evidence.gridContrast, 0.03);
      EXPECT_GE(l.evidence.gridZ, 4.0);
    }
  }
}

TEST(Frame, MarkerCutByTheImageBorderIsExcluded) {
  // A rendered frame cropped so the image border cuts one marker's box: that
  // marker is excluded, the markers wholly inside keep their class.
  DatasetSpec spec = gridSpec(1.0);
  PartCache parts;
  RenderedFrame f;
  for (const WorkItem& w : buildPlan(spec))
    if (w.set == SetKind::Validation) f = frameOf(spec, w, 29, parts, {});
  ASSERT_GE(f.labels.size(), 2u);
  const MarkerLabel& cut = f.labels[0];
  const cv::Rect& b = cut.region.box;
  // Keep the marker's right half and everything right of it.
  const cv::Rect keep(b.x + b.width / 2, 0, f.aov.markerId.cols - (b.x + b.width / 2),
                      f.aov.markerId.rows);
  LabelInputs in;
  in.dn = f.dn(keep);
  in.radiance = f.aov.radiance(keep);
  in.projectorLight = f.aov.projectorLight(keep);
  in.markerId = f.aov.markerId(keep);
  in.projectorPx = f.aov.projectorPx(keep);
  in.blackDn = 0;
  in.saturationDn = 65535;
  for (const MarkerLabel& l : labelMarkers(in)) {
    if (l.region.id == cut.region.id) {
      EXPECT_EQ(l.exposure, ExposureClass::Excluded);
      EXPECT_TRUE(l.evidence.touchesBorder);
    } else if (!l.evidence.touchesBorder) {
      EXPECT_NE(l.exposure, ExposureClass::Excluded) << "marker " << l.region.id;
    }
  }
}

TEST(Frame, MarkerUnderAStrongLampReflectionIsExcluded) {
  // Positive frames (a compact grid of markers around the target) with a
  // bright lamp mirrored at the target: its highlight outshines the markers
  // at the image centre, which are excluded (reflection ratio >= 1); without
  // the lamp none is.
  auto spec = [](int lamps) {
    std::string text = R"({"name": "refl", "marker": {"shape": "square", "size_px": 26}, "spp": 4,
      "effects": {"preset": "full", "ranges": {"specular_weight": [0.6, 0.6],
                  "roughness": [0.05, 0.05], "lamp_power_scale": [1, 1], "tilt_deg": [0, 0],
                  "overexposure_factor": [1, 1], "exposure_ms": [250, 250]}},
      "variation": {"lamps": )" +
                       std::to_string(lamps) +
                       R"(, "lamp_radiance": 20, "ambient_radiance": 0.05, "roll_deg": 0,
                    "lamp_view_spread": 0, "lamp_distance_mm": 1000, "lamp_length_mm": 300,
                    "lamp_width_mm": 300},
      "positives": {"count": 9, "part": "plate", "markers_per_frame": 9, "resolution_scale": 0.3}})";
    JsonDocument doc =
        JsonDocument::parse(text, std::string(PROJMARK_SOURCE_DIR) + "/scenes/datasets/refl.json");
    return parseDatasetSpec(doc.root());
  };
  PartCache parts;
  WorkItem item{SetKind::Positives, 0, 0};
  RenderedFrame lit = frameOf(spec(1), item, 31, parts, {});
  RenderedFrame dark = frameOf(spec(0), item, 31, parts, {});
  writeDebug("reflection", lit.output);
  ASSERT_GE(lit.labels.size(), 4u);
  auto l = classCounts(lit), d = classCounts(dark);
  EXPECT_GE(l[ExposureClass::Excluded], 1);
  EXPECT_EQ(d[ExposureClass::Excluded], 0);
  for (const MarkerLabel& m : lit.labels) {
    if (m.exposure == ExposureClass::Excluded && !m.evidence.touchesBorder) {
      EXPECT_GE(m.evidence.reflectionRatio, 1.0);
    }
  }
}

}  // namespace
}  // namespace projmark

namespace projmark {
namespace {

// The positives' grid is tight (grid_spacing 2.5 extents): the light of the
// other markers in a crop (projector and camera defocus, veiling glare,
// blooming, interreflection) must stay invisible. Each frame is rendered
// again with only one marker on the panel (drawOnlyMarker: same
// sites, window and seeds), so the difference of the two crops is exactly
// what the neighbours add. Full preset, the Table 2 marker and scale.
// PROJMARK_GRID_LEAK_FRAMES=N measures more frames (docs/dataset-spec.md).
TEST(Frame, GridNeighboursAddNoVisibleLightToACrop) {
  const char* env = std::getenv("PROJMARK_GRID_LEAK_FRAMES");
  const int frames = env ? std::max(1, std::atoi(env)) : 1;
  const char* spacingEnv = std::getenv("PROJMARK_GRID_LEAK_SPACING");
  std::string text = R"({"name": "leak", "marker": {"shape": "square", "size_px": 26}, "spp": 4,
    "effects": "full",
    "positives": {"count": 12, "part": "plate", "markers_per_frame": 12)";
  if (spacingEnv) text += std::string(R"(, "grid_spacing": )") + spacingEnv;
  text += "}}";
  JsonDocument doc =
      JsonDocument::parse(text, std::string(PROJMARK_SOURCE_DIR) + "/scenes/datasets/leak.json");
  const DatasetSpec spec = parseDatasetSpec(doc.root());
  PartCache parts;
  int crops = 0, visible = 0;
  double sumMean = 0, worstMean = 0, worstMax = 0;
  std::vector<double> all;
  for (int f = 0; f < frames; ++f) {
    WorkItem item{SetKind::Positives, f, f};
    RenderedFrame full = frameOf(spec, item, 5, parts, {});
    const double fullScale = full.output.depth() == CV_16U ? 65535.0 : 255.0;
    for (const PositiveCrop& pc : positiveCrops(spec, full, {})) {
      const int id = full.labels[pc.label].region.id;
      RenderedFrame alone =
          frameOf(spec, item, 5, parts, {}, [id](FrameRecipe& r) { drawOnlyMarker(r, id); });
      ASSERT_EQ(alone.output.size(), full.output.size());
      cv::Mat a, b, d;
      full.output(pc.crop).convertTo(a, CV_64F, 255.0 / fullScale);
      alone.output(pc.crop).convertTo(b, CV_64F, 255.0 / fullScale);
      d = cv::abs(a - b);
      double maxD = 0;
      cv::minMaxLoc(d, nullptr, &maxD);
      const double meanD = cv::mean(d)[0];
      ++crops;
      sumMean += meanD;
      worstMean = std::max(worstMean, meanD);
      worstMax = std::max(worstMax, maxD);
      for (int y = 0; y < d.rows; ++y)
        for (int x = 0; x < d.cols; ++x) all.push_back(d.at<double>(y, x));
      // Visible: the neighbours brighten the crop by more than 1 grey level
      // on average.
      if (meanD > 1.0) {
        ++visible;
        writeDebug("grid_leak_" + std::to_string(f) + "_full", full.output(pc.crop));
        writeDebug("grid_leak_" + std::to_string(f) + "_alone", alone.output(pc.crop));
      }
    }
  }
  ASSERT_GE(crops, 6 * frames) << "too few positives to measure";
  // Measured (16 frames, spp 4): grid_spacing 3 (the old grid) mean 0.09,
  // 99th percentile 1; 2.5 mean 0.19, p99 1; 2 mean 0.40, p99 3.
  std::sort(all.begin(), all.end());
  const double p99 = all[static_cast<std::size_t>(0.99 * (all.size() - 1))];
  std::printf(
      "grid leak over %d crops of %d frames: mean |diff| %.3f grey levels (worst crop %.3f), "
      "99th percentile pixel %.2f, max pixel %.1f, %d crops with mean > 1\n",
      crops, frames, sumMean / crops, worstMean, p99, worstMax, visible);
  // On frame 0 (seed 5) spacing 2.5 adds 0.44 grey levels (mostly a flat
  // veiling-glare offset), 2 adds 0.98 with 7 crops above 1 and fails.
  EXPECT_LT(sumMean / crops, 0.6);
  EXPECT_LE(p99, 2.0);
  EXPECT_EQ(visible, 0);
}

}  // namespace
}  // namespace projmark

namespace projmark {
namespace {

// The glare term a full-resolution window takes from its frame: a linear
// ramp in frame pixels must come out as the same ramp evaluated at each
// sensor pixel's centre (bilinear is exact on a ramp away from the border).
TEST(Frame, SensorWindowResamplesTheFrameAtItsPixelCentres) {
  const double scale = 0.25;
  cv::Mat frame(60, 80, CV_32FC1);
  auto ramp = [](double u, double v) { return 3.0 + 0.5 * u - 0.25 * v; };
  for (int y = 0; y < frame.rows; ++y)
    for (int x = 0; x < frame.cols; ++x) frame.at<float>(y, x) = static_cast<float>(ramp(x, y));
  const cv::Rect w(40, 64, 37, 21);  // sensor pixels
  cv::Mat up = resampleToSensorWindow(frame, w, scale);
  ASSERT_EQ(up.size(), w.size());
  for (int y = 0; y < up.rows; ++y)
    for (int x = 0; x < up.cols; ++x) {
      const double u = (w.x + x + 0.5) * scale - 0.5, v = (w.y + y + 0.5) * scale - 0.5;
      ASSERT_NEAR(up.at<float>(y, x), ramp(u, v), 2e-3) << x << ", " << y;
    }
}

}  // namespace
}  // namespace projmark

namespace projmark {
namespace {

// A negative frame of the plate, straight on, no tube lamp, one spot lamp
// hung at the target's specular angle, on a near-mirror specular layer.
DatasetSpec spotSpec(const std::string& spot) {
  std::string text = R"({"name": "spot", "marker": "square", "spp": 4,
    "effects": {"preset": "full", "ranges": {"specular_weight": [0.8, 0.8], "roughness": [0.002, 0.002],
                "lamp_power_scale": [1, 1], "ambient_gradient": [0, 0], "stray_light_fraction": [0, 0],
                "camera_focus_error_mm": [0, 0]}},
    "variation": {"lamps": 0, "ambient_radiance": 0.01, "roll_deg": 0, "f0": 0.6,
                  "distance_mm": 570)" +
                     spot + R"(},
    "negatives": {"count": 4, "parts": ["plate"], "resolution_scale": 0.25, "tilt_deg": 0,
                  "exposure_ms": 250}})";
  JsonDocument doc =
      JsonDocument::parse(text, std::string(PROJMARK_SOURCE_DIR) + "/scenes/datasets/spot.json");
  return parseDatasetSpec(doc.root());
}

struct Blob {
  double cx = 0, cy = 0, major = 0, minor = 0;  // centroid, std devs along the principal axes
  int pixels = 0;
};

// Pixels at >= half the peak radiance: centroid and principal spreads.
Blob brightBlob(const cv::Mat& r) {
  double hi = 0;
  cv::minMaxLoc(r, nullptr, &hi);
  std::vector<cv::Point2d> pts;
  for (int y = 0; y < r.rows; ++y)
    for (int x = 0; x < r.cols; ++x)
      if (r.at<float>(y, x) >= 0.5 * hi) pts.emplace_back(x + 0.5, y + 0.5);
  Blob b;
  b.pixels = static_cast<int>(pts.size());
  if (pts.empty()) return b;
  for (const auto& p : pts) b.cx += p.x / pts.size(), b.cy += p.y / pts.size();
  double sxx = 0, syy = 0, sxy = 0;
  for (const auto& p : pts) {
    sxx += (p.x - b.cx) * (p.x - b.cx) / pts.size();
    syy += (p.y - b.cy) * (p.y - b.cy) / pts.size();
    sxy += (p.x - b.cx) * (p.y - b.cy) / pts.size();
  }
  const double m = 0.5 * (sxx + syy), d = std::sqrt(0.25 * (sxx - syy) * (sxx - syy) + sxy * sxy);
  b.major = std::sqrt(m + d);
  b.minor = std::sqrt(std::max(0.0, m - d));
  return b;
}

// A downlight's reflection is a compact bright blob at the mirror point:
// its mirror image (side s seen at the camera's distance d plus the lamp's
// D from the mirror point: s / (d + D) radians) spread by the lens's defocus
// (the image lies d + D away, the focus on the part at d), so a round disc;
// a strip light (aspect 5) gives a bar. These are the compact bright shapes
// of real workshop photographs.
TEST(Frame, SpotLampReflectsAsAMarkerSizedSquareOrBar) {
  PartCache parts;
  WorkItem item{SetKind::Negatives, 0, 0};
  const std::string common = R"(, "spot_lamps": 1, "spot_lamp_view_spread": 0,
      "spot_lamp_distance_mm": 600, "spot_lamp_radiance": 100, "spot_lamp_size_mm": 20)";
  RenderedFrame square =
      frameOf(spotSpec(common + R"(, "spot_lamp_aspect": 1)"), item, 19, parts, {});
  RenderedFrame strip =
      frameOf(spotSpec(common + R"(, "spot_lamp_aspect": 5)"), item, 19, parts, {});
  writeDebug("spot_square", square.output);
  writeDebug("spot_strip", strip.output);
  ASSERT_EQ(square.parameters["spot_lamp"].size(), 1u);
  EXPECT_EQ(square.parameters["lamps"].get<int>(), 0);

  // The lamp's mirror image is s / (d + D) radians wide and lies d + D
  // away, out of the focus plane (the part, d): the lens spreads it over a
  // disc of f^2 / N (d + D - d) / ((d + D) (d - f)) on the sensor.
  const SensorParams sp = sensorPreset("zeiss");
  const int cols = square.aov.radiance.cols, rows = square.aov.radiance.rows;
  const double pitchMm = sp.sensorWidthMm() / cols;
  const double f = sp.focalLengthMm, d = 570, dd = 600;
  const double sidePx = 20.0 / (d + dd) * f / pitchMm;
  const double discPx = f * f / sp.fNumber * dd / ((d + dd) * (d - f)) / pitchMm;
  // Around the mirror point only (the projector's lens, black panel and
  // all, has its own reflection elsewhere on the mirror-like plate).
  const cv::Rect around(cols / 2 - 60, rows / 2 - 60, 120, 120);
  const Blob b = brightBlob(square.aov.radiance(around));
  ASSERT_GT(b.pixels, 0);
  EXPECT_NEAR(b.cx, 60, 2.0);
  EXPECT_NEAR(b.cy, 60, 2.0);
  // Half-maximum area of the square seen through the disc: between the two.
  const double diameter = std::sqrt(4 * b.pixels / kPi);
  std::printf("spot: half-max diameter %.1f px; lamp image %.1f px, defocus disc %.1f px\n",
              diameter, sidePx, discPx);
  // (The half-maximum level sits on a noisy peak, and the GGX lobe rounds
  // the square's corners: measured 15-17 px for a 19.8-px image.)
  EXPECT_GT(diameter, 0.65 * std::max(sidePx, discPx));
  EXPECT_LT(diameter, 1.2 * (sidePx + discPx));
  EXPECT_LT(b.major / b.minor, 1.3);  // compact: as wide as high
  const Blob s = brightBlob(strip.aov.radiance(around));
  EXPECT_GT(s.major / s.minor, 1.5) << s.major << " / " << s.minor;  // a bar
  // Bright: 0.8 x 0.6 x 100 L_sat through the blur still reaches the top.
  double hi = 0;
  cv::minMaxLoc(square.output(around), nullptr, &hi);
  EXPECT_GE(hi, 0.9 * (square.output.depth() == CV_16U ? 65535.0 : 255.0));
}

// spot_lamps 0 (the default) draws nothing from the spot stream and changes
// no byte; positives never get spot lamps.
TEST(Frame, NoSpotLampsChangesNoByteAndPositivesHaveNone) {
  PartCache parts;
  WorkItem item{SetKind::Negatives, 0, 0};
  RenderedFrame none = frameOf(spotSpec(""), item, 23, parts, {});
  RenderedFrame zero = frameOf(spotSpec(R"(, "spot_lamps": 0)"), item, 23, parts, {});
  EXPECT_EQ(none.parameters, zero.parameters);
  EXPECT_FALSE(none.parameters.contains("spot_lamp"));
  EXPECT_EQ(cv::norm(none.output, zero.output, cv::NORM_INF), 0.0);
  DatasetSpec pos = spotSpec(R"(, "spot_lamps": 2)");
  pos.positives.count = 6;
  pos.positives.partPath = pos.negatives.partPaths.at(0);
  pos.positives.resolutionScale = 0.2;
  RenderedFrame p = frameOf(pos, WorkItem{SetKind::Positives, 0, 0}, 23, parts, {});
  EXPECT_FALSE(p.parameters.contains("spot_lamp"));
}

}  // namespace
}  // namespace projmark

namespace projmark {
namespace {

// Adaptive sampling (spec "adaptive") must keep what the data mean. The
// frames of the label tests above (under-, normally and overexposed plates
// at 8 / 250 / 4000 ms, the projector pixel grid seen at sensor resolution,
// a positive grid) are rendered at 16 spp fixed and adaptively (min_spp 8,
// tolerance 0.5, criterion net_halves: the Table 2 specs' setting), same
// seeds: every marker keeps its box and its
// exposure class, and the radiance the sensor sees differs from the fixed render by noise whose RMS
// is a small fraction of the sensor's own noise there, sqrt(mean((L_adaptive - L_fixed)^2 /
// sigma^2(L))), with fewer samples.
TEST(Frame, AdaptiveSamplingKeepsBoxesAndClassesAndAddsLittleNoise) {
  struct Frame {
    std::string name;
    DatasetSpec spec;
    WorkItem item;
    std::uint64_t seed;
  };
  std::vector<Frame> frames;
  DatasetSpec exposures = tinySpec(R"(, "validation": [{"part": "plate", "poses": 1,
      "exposure_ms": [8, 250, 4000], "tilt_deg": [0], "markers_per_frame": 6, "resolution_scale": 0.15}])");
  for (const WorkItem& w : buildPlan(exposures)) {
    if (w.set == SetKind::Validation)
      frames.push_back({"exposure_" + std::to_string(int(w.exposureMs)), exposures, w, 5});
    else if (w.index == 0)
      frames.push_back({"positives", exposures, w, 3});
  }
  DatasetSpec grid = gridSpec(0.55);
  grid.validation[0].resolutionScale = 0.15;  // a third of the pixels; still below 1
  for (const WorkItem& w : buildPlan(grid))
    if (w.set == SetKind::Validation) frames.push_back({"grid", grid, w, 23});

  // PROJMARK_ADAPTIVE="MIN_SPP TOLERANCE h|v" measures other settings (h:
  // criterion net_halves, v: variance). Measured with the Sobol' sampler:
  // samples / RMS / worst frame 0.694 / 0.104 / 0.203 (8 0.5 h),
  // 0.778 / 0.045 / 0.081 (8 0.25 h), 0.723 / 0.102 / 0.194 (8 0.25 v),
  // 0.568 / 0.136 / 0.259 (4 0.5 h: fails the worst-frame bound).
  int kMinSpp = 8;
  double kTolerance = 0.5;
  char kCriterion = 'h';
  if (const char* env = std::getenv("PROJMARK_ADAPTIVE"))
    std::sscanf(env, "%d %lf %c", &kMinSpp, &kTolerance, &kCriterion);
  PartCache parts;
  double traced = 0, fixed = 0, sumRatio2 = 0, pixels = 0, worstFrame = 0;
  for (Frame& f : frames) {
    f.spec.spp = 16;
    DatasetSpec adaptive = f.spec;
    adaptive.adaptive.minSpp = kMinSpp;
    adaptive.adaptive.tolerance = kTolerance;
    if (kCriterion == 'h') adaptive.adaptive.criterion = AdaptiveCriterion::NetHalves;
    // Every window pixel at spp in both (a recipe without windowCap): the
    // capped context of a positive window is not output, and its pixels in
    // 4 x 4 blocks that reach into a crop take the block's samples with
    // net_halves but 4 per pixel at fixed spp (tested on its own in
    // CappedWindowContextKeepsLabelsCropsAndCropPixels).
    const RenderedFrame a = frameOf(f.spec, f.item, f.seed, parts, {}, wholeWindow);
    const RenderedFrame b = frameOf(adaptive, f.item, f.seed, parts, {}, wholeWindow);
    ASSERT_EQ(a.labels.size(), b.labels.size()) << f.name;
    ASSERT_FALSE(a.labels.empty()) << f.name;
    for (std::size_t i = 0; i < a.labels.size(); ++i) {
      EXPECT_EQ(a.labels[i].region.id, b.labels[i].region.id) << f.name;
      EXPECT_EQ(a.labels[i].region.box, b.labels[i].region.box) << f.name;
      EXPECT_EQ(a.labels[i].exposure, b.labels[i].exposure)
          << f.name << " marker " << a.labels[i].region.id << ": "
          << exposureClassName(a.labels[i].exposure) << " at 16 spp, "
          << exposureClassName(b.labels[i].exposure) << " adaptive";
    }
    double frameRatio2 = 0;
    for (int y = 0; y < a.aov.radiance.rows; ++y)
      for (int x = 0; x < a.aov.radiance.cols; ++x) {
        const double la = a.aov.radiance.at<float>(y, x), lb = b.aov.radiance.at<float>(y, x);
        frameRatio2 += (lb - la) * (lb - la) / a.sensorNoise.variance(std::max(0.0, la));
      }
    const double n = double(a.aov.radiance.total());
    sumRatio2 += frameRatio2;
    pixels += n;
    worstFrame = std::max(worstFrame, std::sqrt(frameRatio2 / n));
    traced += b.cameraRays;
    fixed += b.fixedSppCameraRays;
    EXPECT_DOUBLE_EQ(a.cameraRays, a.fixedSppCameraRays) << f.name;
    std::printf("  %-12s samples %.3f of 16 spp, RMS (L_adaptive - L_16) / sigma %.3f\n",
                f.name.c_str(), b.cameraRays / b.fixedSppCameraRays, std::sqrt(frameRatio2 / n));
  }
  const double rms = std::sqrt(sumRatio2 / pixels);
  std::printf(
      "  all: samples %.3f of 16 spp, RMS difference / sensor sigma %.3f (worst frame %.3f)\n",
      traced / fixed, rms, worstFrame);
  // Where a pixel stops at n samples with se_n <= 0.25 sigma, its mean
  // differs from the 16-sample mean by sqrt(1 - n/16) se_n <= 0.18 sigma;
  // most pixels stop well below the bound or never. With independent
  // samples and the variance criterion (8 / 0.25): 0.13 overall, 0.18 in the
  // worst frame; min_spp 4 / tolerance 0.5 gave 0.51 and 2.4 there (pixels
  // whose first 4 samples agreed by chance, e.g. all on a lit projector
  // pixel, stopped with a wrong mean): this test fails there.
  EXPECT_LT(rms, 0.2);
  EXPECT_LT(worstFrame, 0.25);
  EXPECT_LT(traced / fixed, 0.85) << "adaptive sampling saved almost nothing";
}

}  // namespace
}  // namespace projmark

namespace projmark {
namespace {

// A positive window's context (the pixels outside every crop rectangle)
// is rendered at 4 spp (kWindowContextSpp). The crops'
// own pixels keep their samples and seeds, so they reach the output
// through veiling glare alone (a share <= 0.03 of a wide blur of the
// context's Monte Carlo error): the same labels and crops, and crop
// radiance within a small fraction of the sensor's noise of the
// a recipe without windowCap render; with overexposure off (the exposure
// follows the window's peak) nothing is capped.
TEST(Frame, CappedWindowContextKeepsLabelsCropsAndCropPixels) {
  const DatasetSpec base = tinySpec(R"(, "effects": "full")");
  PartCache parts;
  double traced = 0, fixedTraced = 0, sumRatio2 = 0, pixels = 0, worstGrey = 0;
  int crops = 0;
  for (int f = 0; f < 3; ++f) {
    DatasetSpec spec = base;
    spec.spp = 16;
    spec.positives.markersPerFrame = 12;  // the default: a 5 x 3 grid with 3 empty cells
    if (f == 2) {                         // the Table 2 specs' adaptive sampling
      spec.adaptive.minSpp = 8;
      spec.adaptive.tolerance = 0.5;
      spec.adaptive.criterion = AdaptiveCriterion::NetHalves;
    }
    const WorkItem item{SetKind::Positives, f, f};
    FrameOptions one, two;
    one.threads = 1;
    two.threads = 2;
    const RenderedFrame a = frameOf(spec, item, 41, parts, {}, wholeWindow);
    const RenderedFrame b = frameOf(spec, item, 41, parts, one);
    if (f > 0) {  // same seed, same bytes on 1 and 2 threads with the cap
      const RenderedFrame b2 = frameOf(spec, item, 41, parts, two);
      EXPECT_EQ(b.output.size(), b2.output.size());
      EXPECT_EQ(cv::norm(b.output, b2.output, cv::NORM_INF), 0) << f;
      EXPECT_EQ(cv::norm(b.aov.radiance, b2.aov.radiance, cv::NORM_INF), 0) << f;
      EXPECT_EQ(b.cameraRays, b2.cameraRays) << f;
    }
    ASSERT_TRUE(b.parameters.contains("window")) << f;
    EXPECT_EQ(a.parameters["context_spp"], 16) << f;
    EXPECT_EQ(b.parameters["context_spp"], 4) << f;
    EXPECT_FALSE(b.parameters.contains("context_rerendered")) << f;
    ASSERT_EQ(a.output.size(), b.output.size());
    ASSERT_EQ(a.labels.size(), b.labels.size()) << f;
    for (std::size_t i = 0; i < a.labels.size(); ++i) {
      EXPECT_EQ(a.labels[i].region.id, b.labels[i].region.id) << f;
      EXPECT_EQ(a.labels[i].region.box, b.labels[i].region.box) << f;
      EXPECT_EQ(a.labels[i].exposure, b.labels[i].exposure) << f << " marker " << i;
    }
    const std::vector<PositiveCrop> ca = positiveCrops(spec, a, {}),
                                    cb = positiveCrops(spec, b, {});
    ASSERT_EQ(ca.size(), cb.size()) << f;
    const double fullScale = a.output.depth() == CV_16U ? 65535.0 : 255.0;
    for (std::size_t i = 0; i < ca.size(); ++i) {
      ASSERT_EQ(ca[i].crop, cb[i].crop) << f;
      ASSERT_EQ(ca[i].label, cb[i].label) << f;
      ++crops;
      const cv::Rect& c = ca[i].crop;
      for (int y = c.y; y < c.y + c.height; ++y)
        for (int x = c.x; x < c.x + c.width; ++x) {
          const double la = a.aov.radiance.at<float>(y, x), lb = b.aov.radiance.at<float>(y, x);
          sumRatio2 += (lb - la) * (lb - la) / a.sensorNoise.variance(std::max(0.0, la));
          pixels += 1;
        }
      cv::Mat oa, ob;
      a.output(c).convertTo(oa, CV_64F, 255.0 / fullScale);
      b.output(c).convertTo(ob, CV_64F, 255.0 / fullScale);
      worstGrey = std::max(worstGrey, cv::mean(cv::abs(oa - ob))[0]);
    }
    traced += b.cameraRays;
    fixedTraced += a.cameraRays;
  }
  ASSERT_GE(crops, 6) << "too few positives to compare";
  const double rms = std::sqrt(sumRatio2 / pixels);
  std::printf(
      "capped window context: %d crops, camera samples %.3f of the full window's, crop RMS "
      "(L_capped - L_full) / sigma %.4f, worst crop mean |diff| %.3f grey levels\n",
      crops, traced / fixedTraced, rms, worstGrey);
  // Measured (seed 41, frames 0-2, frame 2 net_halves 8 / 0.5): 0.0002
  // sigma, 0.001 grey levels; 0.84 of the samples.
  EXPECT_LT(rms, 0.01);
  EXPECT_LT(worstGrey, 0.05);
  EXPECT_LT(traced / fixedTraced, 0.9) << "the cap saved almost nothing";

  DatasetSpec off = tinySpec(R"(, "effects": "reduced")");
  off.spp = 16;
  const RenderedFrame r = frameOf(off, WorkItem{SetKind::Positives, 0, 0}, 41, parts, {});
  EXPECT_EQ(r.parameters["context_spp"], 16);
  EXPECT_DOUBLE_EQ(r.cameraRays, r.fixedSppCameraRays);
}

}  // namespace
}  // namespace projmark
