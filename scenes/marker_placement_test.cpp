#include "scenes/marker_placement.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace projmark {
namespace {

std::string errorOf(const std::string& json) {
  try {
    parseMarkerPlacement(JsonDocument::parse(json, "p.json").root());
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(MarkerPlacement, ParsesAutomaticAndExplicitPlacements) {
  auto a = parseMarkerPlacement(
      JsonDocument::parse(
          R"({"marker": {"shape": "circle", "size_px": 30}, "count": 12, "min_spacing_m": 0.08,
          "planarity_tolerance_m": 0.0005, "parts": ["door_inner"], "seed": 7})",
          "p.json")
          .root());
  EXPECT_EQ(a.marker.shape, MarkerShape::Circle);
  EXPECT_DOUBLE_EQ(a.marker.sizePx, 30);
  EXPECT_EQ(a.count, 12);
  EXPECT_DOUBLE_EQ(a.minSpacingM, 0.08);
  EXPECT_DOUBLE_EQ(a.planarityToleranceM, 0.0005);
  ASSERT_EQ(a.parts.size(), 1u);
  EXPECT_EQ(a.parts[0], "door_inner");
  EXPECT_EQ(a.seed, 7u);
  EXPECT_TRUE(a.targets.empty());
  auto b = parseMarkerPlacement(
      JsonDocument::parse(
          R"({"targets": [{"position_m": [0.1, 0.0, 0.0], "part": "plate"}, {"position_m": [0, 0.1, 0]}]})",
          "p.json")
          .root());
  ASSERT_EQ(b.targets.size(), 2u);
  EXPECT_EQ(b.count, 2);
  EXPECT_EQ(b.targets[0].part, "plate");
  EXPECT_TRUE(b.targets[1].part.empty());
  EXPECT_DOUBLE_EQ(b.targets[1].position.y(), 0.1);
}

TEST(MarkerPlacement, ErrorsNameFileAndPath) {
  std::string e = errorOf(R"({"count": 0})");
  EXPECT_NE(e.find("p.json: /count"), std::string::npos) << e;
  e = errorOf(R"({"count": 3, "targets": [{"position_m": [0, 0, 0]}]})");
  EXPECT_NE(e.find("not both"), std::string::npos) << e;
  e = errorOf(R"({"targets": [{"position_m": [0, 0]}]})");
  EXPECT_NE(e.find("/targets/0/position_m"), std::string::npos) << e;
  e = errorOf(R"({"planarity_tolerance_mm": 0.3})");
  EXPECT_NE(e.find("planarity_tolerance_mm"), std::string::npos) << e;
  e = errorOf(R"({"marker": {"shape": "hexagon"}})");
  EXPECT_NE(e.find("/marker/shape"), std::string::npos) << e;
  e = errorOf(R"({"max_incidence_deg": 120})");
  EXPECT_NE(e.find("/max_incidence_deg"), std::string::npos) << e;
}

}  // namespace
}  // namespace projmark
