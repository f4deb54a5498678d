// Distractors: each kind drawn as specified, absent when off (same bytes as a
// spec without them), never labelled, clear of the labelled markers; and the
// positives' dim markers and lit surrounds.
#include "generator/distractors.h"

#include <cmath>
#include <set>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "core/json_reader.h"
#include "generator/frame_render.h"
#include "scenes/marker.h"

namespace projmark {
namespace {

void writeDebug(const std::string& name, const cv::Mat& img) {
  cv::imwrite(std::string(PROJMARK_TEST_OUTPUT_DIR) + "/distractors_" + name + ".png", img);
}

MarkerSpec square(double size) {
  MarkerSpec m;
  m.shape = MarkerShape::Square;
  m.sizePx = size;
  return m;
}

TEST(Distractors, BinaryFringesHaveTheirPeriodAndLevel) {
  cv::Mat panel(200, 400, CV_32FC1, cv::Scalar(0));
  PanelDistractor d;
  d.kind = PanelDistractor::Kind::Fringe;
  d.centerPx = {200, 100};
  d.halfWidthPx = 150;
  d.halfHeightPx = 80;
  d.periodPx = 20;
  d.binary = true;
  d.level = 0.8;
  drawPanelDistractor(d, panel);
  // Along the stripes' normal (x, angle 0): a transition every half period.
  int transitions = 0;
  for (int x = 51; x < 349; ++x)
    transitions += panel.at<float>(100, x) != panel.at<float>(100, x - 1);
  EXPECT_NEAR(transitions, 2 * 298 / 20.0, 2);
  double lo, hi;
  cv::minMaxLoc(panel(cv::Rect(51, 21, 298, 158)), &lo, &hi);
  EXPECT_EQ(lo, 0);
  EXPECT_FLOAT_EQ(hi, 0.8f);
  EXPECT_EQ(panel.at<float>(5, 5), 0);  // outside the field
  // A sinusoid's mean over whole periods is half its crest.
  cv::Mat sine(200, 400, CV_32FC1, cv::Scalar(0));
  d.binary = false;
  d.halfWidthPx = 100;  // ten whole periods
  drawPanelDistractor(d, sine);
  EXPECT_NEAR(cv::mean(sine(cv::Rect(100, 30, 200, 140)))[0], 0.4, 0.01);
}

TEST(Distractors, ACheckerboardAlternatesAlongBothAxes) {
  cv::Mat panel(240, 240, CV_32FC1, cv::Scalar(0));
  PanelDistractor d;
  d.kind = PanelDistractor::Kind::Fringe;
  d.centerPx = {120, 120};
  d.halfWidthPx = d.halfHeightPx = 100;
  d.periodPx = 40;  // squares of 20 px
  d.binary = d.checker = true;
  d.level = 0.9;
  drawPanelDistractor(d, panel);
  writeDebug("checker", panel * 255);
  int alongX = 0, alongY = 0;
  for (int i = 31; i < 210; ++i) {
    alongX += panel.at<float>(120, i) != panel.at<float>(120, i - 1);
    alongY += panel.at<float>(i, 120) != panel.at<float>(i - 1, 120);
  }
  EXPECT_NEAR(alongX, 180 / 20.0, 1);
  EXPECT_NEAR(alongY, 180 / 20.0, 1);
  // Half the field lit; a square's neighbours across an edge differ, across
  // a corner they agree.
  EXPECT_NEAR(cv::mean(panel(cv::Rect(40, 40, 160, 160)))[0], 0.45, 0.02);
  for (int y = 40; y < 180; y += 20)
    for (int x = 40; x < 180; x += 20) {
      const float here = panel.at<float>(y + 10, x + 10);
      EXPECT_NE(here, panel.at<float>(y + 10, x + 30)) << x << "," << y;
      EXPECT_NE(here, panel.at<float>(y + 30, x + 10)) << x << "," << y;
      EXPECT_EQ(here, panel.at<float>(y + 30, x + 30)) << x << "," << y;
    }
}

TEST(Distractors, APartialMarkerKeepsItsShareOfTheMarker) {
  for (double keep : {0.3, 0.5, 0.7}) {
    PanelDistractor d;
    d.kind = PanelDistractor::Kind::PartialMarker;
    d.shape = square(40);
    d.centerPx = {60.3, 60.7};
    d.keep = keep;
    d.angleDeg = 0;  // cut perpendicular to x
    cv::Mat cut(120, 120, CV_32FC1, cv::Scalar(0)), whole(120, 120, CV_32FC1, cv::Scalar(0));
    drawPanelDistractor(d, cut);
    d.keep = 1;
    drawPanelDistractor(d, whole);
    // The bounding radius is the half diagonal (28.3 px) and the square's
    // half side 20: the cut at (2 keep - 1) r keeps (20 + (2 keep - 1) r) / 40.
    const double r = markerBoundingRadius(d.shape);
    const double expected = std::clamp((20 + (2 * keep - 1) * r) / 40, 0.0, 1.0);
    EXPECT_NEAR(cv::sum(cut)[0] / cv::sum(whole)[0], expected, 0.03) << keep;
    EXPECT_NEAR(cv::sum(whole)[0], 1600, 1);
  }
}

TEST(Distractors, LinesCoverTheirBarsAndMeetWhereTheySay) {
  cv::Mat panel(300, 300, CV_32FC1, cv::Scalar(0));
  PanelDistractor d;
  d.kind = PanelDistractor::Kind::Lines;
  d.centerPx = {150, 150};
  d.level = 0.7;
  d.lineCount = 2;
  d.lineWidthPx = 6;
  d.lineAngleDeg[0] = 0;   // along x, ending at the junction (a T)
  d.lineAngleDeg[1] = 90;  // along y, crossed at a quarter of its length
  d.lineLengthPx[0] = 100;
  d.lineLengthPx[1] = 160;
  d.lineAt[0] = 1;
  d.lineAt[1] = 0.25;
  drawPanelDistractor(d, panel);
  writeDebug("lines_t", panel * 255);
  // Lit area: both bars less their overlap at the junction (half the
  // horizontal bar's width square lies beyond its end).
  const double lit = cv::countNonZero(panel);
  EXPECT_NEAR(lit, 100 * 6 + 160 * 6 - 3 * 6, 30);
  double lo, hi;
  cv::minMaxLoc(panel, &lo, &hi);
  EXPECT_FLOAT_EQ(static_cast<float>(hi), 0.7f);
  // The horizontal bar lies left of the junction only; the vertical one runs
  // 40 px above it and 120 px below.
  EXPECT_GT(panel.at<float>(150, 60), 0);
  EXPECT_EQ(panel.at<float>(150, 200), 0);
  EXPECT_GT(panel.at<float>(115, 150), 0);
  EXPECT_EQ(panel.at<float>(100, 150), 0);
  EXPECT_GT(panel.at<float>(265, 150), 0);
  EXPECT_EQ(panel.at<float>(280, 150), 0);
}

TEST(Distractors, LinesForACrossNeverMakeACross) {
  DistractorSpec spec;
  spec.lines = Distribution::fixed(20);
  spec.linePairFraction = 1;
  DistractorRegion region;
  region.centerPx = {960, 600};
  region.halfWidthPx = 900;
  region.halfHeightPx = 580;
  region.panelWidth = 1920;
  region.panelHeight = 1200;
  MarkerSpec cross = square(26);
  cross.shape = MarkerShape::Cross;
  int lines = 0, pairs = 0, ends = 0, nearRight = 0;
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    Rng rng{seed, 7};
    for (const PanelDistractor& d : samplePanelDistractors(spec, cross, region, rng)) {
      ASSERT_EQ(d.kind, PanelDistractor::Kind::Lines);
      ++lines;
      pairs += d.lineCount == 2;
      EXPECT_GE(d.lineWidthPx, 0.05 * 26 - 1e-9);
      EXPECT_LE(d.lineWidthPx, 0.4 * 26 + 1e-9);
      for (int k = 0; k < 2; ++k) {
        EXPECT_GE(d.lineLengthPx[k], 1.5 * 26 - 1e-9);
        EXPECT_LE(d.lineLengthPx[k], 6 * 26 + 1e-9);
        ends += d.lineAt[k] == 0 || d.lineAt[k] == 1;
      }
      const double between = std::abs(std::remainder(d.lineAngleDeg[1] - d.lineAngleDeg[0], 180.0));
      EXPECT_GE(between, 20 - 1e-9);
      if (between > 70) {
        ++nearRight;
        EXPECT_FALSE(std::abs(d.lineAt[0] - 0.5) < 0.2 && std::abs(d.lineAt[1] - 0.5) < 0.2)
            << "seed " << seed << ": a cross";
      }
    }
  }
  EXPECT_EQ(lines, 400);
  EXPECT_EQ(pairs, 400);
  EXPECT_GT(ends, 150);  // T and L junctions: 30 % of 800 line ends
  EXPECT_LT(ends, 330);
  EXPECT_GT(nearRight, 50);
}

TEST(Distractors, SamplingGivesTheCountsOtherShapesAndKeepsClearOfMarkers) {
  DistractorSpec spec;
  spec.shapes = Distribution::fixed(6);
  spec.partialMarkers = Distribution::fixed(3);
  spec.patches = Distribution::fixed(2);
  spec.lines = Distribution::fixed(2);
  spec.lineLength = Distribution::uniform(1.5, 3);
  DistractorRegion region;
  region.centerPx = {960, 600};
  region.halfWidthPx = 600;
  region.halfHeightPx = 400;
  region.panelWidth = 1920;
  region.panelHeight = 1200;
  region.keepClear = {{960, 600}, {700, 500}};
  region.keepClearRadiusPx = 18;
  const MarkerSpec marker = square(26);
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    Rng rng{seed, 5};
    const std::vector<PanelDistractor> ds = samplePanelDistractors(spec, marker, region, rng);
    int shapes = 0, partial = 0, patches = 0, lines = 0;
    for (const PanelDistractor& d : ds) {
      if (d.kind == PanelDistractor::Kind::Shape) {
        ++shapes;
        EXPECT_NE(d.shape.shape, MarkerShape::Square);  // never the dataset's own shape
      }
      partial += d.kind == PanelDistractor::Kind::PartialMarker;
      patches += d.kind == PanelDistractor::Kind::Patch;
      lines += d.kind == PanelDistractor::Kind::Lines;
      double reach = d.kind == PanelDistractor::Kind::Patch
                         ? std::hypot(d.halfWidthPx, d.halfHeightPx)
                         : markerBoundingRadius(d.shape);
      if (d.kind == PanelDistractor::Kind::Lines) {
        // Every lit panel pixel of the figure lies within its reach.
        cv::Mat drawn(1200, 1920, CV_32FC1, cv::Scalar(0));
        drawPanelDistractor(d, drawn);
        std::vector<cv::Point> lit;
        cv::findNonZero(drawn, lit);
        ASSERT_FALSE(lit.empty());
        reach = 0;
        for (const cv::Point& p : lit)
          reach = std::max(reach, (Eigen::Vector2d(p.x + 0.5, p.y + 0.5) - d.centerPx).norm());
      }
      for (const Eigen::Vector2d& m : region.keepClear)
        EXPECT_GT((d.centerPx - m).norm(), reach + 3 * region.keepClearRadiusPx);
    }
    // A roomy view: every one placed.
    EXPECT_EQ(shapes, 6);
    EXPECT_EQ(partial, 3);
    EXPECT_EQ(patches, 2);
    EXPECT_EQ(lines, 2);
    Rng again{seed, 5};
    EXPECT_EQ(samplePanelDistractors(spec, marker, region, again).size(), ds.size());
  }
  // Checkerboards: every field one when asked for, squares of their size.
  DistractorSpec boards;
  boards.fringeFraction = 1;
  boards.fringeCheckerFraction = 1;
  int checkers = 0;
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    Rng rng{seed, 6};
    for (const PanelDistractor& d : samplePanelDistractors(boards, marker, region, rng)) {
      ASSERT_TRUE(d.checker);
      ++checkers;
      EXPECT_GE(d.periodPx / 2, 0.5 * 26 - 1e-9);
      EXPECT_LE(d.periodPx / 2, 2 * 26 + 1e-9);
    }
  }
  EXPECT_GT(checkers, 10);
  // Off: nothing, and no draw at all.
  Rng a{1}, b{1};
  EXPECT_TRUE(samplePanelDistractors(DistractorSpec{}, marker, region, a).empty());
}

// --------------------------------------------------------------- rendered

DatasetSpec clutterSpec(const std::string& distractors, const std::string& positives = "") {
  std::string text = R"({"name": "clutter", "marker": {"shape": "square", "size_px": 26}, "spp": 4,
    "variation": {"lamps": 0},
    "positives": {"count": 6, "part": "plate", "markers_per_frame": 6, "resolution_scale": 0.3)" +
                     positives + R"(},
    "negatives": {"count": 20, "parts": ["door_outside"], "resolution_scale": 0.15},
    "validation": [{"part": "door_inside", "poses": 1, "exposure_ms": [250], "tilt_deg": [0],
                    "markers_per_frame": 4, "resolution_scale": 0.15}])" +
                     distractors + "}";
  JsonDocument doc =
      JsonDocument::parse(text, std::string(PROJMARK_SOURCE_DIR) + "/scenes/datasets/clutter.json");
  return parseDatasetSpec(doc.root());
}

RenderedFrame frameOf(const DatasetSpec& spec, const WorkItem& item, PartCache& parts,
                      bool aovs = false) {
  FrameRecipe r = planFrame(spec, item, 3, parts);
  if (aovs) r.render.aovs = true;
  return renderFrame(spec, r, {});
}

TEST(DistractorsRender, OffGivesTheBytesOfASpecWithoutThem) {
  PartCache parts;
  const DatasetSpec none = clutterSpec("");
  const DatasetSpec zero =
      clutterSpec(R"(, "distractors": {"shapes": 0, "fringe_fraction": 0, "leds": 0})");
  for (const WorkItem& w :
       {WorkItem{SetKind::Negatives, 0, 1}, WorkItem{SetKind::Positives, 0, 0}}) {
    const RenderedFrame a = frameOf(none, w, parts), b = frameOf(zero, w, parts);
    EXPECT_EQ(cv::norm(a.output, b.output, cv::NORM_INF), 0) << setName(w.set);
    EXPECT_EQ(a.parameters, b.parameters) << setName(w.set);
  }
}

TEST(DistractorsRender, NegativesShowEveryKindAndNoMarker) {
  PartCache parts;
  const DatasetSpec plain = clutterSpec("");
  const DatasetSpec clutter = clutterSpec(
      R"(, "distractors": {"fringe_fraction": 1, "shapes": 4, "partial_markers": 2,
                           "patches": 2, "lines": 2, "leds": 3})");
  const WorkItem w{SetKind::Negatives, 0, 1};
  const FrameRecipe r = planFrame(clutter, w, 3, parts);
  std::set<std::string> kinds;
  for (const PanelDistractor& d : r.distractors) kinds.insert(panelDistractorKindName(d.kind));
  EXPECT_EQ(kinds, (std::set<std::string>{"fringe", "shape", "partial_marker", "patch", "lines"}));
  EXPECT_EQ(r.parameters["leds"].size(), 3u);
  EXPECT_EQ(r.scene.lamps.size(), 3u);  // variation.lamps 0: the LEDs alone
  double lo, hi;
  cv::minMaxLoc(r.scene.projectors[0].markerIds, &lo, &hi);
  EXPECT_EQ(hi, -1);  // nothing labelled
  const RenderedFrame off = frameOf(plain, w, parts, true), on = frameOf(clutter, w, parts, true);
  writeDebug("negative_off", off.output);
  writeDebug("negative_on", on.output);
  EXPECT_TRUE(on.labels.empty());
  cv::minMaxLoc(on.aov.markerId, &lo, &hi);
  EXPECT_EQ(hi, -1);
  // The projector's light in the view grows with what it projects.
  EXPECT_GT(cv::mean(on.aov.projectorLight)[0], 2 * cv::mean(off.aov.projectorLight)[0]);
  // The LEDs are bright spots in the image: the brightest pixels are brighter.
  double offMax, onMax;
  cv::minMaxLoc(off.aov.radiance - off.aov.projectorLight, nullptr, &offMax);
  cv::minMaxLoc(on.aov.radiance - on.aov.projectorLight, nullptr, &onMax);
  EXPECT_GT(onMax, 2 * offMax);
}

TEST(DistractorsRender, ValidationKeepsItsMarkersAndTheirBoxes) {
  PartCache parts;
  const DatasetSpec plain = clutterSpec("");
  const DatasetSpec clutter = clutterSpec(
      R"(, "distractors": {"fringe_fraction": 1, "shapes": 4, "partial_markers": 2, "patches": 2})");
  for (const WorkItem& w : buildPlan(plain)) {
    if (w.set != SetKind::Validation) continue;
    const RenderedFrame a = frameOf(plain, w, parts), b = frameOf(clutter, w, parts);
    writeDebug("validation_on", b.output);
    ASSERT_EQ(a.labels.size(), b.labels.size());
    ASSERT_FALSE(a.labels.empty());
    for (std::size_t i = 0; i < a.labels.size(); ++i) {
      EXPECT_EQ(a.labels[i].region.id, b.labels[i].region.id);
      EXPECT_EQ(a.labels[i].region.box, b.labels[i].region.box);
    }
    EXPECT_FALSE(b.parameters["distractors"].empty());
  }
}

// Positives: a marker level sets the marker's brightness, a lit surround
// lights the crops' background.
TEST(DistractorsRender, PositivesCanBeDimAndOnALitSurround) {
  PartCache parts;
  const WorkItem w{SetKind::Positives, 0, 0};
  const DatasetSpec bright = clutterSpec("", R"(, "marker_level": 0.6, "exposure_ms": 250)");
  const DatasetSpec dim = clutterSpec("", R"(, "marker_level": 0.06, "exposure_ms": 250)");
  const RenderedFrame a = frameOf(bright, w, parts), b = frameOf(dim, w, parts);
  ASSERT_FALSE(a.labels.empty());
  ASSERT_FALSE(b.labels.empty());
  const cv::Rect box = a.labels[0].region.box;
  const double ratio =
      cv::mean(b.aov.projectorLight(box))[0] / cv::mean(a.aov.projectorLight(box))[0];
  EXPECT_NEAR(ratio, 0.1, 0.02);
  const DatasetSpec lit =
      clutterSpec("", R"(, "surround_level": 0.3, "marker_level": 0.6, "exposure_ms": 250)");
  const RenderedFrame c = frameOf(lit, w, parts);
  writeDebug("positive_surround", c.output);
  ASSERT_FALSE(c.labels.empty());
  // Between the markers: the surround's light, ~0.3 of the markers'.
  cv::Mat between = (c.aov.markerId < 0);
  const double ring = cv::mean(c.aov.projectorLight, between)[0];
  const double inside = cv::mean(c.aov.projectorLight, c.aov.markerId >= 0)[0];
  EXPECT_NEAR(ring / inside, 0.3, 0.1);
  EXPECT_EQ(c.parameters["surround_level"], 0.3);
}

}  // namespace
}  // namespace projmark
