// Region-specific projection against real renders: every placed marker's
// rendered centroid lands within 0.5 px of the camera projection of its 3-D
// target, on the plate and on the door; markers avoid curved and hidden
// regions.
#include "renderer/placement.h"

#include <cmath>
#include <filesystem>
#include <memory>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/math.h"
#include "core/rng.h"
#include "renderer/mesh.h"
#include "renderer/projection.h"
#include "renderer/render.h"

namespace projmark {
namespace {

const std::string kSceneName = std::string(PROJMARK_SOURCE_DIR) + "/scenes/placement_test.json";

Scene sceneFromJson(const std::string& json) {
  return parseScene(JsonDocument::parse(json, kSceneName).root());
}

// Camera 816 x 544 (half the paper's 1632 x 1088 on the same sensor), projector
// 1 m away, no lamps: only projector light, so the marker AOV and the
// projector light show the markers alone.
std::string rig(const std::string& cameraPos, const std::string& cameraLook,
                const std::string& projectorPos, const std::string& projectorLook,
                const std::string& parts, const std::string& placement) {
  return R"({"camera": {"pose": {"position": )" + cameraPos + R"(, "look_at": )" + cameraLook +
         R"(}, "resolution": [816, 544], "sensor_mm": [16.891, 11.261], "focal_length_mm": 16,
          "f_number": 8, "focus_distance_m": 0.6},
   "projectors": [{"pose": {"position": )" +
         projectorPos + R"(, "look_at": )" + projectorLook +
         R"(}, "fov_deg": 40, "power_w": 0.5, "aperture_radius_m": 0.002,
                   "pattern": {"background": 0.0, "placement": )" +
         placement + R"(}}],
   "parts": )" +
         parts + "}";
}

struct Centroids {
  cv::Point2d mask, weighted;
  int pixels = 0;
};

// Centroid of the pixels whose marker AOV is `id`, and the projector-light
// weighted centroid over that mask dilated by 2 px (background subtracted).
Centroids renderedCentroid(const RenderResult& r, int id) {
  cv::Mat mask = r.markerId == id;
  Centroids c;
  c.pixels = cv::countNonZero(mask);
  if (c.pixels == 0) return c;
  cv::Moments m = cv::moments(mask, true);
  c.mask = {m.m10 / m.m00, m.m01 / m.m00};
  cv::Mat grown;
  cv::dilate(mask, grown, cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5}));
  cv::Mat ring;
  cv::dilate(grown, ring, cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5}));
  ring &= ~grown;
  double bg = cv::mean(r.projectorLight, ring)[0];
  double sw = 0, sx = 0, sy = 0;
  for (int y = 0; y < mask.rows; ++y)
    for (int x = 0; x < mask.cols; ++x) {
      if (!grown.at<unsigned char>(y, x)) continue;
      double w = std::max(0.0, r.projectorLight.at<float>(y, x) - bg);
      sw += w;
      sx += w * x;
      sy += w * y;
    }
  c.weighted = {sx / sw, sy / sw};
  return c;
}

void writeImage(const RenderResult& r, const std::string& name) {
  std::filesystem::path dir = PROJMARK_TEST_OUTPUT_DIR;
  std::filesystem::create_directories(dir);
  double mx;
  cv::minMaxLoc(r.projectorLight, nullptr, &mx);
  cv::Mat out;
  r.projectorLight.convertTo(out, CV_8U, 255.0 / std::max(mx, 1e-12));
  cv::imwrite((dir / name).string(), out);
}

// Places, draws, renders and compares; returns the worst error (px).
double checkRenderedPlacement(Scene& scene, const std::string& name, int expectedCount) {
  SceneGeometry geometry(scene);
  auto placed = applyPlacements(scene, geometry);
  EXPECT_EQ(static_cast<int>(placed[0].size()), expectedCount);
  RenderSettings settings;
  settings.spp = 4;
  settings.maxDepth = 1;
  settings.seed = 5;
  RenderResult r = render(scene, geometry, settings);
  double worst = 0;
  for (const PlacedMarker& m : placed[0]) {
    Centroids c = renderedCentroid(r, m.id);
    EXPECT_GT(c.pixels, 20) << name << " marker " << m.id;
    double eMask = std::hypot(c.mask.x - m.imagePx.x(), c.mask.y - m.imagePx.y());
    double eWeighted = std::hypot(c.weighted.x - m.imagePx.x(), c.weighted.y - m.imagePx.y());
    // The radiance centroid is the measurement; the AOV mask is binary (a
    // pixel is in or out at its centre), so its centroid carries up to ~0.5 px
    // of digitisation error per axis on a 13 px marker and gets a looser bound.
    EXPECT_LT(eWeighted, 0.5) << name << " marker " << m.id << " at " << m.imagePx.transpose();
    EXPECT_LT(eMask, 1.0) << name << " marker " << m.id << " at " << m.imagePx.transpose();
    worst = std::max(worst, eWeighted);
    std::cout << "[placement] " << name << " id " << m.id << " predicted (" << m.imagePx.x() << ", "
              << m.imagePx.y() << ") mask err " << eMask << " px, radiance err " << eWeighted
              << " px, planarity " << m.planarityM * 1e6 << " um, incidence " << m.incidenceDeg
              << " deg\n";
  }
  if (::testing::Test::HasFailure()) writeImage(r, "placement_" + name + ".png");
  return worst;
}

std::string platePart(double tiltDeg) {
  return R"([{"name": "plate", "gltf": "../assets/parts/plate.gltf",
              "pose": {"rotation_deg": [0, )" +
         std::to_string(tiltDeg) + R"(, 0]}, "material": {"type": "lambertian", "albedo": 0.6}}])";
}

TEST(Placement, RenderedCentroidsLandOnTargetsOnTiltedPlates) {
  for (double tilt : {0.0, 20.0}) {
    Scene scene = sceneFromJson(rig(
        "[0.20, 0.05, 0.55]", "[0, 0, 0]", "[0, 0, 1.0]", "[0, 0, 0]", platePart(tilt),
        R"({"marker": {"shape": "square", "size_px": 26}, "count": 6, "min_spacing_m": 0.06, "seed": 3})"));
    double worst = checkRenderedPlacement(scene, "plate_tilt" + std::to_string(int(tilt)), 6);
    std::cout << "[placement] plate tilt " << tilt << ": worst centroid error " << worst << " px\n";
  }
}

TEST(Placement, RenderedCentroidsLandOnTargetsOnTheDoorInside) {
  // Looking at the cabin side of the door (the inner panel, facing -z).
  Scene scene = sceneFromJson(rig(
      "[-0.25, 0.0, -0.75]", "[0.0, -0.2, 0]", "[0.1, -0.1, -1.1]", "[0.0, -0.2, 0]",
      R"([{"name": "door", "gltf": "../assets/parts/door.gltf", "material": {"type": "lambertian", "albedo": 0.6}}])",
      R"({"marker": {"shape": "circle", "size_px": 26}, "count": 6, "min_spacing_m": 0.08, "seed": 11})"));
  double worst = checkRenderedPlacement(scene, "door_inside", 6);
  std::cout << "[placement] door inside: worst centroid error " << worst << " px\n";
}

TEST(Placement, ExplicitTargetsLandWhereAsked) {
  Scene scene = sceneFromJson(rig("[0.20, 0.05, 0.55]", "[0, 0, 0]", "[0, 0, 1.0]", "[0, 0, 0]",
                                  platePart(10.0),
                                  R"({"marker": {"shape": "cross", "size_px": 30}, "targets": [
           {"position_m": [0.1, 0.05, 0.0005], "part": "plate"},
           {"position_m": [-0.12, -0.08, 0.0005], "part": "plate"}]})"));
  SceneGeometry geometry(scene);
  auto placed = placeMarkers(scene, geometry, 0, *scene.projectors[0].placement);
  ASSERT_EQ(placed.size(), 2u);
  Eigen::Vector3d t0 = scene.parts[0].worldFromPart * Eigen::Vector3d(0.1, 0.05, 0.0005);
  EXPECT_LT((placed[0].world - t0).norm(), 1e-5);
  auto back = projectToPanel(scene.projectors[0], placed[0].world);
  EXPECT_LT((*back - placed[0].panelPx).norm(), 1e-6);
  double worst = checkRenderedPlacement(scene, "plate_targets", 2);
  EXPECT_LT(worst, 0.5);
  // A target off the part is an input error naming it.
  auto bad = *scene.projectors[0].placement;
  bad.targets = {{Eigen::Vector3d(0.5, 0.0, 0.0), "plate"}};
  EXPECT_THROW(placeMarkers(scene, geometry, 0, bad), InputError);
}

// A cylinder-shaped sheet (radius R, axis along y), in code.
std::shared_ptr<TriangleMesh> cylinderPatch(double radius, double halfAngle, double halfHeight) {
  auto m = std::make_shared<TriangleMesh>();
  int nu = 200, nv = 40;
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i <= nu; ++i) {
      double a = -halfAngle + 2 * halfAngle * i / nu, y = -halfHeight + 2 * halfHeight * j / nv;
      m->positions.emplace_back(static_cast<float>(radius * std::sin(a)), static_cast<float>(y),
                                static_cast<float>(radius * std::cos(a) - radius));
      m->normals.emplace_back(static_cast<float>(std::sin(a)), 0.0f,
                              static_cast<float>(std::cos(a)));
    }
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      std::uint32_t v0 = j * (nu + 1) + i, v1 = v0 + 1, v2 = v0 + nu + 1, v3 = v2 + 1;
      m->indices.insert(m->indices.end(), {v0, v1, v3, v0, v3, v2});
    }
  return m;
}

TEST(Placement, RejectsRegionsCurvedBeyondTheTolerance) {
  // The footprint (1.5 x the 26 px square's bounding radius) has a radius r
  // of ~10 mm on the cylinder's apex 1 m from the projector; the sagitta
  // r^2 / 2R over R = 0.2 m is ~0.27 mm, and the plane fit splits it into
  // deviations of a fraction of that each way.
  Scene scene =
      sceneFromJson(rig("[0.10, 0.05, 0.55]", "[0, 0, -0.05]", "[0, 0, 1.0]", "[0, 0, -0.05]",
                        platePart(0.0), R"({"count": 4, "min_spacing_m": 0.02})"));
  scene.parts[0].mesh = cylinderPatch(0.2, 0.6, 0.15);
  SceneGeometry geometry(scene);
  MarkerPlacementSpec spec = *scene.projectors[0].placement;
  spec.planarityToleranceM = 2e-5;
  spec.normalToleranceDeg = 30;
  EXPECT_THROW(placeMarkers(scene, geometry, 0, spec), InputError);
  spec.allowFewer = true;
  EXPECT_TRUE(placeMarkers(scene, geometry, 0, spec).empty());
  // Every footprint measured there really deviates by about the sagitta's
  // share: the test rejects for the right reason.
  FootprintCheck c = checkFootprint(scene, geometry, 0, spec, {960, 600});
  EXPECT_FALSE(c.ok);
  const ProjectorModel& proj = scene.projectors[0];
  double pxM = 2 * std::tan(0.5 * proj.horizontalFovDeg * kPi / 180) / proj.panelWidth;
  double r = spec.footprintScale * markerBoundingRadius(spec.marker) * pxM;
  double sagitta = r * r / (2 * 0.2);
  EXPECT_GT(c.marker.planarityM, 0.3 * sagitta);
  EXPECT_LT(c.marker.planarityM, 1.0 * sagitta);
  spec.planarityToleranceM = 3e-4;
  spec.allowFewer = false;
  auto placed = placeMarkers(scene, geometry, 0, spec);
  EXPECT_EQ(placed.size(), 4u);
  // The normal tolerance alone also rejects: over r = 10 mm of a 0.2 m radius
  // the normals turn by ~3 degrees each way.
  spec.normalToleranceDeg = 1.0;
  spec.allowFewer = true;
  EXPECT_TRUE(placeMarkers(scene, geometry, 0, spec).empty());
}

TEST(Placement, NoMarkerOnRegionsHiddenFromTheCamera) {
  // A second plate between the camera and the left half of the main plate;
  // the projector still lights all of the main plate (it is off its path).
  Scene scene = sceneFromJson(rig(
      "[0.0, 0.0, 0.55]", "[0, 0, 0]", "[0.0, -0.25, 0.95]", "[0, 0, 0]",
      R"([{"name": "plate", "gltf": "../assets/parts/plate.gltf"},
          {"name": "shield", "gltf": "../assets/parts/plate.gltf", "scale": 0.25,
           "pose": {"position": [-0.06, 0.0, 0.35]}}])",
      R"({"count": 200, "min_spacing_m": 0.02, "parts": ["plate"], "allow_fewer": true, "seed": 2})"));
  SceneGeometry geometry(scene);
  MarkerPlacementSpec spec = *scene.projectors[0].placement;
  auto placed = placeMarkers(scene, geometry, 0, spec);
  ASSERT_GT(placed.size(), 10u);
  Eigen::Vector3d cam = scene.camera.worldFromCamera.translation();
  for (const auto& m : placed) {
    EXPECT_EQ(scene.parts[m.part].name, "plate");
    // Independent check: dense rays over the marker's own footprint.
    double r = markerBoundingRadius(spec.marker);
    Rng rng{9, static_cast<std::uint64_t>(m.id)};
    for (int k = 0; k < 64; ++k) {
      Eigen::Vector2d o(rng.uniform(-r, r), rng.uniform(-r, r));
      auto hit = geometry.intersect(panelRay(scene.projectors[0], m.panelPx + o));
      ASSERT_TRUE(hit.has_value());
      EXPECT_FALSE(geometry.occluded(hit->position, cam)) << "marker " << m.id << " partly hidden";
    }
  }
  // And the shield did hide candidates: some panel positions that hit the
  // plate were rejected as hidden.
  int hidden = 0;
  for (int y = 100; y < 1100; y += 50)
    for (int x = 100; x < 1820; x += 50) {
      FootprintCheck c = checkFootprint(scene, geometry, 0, spec, {double(x), double(y)});
      if (!c.ok && std::string(c.reason) == "footprint hidden from the camera") ++hidden;
    }
  EXPECT_GT(hidden, 10);
}

TEST(Placement, ExampleScenesPlaceAllTheirMarkers) {
  // Every example scene of scenes/ with a placement block: all requested
  // markers fit, each on a flat, visible region within the limits.
  const char* files[] = {"plate_tilt0",  "plate_tilt10",      "plate_tilt20",      "plate_tilt30",
                         "door_inside",  "door_outside",      "door_outside_dslr", "bpillar",
                         "bpillar_dslr", "bpillar_smartphone"};
  for (const char* f : files) {
    std::filesystem::path file =
        std::filesystem::path(PROJMARK_SOURCE_DIR) / "scenes" / (std::string(f) + ".json");
    Scene scene = loadScene(file);
    ASSERT_TRUE(scene.projectors.at(0).placement.has_value()) << f;
    const MarkerPlacementSpec spec = *scene.projectors[0].placement;
    SceneGeometry geometry(scene);
    auto placed = applyPlacements(scene, geometry);
    EXPECT_EQ(static_cast<int>(placed[0].size()), spec.count) << f;
    for (const auto& m : placed[0]) {
      EXPECT_LE(m.planarityM, spec.planarityToleranceM) << f;
      EXPECT_LE(m.incidenceDeg, spec.maxIncidenceDeg) << f;
      EXPECT_LE(m.viewDeg, spec.maxViewDeg) << f;
      EXPECT_EQ(scene.projectors[0].markerIds.at<int>(static_cast<int>(m.panelPx.y()),
                                                      static_cast<int>(m.panelPx.x())),
                m.id)
          << f;
    }
  }
}

TEST(Placement, BadPlacementBlocksNameFileAndPath) {
  auto errorOf = [](const std::string& placement, const std::string& gltf) {
    std::string json = rig("[0.2, 0.05, 0.55]", "[0, 0, 0]", "[0, 0, 1.0]", "[0, 0, 0]",
                           R"([{"name": "plate", "gltf": ")" + gltf + R"("}])", placement);
    try {
      Scene scene = sceneFromJson(json);
      SceneGeometry geometry(scene);
      applyPlacements(scene, geometry);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  std::string e = errorOf(R"({"count": 3, "spacing_m": 0.1})", "../assets/parts/plate.gltf");
  EXPECT_NE(e.find("/projectors/0/pattern/placement"), std::string::npos) << e;
  EXPECT_NE(e.find("spacing_m"), std::string::npos) << e;
  e = errorOf(R"({"count": 3, "min_spacing_m": -1})", "../assets/parts/plate.gltf");
  EXPECT_NE(e.find("/projectors/0/pattern/placement/min_spacing_m"), std::string::npos) << e;
  e = errorOf(R"({"count": 3, "parts": ["door"]})", "../assets/parts/plate.gltf");
  EXPECT_NE(e.find("no part named \"door\""), std::string::npos) << e;
  e = errorOf(R"({"count": 500, "min_spacing_m": 0.2})", "../assets/parts/plate.gltf");
  EXPECT_NE(e.find("only"), std::string::npos) << e;
  e = errorOf(R"({"count": 3})", "../assets/parts/no_such_part.gltf");
  EXPECT_NE(e.find("no_such_part.gltf"), std::string::npos) << e;
}

}  // namespace
}  // namespace projmark
