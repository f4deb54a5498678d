#include "generator/dataset_spec.h"

#include <gtest/gtest.h>

#include <array>
#include <filesystem>

#include "core/atomic_file.h"
#include "core/error.h"

namespace projmark {
namespace {

std::string partFile() {
  auto p = std::filesystem::path(PROJMARK_TEST_OUTPUT_DIR) / "dataset_spec_test" / "part.gltf";
  writeFileAtomic(p, "{}");
  return p.string();
}

DatasetSpec parse(const std::string& text) {
  JsonDocument doc = JsonDocument::parse(text, "spec.json");
  return parseDatasetSpec(doc.root());
}

std::string errorOf(const std::string& text) {
  try {
    parse(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(DatasetSpec, DefaultsAndFields) {
  std::string part = partFile();
  DatasetSpec d = parse(R"({"name": "t", "marker": "circle", "effects": "reduced",
    "positives": {"count": 40, "part": ")" +
                        part + R"(", "tilt_deg": {"range": [0, 30]}},
    "negatives": {"count": 80, "parts": [")" +
                        part + R"("], "exposure_ms": {"values": [250, 350]}},
    "validation": [{"part": ")" +
                        part + R"(", "poses": 5, "tilt_deg": [0, 15]}]})");
  EXPECT_EQ(d.name, "t");
  EXPECT_EQ(d.marker.shape, MarkerShape::Circle);
  EXPECT_EQ(d.effects.preset, "reduced");
  EXPECT_EQ(d.sampleSize, cv::Size(100, 100));
  EXPECT_EQ(d.vecSize, cv::Size(24, 24));
  EXPECT_DOUBLE_EQ(d.primitiveToBackground, 2.0);
  EXPECT_EQ(d.positives.count, 40);
  ASSERT_TRUE(d.positives.tiltDeg.has_value());
  EXPECT_EQ(d.positives.tiltDeg->kind, Distribution::Kind::Uniform);
  EXPECT_DOUBLE_EQ(d.positives.tiltDeg->maxValue(), 30);
  EXPECT_EQ(d.negatives.exposureMs.values, (std::vector<double>{250, 350}));
  ASSERT_EQ(d.validation.size(), 1u);
  EXPECT_EQ(d.validation[0].frames(), 10);
  EXPECT_EQ(d.validation[0].exposureMs, std::vector<double>{250});
  EXPECT_EQ(d.positives.rotationDeg, (std::array<double, 2>{0, 0}));
  EXPECT_EQ(d.validation[0].rotationDeg, (std::array<double, 2>{0, 0}));
  EXPECT_DOUBLE_EQ(d.blackLevelRayRate, 0.125);
  EXPECT_DOUBLE_EQ(parse(R"({"marker": "square", "black_level_ray_rate": 1, "positives":
    {"count": 1, "part": ")" +
                         part + "\"}}")
                       .blackLevelRayRate,
                   1.0);
  EXPECT_TRUE(d.projectorFootprint);
  EXPECT_FALSE(parse(R"({"marker": "square", "projector_footprint": false, "positives":
    {"count": 1, "part": ")" +
                     part + "\"}}")
                   .projectorFootprint);
  const std::string e = errorOf(R"({"marker": "square", "projector_footprint": 1, "positives":
    {"count": 1, "part": ")" + part +
                                "\"}}");
  EXPECT_NE(e.find("/projector_footprint"), std::string::npos) << e;
  EXPECT_EQ(d.projectorLensPoints, 16);
  EXPECT_EQ(parse(R"({"marker": "square", "projector_lens_points": 1, "positives":
    {"count": 1, "part": ")" +
                  part + "\"}}")
                .projectorLensPoints,
            1);
  for (const char* points : {"0", "33", "2.5"}) {
    const std::string p =
        errorOf(std::string(R"({"marker": "square", "projector_lens_points": )") + points +
                R"(, "positives": {"count": 1, "part": ")" + part + "\"}}");
    EXPECT_NE(p.find("/projector_lens_points"), std::string::npos) << p;
  }
  EXPECT_EQ(d.lampSampling, LampSampling::Every);
  EXPECT_EQ(parse(R"({"marker": "square", "lamp_sampling": "one_by_intensity", "positives":
    {"count": 1, "part": ")" +
                  part + "\"}}")
                .lampSampling,
            LampSampling::OneByIntensity);
  const std::string l = errorOf(R"({"marker": "square", "lamp_sampling": "some", "positives":
    {"count": 1, "part": ")" + part +
                                "\"}}");
  EXPECT_NE(l.find("/lamp_sampling"), std::string::npos) << l;
  EXPECT_NE(l.find("one_by_intensity"), std::string::npos) << l;
}

TEST(DatasetSpec, RotationRangeForPositivesAndSessions) {
  std::string part = partFile();
  DatasetSpec d = parse(R"({"marker": "square", "positives": {"count": 4, "part": ")" + part +
                        R"(", "rotation_deg": [-30, 45]}, "test": [{"part": ")" + part +
                        R"(", "rotation_deg": [90, 90]}]})");
  EXPECT_EQ(d.positives.rotationDeg, (std::array<double, 2>{-30, 45}));
  EXPECT_EQ(d.test[0].rotationDeg, (std::array<double, 2>{90, 90}));
  std::string e = errorOf(R"({"marker": "square", "positives": {"count": 1, "part": ")" + part +
                          R"(", "rotation_deg": [45, 0]}})");
  EXPECT_NE(e.find("spec.json: /positives/rotation_deg"), std::string::npos) << e;
  EXPECT_NE(e.find("inverted"), std::string::npos) << e;
  e = errorOf(R"({"marker": "square", "validation": [{"part": ")" + part +
              R"(", "rotation_deg": [0, 400]}]})");
  EXPECT_NE(e.find("/validation/0/rotation_deg"), std::string::npos) << e;
  e = errorOf(R"({"marker": "square", "validation": [{"part": ")" + part +
              R"(", "rotation_deg": 30}]})");
  EXPECT_NE(e.find("/validation/0/rotation_deg"), std::string::npos) << e;
}

TEST(DatasetSpec, DistributionsSampleInsideTheirSupport) {
  Rng rng{7};
  Distribution u = Distribution::uniform(2, 3), c = Distribution::choice({1, 5});
  for (int i = 0; i < 100; ++i) {
    double a = u.sample(rng), b = c.sample(rng);
    EXPECT_GE(a, 2);
    EXPECT_LT(a, 3);
    EXPECT_TRUE(b == 1 || b == 5);
  }
  EXPECT_DOUBLE_EQ(Distribution::fixed(4).sample(rng), 4);
}

TEST(DatasetSpec, BadSpecsNameTheFieldAndWhatWasExpected) {
  std::string part = partFile();
  std::string e =
      errorOf(R"({"marker": "hexagon", "positives": {"count": 1, "part": ")" + part + "\"}}");
  EXPECT_NE(e.find("hexagon"), std::string::npos) << e;
  e = errorOf(R"({"marker": "square", "positives": {"count": -5}})");
  EXPECT_NE(e.find("spec.json: /positives/count"), std::string::npos) << e;
  e = errorOf(R"({"marker": "square", "positives": {"count": 1, "part": ")" + part +
              R"(", "tilt_deg": {"range": [30, 0]}}})");
  EXPECT_NE(e.find("/positives/tilt_deg/range"), std::string::npos) << e;
  EXPECT_NE(e.find("inverted"), std::string::npos) << e;
  e = errorOf(R"({"marker": "square", "positivs": {"count": 1}})");
  EXPECT_NE(e.find("/positivs"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown field"), std::string::npos) << e;
  e = errorOf(R"({"marker": "square", "positives": {"count": 3, "part": "no_such_part"}})");
  EXPECT_NE(e.find("/positives/part"), std::string::npos) << e;
  EXPECT_NE(e.find("no_such_part"), std::string::npos) << e;
  e = errorOf(R"({"marker": "square"})");
  EXPECT_NE(e.find("asks for nothing"), std::string::npos) << e;
  e = errorOf(R"({"marker": "square", "test": [{"part": ")" + part + R"(", "sensor": "webcam"}]})");
  EXPECT_NE(e.find("/test/0/sensor"), std::string::npos) << e;
  e = errorOf(R"({"marker": "square", "positives": {"count": 1, "part": ")" + part +
              R"(", "marker_size_px": {"range": [0, 30]}}})");
  EXPECT_NE(e.find("/positives/marker_size_px"), std::string::npos) << e;
  const DatasetSpec sized = parse(R"({"marker": "square", "positives": {"count": 1, "part": ")" +
                                  part + R"(", "marker_size_px": {"range": [16, 40]}}})");
  ASSERT_TRUE(sized.positives.markerSizePx);
  EXPECT_EQ(sized.positives.markerSizePx->maxValue(), 40);
  EXPECT_FALSE(parse(R"({"marker": "square", "positives": {"count": 1, "part": ")" + part + "\"}}")
                   .positives.markerSizePx);
  for (const char* rate : {"0", "1.5"}) {
    e = errorOf(std::string(R"({"marker": "square", "black_level_ray_rate": )") + rate +
                R"(, "positives": {"count": 1, "part": ")" + part + "\"}}");
    EXPECT_NE(e.find("/black_level_ray_rate"), std::string::npos) << e;
  }
}

TEST(DatasetSpec, CentredNegativeCrops) {
  const std::string part = partFile();
  const std::string head =
      R"({"marker": "square", "negatives": {"count": 4, "parts": [")" + part + R"("])";
  DatasetSpec d = parse(head + "}}");
  EXPECT_EQ(d.negatives.centredCrops, 0);
  EXPECT_EQ(d.negatives.centredSidePx[0], 6);
  EXPECT_EQ(d.negatives.centredSidePx[1], 40);
  EXPECT_EQ(d.negatives.centredMinScore, 0.5);
  d = parse(head + R"(, "centred_crops": 12, "centred_side_px": [8, 30], "centred_min_score": 1})" +
            "}");
  EXPECT_EQ(d.negatives.centredCrops, 12);
  EXPECT_EQ(d.negatives.centredSidePx[0], 8);
  EXPECT_EQ(d.negatives.centredSidePx[1], 30);
  EXPECT_EQ(d.negatives.centredMinScore, 1);
  std::string e = errorOf(head + R"(, "centred_side_px": [30, 8]}})");
  EXPECT_NE(e.find("spec.json: /negatives/centred_side_px: inverted range"), std::string::npos)
      << e;
  e = errorOf(head + R"(, "centred_crops": -1}})");
  EXPECT_NE(e.find("/negatives/centred_crops"), std::string::npos) << e;
  e = errorOf(head + R"(, "centred_side_px": [1, 8]}})");
  EXPECT_NE(e.find("/negatives/centred_side_px"), std::string::npos) << e;
}

TEST(DatasetSpec, LineDistractors) {
  const std::string part = partFile();
  const std::string head =
      R"({"marker": "cross", "negatives": {"count": 4, "parts": [")" + part + R"("]})";
  DatasetSpec d = parse(head + "}");
  EXPECT_FALSE(d.distractors.any());
  EXPECT_EQ(d.distractors.lines.maxValue(), 0);
  EXPECT_EQ(d.distractors.linePairFraction, 0.8);
  d = parse(head +
            R"(, "distractors": {"lines": {"range": [4, 12]}, "line_length": {"range": [2, 3]},
                       "line_width": 0.2, "line_level": 0.9, "line_pair_fraction": 0.5}})");
  EXPECT_TRUE(d.distractors.any());
  EXPECT_EQ(d.distractors.lines.minValue(), 4);
  EXPECT_EQ(d.distractors.lines.maxValue(), 12);
  EXPECT_EQ(d.distractors.lineLength.maxValue(), 3);
  EXPECT_EQ(d.distractors.lineWidth.minValue(), 0.2);
  EXPECT_EQ(d.distractors.lineLevel.minValue(), 0.9);
  EXPECT_EQ(d.distractors.linePairFraction, 0.5);
  std::string e = errorOf(head + R"(, "distractors": {"lines": -1}})");
  EXPECT_NE(e.find("spec.json: /distractors/lines"), std::string::npos) << e;
  e = errorOf(head + R"(, "distractors": {"line_pair_fraction": 1.5}})");
  EXPECT_NE(e.find("spec.json: /distractors/line_pair_fraction"), std::string::npos) << e;
  e = errorOf(head + R"(, "distractors": {"line_width": 0}})");
  EXPECT_NE(e.find("spec.json: /distractors/line_width"), std::string::npos) << e;
}

TEST(DatasetSpec, CheckerboardFringes) {
  const std::string part = partFile();
  const std::string head =
      R"({"marker": "square", "negatives": {"count": 4, "parts": [")" + part + R"("]})";
  DatasetSpec d = parse(head + "}");
  EXPECT_EQ(d.distractors.fringeCheckerFraction, 0);
  EXPECT_EQ(d.distractors.checkerSquare.minValue(), 0.5);
  EXPECT_EQ(d.distractors.checkerSquare.maxValue(), 2);
  d = parse(head + R"(, "distractors": {"fringe_fraction": 0.3, "fringe_checker_fraction": 0.5,
                       "checker_square": {"range": [0.8, 1.5]}}})");
  EXPECT_EQ(d.distractors.fringeCheckerFraction, 0.5);
  EXPECT_EQ(d.distractors.checkerSquare.minValue(), 0.8);
  std::string e = errorOf(head + R"(, "distractors": {"fringe_checker_fraction": -0.1}})");
  EXPECT_NE(e.find("spec.json: /distractors/fringe_checker_fraction"), std::string::npos) << e;
  e = errorOf(head + R"(, "distractors": {"checker_square": 0}})");
  EXPECT_NE(e.find("spec.json: /distractors/checker_square"), std::string::npos) << e;
}

TEST(DatasetSpec, AdaptiveSampling) {
  const std::string part = partFile();
  auto spec = [&](const std::string& extra) {
    return R"({"marker": "square", "positives": {"count": 4, "part": ")" + part + R"("})" + extra +
           "}";
  };
  EXPECT_EQ(parse(spec("")).adaptive.minSpp, 0);
  DatasetSpec on = parse(spec(R"(, "spp": 16, "adaptive": {"min_spp": 4, "tolerance": 0.3})"));
  EXPECT_EQ(on.adaptive.minSpp, 4);
  EXPECT_DOUBLE_EQ(on.adaptive.tolerance, 0.3);
  const std::string tooMany = errorOf(spec(R"(, "spp": 8, "adaptive": {"min_spp": 12})"));
  EXPECT_NE(tooMany.find("spec.json: /adaptive/min_spp: expected 0 (off) or at most spp (8)"),
            std::string::npos)
      << tooMany;
  EXPECT_NE(errorOf(spec(R"(, "adaptive": {"tolerance": 0})")).find("/adaptive/tolerance"),
            std::string::npos);
  EXPECT_NE(errorOf(spec(R"(, "adaptive": {"min_spp": 4, "tol": 1})")).find("/adaptive"),
            std::string::npos);
  EXPECT_EQ(on.adaptive.criterion, AdaptiveCriterion::SampleVariance);
  DatasetSpec halves = parse(spec(R"(, "adaptive": {"min_spp": 8, "criterion": "net_halves"})"));
  EXPECT_EQ(halves.adaptive.criterion, AdaptiveCriterion::NetHalves);
  EXPECT_NE(errorOf(spec(R"(, "adaptive": {"min_spp": 8, "criterion": "halves"})"))
                .find("/adaptive/criterion"),
            std::string::npos);
  EXPECT_NE(errorOf(spec(R"(, "adaptive": {"min_spp": 3, "criterion": "net_halves"})"))
                .find("/adaptive/min_spp: expected an even number"),
            std::string::npos);
  // Marker pixels' own tolerance and most samples (0: the others').
  EXPECT_EQ(on.adaptive.markerTolerance, 0);
  EXPECT_EQ(on.adaptive.markerSpp, 0);
  DatasetSpec markers = parse(spec(
      R"(, "spp": 16, "adaptive": {"min_spp": 8, "marker_tolerance": 0.25, "marker_spp": 128})"));
  EXPECT_DOUBLE_EQ(markers.adaptive.markerTolerance, 0.25);
  EXPECT_EQ(markers.adaptive.markerSpp, 128);
  const std::string fewer = errorOf(spec(R"(, "spp": 16, "adaptive": {"marker_spp": 8})"));
  EXPECT_NE(fewer.find("spec.json: /adaptive/marker_spp: expected at least spp (16)"),
            std::string::npos)
      << fewer;
  EXPECT_NE(
      errorOf(spec(R"(, "adaptive": {"marker_tolerance": 0})")).find("/adaptive/marker_tolerance"),
      std::string::npos);
}

}  // namespace
}  // namespace projmark
