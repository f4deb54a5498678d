#include "generator/dataset_writer.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <thread>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/sha256.h"
#include "core/vec_file.h"

namespace projmark {
namespace {

namespace fs = std::filesystem;

// A dataset directory with hand-made item records (no rendering): 2
// positive frames of 2 crops, 1 negative frame of 3 tiles, 2 test frames.
struct FakeDataset {
  fs::path dir;
  std::vector<WorkItem> plan;
  // positives: the count asked for; the 2 frames make 4 crops, so 3 uses
  // one of frame 1's and 2 makes frame 1 surplus.
  explicit FakeDataset(const std::string& name, int positives = 3) {
    dir = fs::path(PROJMARK_TEST_OUTPUT_DIR) / "dataset_writer_test" / name;
    fs::remove_all(dir);
    DatasetSpec spec;
    spec.name = "fake";
    spec.positives.count = positives;
    spec.positives.markersPerFrame = 2;
    spec.positives.spareFrames = 0;
    spec.negatives.count = 3;
    spec.negatives.spareFrames = 0;
    spec.source = {{"marker", "square"}};
    FrameSession s;
    s.poses = 2;
    spec.test.push_back(s);
    plan.push_back({SetKind::Positives, 0, 0});
    plan.push_back({SetKind::Positives, 1, 1});
    plan.push_back({SetKind::Negatives, 0, 2});
    WorkItem t0{SetKind::Test, 0, 3}, t1{SetKind::Test, 1, 4};
    t0.session = t1.session = 0;
    t0.pose = 0;
    t1.pose = 1;
    plan.push_back(t0);
    plan.push_back(t1);
    writeOrCheckPlan(dir, makePlanJson(spec, 5, plan));
  }
  void writeItem(const WorkItem& w) {
    nlohmann::json rec = {
        {"set", setName(w.set)}, {"index", w.index}, {"files", nlohmann::json::object()}};
    auto img = [&](const std::string& rel, int value, cv::Size size) {
      cv::Mat m(size, CV_8UC1, cv::Scalar(value));
      cv::circle(m, {size.width / 2, size.height / 2}, size.width / 4, cv::Scalar(255), -1);
      rec["files"][rel] = writePngAtomic(dir / rel, m);
    };
    if (w.set == SetKind::Positives) {
      rec["positives"] = nlohmann::json::array();
      for (int k = 0; k < 2; ++k) {
        std::string rel =
            "train/pos/p00000" + std::to_string(w.index) + "_0" + std::to_string(k) + ".png";
        img(rel, 10 * k + w.index, {100, 100});
        rec["positives"].push_back({{"file", rel},
                                    {"bbox", {25, 25, 50, 50}},
                                    {"exposure", "normal"},
                                    {"attributes", {{"tilt_deg", 3}}}});
      }
    } else if (w.set == SetKind::Negatives) {
      rec["negatives"] = nlohmann::json::array();
      for (int k = 0; k < 3; ++k) {
        std::string rel = "train/neg/n000000_00" + std::to_string(k) + ".png";
        img(rel, 40 + k, {100, 100});
        rec["negatives"].push_back({{"file", rel}});
      }
    } else {
      std::string rel = "images/00000" + std::to_string(w.index) + ".png";
      img("test/" + rel, 30, {160, 120});
      nlohmann::json anns = nlohmann::json::array();
      for (int k = 0; k <= w.index; ++k)
        anns.push_back({{"bbox", {10 + 40 * k, 20, 12, 14}},
                        {"exposure", k ? "overexposed" : "normal"},
                        {"marker_id", k}});
      rec["frame"] = {{"file_name", rel},
                      {"width", 160},
                      {"height", 120},
                      {"attributes", {{"part", "plate"}, {"exposure_ms", 250}, {"pose", w.pose}}},
                      {"annotations", anns}};
    }
    writeFileAtomic(dir / recordPath(w), dumpJson(rec));
  }
};

TEST(DatasetWriter, RefusesToMergeAnIncompletePlan) {
  FakeDataset d("incomplete");
  for (std::size_t i = 0; i + 1 < d.plan.size(); ++i) d.writeItem(d.plan[i]);
  EXPECT_EQ(incompleteItems(d.dir, d.plan).size(), 1u);
  EXPECT_THROW(mergeDataset(d.dir), std::runtime_error);
  EXPECT_FALSE(fs::exists(d.dir / "manifest.json"));
}

TEST(DatasetWriter, MergeWritesListsVecCocoAndManifest) {
  FakeDataset d("complete");
  for (const auto& w : d.plan) d.writeItem(w);
  MergeSummary s = mergeDataset(d.dir);
  EXPECT_EQ(s.positives, 3);
  EXPECT_EQ(s.negatives, 3);
  EXPECT_EQ(s.testFrames, 2);
  EXPECT_EQ(s.testMarkers, 3);

  // info.dat: the first three crops in item order, each box the whole crop.
  auto info = readInfoFile(d.dir / "train/info.dat");
  ASSERT_EQ(info.size(), 3u);
  EXPECT_EQ(info[2].image.filename(), "p000001_00.png");
  EXPECT_EQ(info[0].boxes.at(0), cv::Rect(0, 0, 100, 100));
  // .vec: 24 x 24 samples equal to the crops resized as createsamples does.
  auto vec = readVecFile(d.dir / "train/positives.vec", 24, 24);
  ASSERT_EQ(vec.size(), 3u);
  cv::Mat crop = cv::imread((d.dir / "train/pos/p000001_00.png").string(), cv::IMREAD_GRAYSCALE);
  EXPECT_EQ(cv::norm(vec[2], vecSample(crop, {24, 24}), cv::NORM_INF), 0.0);
  auto bg = readBackgroundList(d.dir / "train/bg.txt");
  EXPECT_EQ(bg.size(), 3u);

  // COCO boxes equal the test info.dat boxes, image by image.
  auto coco = nlohmann::json::parse(readFile(d.dir / "test/annotations.json"));
  auto testInfo = readInfoFile(d.dir / "test/info.dat");
  ASSERT_EQ(coco["images"].size(), 2u);
  ASSERT_EQ(testInfo.size(), 2u);
  EXPECT_EQ(coco["images"][0]["file_name"], "images/000000.png");
  EXPECT_EQ(coco["categories"][0]["name"], "square");
  std::size_t a = 0;
  for (std::size_t i = 0; i < testInfo.size(); ++i)
    for (const cv::Rect& r : testInfo[i].boxes) {
      const auto& ann = coco["annotations"][a++];
      EXPECT_EQ(ann["image_id"], static_cast<int>(i + 1));
      EXPECT_EQ(ann["bbox"], nlohmann::json({r.x, r.y, r.width, r.height}));
      EXPECT_EQ(ann["area"], r.width * r.height);
    }
  EXPECT_EQ(a, coco["annotations"].size());
  EXPECT_EQ(coco["annotations"][2]["attributes"]["exposure"], "overexposed");

  // Manifest: a checksum of every file.
  auto manifest = nlohmann::json::parse(readFile(d.dir / "manifest.json"));
  EXPECT_EQ(manifest["seed"], 5);
  EXPECT_EQ(manifest["counts"]["positives"], 3);
  for (const char* f :
       {"train/info.dat", "train/positives.vec", "train/bg.txt", "test/annotations.json",
        "contact_sheet.png", "plan.json", "items/test/000001.json"}) {
    ASSERT_TRUE(manifest["files"].contains(f)) << f;
    EXPECT_EQ(manifest["files"][f], sha256File(d.dir / f)) << f;
  }
  // Merging again gives the same bytes.
  std::string before = readFile(d.dir / "manifest.json");
  mergeDataset(d.dir);
  EXPECT_EQ(readFile(d.dir / "manifest.json"), before);
}

// A writer killed between writing its temporary file and the rename leaves
// ".NAME.tmp.PID" behind (the Slurm test's scancel found one in train/neg).
// The merge removes those in the item folders once every item is complete,
// and leaves the merge outputs' folders alone (another merge may be writing).
TEST(DatasetWriter, MergeRemovesTemporariesThatKilledItemWritersLeft) {
  FakeDataset d("stale_temporaries");
  for (const auto& w : d.plan) d.writeItem(w);
  const std::vector<fs::path> stale = {
      d.dir / "train/neg/.n000000_001.png.tmp.14683", d.dir / "train/pos/.p000001_00.png.tmp.7",
      d.dir / "test/images/.000001.png.tmp.123", d.dir / "items/negatives/.000000.json.tmp.99"};
  const std::vector<fs::path> kept = {d.dir / "train/.positives.vec.tmp.5",
                                      d.dir / "train/neg/.notes.tmp.x",
                                      d.dir / "train/neg/a.tmp.1"};
  for (const auto& f : stale) writeFileAtomic(f, "half");
  for (const auto& f : kept) writeFileAtomic(f, "other");
  MergeSummary s = mergeDataset(d.dir);
  EXPECT_EQ(s.staleTemporariesRemoved, 4);
  for (const auto& f : stale) EXPECT_FALSE(fs::exists(f)) << f;
  for (const auto& f : kept) EXPECT_TRUE(fs::exists(f)) << f;
  EXPECT_TRUE(isTemporaryPath(temporaryPathFor(d.dir / "x.png")));
  EXPECT_FALSE(isTemporaryPath(d.dir / ".x.png"));
  EXPECT_FALSE(isTemporaryPath(d.dir / ".tmp.12"));
}

// Surplus items (work_plan.h): with 2 positives asked for, positive frame 0's
// two crops are the set, so frame 1 is surplus. Whether a run skipped it
// (its surplus record) or rendered it (a shard that could not know), the
// merge gives the same files: frame 1's crops are removed and its record
// is the skipped one.
TEST(DatasetWriter, SurplusItemsMergeToTheSameBytesWhetherTheyRanOrNot) {
  FakeDataset ran("surplus_ran", 2), skipped("surplus_skipped", 2);
  for (const auto& w : ran.plan) ran.writeItem(w);
  for (const auto& w : skipped.plan)
    if (w.set == SetKind::Positives && w.index == 1)
      writeFileAtomic(skipped.dir / recordPath(w), dumpJson(surplusRecord(w)));
    else
      skipped.writeItem(w);
  ASSERT_TRUE(fs::exists(ran.dir / "train/pos/p000001_00.png"));
  MergeSummary a = mergeDataset(ran.dir), b = mergeDataset(skipped.dir);
  EXPECT_EQ(a.surplusRewritten, 1);
  EXPECT_EQ(b.surplusRewritten, 0);
  EXPECT_EQ(a.positives, 2);
  EXPECT_EQ(a.positivesShort, 0);
  EXPECT_FALSE(fs::exists(ran.dir / "train/pos/p000001_00.png"));
  EXPECT_FALSE(fs::exists(ran.dir / "train/pos/p000001_01.png"));
  EXPECT_TRUE(fs::exists(ran.dir / "train/pos/p000000_01.png"));
  const WorkItem& p1 = ran.plan[1];
  EXPECT_EQ(readFile(ran.dir / recordPath(p1)), dumpJson(surplusRecord(p1)));
  EXPECT_TRUE(readCompleteRecord(ran.dir, p1).has_value());
  // The same manifest (it holds the SHA-256 of every other file, records included).
  EXPECT_EQ(readFile(ran.dir / "manifest.json"), readFile(skipped.dir / "manifest.json"));
  // A run killed after frame 1 wrote its crops and before its record, then
  // resumed (which skips frame 1 as surplus): the same bytes again.
  FakeDataset killed("surplus_killed", 2);
  for (const auto& w : killed.plan) killed.writeItem(w);
  writeFileAtomic(killed.dir / recordPath(p1), dumpJson(surplusRecord(p1)));
  ASSERT_TRUE(fs::exists(killed.dir / "train/pos/p000001_00.png"));
  const MergeSummary k = mergeDataset(killed.dir);
  EXPECT_EQ(k.surplusRewritten, 0);
  EXPECT_EQ(k.surplusLeftoversRemoved, 2);
  EXPECT_FALSE(fs::exists(killed.dir / "train/pos/p000001_00.png"));
  EXPECT_TRUE(fs::exists(killed.dir / "train/pos/p000000_01.png"));
  EXPECT_EQ(readFile(killed.dir / "manifest.json"), readFile(skipped.dir / "manifest.json"));
  // The negative frame's 3 tiles are exactly the count asked for: it stays.
  EXPECT_TRUE(fs::exists(ran.dir / "train/neg/n000000_002.png"));
  // Merging again changes nothing.
  const std::string before = readFile(ran.dir / "manifest.json");
  EXPECT_EQ(mergeDataset(ran.dir).surplusRewritten, 0);
  EXPECT_EQ(readFile(ran.dir / "manifest.json"), before);
}

// Shards that finish together may both merge. One merge rewriting a surplus
// item (its crops removed, then its record) must not make the other see an
// incomplete plan: merges of one dataset take turns (DIR/.merge.lock). Both
// succeed and leave the bytes one merge leaves.
TEST(DatasetWriter, ConcurrentMergesOfOneDatasetBothSucceed) {
  FakeDataset ref("surplus_once", 2);
  for (const auto& w : ref.plan) ref.writeItem(w);
  mergeDataset(ref.dir);
  const std::string want = readFile(ref.dir / "manifest.json");
  for (int round = 0; round < 10; ++round) {
    FakeDataset d("surplus_concurrent", 2);
    for (const auto& w : d.plan) d.writeItem(w);
    std::string errors[2];
    int rewritten[2] = {0, 0};
    auto merge = [&](int k) {
      try {
        rewritten[k] = mergeDataset(d.dir).surplusRewritten;
      } catch (const std::exception& e) {
        errors[k] = e.what();
      }
    };
    std::thread a(merge, 0), b(merge, 1);
    a.join();
    b.join();
    EXPECT_EQ(errors[0], "") << "round " << round;
    EXPECT_EQ(errors[1], "") << "round " << round;
    EXPECT_EQ(rewritten[0] + rewritten[1], 1) << "round " << round;  // the first rewrites
    EXPECT_EQ(readFile(d.dir / "manifest.json"), want) << "round " << round;
  }
}

// A surplus record where the set still needs crops (an earlier item's record
// lost crops, or a hand edit) is refused by name, not merged into a short set.
TEST(DatasetWriter, SurplusRecordOfANeededItemIsRefused) {
  FakeDataset d("surplus_needed", 3);
  for (const auto& w : d.plan)
    if (w.set == SetKind::Positives && w.index == 1)
      writeFileAtomic(d.dir / recordPath(w), dumpJson(surplusRecord(w)));
    else
      d.writeItem(w);
  try {
    mergeDataset(d.dir);
    ADD_FAILURE() << "merged a set short of its count";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("items/positives/000001.json"), std::string::npos) << what;
    EXPECT_NE(what.find("2 of the 3"), std::string::npos) << what;
  }
  EXPECT_FALSE(fs::exists(d.dir / "manifest.json"));
}

TEST(DatasetWriter, PlanOfAnotherDatasetIsRefused) {
  FakeDataset d("other");
  DatasetSpec other;
  other.positives.count = 1;
  EXPECT_THROW(writeOrCheckPlan(d.dir, makePlanJson(other, 5, buildPlan(other))), InputError);
}

TEST(DatasetWriter, CocoCarriesTheRecordsMaskAsRleWithItsPixelCountAsArea) {
  // A 4 x 3 frame: a marker of 3 pixels in column 1 (rows 0-1) and column 2 (row 0).
  nlohmann::json seg = {{"counts", {3, 2, 1, 1, 5}}, {"size", {3, 4}}};
  nlohmann::json rec = {{"frame",
                         {{"file_name", "images/000000.png"},
                          {"width", 4},
                          {"height", 3},
                          {"attributes", {{"part", "plate"}}},
                          {"annotations",
                           {{{"bbox", {1, 0, 2, 2}},
                             {"exposure", "normal"},
                             {"marker_id", 0},
                             {"pixels", 3},
                             {"segmentation", seg}},
                            {{"bbox", {0, 0, 1, 1}}, {"exposure", "normal"}, {"marker_id", 1}}}}}}};
  CocoDataset coco = cocoFromRecords({rec}, "circle", "t", "test");
  ASSERT_EQ(coco.annotations.size(), 2u);
  const CocoAnnotation& a = coco.annotations[0];
  EXPECT_EQ(a.rleCounts, (std::vector<std::uint32_t>{3, 2, 1, 1, 5}));
  EXPECT_EQ(a.rleSize, (std::array<int, 2>{3, 4}));
  EXPECT_EQ(a.area, 3);
  EXPECT_FALSE(a.crowd);
  EXPECT_EQ(a.attributes.at("marker_id").text(), "0");
  // As written: the record's segmentation unchanged, integer areas.
  auto j = nlohmann::json::parse(cocoJson(coco, CocoGeometry::Integers));
  EXPECT_EQ(j["annotations"][0]["segmentation"], seg);
  EXPECT_EQ(j["annotations"][0]["area"], 3);
  EXPECT_EQ(j["annotations"][0]["iscrowd"], 0);
  // A record without a mask (older datasets) keeps the box area and no segmentation.
  EXPECT_FALSE(j["annotations"][1].contains("segmentation"));
  EXPECT_EQ(j["annotations"][1]["area"], 1);
}

}  // namespace
}  // namespace projmark
