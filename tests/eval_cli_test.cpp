// End-to-end: `projmark detect` and `projmark eval` run as programs on a drawn
// COCO set whose answers are known, with a real (hand-written) OpenCV cascade.
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace fs = std::filesystem;

#include "cli_support.h"

namespace {

using pmtest::CmdResult;
using pmtest::slurp;

const fs::path kCascade = fs::path(PROJMARK_SOURCE_DIR) / "eval/testdata/center_surround_24.xml";
const fs::path kOut = fs::path(PROJMARK_TEST_OUTPUT_DIR) / "eval_e2e";

CmdResult projmark(const std::string& args) {
  return pmtest::runProjmark(args, kOut);
}

nlohmann::json loadJson(const fs::path& p) {
  return nlohmann::json::parse(slurp(p));
}

cv::Mat frame() {
  cv::Mat img(240, 360, CV_8U, cv::Scalar(30));
  return img;
}

void square(cv::Mat& img, cv::Rect r, int v) {
  cv::rectangle(img, r, cv::Scalar(v), cv::FILLED);
}

// Image 1 (tilt 0, zeiss): two labeled squares (normal)               -> TP 2
// Image 2 (tilt 10, dslr): a labeled square (overexposed)            -> TP 1
//          a label where nothing was drawn (underexposed)            -> FN 1
//          a drawn square labeled excluded                           -> ignored
// Image 3 (tilt 10, zeiss): a drawn square nobody labeled            -> FP 1
fs::path writeDataset() {
  fs::path dir = kOut / "set";
  fs::remove_all(dir);
  fs::create_directories(dir / "test");
  cv::Mat a = frame(), b = frame(), c = frame();
  square(a, {60, 80, 40, 40}, 220);
  square(a, {230, 60, 30, 30}, 200);
  square(b, {50, 50, 36, 36}, 250);
  square(b, {250, 150, 32, 32}, 210);
  square(c, {150, 100, 40, 40}, 220);
  cv::imwrite((dir / "test/000001.png").string(), a);
  cv::imwrite((dir / "test/000002.png").string(), b);
  cv::imwrite((dir / "test/000003.png").string(), c);
  nlohmann::json j = nlohmann::json::parse(R"({
    "info": {"description": "eval e2e"},
    "categories": [{"id": 1, "name": "square"}],
    "images": [
      {"id": 1, "file_name": "test/000001.png", "width": 360, "height": 240,
       "attributes": {"tilt_deg": 0, "sensor": "zeiss", "part": "plate"}},
      {"id": 2, "file_name": "test/000002.png", "width": 360, "height": 240,
       "attributes": {"tilt_deg": 10, "sensor": "dslr", "part": "plate"}},
      {"id": 3, "file_name": "test/000003.png", "width": 360, "height": 240,
       "attributes": {"tilt_deg": 10, "sensor": "zeiss", "part": "plate"}}],
    "annotations": [
      {"id": 1, "image_id": 1, "category_id": 1, "bbox": [60, 80, 40, 40], "area": 1600, "iscrowd": 0,
       "attributes": {"exposure": "normal"}},
      {"id": 2, "image_id": 1, "category_id": 1, "bbox": [230, 60, 30, 30], "area": 900, "iscrowd": 0,
       "attributes": {"exposure": "normal"}},
      {"id": 3, "image_id": 2, "category_id": 1, "bbox": [50, 50, 36, 36], "area": 1296, "iscrowd": 0,
       "attributes": {"exposure": "overexposed"}},
      {"id": 4, "image_id": 2, "category_id": 1, "bbox": [150, 60, 30, 30], "area": 900, "iscrowd": 0,
       "attributes": {"exposure": "underexposed"}},
      {"id": 5, "image_id": 2, "category_id": 1, "bbox": [250, 150, 32, 32], "area": 1024, "iscrowd": 0,
       "attributes": {"exposure": "excluded"}}]
  })");
  std::ofstream(dir / "annotations.json") << j.dump(2);
  return dir / "annotations.json";
}

void expectKnownAnswers(const nlohmann::json& m) {
  EXPECT_EQ(m["images"], 3);
  EXPECT_EQ(m["overall"]["tp"], 3);
  EXPECT_EQ(m["overall"]["fp"], 1);
  EXPECT_EQ(m["overall"]["fn"], 1);
  EXPECT_EQ(m["overall"]["ignored"], 1);
  EXPECT_DOUBLE_EQ(m["overall"]["recall"].get<double>(), 0.75);
  EXPECT_DOUBLE_EQ(m["overall"]["precision"].get<double>(), 0.75);
  EXPECT_DOUBLE_EQ(m["overall"]["f1"].get<double>(), 0.75);
  EXPECT_EQ(m["false_positives"]["background"], 1);
  EXPECT_EQ(m["excluded_markers"], 1);
  EXPECT_EQ(m["by_exposure"][0]["exposure"], "underexposed");
  EXPECT_EQ(m["by_exposure"][0]["fn"], 1);
  EXPECT_EQ(m["by_exposure"][1]["tp"], 2);
  EXPECT_EQ(m["by_exposure"][2]["tp"], 1);
  EXPECT_EQ(m["by_attribute"]["sensor"][0]["value"], "dslr");
  EXPECT_DOUBLE_EQ(m["by_attribute"]["sensor"][0]["recall"].get<double>(), 0.5);
  EXPECT_EQ(m["by_attribute"]["tilt_deg"][1]["value"], 10);
  EXPECT_EQ(m["by_attribute"]["tilt_deg"][1]["fp"], 1);
}

TEST(EvalE2E, DetectThenEvalGivesTheKnownAnswers) {
  fs::path ann = writeDataset();
  fs::path det = kOut / "detect";
  fs::remove_all(det);
  CmdResult r = projmark("detect --cascade " + kCascade.string() + " --coco " + ann.string() +
                         " -o " + det.string());
  ASSERT_EQ(r.code, 0) << r.err;
  nlohmann::json d = loadJson(det / "detections.json");
  ASSERT_TRUE(d.is_array());
  EXPECT_GE(d.size(), 4u);
  EXPECT_TRUE(fs::exists(det / "overlays/test_000001.png"));

  fs::path ev = kOut / "eval";
  fs::remove_all(ev);
  r = projmark("eval --detections " + (det / "detections.json").string() + " --coco " +
               ann.string() + " -o " + ev.string() + " --overlays all --feature-extraction");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("recall 75.0 %"), std::string::npos) << r.out;
  nlohmann::json m = loadJson(ev / "metrics.json");
  expectKnownAnswers(m);
  for (const char* f :
       {"metrics.csv", "metrics.md", "recall_by_exposure.png", "recall_by_exposure.csv",
        "recall_by_tilt_deg.png", "recall_by_sensor.png", "recall_by_part.png",
        "feature_extraction.csv", "feature_extraction.md", "overlays/test_000002.png"})
    EXPECT_TRUE(fs::exists(ev / f)) << f;
  // The plot's numbers are metrics.json's.
  std::istringstream csv(slurp(ev / "recall_by_sensor.csv"));
  std::string header, dslr;
  std::getline(csv, header);
  std::getline(csv, dslr);
  EXPECT_EQ(header, "sensor,tp,fn,recall");
  EXPECT_EQ(dslr, "dslr,1,1,0.5");
  // Overlays mark the miss in red: the unlabeled-drawn FN box of image 2.
  cv::Mat ov = cv::imread((ev / "overlays/test_000002.png").string());
  ASSERT_FALSE(ov.empty());
  EXPECT_EQ(ov.at<cv::Vec3b>(60, 160), cv::Vec3b(0, 0, 255));
  // Feature extraction: the drawn squares are clean steps, local Otsu is exact.
  nlohmann::json fe = loadJson(ev / "feature_extraction.json");
  EXPECT_EQ(fe["overall"]["regions"], 3);
  EXPECT_GT(fe["overall"]["iou_otsu_local"].get<double>(), 0.95);

  // Running the cascade inside eval gives the same metrics.
  fs::path ev2 = kOut / "eval_cascade";
  fs::remove_all(ev2);
  r = projmark("eval --cascade " + kCascade.string() + " --coco " + ann.string() + " -o " +
               ev2.string() + " --overlays none");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json m2 = loadJson(ev2 / "metrics.json");
  expectKnownAnswers(m2);
  EXPECT_EQ(slurp(ev2 / "detections.json"), slurp(det / "detections.json"));
  // A Haar cascade run here measures every scored marker's window contrast:
  // the drawn squares stand far above the gate; the missed marker, labeled
  // where nothing is drawn, is a flat window the detector never evaluates.
  std::int64_t measured = 0;
  for (const auto& row : m2["by_window_contrast"]) {
    measured += row["markers"].get<std::int64_t>();
    EXPECT_EQ(row["below_haar_variance_gate"].get<bool>(), row["min_std"] == 0) << row.dump();
  }
  EXPECT_EQ(measured, 4);
  EXPECT_EQ(m2["by_window_contrast"][0]["fn"], 1);
  EXPECT_NE(r.out.find("window contrast: 1 of 4 markers at or below the Haar detector's variance "
                       "gate (std <= 10 grey levels); recall of the rest 100.0 %"),
            std::string::npos)
      << r.out;
  EXPECT_TRUE(fs::exists(ev2 / "recall_by_window_contrast.png"));
  // From a results file there is no window to measure.
  EXPECT_FALSE(loadJson(ev / "metrics.json").contains("by_window_contrast"));

  // IoU matching rejects the loose 2:1 windows the paper's rule accepts.
  fs::path ev3 = kOut / "eval_iou";
  r = projmark("eval --detections " + (det / "detections.json").string() + " --coco " +
               ann.string() + " -o " + ev3.string() + " --overlays none --match iou --iou 0.5");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(loadJson(ev3 / "metrics.json")["overall"]["tp"], 0);
}

// --stages and --depth-curve on a cascade whose second stage rejects every
// window: cut to one stage it gives the known answers, whole it finds
// nothing, and the depth curve holds both, its numbers those of the runs.
TEST(EvalE2E, DepthCurveScoresTheCascadeCutToEachDepth) {
  const fs::path ann = writeDataset();
  const fs::path two = kCascade.parent_path() / "center_surround_then_reject_24.xml";
  const fs::path ev = kOut / "eval_depth";
  fs::remove_all(ev);
  CmdResult r = projmark("eval --cascade " + two.string() + " --coco " + ann.string() + " -o " +
                         ev.string() + " --overlays none --depth-curve");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json whole = loadJson(ev / "metrics.json");
  EXPECT_EQ(whole["overall"]["tp"], 0);
  EXPECT_EQ(whole["overall"]["fp"], 0);
  EXPECT_EQ(whole["overall"]["fn"], 4);
  std::istringstream csv(slurp(ev / "depth_curve.csv"));
  std::string header, one, both, extra;
  std::getline(csv, header);
  std::getline(csv, one);
  std::getline(csv, both);
  EXPECT_FALSE(std::getline(csv, extra));
  EXPECT_EQ(header, "stages,tp,fp,fn,recall,precision,f1,fp_per_mpix");
  // 1 false positive on three 360 x 240 images (0.2592 MPix).
  const std::string prefix = "1,3,1,1,0.75,0.75,0.75,";
  ASSERT_EQ(one.substr(0, prefix.size()), prefix) << one;
  EXPECT_NEAR(std::stod(one.substr(prefix.size())), 1 / 0.2592, 1e-9) << one;
  EXPECT_EQ(both, "2,0,0,4,0,,0,0");  // no proposal: precision undefined, F1 0
  EXPECT_TRUE(fs::exists(ev / "depth_curve.png"));
  EXPECT_NE(
      slurp(ev / "depth_curve.md").find("| 1 | 3 | 1 | 1 | 75.0 % | 75.0 % | 75.0 % | 3.86 |"),
      std::string::npos);

  const fs::path cut = kOut / "eval_stages_1";
  fs::remove_all(cut);
  r = projmark("eval --cascade " + two.string() + " --coco " + ann.string() + " -o " +
               cut.string() + " --overlays none --stages 1");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json m = loadJson(cut / "metrics.json");
  expectKnownAnswers(m);
  EXPECT_EQ(m["run"]["stages"], 1);

  r = projmark("eval --cascade " + two.string() + " --coco " + ann.string() + " -o " +
               cut.string() + " --stages 3");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("center_surround_then_reject_24.xml"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("at most the cascade's 2 stages"), std::string::npos) << r.err;
  r = projmark("eval --detections " + (cut / "detections.json").string() + " --coco " +
               ann.string() + " -o " + cut.string() + " --depth-curve");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--depth-curve"), std::string::npos) << r.err;
}

TEST(EvalE2E, DetectOnPlainImageFiles) {
  fs::path ann = writeDataset();
  fs::path det = kOut / "detect_files";
  fs::remove_all(det);
  CmdResult r = projmark("detect --cascade " + kCascade.string() + " " +
                         (ann.parent_path() / "test/000001.png").string() + " " +
                         (ann.parent_path() / "test/000003.png").string() + " -o " + det.string() +
                         " --min-neighbors 3 --min-size 24");
  ASSERT_EQ(r.code, 0) << r.err;
  nlohmann::json images = loadJson(det / "images.json");
  ASSERT_EQ(images["images"].size(), 2u);
  nlohmann::json d = loadJson(det / "detections.json");
  int perImage[3] = {0, 0, 0};
  for (const auto& x : d) ++perImage[x["image_id"].get<int>()];
  EXPECT_GE(perImage[1], 2);
  EXPECT_GE(perImage[2], 1);
}

// COCO from other tools: fields projmark does not know, at every level, are
// skipped with one warning line (as pycocotools skips them), per-image
// top-level scalars become attributes; the scores are those of the plain file.
TEST(EvalE2E, CocoWithForeignFieldsScoresAsThePlainFile) {
  fs::path ann = writeDataset();
  nlohmann::json j = loadJson(ann);
  j["licenses"] = nlohmann::json::array({{{"id", 1}, {"name", "CC-BY"}}});
  j["info"]["year"] = 2024;
  for (auto& im : j["images"]) {
    im["lamp_highlight_in_view"] = im["id"] == 2;
    im["capture"] = {{"iso", 100}};
    im["license"] = 1;
  }
  for (auto& a : j["annotations"]) {
    a["bbox_unclipped"] = a["bbox"];
    a["attributes"]["occluded"] = false;
  }
  j["categories"][0]["color"] = "red";
  const fs::path foreign = ann.parent_path() / "foreign.json";
  std::ofstream(foreign) << j.dump(2);

  fs::path ev = kOut / "eval_foreign";
  fs::remove_all(ev);
  CmdResult r = projmark("eval --cascade " + kCascade.string() + " --coco " + foreign.string() +
                         " -o " + ev.string() + " --overlays none");
  ASSERT_EQ(r.code, 0) << r.err;
  expectKnownAnswers(loadJson(ev / "metrics.json"));
  const std::string warning = "warning: " + foreign.string() +
                              ": ignored fields projmark does not read: /categories/*/color, "
                              "/images/*/capture, /annotations/*/bbox_unclipped\n";
  EXPECT_NE(r.err.find(warning), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("warning:"), r.err.rfind("warning:")) << r.err;  // once per file
  nlohmann::json lamp = loadJson(ev / "metrics.json")["by_attribute"]["lamp_highlight_in_view"];
  ASSERT_EQ(lamp.size(), 2u) << lamp;
  EXPECT_EQ(lamp[0]["value"], "false");  // images 1 and 3: TP 2, FP 1
  EXPECT_EQ(lamp[0]["images"], 2);
  EXPECT_EQ(lamp[1]["value"], "true");  // image 2: TP 1, FN 1
  EXPECT_EQ(lamp[1]["fn"], 1);

  // A known field of the wrong type is still an error naming it.
  j["annotations"][1]["bbox"] = "60 80 40 40";
  std::ofstream(foreign) << j.dump(2);
  r = projmark("eval --cascade " + kCascade.string() + " --coco " + foreign.string() + " -o " +
               ev.string() + " --overlays none");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("foreign.json: /annotations/1/bbox"), std::string::npos) << r.err;
}

// pycocotools' rleToString, written out here independently of the reader:
// 5 bits per character plus a continuation bit, offset 48, counts after the
// second written as the difference to the count two before.
std::string cocoRleString(const std::vector<long>& counts) {
  std::string s;
  for (std::size_t i = 0; i < counts.size(); ++i) {
    long x = counts[i] - (i > 2 ? counts[i - 2] : 0);
    for (bool more = true; more;) {
      long c = x & 0x1f;
      x >>= 5;
      more = (c & 0x10) ? x != -1 : x != 0;
      if (more) c |= 0x20;
      s += static_cast<char>(c + 48);
    }
  }
  return s;
}

// Column-major runs (0 first) of a filled box in a W x H mask.
std::vector<long> boxRuns(int x, int y, int w, int h, int W, int H) {
  std::vector<long> runs = {static_cast<long>(x) * H + y};
  for (int c = 0; c < w; ++c) {
    runs.push_back(h);
    runs.push_back(c + 1 < w ? H - h : (H - y - h) + static_cast<long>(W - x - w) * H);
  }
  return runs;
}

// The e2e set as another tool would write it: per-image metadata at the top
// level of each image (no `attributes`, except image 3's sensor, which wins
// over its top-level one), polygon and RLE segmentations, the excluded
// square as an `iscrowd: 1` region with a compressed RLE, no
// attributes.exposure (so every marker is "normal"), extras at every level.
// The cascade's detections are those of the plain set (image 1: TP 2; image 2:
// TP 1, FN 1, one detection on the crowd; image 3: FP 1), so by hand:
//   overall TP 3, FP 1, FN 1, ignored 1 (the crowd), excluded markers 1;
//   normal TP 3, FN 1;
//   lamp_highlight_in_view false (images 1, 3): TP 2, FP 1, FN 0, precision 2/3;
//                          true  (image 2):     TP 1, FP 0, FN 1, recall 1/2;
//   sensor dslr (image 2): TP 1, FN 1; zeiss (images 1 top-level, 3 attributes):
//          TP 2, FP 1 (no "cam9" row: image 3's top-level value is shadowed);
//   exposure_ms 100 (image 1): TP 2; 250 (image 2): TP 1, FN 1; (none) (image 3): FP 1.
TEST(EvalE2E, CocoFromAnotherToolScoresAsComputedByHand) {
  fs::path ann = writeDataset();
  const std::vector<long> crowdRuns = boxRuns(250, 150, 32, 32, 360, 240);
  long total = 0;
  for (long r : crowdRuns) total += r;
  ASSERT_EQ(total, 360 * 240);
  nlohmann::json j = nlohmann::json::parse(R"({
    "info": {"year": 2025, "version": 2, "description": "another tool"},
    "licenses": [{"id": 1, "name": "CC-BY", "url": ""}],
    "categories": [{"id": 1, "name": "square", "supercategory": "marker"}],
    "images": [
      {"id": 1, "file_name": "test/000001.png", "width": 360, "height": 240, "license": 1,
       "sensor": "zeiss", "lamp_highlight_in_view": false, "exposure_ms": 100,
       "capture": {"iso": 100}},
      {"id": 2, "file_name": "test/000002.png", "width": 360, "height": 240,
       "sensor": "dslr", "lamp_highlight_in_view": true, "exposure_ms": 250,
       "date_captured": "2025-01-02 10:00:00"},
      {"id": 3, "file_name": "test/000003.png", "width": 360, "height": 240,
       "sensor": "cam9", "lamp_highlight_in_view": false, "attributes": {"sensor": "zeiss"}}],
    "annotations": [
      {"id": 1, "image_id": 1, "category_id": 1, "bbox": [60, 80, 40, 40], "area": 1600,
       "iscrowd": 0, "segmentation": [[60, 80, 100, 80, 100, 120, 60, 120]],
       "bbox_unclipped": [60, 80, 40, 40]},
      {"id": 2, "image_id": 1, "category_id": 1, "bbox": [230, 60, 30, 30], "area": 900,
       "iscrowd": 0, "segmentation": [[230, 60, 260, 60, 260, 90], [230, 60, 260, 90, 230, 90]]},
      {"id": 3, "image_id": 2, "category_id": 1, "bbox": [50, 50, 36, 36], "area": 1296,
       "iscrowd": 0, "score": 1.0},
      {"id": 4, "image_id": 2, "category_id": 1, "bbox": [150, 60, 30, 30], "area": 900,
       "iscrowd": 0, "attributes": {"occluded": false}},
      {"id": 5, "image_id": 2, "category_id": 1, "bbox": [250, 150, 32, 32], "area": 1024,
       "iscrowd": 1}]
  })");
  j["annotations"][2]["segmentation"] = {{"counts", boxRuns(50, 50, 36, 36, 360, 240)},
                                         {"size", {240, 360}}};
  j["annotations"][4]["segmentation"] = {{"counts", cocoRleString(crowdRuns)},
                                         {"size", {240, 360}}};
  const fs::path other = ann.parent_path() / "other_tool.json";
  std::ofstream(other) << j.dump(1);

  fs::path ev = kOut / "eval_other_tool";
  fs::remove_all(ev);
  CmdResult r = projmark("eval --cascade " + kCascade.string() + " --coco " + other.string() +
                         " -o " + ev.string() + " --overlays none --no-plots");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: " + other.string() +
                       ": ignored fields projmark does not read: /images/*/capture, "
                       "/images/*/sensor, /annotations/*/bbox_unclipped\n"),
            std::string::npos)
      << r.err;
  nlohmann::json m = loadJson(ev / "metrics.json");
  EXPECT_EQ(m["overall"]["tp"], 3);
  EXPECT_EQ(m["overall"]["fp"], 1);
  EXPECT_EQ(m["overall"]["fn"], 1);
  EXPECT_EQ(m["overall"]["ignored"], 1);
  EXPECT_EQ(m["excluded_markers"], 1);
  EXPECT_EQ(m["by_exposure"][1]["exposure"], "normal");
  EXPECT_EQ(m["by_exposure"][1]["tp"], 3);
  EXPECT_EQ(m["by_exposure"][1]["fn"], 1);
  EXPECT_EQ(m["by_exposure"][0]["markers"], 0);

  auto row = [&](const char* key, std::size_t i) { return m["by_attribute"][key][i]; };
  ASSERT_EQ(m["by_attribute"]["lamp_highlight_in_view"].size(), 2u) << m["by_attribute"];
  EXPECT_EQ(row("lamp_highlight_in_view", 0)["value"], "false");
  EXPECT_EQ(row("lamp_highlight_in_view", 0)["images"], 2);
  EXPECT_EQ(row("lamp_highlight_in_view", 0)["tp"], 2);
  EXPECT_EQ(row("lamp_highlight_in_view", 0)["fp"], 1);
  EXPECT_EQ(row("lamp_highlight_in_view", 0)["fn"], 0);
  EXPECT_DOUBLE_EQ(row("lamp_highlight_in_view", 0)["precision"].get<double>(), 2.0 / 3.0);
  EXPECT_EQ(row("lamp_highlight_in_view", 1)["value"], "true");
  EXPECT_EQ(row("lamp_highlight_in_view", 1)["tp"], 1);
  EXPECT_EQ(row("lamp_highlight_in_view", 1)["fp"], 0);
  EXPECT_EQ(row("lamp_highlight_in_view", 1)["fn"], 1);
  EXPECT_DOUBLE_EQ(row("lamp_highlight_in_view", 1)["recall"].get<double>(), 0.5);

  ASSERT_EQ(m["by_attribute"]["sensor"].size(), 2u) << m["by_attribute"]["sensor"];
  EXPECT_EQ(row("sensor", 0)["value"], "dslr");
  EXPECT_EQ(row("sensor", 0)["tp"], 1);
  EXPECT_EQ(row("sensor", 0)["fn"], 1);
  EXPECT_EQ(row("sensor", 1)["value"], "zeiss");
  EXPECT_EQ(row("sensor", 1)["images"], 2);
  EXPECT_EQ(row("sensor", 1)["tp"], 2);
  EXPECT_EQ(row("sensor", 1)["fp"], 1);

  ASSERT_EQ(m["by_attribute"]["exposure_ms"].size(), 3u) << m["by_attribute"]["exposure_ms"];
  EXPECT_EQ(row("exposure_ms", 0)["value"], 100);
  EXPECT_EQ(row("exposure_ms", 0)["tp"], 2);
  EXPECT_EQ(row("exposure_ms", 1)["value"], 250);
  EXPECT_EQ(row("exposure_ms", 1)["fn"], 1);
  EXPECT_EQ(row("exposure_ms", 2)["value"], "(none)");
  EXPECT_EQ(row("exposure_ms", 2)["fp"], 1);
  // Standard COCO image fields are not attributes.
  EXPECT_FALSE(m["by_attribute"].contains("license"));
  EXPECT_FALSE(m["by_attribute"].contains("date_captured"));
  const std::string md = slurp(ev / "metrics.md");
  EXPECT_NE(md.find("## By lamp_highlight_in_view"), std::string::npos) << md;
  EXPECT_NE(slurp(ev / "metrics.csv").find("\nlamp_highlight_in_view,true,1,1,0,1,1,0.5,1,"),
            std::string::npos);
}

TEST(EvalE2E, BadInputExitsTwoNamingFileAndJsonPath) {
  fs::path ann = writeDataset();
  std::string text = slurp(ann);
  std::string bad = text;
  bad.replace(bad.find("\"normal\""), 8, "\"bright\"");
  fs::path badFile = ann.parent_path() / "bad.json";
  std::ofstream(badFile) << bad;
  CmdResult r = projmark("eval --detections " + (kOut / "detect/detections.json").string() +
                         " --coco " + badFile.string() + " -o " + (kOut / "bad").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("bad.json: /annotations/0/attributes/exposure"), std::string::npos) << r.err;

  std::ofstream(kOut / "bad_results.json") << R"([{"image_id": 1, "bbox": [1, 2, 3]}])";
  r = projmark("eval --detections " + (kOut / "bad_results.json").string() + " --coco " +
               ann.string() + " -o " + (kOut / "bad").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("bad_results.json: /0/bbox"), std::string::npos) << r.err;

  r = projmark("eval --coco " + ann.string() + " -o " + (kOut / "bad").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--cascade"), std::string::npos) << r.err;

  r = projmark("eval --coco " + ann.string() + " -o x --no-such-flag");
  EXPECT_EQ(r.code, 2);

  r = projmark("detect --cascade " + (kOut / "missing.xml").string() + " --coco " + ann.string() +
               " -o " + (kOut / "bad").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("missing.xml"), std::string::npos) << r.err;
}

}  // namespace
