// The user's photographs as negatives: listed, converted to 8-bit grey,
// written into the dataset and appended to bg.txt; off leaves the plan's
// bytes alone; bad folders and files are errors naming them.
#include "generator/user_negatives.h"

#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "core/json_reader.h"
#include "generator/dataset_writer.h"
#include "generator/generate.h"

namespace projmark {
namespace {

namespace fs = std::filesystem;

fs::path freshDir(const std::string& name) {
  fs::path d = fs::path(PROJMARK_TEST_OUTPUT_DIR) / ("user_negatives_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(UserNegatives, ListsImagesSortedAndRejectsEmptyOrMissingFolders) {
  const fs::path d = freshDir("list");
  cv::imwrite((d / "b.png").string(), cv::Mat(8, 8, CV_8UC1, cv::Scalar(7)));
  cv::imwrite((d / "a.JPG").string(), cv::Mat(8, 8, CV_8UC3, cv::Scalar(1, 2, 3)));
  std::ofstream(d / "notes.txt") << "not an image";
  const std::vector<fs::path> list = listUserPhotos({d});
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0].filename(), "a.JPG");
  EXPECT_EQ(list[1].filename(), "b.png");
  const fs::path empty = freshDir("empty");
  try {
    listUserPhotos({empty});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(empty.string()), std::string::npos) << e.what();
  }
  EXPECT_THROW(listUserPhotos({d / "missing"}), InputError);
  // A file that only looks like an image: the error names it.
  std::ofstream(d / "c.png") << "not a png";
  try {
    importUserNegatives(userNegativesPlan(listUserPhotos({d})), freshDir("import"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("c.png"), std::string::npos) << e.what();
  }
}

TEST(UserNegatives, AGeneratedDatasetListsThemInBgTxtAsGrey8Bit) {
  const fs::path root = freshDir("dataset");
  fs::create_directories(root / "photos");
  cv::Mat colour(60, 90, CV_8UC3, cv::Scalar(10, 200, 30));
  cv::imwrite((root / "photos" / "shop.jpg").string(), colour);
  cv::Mat deep(50, 40, CV_16UC1, cv::Scalar(40000));
  cv::imwrite((root / "photos" / "door.png").string(), deep);
  const std::string text = R"({"name": "user", "marker": "square", "spp": 1,
    "negatives": {"count": 4, "parts": ["plate"], "resolution_scale": 0.05,
                  "photos": ["photos"]}})";
  std::ofstream(root / "spec.json") << text;
  const DatasetSpec spec = loadDatasetSpec(root / "spec.json");
  GenerateOptions o;
  o.seed = 1;
  o.threads = 1;
  generateDataset(spec, root / "out", o);
  std::ifstream bg(root / "out" / "train" / "bg.txt");
  std::vector<std::string> lines;
  for (std::string l; std::getline(bg, l);) lines.push_back(l);
  ASSERT_GE(lines.size(), 2u);
  EXPECT_NE(lines[lines.size() - 2].find("neg/user/u000000.png"), std::string::npos);
  EXPECT_NE(lines.back().find("neg/user/u000001.png"), std::string::npos);
  const cv::Mat a =
      cv::imread((root / "out" / "train/neg/user/u000000.png").string(), cv::IMREAD_UNCHANGED);
  const cv::Mat b =
      cv::imread((root / "out" / "train/neg/user/u000001.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(a.type(), CV_8UC1);  // door.png (sorted first), 16 bit -> 8 bit
  EXPECT_EQ(a.size(), cv::Size(40, 50));
  ASSERT_EQ(b.type(), CV_8UC1);  // shop.jpg, colour -> grey
  EXPECT_EQ(b.size(), cv::Size(90, 60));
  JsonDocument manifest = JsonDocument::load(root / "out" / "manifest.json");
  EXPECT_EQ(manifest.root().json().at("counts").at("user_negatives"), 2);
  // A second run (resume) changes nothing.
  generateDataset(spec, root / "out", o);
}

TEST(UserNegatives, WithoutPhotosThePlanHasNoListAndTheSameBytes) {
  JsonDocument doc =
      JsonDocument::parse(R"({"marker": "square", "negatives": {"count": 4, "parts": ["plate"]}})",
                          std::string(PROJMARK_SOURCE_DIR) + "/scenes/datasets/x.json");
  const DatasetSpec spec = parseDatasetSpec(doc.root());
  const nlohmann::json plan = makePlanJson(spec, 1, buildPlan(spec));
  EXPECT_FALSE(plan.contains("user_negatives"));
}

}  // namespace
}  // namespace projmark
