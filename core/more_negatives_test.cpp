#include "core/more_negatives.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "core/atomic_file.h"
#include "core/error.h"

namespace projmark {
namespace {

namespace fs = std::filesystem;

// A round directory as `projmark generate` leaves it: the manifest's crop
// count, then bg.txt with the crops, any centred crops and the whole frames.
fs::path roundDir(const std::string& name, int crops, const std::vector<std::string>& lines) {
  const fs::path d = fs::path(PROJMARK_TEST_OUTPUT_DIR) / "more_negatives_test" / name;
  fs::remove_all(d);
  writeFileAtomic(d / "manifest.json",
                  R"({"counts": {"negatives": )" + std::to_string(crops) + "}}");
  std::string bg;
  for (const std::string& l : lines) {
    writeFileAtomic(d / "train" / l, "png");
    bg += l + "\n";
  }
  writeFileAtomic(d / "train/bg.txt", bg);
  return d;
}

TEST(MoreNegatives, ARoundGivesItsCentredCropsAndWholeFramesNotItsCountCrop) {
  fs::path d = roundDir("plain", 1, {"neg/n000000_000.png", "neg/f000000.png", "neg/f000001.png"});
  auto got = roundBackgrounds(d, 2);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].filename(), "f000000.png");
  EXPECT_EQ(got[1].filename(), "f000001.png");

  d = roundDir("centred", 1,
               {"neg/n000000_000.png", "neg/c000000_00.png", "neg/c000001_00.png",
                "neg/f000000.png", "neg/f000001.png"});
  got = roundBackgrounds(d, 2);
  ASSERT_EQ(got.size(), 4u);
  EXPECT_EQ(got[0].filename(), "c000000_00.png");
  EXPECT_EQ(got[3].filename(), "f000001.png");

  // The one crop omitted as black: the count is 0 and every line is used.
  d = roundDir("black", 0, {"neg/f000000.png", "neg/f000001.png"});
  EXPECT_EQ(roundBackgrounds(d, 2).size(), 2u);
}

TEST(MoreNegatives, AShortOrUnreadableRoundNamesTheFile) {
  fs::path d = roundDir("short", 1, {"neg/n000000_000.png", "neg/f000000.png"});
  try {
    roundBackgrounds(d, 2);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find((d / "train/bg.txt").string()), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("at least 2 whole frames"), std::string::npos) << e.what();
  }
  writeFileAtomic(d / "manifest.json", R"({"counts": {}})");
  try {
    roundBackgrounds(d, 1);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("manifest.json: /counts/negatives"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace projmark
