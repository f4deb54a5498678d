#include "scenes/scene.h"

#include <gtest/gtest.h>

#include <set>

#include "core/error.h"

namespace projmark {
namespace {

std::string errorOf(const std::string& json) {
  try {
    parseScene(JsonDocument::parse(json, "test.json").root());
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

const char* kMinimal = R"({"camera": {}, "parts": [{"gltf": "p.gltf"}]})";

TEST(SceneParser, ExamplePlateSceneLoads) {
  Scene s = loadScene(std::string(PROJMARK_SOURCE_DIR) + "/scenes/plate.json");
  EXPECT_EQ(s.camera.width, 1632);
  EXPECT_EQ(s.camera.height, 1088);
  ASSERT_EQ(s.projectors.size(), 1u);
  const ProjectorModel& p = s.projectors[0];
  EXPECT_EQ(p.panel.cols, 1920);
  EXPECT_EQ(p.panel.rows, 1200);
  std::set<int> ids;
  for (auto it = p.markerIds.begin<int>(); it != p.markerIds.end<int>(); ++it)
    if (*it >= 0) ids.insert(*it);
  EXPECT_EQ(ids.size(), 35u);  // the 7 x 5 grid
  // A 26 px square covers ~26^2 panel pixels at value 1.
  EXPECT_NEAR(cv::sum(p.panel)[0], 35 * 26.0 * 26.0, 35 * 60.0);
  ASSERT_EQ(s.parts.size(), 1u);
  EXPECT_TRUE(std::filesystem::exists(s.parts[0].gltf)) << s.parts[0].gltf;
  // The camera is 570 mm from the plate centre and looks at it.
  EXPECT_NEAR(s.camera.worldFromCamera.translation().norm(), 0.57, 0.005);
  Eigen::Vector3d toCentre = -s.camera.worldFromCamera.translation().normalized();
  EXPECT_NEAR(s.camera.worldFromCamera.linear().col(2).dot(toCentre), 1.0, 1e-9);
}

TEST(SceneParser, DefaultsAndLookAtFrame) {
  Scene s = parseScene(JsonDocument::parse(R"({
    "camera": {"pose": {"position": [0, 0, 2], "look_at": [0, 0, 0]}},
    "projectors": [{}],
    "parts": [{"gltf": "p.gltf", "material": {"type": "conductor", "roughness": 0.1}}]})",
                                           "t.json")
                           .root());
  const Transform& c = s.camera.worldFromCamera;
  EXPECT_TRUE(c.linear().col(2).isApprox(Eigen::Vector3d(0, 0, -1)));
  EXPECT_TRUE(c.linear().col(1).isApprox(Eigen::Vector3d(0, -1, 0)));  // +y down
  EXPECT_NEAR(c.linear().determinant(), 1.0, 1e-12);
  EXPECT_EQ(s.projectors[0].panelWidth, 1920);
  EXPECT_FLOAT_EQ(s.projectors[0].panel.at<float>(0, 0), 1.0f);  // no pattern: white
  auto* m = std::get_if<ConductorMaterial>(&s.parts[0].material);
  ASSERT_NE(m, nullptr);
  EXPECT_DOUBLE_EQ(m->roughness, 0.1);
  EXPECT_DOUBLE_EQ(m->f0, 0.6);
}

TEST(SceneParser, AnisotropicAndGltfMaterials) {
  Scene s = parseScene(JsonDocument::parse(R"({"camera": {}, "parts": [
    {"gltf": "a.gltf", "material": {"type": "anisotropic_conductor", "roughness_x": 0.05,
                                    "roughness_y": 0.4, "f0": 0.7, "tangent": [0, 2, 0]}},
    {"gltf": "b.gltf", "material": {"type": "anisotropic_conductor"}},
    {"gltf": "c.gltf", "material": {"type": "gltf"}}]})",
                                           "t.json")
                           .root());
  const auto* a = std::get_if<AnisotropicConductorMaterial>(&s.parts[0].material);
  ASSERT_NE(a, nullptr);
  EXPECT_DOUBLE_EQ(a->roughnessX, 0.05);
  EXPECT_DOUBLE_EQ(a->roughnessY, 0.4);
  EXPECT_DOUBLE_EQ(a->f0, 0.7);
  EXPECT_EQ(a->tangent, Eigen::Vector3d(0, 1, 0));  // normalised
  const auto* d = std::get_if<AnisotropicConductorMaterial>(&s.parts[1].material);
  ASSERT_NE(d, nullptr);
  EXPECT_DOUBLE_EQ(d->roughnessX, 0.1);
  EXPECT_DOUBLE_EQ(d->roughnessY, 0.3);
  EXPECT_EQ(d->tangent, Eigen::Vector3d(1, 0, 0));
  EXPECT_TRUE(std::holds_alternative<GltfMaterialRef>(s.parts[2].material));
  std::string e = errorOf(R"({"camera": {}, "parts": [{"gltf": "a", "material":
      {"type": "anisotropic_conductor", "tangent": [0, 0, 0]}}]})");
  EXPECT_NE(e.find("/parts/0/material/tangent"), std::string::npos) << e;
  e = errorOf(R"({"camera": {}, "parts": [{"gltf": "a", "material":
      {"type": "anisotropic_conductor", "roughness_y": 0}}]})");
  EXPECT_NE(e.find("/parts/0/material/roughness_y"), std::string::npos) << e;
  e = errorOf(R"({"camera": {}, "parts": [{"gltf": "a", "material":
      {"type": "gltf", "roughness": 0.2}}]})");
  EXPECT_NE(e.find("roughness"), std::string::npos) << e;
}

TEST(SceneParser, ErrorsNameFileFieldAndExpectation) {
  EXPECT_EQ(errorOf(kMinimal), "");
  std::string e = errorOf(R"({"camera": {"focal_lenght_mm": 16}, "parts": []})");
  EXPECT_NE(e.find("test.json"), std::string::npos) << e;
  EXPECT_NE(e.find("focal_lenght_mm"), std::string::npos) << e;
  e = errorOf(R"({"camera": {}, "projectors": [{"fill_factor": 0}], "parts": []})");
  EXPECT_NE(e.find("/projectors/0/fill_factor"), std::string::npos) << e;
  e = errorOf(R"({"camera": {"resolution": [10.5, 3]}, "parts": []})");
  EXPECT_NE(e.find("/camera/resolution"), std::string::npos) << e;
  e = errorOf(R"({"camera": {}, "parts": [{"gltf": "a", "material": {"type": "glass"}}]})");
  EXPECT_NE(e.find("/parts/0/material/type"), std::string::npos) << e;
  e = errorOf(R"({"camera": {}, "lamps": [{"radiance": 1, "power_w": 2}], "parts": []})");
  EXPECT_NE(e.find("/lamps/0"), std::string::npos) << e;
  e = errorOf(R"({"camera": {"pose": {"position": [0,0,1], "look_at": [0,0,1]}}, "parts": []})");
  EXPECT_NE(e.find("look_at"), std::string::npos) << e;
  e = errorOf(R"({"camera": {}, "parts": [], "projectors": [{"pattern": {"markers": [
      {"shape": "square", "size_px": 26, "center_px": [5, 5]}]}}]})");
  EXPECT_NE(e.find("/projectors/0/pattern/markers/0"), std::string::npos) << e;
  e = errorOf(R"({"camera": {}})");
  EXPECT_NE(e.find("parts"), std::string::npos) << e;
}

TEST(SceneParser, MarkerListAndLampPower) {
  Scene s = parseScene(JsonDocument::parse(R"({
    "camera": {}, "parts": [],
    "lamps": [{"size_m": [0.5, 0.2], "power_w": 3.14159265358979}],
    "projectors": [{"panel_px": [200, 100], "pattern": {"background": 0.1, "markers": [
      {"shape": "square", "size_px": 20, "center_px": [50, 50]},
      {"shape": "circle", "size_px": 30, "center_px": [150, 50], "id": 9}]}}]})",
                                           "t.json")
                           .root());
  EXPECT_NEAR(s.lamps[0].radiance, 1.0 / 0.1, 1e-9);  // P / (pi A)
  const ProjectorModel& p = s.projectors[0];
  EXPECT_EQ(p.markerIds.at<int>(50, 50), 0);
  EXPECT_EQ(p.markerIds.at<int>(50, 150), 9);
  EXPECT_EQ(p.markerIds.at<int>(5, 5), -1);
  EXPECT_FLOAT_EQ(p.panel.at<float>(5, 5), 0.1f);
  EXPECT_FLOAT_EQ(p.panel.at<float>(50, 50), 1.0f);
}

// docs/scene-format.md: power_lm / efficacy, 300 lm/W for white and 33.5 lm/W
// for blue; equal lumens give the documented watts (a blue projector needs ~9x
// the radiant flux of a white one for the same lumens).
TEST(SceneParser, ProjectorLumensBecomeDocumentedWatts) {
  auto projector = [](const std::string& fields) {
    return parseScene(
               JsonDocument::parse(
                   R"({"camera": {}, "parts": [], "projectors": [{)" + fields + R"(}]})", "lm.json")
                   .root())
        .projectors.at(0);
  };
  EXPECT_NEAR(projector(R"("power_lm": 600)").powerW, 2.0, 1e-12);
  EXPECT_NEAR(projector(R"("power_lm": 600, "color": "white")").powerW, 600.0 / 300.0, 1e-12);
  EXPECT_NEAR(projector(R"("power_lm": 600, "color": "blue")").powerW, 600.0 / 33.5, 1e-12);
  EXPECT_NEAR(projector(R"("color": "blue", "power_lm": 33.5)").powerW, 1.0, 1e-12);
  EXPECT_EQ(projector(R"("power_w": 0.25)").powerW, 0.25);
  std::string e =
      errorOf(R"({"camera": {}, "parts": [], "projectors": [{"power_w": 1, "power_lm": 300}]})");
  EXPECT_NE(e.find("/projectors/0"), std::string::npos) << e;
  EXPECT_NE(e.find("power_lm"), std::string::npos) << e;
  e = errorOf(R"({"camera": {}, "parts": [], "projectors": [{"power_lm": -1}]})");
  EXPECT_NE(e.find("/projectors/0/power_lm"), std::string::npos) << e;
}

}  // namespace
}  // namespace projmark
