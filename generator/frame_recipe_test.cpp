// The frame recipe without rendering: what an item and a seed decide (the
// view, the effects in the scene, the marker sites, the window), checked by
// geometry alone.
#include "generator/frame_recipe.h"

#include <cmath>
#include <set>

#include <gtest/gtest.h>

#include "core/json_reader.h"
#include "core/math.h"
#include "renderer/projection.h"

namespace projmark {
namespace {

DatasetSpec recipeSpec(const std::string& extra, const std::string& positivePart = "plate") {
  std::string text = R"({"name": "recipe", "marker": {"shape": "square", "size_px": 26}, "spp": 8,
    "positives": {"count": 6, "part": ")" +
                     positivePart +
                     R"(", "markers_per_frame": 6, "resolution_scale": 0.3},
    "negatives": {"count": 10, "parts": ["plate", "door_inside"], "lit_fraction": 1,
                  "lit_level": {"range": [0.5, 0.6]}},
    "validation": [{"part": "door_inside", "poses": 1, "exposure_ms": [100, 400],
                    "tilt_deg": [0, 10], "markers_per_frame": 4, "resolution_scale": 0.15}])" +
                     extra + "}";
  JsonDocument doc =
      JsonDocument::parse(text, std::string(PROJMARK_SOURCE_DIR) + "/scenes/datasets/recipe.json");
  return parseDatasetSpec(doc.root());
}

double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * kRadToDeg;
}

TEST(FrameRecipe, SameItemAndSeedGiveTheSameRecipeAndAnotherSeedAnother) {
  const DatasetSpec spec = recipeSpec("");
  PartCache parts;
  const WorkItem item{SetKind::Positives, 1, 1};
  const FrameRecipe a = planFrame(spec, item, 7, parts), b = planFrame(spec, item, 7, parts);
  EXPECT_EQ(a.parameters, b.parameters);
  EXPECT_EQ(a.values.toJson(), b.values.toJson());
  EXPECT_TRUE(a.scene.camera.worldFromCamera.isApprox(b.scene.camera.worldFromCamera, 0));
  ASSERT_EQ(a.sites.size(), b.sites.size());
  for (std::size_t i = 0; i < a.sites.size(); ++i)
    EXPECT_EQ(a.sites[i].panelPx, b.sites[i].panelPx);
  EXPECT_EQ(cv::norm(a.scene.projectors[0].panel, b.scene.projectors[0].panel, cv::NORM_INF), 0);
  EXPECT_EQ(a.render.seed, b.render.seed);
  const FrameRecipe c = planFrame(spec, item, 8, parts);
  EXPECT_NE(a.parameters, c.parameters);
  EXPECT_NE(a.render.seed, c.render.seed);
}

// A textured part (assets/parts/*_textured.gltf) renders with its glTF
// material; every other decision of the recipe is the untextured part's
// (same mesh, same random draws).
TEST(FrameRecipe, TexturedPartKeepsItsGltfMaterialAndTheRecipe) {
  const DatasetSpec plain = recipeSpec(""), textured = recipeSpec("", "plate_textured");
  PartCache parts;
  const WorkItem item{SetKind::Positives, 2, 0};
  const FrameRecipe a = planFrame(plain, item, 7, parts), b = planFrame(textured, item, 7, parts);
  EXPECT_TRUE(std::holds_alternative<DiffuseSpecularMaterial>(a.scene.parts[0].material));
  EXPECT_TRUE(std::holds_alternative<GltfMaterialRef>(b.scene.parts[0].material));
  EXPECT_TRUE(a.scene.camera.worldFromCamera.isApprox(b.scene.camera.worldFromCamera, 1e-12));
  ASSERT_EQ(a.sites.size(), b.sites.size());
  EXPECT_EQ(a.render.seed, b.render.seed);
}

// Camera defects on: one camera per sensor preset (the fixed-pattern seed
// of the dataset seed and the sensor name, in every frame), the draw in the
// sensor, and every other decision of the recipe as with them off.
TEST(FrameRecipe, CameraDefectsAreOneCameraPerSensorAndChangeNothingElse) {
  const DatasetSpec off = recipeSpec("");
  const DatasetSpec on = recipeSpec(R"(, "effects": {"preset": "full", "camera_defects": true})");
  PartCache parts;
  EXPECT_NE(fixedPatternSeed(7, "zeiss"), fixedPatternSeed(7, "dslr"));
  EXPECT_NE(fixedPatternSeed(7, "zeiss"), fixedPatternSeed(8, "zeiss"));
  for (const WorkItem& item :
       {WorkItem{SetKind::Positives, 0, 0}, WorkItem{SetKind::Positives, 1, 1},
        WorkItem{SetKind::Negatives, 2, 2}}) {
    const FrameRecipe a = planFrame(off, item, 7, parts), b = planFrame(on, item, 7, parts);
    EXPECT_EQ(b.sensor.fixedPatternSeed, fixedPatternSeed(7, b.sensorName));
    EXPECT_EQ(a.sensor.fixedPatternSeed, b.sensor.fixedPatternSeed);
    EXPECT_FALSE(a.sensor.hasVignetting() || a.sensor.hasFixedPattern());
    EXPECT_TRUE(b.sensor.cos4Falloff && b.sensor.prnuSigma > 0);
    EXPECT_EQ(a.parameters, b.parameters);
    EXPECT_TRUE(a.scene.camera.worldFromCamera.isApprox(b.scene.camera.worldFromCamera, 0));
    ASSERT_EQ(a.sites.size(), b.sites.size());
    for (std::size_t i = 0; i < a.sites.size(); ++i)
      EXPECT_EQ(a.sites[i].panelPx, b.sites[i].panelPx);
    EXPECT_EQ(a.render.seed, b.render.seed);
    EXPECT_EQ(a.sensorSeed, b.sensorSeed);
    EXPECT_EQ(a.window, b.window);
    nlohmann::json va = nlohmann::json::parse(a.values.toJson()),
                   vb = nlohmann::json::parse(b.values.toJson());
    for (const char* key : {"vignetting_exponent", "prnu_sigma", "dsnu_e_per_s",
                            "hot_pixel_fraction", "hot_pixel_dark_current_e_per_s"})
      vb.erase(key);
    EXPECT_EQ(va, vb);
  }
}

// A positive's window (cameraWindow) is exposed with its own camera and its
// full-frame origin: its relative illumination and fixed pattern are the
// crops of the whole frame's.
TEST(FrameRecipe, AWindowSeesTheFramesVignettingAndFixedPattern) {
  const DatasetSpec spec = recipeSpec(R"(, "effects": {"preset": "full", "camera_defects": true})");
  PartCache parts;
  const FrameRecipe r = planFrame(spec, WorkItem{SetKind::Positives, 0, 0}, 7, parts);
  ASSERT_GT(r.window.area(), 0);
  const CameraModel& full = r.scene.camera;
  const CameraModel win = cameraWindow(full, r.window);
  SensorParams sp = r.sensor;
  sp.width = full.width;
  sp.height = full.height;
  const SensorModel model(sp);
  const cv::Size frame(full.width, full.height);
  const cv::Mat riFull = model.relativeIllumination(frame, sensorImageGeometry(full));
  const cv::Mat riWin =
      model.relativeIllumination(r.window.size(), sensorImageGeometry(win, r.window.tl()));
  EXPECT_LT(cv::norm(riWin, riFull(r.window), cv::NORM_INF), 1e-12);
  // The frame's corners are darker than its centre.
  EXPECT_LT(riFull.at<double>(0, 0), 0.9 * riFull.at<double>(frame.height / 2, frame.width / 2));
  const FixedPattern fpFull = model.fixedPattern(frame, {0, 0});
  const FixedPattern fpWin = model.fixedPattern(r.window.size(), r.window.tl());
  EXPECT_EQ(cv::norm(fpWin.gain, fpFull.gain(r.window), cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(fpWin.darkCurrentEPerS, fpFull.darkCurrentEPerS(r.window), cv::NORM_INF), 0.0);
}

// Positives: every site's marker lands on the plate where the camera of the
// recipe's scene (tilt and roll applied) sees it, inside its crop rectangle,
// and the window holds every crop; the context outside the crops is capped.
TEST(FrameRecipe, PositiveSitesLieInTheirCropsInsideTheWindow) {
  const DatasetSpec spec = recipeSpec("");
  PartCache parts;
  for (int index = 0; index < 3; ++index) {
    const FrameRecipe r = planFrame(spec, WorkItem{SetKind::Positives, index, index}, 3, parts);
    ASSERT_GE(r.sites.size(), 4u) << index;
    ASSERT_EQ(r.cropRects.size(), r.sites.size());
    ASSERT_GT(r.window.area(), 0);
    const CameraModel& cam = r.scene.camera;
    const ProjectorModel& proj = r.scene.projectors[0];
    for (std::size_t i = 0; i < r.sites.size(); ++i) {
      auto hit = r.part->geometry->intersect(panelRay(proj, r.sites[i].panelPx));
      ASSERT_TRUE(hit);
      auto px = projectToImage(cam, hit->position);
      ASSERT_TRUE(px);
      const cv::Point p(int(px->x()), int(px->y()));
      EXPECT_TRUE(r.cropRects[i].contains(p)) << index << " site " << i;
      EXPECT_TRUE((r.window & r.cropRects[i]).area() > 0);
      // The marker is on the panel with its id.
      const int x = int(r.sites[i].panelPx.x()), y = int(r.sites[i].panelPx.y());
      EXPECT_EQ(proj.markerIds.at<int>(y, x), int(i));
      EXPECT_GT(proj.panel.at<float>(y, x), 0.5f);
      // Full samples inside the crop, the context's elsewhere.
      const cv::Point inWindow = p - r.window.tl();
      EXPECT_EQ(r.windowCap.at<std::uint8_t>(inWindow), 0);
    }
    EXPECT_GT(cv::countNonZero(r.windowCap == kWindowContextSpp), 0);
    EXPECT_TRUE(r.render.aovs);
    EXPECT_EQ(r.render.spp, spec.spp);
  }
}

// positives.marker_size_px: each positive frame draws its marker's panel
// size from its own stream; the markers on the panel, the grid pitch and the
// crops scale with it, and every other draw is that of the spec without it.
TEST(FrameRecipe, PositiveMarkerSizeIsDrawnPerFrameAndScalesItsMarkersAndCrops) {
  const DatasetSpec plain = recipeSpec("");
  auto sizedSpec = [](const std::string& sizes) {
    return recipeSpec(R"(, "positives": {"count": 6, "part": "plate", "markers_per_frame": 6,
                          "resolution_scale": 0.3, "marker_size_px": )" +
                      sizes + "}");
  };
  PartCache parts;
  auto panelArea = [](const FrameRecipe& r, int id) {
    return cv::countNonZero(r.scene.projectors[0].markerIds == id);
  };
  std::set<double> sizes;
  for (int index = 0; index < 4; ++index) {
    const WorkItem item{SetKind::Positives, index, index};
    const FrameRecipe a = planFrame(plain, item, 3, parts);
    EXPECT_FALSE(a.parameters.contains("marker_size_px"));
    for (double size : {13.0, 52.0}) {
      const DatasetSpec sized =
          sizedSpec(size == 13 ? R"({"values": [13]})" : R"({"values": [52]})");
      const FrameRecipe b = planFrame(sized, item, 3, parts);
      EXPECT_EQ(b.marker.sizePx, size);
      EXPECT_EQ(b.parameters.at("marker_size_px").get<double>(), size);
      EXPECT_EQ(a.render.seed, b.render.seed);
      EXPECT_EQ(a.values.toJson(), b.values.toJson());
      ASSERT_GE(b.sites.size(), 1u);
      // A square of side s covers s^2 panel pixels (1 % for the rounding
      // of its edges); the crop's side scales with the marker's.
      const double ratio = size / 26.0;
      EXPECT_NEAR(panelArea(b, 0), size * size, 0.1 * size + 2) << index;
      EXPECT_NEAR(b.sites[0].halfExtentPx, a.sites[0].halfExtentPx * ratio, 1e-9);
      EXPECT_NEAR(double(b.cropRects[0].width - 11) / (a.cropRects[0].width - 11), ratio,
                  0.15 * ratio)
          << index;
      // The grid's pitch scales too: the crops keep their gaps.
      if (b.sites.size() >= 2 && a.sites.size() >= 2) {
        EXPECT_NEAR((b.sites[1].panelPx - b.sites[0].panelPx).norm(),
                    ratio * (a.sites[1].panelPx - a.sites[0].panelPx).norm(), 1.5);
      }
    }
    const DatasetSpec ranged = sizedSpec(R"({"range": [16, 40]})");
    const FrameRecipe c = planFrame(ranged, item, 3, parts), d = planFrame(ranged, item, 3, parts);
    EXPECT_GE(c.marker.sizePx, 16);
    EXPECT_LE(c.marker.sizePx, 40);
    EXPECT_EQ(c.marker.sizePx, d.marker.sizePx);
    sizes.insert(c.marker.sizePx);
  }
  EXPECT_EQ(sizes.size(), 4u);  // one draw per frame
  // The other sets keep the spec's marker.
  const DatasetSpec sized = sizedSpec(R"({"values": [52]})");
  for (const WorkItem& w : buildPlan(sized)) {
    if (w.set == SetKind::Positives) continue;
    const FrameRecipe v = planFrame(sized, w, 3, parts);
    EXPECT_EQ(v.marker.sizePx, 26);
    EXPECT_FALSE(v.parameters.contains("marker_size_px"));
  }
}

// The effects are in the scene once: the camera looks at the target at the
// drawn tilt from the surface normal (the plate is flat), with the drawn
// exposure, fill factor and roughness; an unset value keeps the base's.
TEST(FrameRecipe, TheSceneHoldsTheDrawnEffects) {
  const DatasetSpec spec =
      recipeSpec(R"(, "effects": {"preset": "full", "ranges": {"tilt_deg": [20, 20]}})");
  PartCache parts;
  const FrameRecipe r = planFrame(spec, WorkItem{SetKind::Positives, 0, 0}, 5, parts);
  ASSERT_TRUE(r.values.tiltDeg && r.values.projectorFillFactor && r.values.roughness);
  EXPECT_EQ(std::abs(*r.values.tiltDeg), 20);
  const Eigen::Vector3d axis = r.scene.camera.worldFromCamera.linear().col(2);
  EXPECT_NEAR(angleDeg(axis, Eigen::Vector3d(0, 0, -1)), 20.0, 1e-6);
  EXPECT_EQ(r.scene.projectors[0].fillFactor, *r.values.projectorFillFactor);
  const auto& mat = std::get<DiffuseSpecularMaterial>(r.scene.parts[0].material);
  EXPECT_EQ(mat.roughness, *r.values.roughness);
  ASSERT_TRUE(r.values.exposureMs);
  const double factor = r.values.overexposureFactor.value_or(1);
  EXPECT_NEAR(r.sensor.exposureTimeS, *r.values.exposureMs * 1e-3 * factor, 1e-15);
  // Minimal: no pixelation, so the fill factor is 1 (the effect removed);
  // no perspective, so no tilt and the record says so (null).
  const DatasetSpec minimal = recipeSpec(R"(, "effects": "minimal")");
  const FrameRecipe m = planFrame(minimal, WorkItem{SetKind::Positives, 0, 0}, 5, parts);
  EXPECT_FALSE(m.values.tiltDeg);
  EXPECT_FALSE(m.values.projectorFillFactor);
  EXPECT_EQ(m.scene.projectors[0].fillFactor, 1.0);
  EXPECT_NEAR(angleDeg(m.scene.camera.worldFromCamera.linear().col(2), Eigen::Vector3d(0, 0, -1)),
              0.0, 1e-6);
  EXPECT_TRUE(nlohmann::json::parse(m.values.toJson())["tilt_deg"].is_null());
}

// Lit negatives: no marker, a flat panel at the drawn level, no AOVs.
TEST(FrameRecipe, LitNegativeHasAFlatPanelAndNoMarker) {
  const DatasetSpec spec = recipeSpec("");
  PartCache parts;
  const FrameRecipe r = planFrame(spec, WorkItem{SetKind::Negatives, 0, 6}, 9, parts);
  EXPECT_TRUE(r.sites.empty());
  ASSERT_GE(r.litLevel, 0.5);
  ASSERT_LE(r.litLevel, 0.6);
  const ProjectorModel& p = r.scene.projectors[0];
  double lo, hi;
  cv::minMaxLoc(p.panel, &lo, &hi);
  // Edge distortion's lens PSF of a flat panel is flat.
  EXPECT_NEAR(lo, r.litLevel, 1e-6);
  EXPECT_NEAR(hi, r.litLevel, 1e-6);
  cv::minMaxLoc(p.markerIds, &lo, &hi);
  EXPECT_EQ(hi, -1);
  EXPECT_FALSE(r.render.aovs);
  EXPECT_EQ(r.window.area(), 0);
}

// Validation: every exposure and tilt of a pose shows the same markers on
// the same part spot; the exposure and tilt are the item's.
TEST(FrameRecipe, ExposuresAndTiltsOfAPoseShareTheirMarkers) {
  const DatasetSpec spec = recipeSpec("");
  PartCache parts;
  std::vector<FrameRecipe> recipes;
  for (const WorkItem& w : buildPlan(spec))
    if (w.set == SetKind::Validation) recipes.push_back(planFrame(spec, w, 4, parts));
  ASSERT_EQ(recipes.size(), 4u);
  for (const FrameRecipe& r : recipes) {
    ASSERT_TRUE(r.values.exposureMs && r.values.tiltDeg);
    EXPECT_EQ(*r.values.exposureMs, r.item.exposureMs);
    EXPECT_EQ(*r.values.tiltDeg, r.item.tiltDeg);
    EXPECT_EQ(r.parameters["target"], recipes[0].parameters["target"]);
    EXPECT_GE(r.sites.size(), 1u);
  }
  // Same tilt, other exposure: the very same sites.
  for (const FrameRecipe& r : recipes) {
    if (r.item.tiltDeg != recipes[0].item.tiltDeg) continue;
    ASSERT_EQ(r.sites.size(), recipes[0].sites.size());
    for (std::size_t i = 0; i < r.sites.size(); ++i)
      EXPECT_EQ(r.sites[i].panelPx, recipes[0].sites[i].panelPx);
  }
}

TEST(FrameRecipe, OnlyOneMarkerAndReseedingChangeNothingElse) {
  const DatasetSpec spec = recipeSpec("");
  PartCache parts;
  const FrameRecipe full = planFrame(spec, WorkItem{SetKind::Positives, 0, 0}, 3, parts);
  ASSERT_GE(full.sites.size(), 2u);
  FrameRecipe one = full;
  drawOnlyMarker(one, 1);
  std::set<int> ids;
  const cv::Mat& m = one.scene.projectors[0].markerIds;
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols; ++x) ids.insert(m.at<int>(y, x));
  EXPECT_EQ(ids, (std::set<int>{-1, 1}));
  EXPECT_EQ(one.window, full.window);
  EXPECT_EQ(one.render.seed, full.render.seed);
  // The original recipe's panel is untouched (the redraw has its own).
  EXPECT_EQ(full.scene.projectors[0].markerIds.at<int>(int(full.sites[0].panelPx.y()),
                                                       int(full.sites[0].panelPx.x())),
            0);
  FrameRecipe salted = full;
  reseedRender(salted, 99);
  EXPECT_NE(salted.render.seed, full.render.seed);
  EXPECT_NE(gridRenderSeed(salted, 0), gridRenderSeed(full, 0));
  EXPECT_EQ(gridSensorSeed(salted, 0), gridSensorSeed(full, 0));
  EXPECT_EQ(salted.sensorSeed, full.sensorSeed);
  reseedRender(salted, 0);
  EXPECT_EQ(salted.render.seed, full.render.seed);
}

}  // namespace
}  // namespace projmark
