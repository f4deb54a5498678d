// The robot cell around the part (generator/cell.h): absent when off (same
// bytes as a spec without it), present and lit when on, seen behind the
// part's silhouette and in its reflections, the same for a seed; markers stay
// on the part with boxes that hold them; and positives on every part
// (curved and tilted regions of the door and B-pillar) with boxes verified
// against the renderer's marker-id AOV.
#include "generator/cell.h"

#include <cmath>
#include <set>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "core/json_reader.h"
#include "core/math.h"
#include "generator/frame_render.h"
#include "renderer/projection.h"

namespace projmark {
namespace {

void writeDebug(const std::string& name, const cv::Mat& img) {
  cv::imwrite(std::string(PROJMARK_TEST_OUTPUT_DIR) + "/cell_" + name + ".png", img);
}

const std::string kPlatePositives =
    R"("count": 6, "part": "plate", "markers_per_frame": 6, "resolution_scale": 0.3)";

DatasetSpec cellSpec(const std::string& extra, const std::string& positives = kPlatePositives) {
  std::string text = R"({"name": "cell", "marker": {"shape": "square", "size_px": 26}, "spp": 4,
    "positives": {)" +
                     positives + R"(},
    "negatives": {"count": 20, "parts": ["bpillar", "door_inside"], "resolution_scale": 0.12},
    "validation": [{"part": "bpillar", "poses": 2, "exposure_ms": [250], "tilt_deg": [0, 10],
                    "markers_per_frame": 6, "resolution_scale": 0.15}])" +
                     extra + "}";
  JsonDocument doc =
      JsonDocument::parse(text, std::string(PROJMARK_SOURCE_DIR) + "/scenes/datasets/cell.json");
  return parseDatasetSpec(doc.root());
}

RenderedFrame frameOf(const DatasetSpec& spec, const WorkItem& item, PartCache& parts,
                      bool aovs = false) {
  FrameRecipe r = planFrame(spec, item, 3, parts);
  if (aovs) r.render.aovs = true;
  return renderFrame(spec, r, {});
}

double finiteShare(const cv::Mat& depth) {
  int n = 0;
  for (int y = 0; y < depth.rows; ++y)
    for (int x = 0; x < depth.cols; ++x) n += std::isfinite(depth.at<float>(y, x));
  return double(n) / depth.total();
}

// Every marker pixel of the AOV lies in its label's box, the box holds no
// other marker, and its pixel count is the AOV's.
void expectBoxesHoldTheirMarkers(const RenderedFrame& f, const std::string& what) {
  for (const MarkerLabel& l : f.labels) {
    const cv::Rect& b = l.region.box;
    int inside = 0, others = 0;
    for (int y = 0; y < f.aov.markerId.rows; ++y)
      for (int x = 0; x < f.aov.markerId.cols; ++x) {
        const int id = f.aov.markerId.at<int>(y, x);
        if (id == l.region.id) {
          EXPECT_TRUE(b.contains({x, y})) << what << ": marker pixel outside its box";
          ++inside;
        } else if (id >= 0 && b.contains({x, y})) {
          ++others;
        }
      }
    EXPECT_EQ(inside, l.region.pixels) << what;
    EXPECT_EQ(others, 0) << what << ": box of marker " << l.region.id << " holds another";
    EXPECT_GT(l.region.pixels, 0.4 * b.area()) << what << ": box " << b;
  }
}

TEST(CellRender, OffGivesTheBytesOfASpecWithoutIt) {
  PartCache parts;
  const DatasetSpec none = cellSpec("");
  // A cell for validation only, and one that shows no frame: the other sets
  // draw nothing from it.
  const DatasetSpec other = cellSpec(R"(, "cell": {"sets": ["validation"]})");
  const DatasetSpec never = cellSpec(R"(, "cell": {"fraction": 0})");
  for (const WorkItem& w :
       {WorkItem{SetKind::Negatives, 0, 1}, WorkItem{SetKind::Positives, 0, 0}}) {
    const RenderedFrame a = frameOf(none, w, parts);
    for (const DatasetSpec* s : {&other, &never}) {
      const RenderedFrame b = frameOf(*s, w, parts);
      EXPECT_EQ(cv::norm(a.output, b.output, cv::NORM_INF), 0) << setName(w.set);
      EXPECT_EQ(a.parameters, b.parameters) << setName(w.set);
      EXPECT_FALSE(b.parameters.contains("cell"));
    }
  }
}

TEST(CellRender, NegativesShowThePartAgainstTheCell) {
  PartCache parts;
  const DatasetSpec plain = cellSpec("");
  const DatasetSpec cell = cellSpec(R"(, "cell": {"windows": 1, "clamps": 3, "neighbours": 1})");
  // Negative 0 looks at the B-pillar (0.3 m wide in a 0.6 m view): most of
  // the frame is what stands behind it.
  const WorkItem w{SetKind::Negatives, 0, 0};
  const FrameRecipe r = planFrame(cell, w, 3, parts);
  ASSERT_EQ(r.partName, "bpillar");
  ASSERT_TRUE(r.sceneGeometry);
  ASSERT_TRUE(r.parameters.contains("cell"));
  std::multiset<std::string> pieces;
  for (const auto& p : r.parameters["cell"]["pieces"]) pieces.insert(p["piece"]);
  for (const char* p : {"floor", "wall_window", "window_frame", "table", "robot_flange"})
    EXPECT_EQ(pieces.count(p), 1u) << p;
  EXPECT_EQ(pieces.count("clamp"), 3u);
  EXPECT_EQ(pieces.count("neighbour"), 1u);
  EXPECT_GE(pieces.count("fixture_post"), 1u);
  EXPECT_EQ(r.scene.parts.size(), pieces.size() + 1);  // the part is parts[0]
  // The window and the ceiling lights are lamps of the scene.
  EXPECT_GE(r.scene.lamps.size(), planFrame(plain, w, 3, parts).scene.lamps.size() + 2);

  const RenderedFrame off = frameOf(plain, w, parts, true), on = frameOf(cell, w, parts, true);
  writeDebug("negative_off", off.output);
  writeDebug("negative_on", on.output);
  // Off: the background is the void (no primary hit: the dome); on: every
  // pixel sees the part, a piece of the cell or the daylight window (a lamp:
  // no hit either, but far brighter than the dome).
  const cv::Mat offVoid = off.aov.depth == std::numeric_limits<float>::infinity();
  const cv::Mat onVoid = on.aov.depth == std::numeric_limits<float>::infinity();
  const double offBg = cv::mean(off.aov.radiance, offVoid)[0];
  EXPECT_GT(cv::countNonZero(offVoid), 0.2 * offVoid.total());
  EXPECT_GT(finiteShare(on.aov.depth), 0.6);
  if (cv::countNonZero(onVoid) > 0) {
    EXPECT_GT(cv::mean(on.aov.radiance, onVoid)[0], 5 * offBg);
  }
  // Where the void was, the cell is lit: its radiance is the cell's, not the
  // dome's.
  const double onBg = cv::mean(on.aov.radiance, offVoid)[0];
  EXPECT_GT(std::abs(onBg - offBg), 0.2 * offBg) << offBg << " " << onBg;
  EXPECT_TRUE(on.labels.empty());
}

TEST(CellRender, ThePartsMetalReflectsTheCell) {
  // Mirror rays from the part seen at the image centre go back towards the
  // camera, where the robot that carries the sensor stands: with the cell
  // they meet its pieces, without it nothing.
  PartCache parts;
  const DatasetSpec cell = cellSpec(R"(, "cell": {"robot": 1})");
  const FrameRecipe r = planFrame(cell, WorkItem{SetKind::Negatives, 0, 1}, 3, parts);
  ASSERT_TRUE(r.sceneGeometry);
  const CameraModel& cam = r.scene.camera;
  int onPart = 0, seesCell = 0, seesCellOff = 0;
  for (int y = cam.height / 3; y < 2 * cam.height / 3; y += 2)
    for (int x = cam.width / 3; x < 2 * cam.width / 3; x += 2) {
      const Ray ray = cameraRay(cam, Eigen::Vector2d(x, y));
      auto h = r.sceneGeometry->intersect(ray);
      if (!h || h->part != 0) continue;
      ++onPart;
      const Eigen::Vector3d d = ray.direction.normalized();
      const Eigen::Vector3d n = h->shadingNormal;
      Ray m;
      m.direction = d - 2 * d.dot(n) * n;
      m.origin = h->position + 1e-5 * n;
      if (auto g = r.sceneGeometry->intersect(m); g && g->part > 0) ++seesCell;
      if (r.part->geometry->intersect(m)) ++seesCellOff;
    }
  ASSERT_GT(onPart, 100);
  EXPECT_GT(seesCell, onPart / 4) << "mirror rays meeting the cell";
  EXPECT_LT(seesCellOff, onPart / 10);
}

TEST(CellRender, TheSameSeedGivesTheSameCell) {
  const DatasetSpec cell = cellSpec(R"(, "cell": {"cables": 2, "neighbours": 2})");
  const WorkItem w{SetKind::Negatives, 0, 3};
  PartCache a, b;
  const RenderedFrame x = frameOf(cell, w, a), y = frameOf(cell, w, b);
  EXPECT_EQ(cv::norm(x.output, y.output, cv::NORM_INF), 0);
  EXPECT_EQ(x.parameters, y.parameters);
  // Another frame draws another cell.
  const FrameRecipe other = planFrame(cell, WorkItem{SetKind::Negatives, 1, 4}, 3, a);
  EXPECT_NE(other.parameters["cell"], x.parameters["cell"]);
  // Another seed too.
  EXPECT_NE(planFrame(cell, w, 4, a).parameters["cell"], x.parameters["cell"]);
}

TEST(CellRender, ValidationMarkersStayOnThePartWithTheirBoxes) {
  PartCache parts;
  const DatasetSpec cell = cellSpec(R"(, "cell": {"clamps": 4})");
  int labelled = 0;
  std::set<std::string> cells;
  for (const WorkItem& w : buildPlan(cell)) {
    if (w.set != SetKind::Validation) continue;
    const FrameRecipe r = planFrame(cell, w, 3, parts);
    ASSERT_TRUE(r.sceneGeometry);
    // The robot follows the camera (the tilt); the rest is the pose's.
    nlohmann::json room = r.parameters["cell"];
    nlohmann::json still = nlohmann::json::array();
    for (const auto& p : room["pieces"])
      if (p["piece"].get<std::string>().rfind("robot_", 0) != 0) still.push_back(p);
    room["pieces"] = still;
    cells.insert(room.dump());
    for (const MarkerSite& s : r.sites) {
      auto h = r.sceneGeometry->intersect(panelRay(r.scene.projectors[0], s.panelPx));
      ASSERT_TRUE(h);
      EXPECT_EQ(h->part, 0) << "a marker on the cell's piece " << r.scene.parts[h->part].name;
    }
    const RenderedFrame f = renderFrame(cell, r, {});
    expectBoxesHoldTheirMarkers(f, "validation");
    labelled += static_cast<int>(f.labels.size());
  }
  EXPECT_GT(labelled, 4);
  // Two poses, two tilts each: every tilt of a pose shows the same room.
  EXPECT_EQ(cells.size(), 2u);
}

TEST(PositivesOnEveryPart, CurvedAndTiltedRegionsHaveBoxesHoldingTheirMarkers) {
  PartCache parts;
  const DatasetSpec spec =
      cellSpec("", R"("count": 60, "parts": ["door_outside", "door_inside", "bpillar"],
             "tilt_deg": {"range": [0, 30]}, "markers_per_frame": 12, "resolution_scale": 0.3)");
  std::set<std::string> seen;
  int labelled = 0, tilted = 0;
  for (int i = 0; i < 9; ++i) {
    const WorkItem w{SetKind::Positives, i, i};
    FrameRecipe r = planFrame(spec, w, 3, parts);
    r.windowCap = cv::Mat();
    const RenderedFrame f = renderFrame(spec, r, {});
    seen.insert(r.partName);
    expectBoxesHoldTheirMarkers(f, r.partName);
    const Eigen::Vector3d axis = r.scene.camera.worldFromCamera.linear().col(2);
    for (const MarkerLabel& l : f.labels) {
      ++labelled;
      // The surface normal under the marker (normal AOV at its box centre)
      // against the optical axis: the camera looks along the target's
      // normal, so a marker beyond 15 deg sits on a curved or tilted region.
      const cv::Point c(l.region.box.x + l.region.box.width / 2,
                        l.region.box.y + l.region.box.height / 2);
      const cv::Vec3f n = f.aov.normal.at<cv::Vec3f>(c);
      const double cosA = std::abs(Eigen::Vector3d(n[0], n[1], n[2]).dot(axis));
      if (cosA < std::cos(15 * kDegToRad)) ++tilted;
    }
  }
  EXPECT_EQ(seen, (std::set<std::string>{"door_outside", "door_inside", "bpillar"}));
  EXPECT_GT(labelled, 40);
  EXPECT_GT(tilted, 5) << "markers on curved or tilted regions";
}

std::string errorOf(const std::string& extra) {
  try {
    cellSpec(extra);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(CellSpec, ErrorsNameTheFileFieldAndExpectation) {
  const std::string file = "scenes/datasets/cell.json: ";
  std::string e = errorOf(R"(, "cell": {"clamps": -1})");
  EXPECT_NE(e.find(file + "/cell/clamps"), std::string::npos) << e;
  EXPECT_NE(e.find(">= 0"), std::string::npos) << e;
  e = errorOf(R"(, "cell": {"sets": ["positive"]})");
  EXPECT_NE(e.find(file + "/cell/sets/0: expected one of \"positives\""), std::string::npos) << e;
  e = errorOf(R"(, "cell": {"fraction": 2})");
  EXPECT_NE(e.find(file + "/cell/fraction"), std::string::npos) << e;
  EXPECT_NE(e.find("<= 1"), std::string::npos) << e;
  e = errorOf(R"(, "cell": {"tables": 1})");
  EXPECT_NE(e.find(file + "/cell"), std::string::npos) << e;
  EXPECT_NE(e.find("tables"), std::string::npos) << e;
  e = errorOf(R"(, "cell": {"neighbour_parts": ["truck"]})");
  EXPECT_NE(e.find(file + "/cell/neighbour_parts/0: unknown part \"truck\""), std::string::npos)
      << e;
  e = errorOf(R"(, "cell": {"windows": {"values": [0, 2]}})");
  EXPECT_NE(e.find(file + "/cell/windows"), std::string::npos) << e;
}

TEST(CellSpec, PositivesTakePartOrPartsNotBoth) {
  try {
    cellSpec("", kPlatePositives + R"(, "parts": ["door_outside"])");
    FAIL() << "part and parts together must be rejected";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/positives/parts: expected either part or parts"),
              std::string::npos)
        << e.what();
  }
  const DatasetSpec s = cellSpec(R"(, "cell": {})");
  EXPECT_TRUE(s.cell.enabled);
  EXPECT_FALSE(cellAppliesTo(s.cell, SetKind::Positives));
  EXPECT_TRUE(cellAppliesTo(s.cell, SetKind::Negatives));
  EXPECT_FALSE(cellAppliesTo(cellSpec("").cell, SetKind::Negatives));
}

}  // namespace
}  // namespace projmark
