// Objects on the surfaces in view (generator/clutter.h): absent when off or
// for other sets (same bytes as a spec without them), present where the
// record puts them (the rendered frame changes there, the camera ray there
// hits the object), clear of every labelled marker (the labels equal those
// of the frame without clutter), the same bytes for a seed, and spec errors
// that name the field.
#include "generator/clutter.h"

#include <set>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/json_reader.h"
#include "generator/frame_render.h"
#include "renderer/projection.h"

namespace projmark {
namespace {

void writeDebug(const std::string& name, const cv::Mat& img) {
  cv::imwrite(std::string(PROJMARK_TEST_OUTPUT_DIR) + "/clutter_" + name + ".png", img);
}

DatasetSpec clutterSpec(const std::string& extra) {
  std::string text = R"({"name": "clutter", "marker": {"shape": "square", "size_px": 26}, "spp": 4,
    "positives": {"count": 4, "part": "plate", "markers_per_frame": 4, "resolution_scale": 0.15},
    "negatives": {"count": 20, "parts": ["door_inside"], "resolution_scale": 0.08,
                  "lit_fraction": 1, "lit_level": 0.3},
    "validation": [{"part": "door_outside", "poses": 2, "exposure_ms": [250], "tilt_deg": [0],
                    "markers_per_frame": 8, "resolution_scale": 0.1}])" +
                     extra + "}";
  JsonDocument doc =
      JsonDocument::parse(text, std::string(PROJMARK_SOURCE_DIR) + "/scenes/datasets/clutter.json");
  return parseDatasetSpec(doc.root());
}

RenderedFrame frameOf(const DatasetSpec& spec, const WorkItem& item, PartCache& parts) {
  return renderFrame(spec, planFrame(spec, item, 5, parts), {});
}

TEST(Clutter, OffOrForOtherSetsGivesTheBytesOfASpecWithoutIt) {
  PartCache parts;
  const DatasetSpec none = clutterSpec("");
  const DatasetSpec other = clutterSpec(R"(, "clutter": {"sets": ["validation"], "objects": 6})");
  const WorkItem neg{SetKind::Negatives, 0, 1}, pos{SetKind::Positives, 0, 0};
  for (const WorkItem& w : {neg, pos}) {
    const RenderedFrame a = frameOf(none, w, parts), b = frameOf(other, w, parts);
    EXPECT_EQ(cv::norm(a.output, b.output, cv::NORM_INF), 0) << setName(w.set);
    EXPECT_EQ(a.parameters, b.parameters) << setName(w.set);
    EXPECT_FALSE(b.parameters.contains("clutter"));
  }
  // Positives stay clean by default.
  const DatasetSpec on = clutterSpec(R"(, "clutter": {"objects": 6})");
  EXPECT_FALSE(planFrame(on, pos, 5, parts).parameters.contains("clutter"));
}

TEST(Clutter, ObjectsStandWhereTheRecordSaysAndChangeTheFrameThere) {
  PartCache parts;
  const DatasetSpec none = clutterSpec("");
  const DatasetSpec on =
      clutterSpec(R"(, "clutter": {"objects": 8, "size_mm": {"range": [30, 60]}})");
  const WorkItem w{SetKind::Negatives, 0, 1};
  const FrameRecipe r = planFrame(on, w, 5, parts);
  ASSERT_TRUE(r.sceneGeometry);
  const nlohmann::json& rec = r.parameters.at("clutter");
  ASSERT_GE(rec.size(), 6u) << rec.dump();
  ASSERT_EQ(r.scene.parts.size(), 1 + rec.size());
  const CameraModel& cam = r.scene.camera;
  const Eigen::Vector3d camPos = cam.worldFromCamera.translation();
  const RenderedFrame a = frameOf(none, w, parts), b = renderFrame(on, r, {});
  cv::Mat diff;
  cv::absdiff(a.output, b.output, diff);
  writeDebug("negative_without", a.output);
  writeDebug("negative_with", b.output);
  double fullScale = 0;
  cv::minMaxLoc(a.output, nullptr, &fullScale);
  int seen = 0;
  for (std::size_t i = 0; i < rec.size(); ++i) {
    const Eigen::Vector3d p(rec[i]["position_m"][0], rec[i]["position_m"][1],
                            rec[i]["position_m"][2]);
    const Eigen::Vector3d n(rec[i]["normal"][0], rec[i]["normal"][1], rec[i]["normal"][2]);
    const double height = rec[i]["size_mm"][2].get<double>() * 1e-3;
    // The top face's centre: seen by the camera (the first hit along its ray
    // is object i) and, in the image, where the frame changed.
    const Eigen::Vector3d top = p + 0.5 * height * n;
    auto px = projectToImage(cam, top);
    ASSERT_TRUE(px);
    const auto hit = r.geometry().intersect(cameraRay(cam, *px));
    ASSERT_TRUE(hit);
    if (hit->part != static_cast<int>(1 + i)) continue;  // behind a later object
    EXPECT_LT((hit->position - top).norm(), 0.02) << i;
    EXPECT_GT((top - camPos).dot(n), -1.0);
    const cv::Rect around(static_cast<int>(px->x()) - 2, static_cast<int>(px->y()) - 2, 5, 5);
    const cv::Rect in = around & cv::Rect(0, 0, diff.cols, diff.rows);
    double changed = 0, darkest = 0, lit = 0;
    cv::minMaxLoc(diff(in), nullptr, &changed);
    cv::minMaxLoc(b.output(in), &darkest, &lit);
    // In the dark or in the saturated highlight: the same with or without it.
    if (lit == 0 || darkest == fullScale) continue;
    ++seen;
    EXPECT_GT(changed, 0) << "object " << i << " at " << px->transpose();
  }
  EXPECT_GE(seen, 4);  // seen and lit
  // Same seed, same bytes.
  const RenderedFrame again = frameOf(on, w, parts);
  EXPECT_EQ(cv::norm(again.output, b.output, cv::NORM_INF), 0);
  EXPECT_EQ(again.parameters, b.parameters);
}

// Labels with print: the same objects in the same places as without it, an
// ink part on each printed label, and the labels' faces no longer plain.
TEST(Clutter, PrintedLabelsCarryContrastingInk) {
  PartCache parts;
  const std::string labels =
      R"(, "clutter": {"objects": 12, "label_fraction": 1, "cylinder_fraction": 0,
                       "size_mm": {"range": [60, 120]}, "aspect": {"range": [0.6, 1]},
                       "print_fraction": )";
  const DatasetSpec plain = clutterSpec(labels + "0}"), printed = clutterSpec(labels + "1}");
  const WorkItem w{SetKind::Negatives, 0, 1};
  const FrameRecipe a = planFrame(plain, w, 5, parts), b = planFrame(printed, w, 5, parts);
  const nlohmann::json &ra = a.parameters.at("clutter"), &rb = b.parameters.at("clutter");
  ASSERT_EQ(ra.size(), rb.size());
  ASSERT_GE(ra.size(), 6u);
  std::set<std::string> kinds;
  for (std::size_t i = 0; i < ra.size(); ++i) {
    nlohmann::json e = rb[i];
    ASSERT_TRUE(e.contains("print")) << e.dump();
    kinds.insert(e["print"]["kind"].get<std::string>());
    EXPECT_GT(e["print"]["marks"].get<int>(), 0);
    // Ink that contrasts with its label.
    const double label = e["material"]["albedo"], ink = e["print"]["albedo"];
    EXPECT_GT(std::abs(label - ink), label > 0.45 ? 0.35 : 0.15) << e.dump();
    e.erase("print");
    EXPECT_EQ(e, ra[i]) << "object " << i << " moved";
  }
  EXPECT_GE(kinds.size(), 3u);
  EXPECT_EQ(b.scene.parts.size(), a.scene.parts.size() + ra.size());
  // Where the camera sees a label's centre, the printed frame has more
  // contrast around it than the plain one.
  const RenderedFrame fa = renderFrame(plain, a, {}), fb = renderFrame(printed, b, {});
  writeDebug("printed_labels", fb.output);
  int compared = 0, busier = 0;
  for (const auto& e : ra) {
    const Eigen::Vector3d p(e["position_m"][0], e["position_m"][1], e["position_m"][2]);
    auto px = projectToImage(a.scene.camera, p);
    if (!px) continue;
    const cv::Rect box =
        cv::Rect(static_cast<int>(px->x()) - 4, static_cast<int>(px->y()) - 4, 9, 9) &
        cv::Rect(0, 0, fa.output.cols, fa.output.rows);
    if (box.area() < 81) continue;
    cv::Scalar ma, sa, mb, sb;
    cv::meanStdDev(fa.output(box), ma, sa);
    cv::meanStdDev(fb.output(box), mb, sb);
    if (ma[0] == 0 && mb[0] == 0) continue;  // in the dark
    ++compared;
    busier += sb[0] > sa[0];
  }
  EXPECT_GE(compared, 4);
  EXPECT_GE(busier, compared * 2 / 3) << busier << " of " << compared;
}

TEST(Clutter, ValidationObjectsKeepClearOfEveryLabel) {
  PartCache parts;
  const DatasetSpec none = clutterSpec("");
  const DatasetSpec on = clutterSpec(R"(, "clutter": {"objects": 30})");
  for (int pose = 0; pose < 2; ++pose) {
    const WorkItem w{SetKind::Validation, pose, pose, 0, pose, 250.0, 0.0};
    const FrameRecipe r = planFrame(on, w, 5, parts);
    ASSERT_GT(r.parameters.at("clutter").size(), 5u);
    const RenderedFrame a = frameOf(none, w, parts), b = renderFrame(on, r, {});
    ASSERT_FALSE(a.labels.empty());
    ASSERT_EQ(a.labels.size(), b.labels.size()) << "pose " << pose;
    for (std::size_t k = 0; k < a.labels.size(); ++k) {
      EXPECT_EQ(a.labels[k].region.id, b.labels[k].region.id);
      EXPECT_EQ(a.labels[k].region.box, b.labels[k].region.box) << "pose " << pose;
    }
    if (pose == 0) writeDebug("validation", b.output);
  }
}

TEST(Clutter, SpecErrorsNameTheField) {
  auto failure = [](const std::string& clutter) {
    try {
      clutterSpec(", \"clutter\": " + clutter);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(failure(R"({"objects": -1})").find("/clutter/objects"), std::string::npos);
  EXPECT_NE(failure(R"({"label_fraction": 0.7, "cylinder_fraction": 0.5})")
                .find("/clutter/cylinder_fraction"),
            std::string::npos);
  EXPECT_NE(failure(R"({"sets": ["training"]})").find("/clutter/sets/0"), std::string::npos);
  EXPECT_NE(failure(R"({"object": 3})").find("/clutter/object"), std::string::npos);
}

}  // namespace
}  // namespace projmark
