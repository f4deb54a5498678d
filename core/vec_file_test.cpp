#include "core/vec_file.h"

#include <gtest/gtest.h>

#include <fstream>

#include "core/atomic_file.h"
#include "core/error.h"

namespace projmark {
namespace {

std::filesystem::path testDir(const std::string& name) {
  auto d = std::filesystem::path(PROJMARK_TEST_OUTPUT_DIR) / "vec_file" / name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

std::vector<cv::Mat> makeSamples(int n, int w, int h) {
  std::vector<cv::Mat> out;
  for (int i = 0; i < n; ++i) {
    cv::Mat m(h, w, CV_8UC1);
    for (int k = 0; k < w * h; ++k) m.data[k] = static_cast<unsigned char>((k * 7 + i * 31) % 256);
    out.push_back(m);
  }
  return out;
}

TEST(VecFile, RoundTrip) {
  auto d = testDir("roundtrip");
  auto samples = makeSamples(5, 6, 4);
  writeVecFile(d / "a.vec", samples);
  auto back = readVecFile(d / "a.vec", 6, 4);
  ASSERT_EQ(back.size(), 5u);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(cv::norm(samples[i], back[i], cv::NORM_INF), 0.0);
  EXPECT_EQ(readVecFile(d / "a.vec", 6, 4, 2).size(), 2u);
}

TEST(VecFile, BytesFollowTheCreatesamplesLayout) {
  auto d = testDir("layout");
  auto samples = makeSamples(3, 5, 2);
  writeVecFile(d / "b.vec", samples);
  std::string b = readFile(d / "b.vec");
  ASSERT_EQ(b.size(), 12u + 3u * (1u + 2u * 10u));
  auto i32 = [&](int off) {
    return static_cast<int>(static_cast<unsigned char>(b[off]) |
                            static_cast<unsigned char>(b[off + 1]) << 8 |
                            static_cast<unsigned char>(b[off + 2]) << 16 |
                            static_cast<unsigned char>(b[off + 3]) << 24);
  };
  EXPECT_EQ(i32(0), 3);
  EXPECT_EQ(i32(4), 10);
  EXPECT_EQ(i32(8), 0);  // int16 min and max, both 0
  for (int s = 0; s < 3; ++s) {
    std::size_t base = 12 + s * 21;
    EXPECT_EQ(b[base], '\0');
    for (int k = 0; k < 10; ++k) {
      EXPECT_EQ(static_cast<unsigned char>(b[base + 1 + 2 * k]), samples[s].data[k]);
      EXPECT_EQ(b[base + 2 + 2 * k], '\0');
    }
  }
}

TEST(VecFile, RejectsWrongWindowAndTruncation) {
  auto d = testDir("errors");
  writeVecFile(d / "c.vec", makeSamples(2, 4, 4));
  try {
    readVecFile(d / "c.vec", 5, 5);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("c.vec"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("vecSize 16"), std::string::npos);
  }
  std::string b = readFile(d / "c.vec");
  writeFileAtomic(d / "t.vec", b.substr(0, b.size() - 3));
  try {
    readVecFile(d / "t.vec", 4, 4);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("does not match the header"), std::string::npos);
  }
  writeFileAtomic(d / "s.vec", "abc");
  EXPECT_THROW(readVecHeader(d / "s.vec"), InputError);
  EXPECT_THROW(readVecHeader(d / "missing.vec"), InputError);
}

TEST(VecFile, RejectsWrongSampleSizeOnWrite) {
  auto d = testDir("write");
  VecWriter w(d / "d.vec", 4, 4);
  EXPECT_THROW(w.add(cv::Mat(4, 5, CV_8UC1)), std::invalid_argument);
  EXPECT_THROW(w.add(cv::Mat(4, 4, CV_32FC1)), std::invalid_argument);
}

TEST(InfoFile, RoundTripWithRelativePaths) {
  auto d = testDir("info");
  std::filesystem::create_directories(d / "img");
  std::vector<InfoEntry> e = {{d / "img" / "a.png", {{1, 2, 3, 4}, {5, 6, 7, 8}}},
                              {d / "img" / "b.png", {}}};
  writeInfoFile(d / "info.dat", e);
  EXPECT_EQ(readFile(d / "info.dat"), "img/a.png 2 1 2 3 4 5 6 7 8\nimg/b.png 0\n");
  auto back = readInfoFile(d / "info.dat");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].image, d / "img/a.png");
  ASSERT_EQ(back[0].boxes.size(), 2u);
  EXPECT_EQ(back[0].boxes[1], cv::Rect(5, 6, 7, 8));
}

TEST(InfoFile, ErrorsNameTheLine) {
  auto d = testDir("infoerr");
  writeFileAtomic(d / "info.dat", "a.png 1 0 0 5 5\n\nb.png 2 0 0 5 5\n");
  try {
    readInfoFile(d / "info.dat");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("info.dat: line 3"), std::string::npos) << e.what();
  }
  writeFileAtomic(d / "info2.dat", "a.png x\n");
  EXPECT_THROW(readInfoFile(d / "info2.dat"), InputError);
  writeFileAtomic(d / "info3.dat", "a.png 1 0 0 0 5\n");
  EXPECT_THROW(readInfoFile(d / "info3.dat"), InputError);
}

TEST(BackgroundList, ResolvesRelativePathsAndNamesMissingLines) {
  auto d = testDir("bg");
  writeFileAtomic(d / "neg" / "x.png", "not really a png");
  writeBackgroundList(d / "bg.txt", {d / "neg" / "x.png"});
  EXPECT_EQ(readFile(d / "bg.txt"), "neg/x.png\n");
  auto l = readBackgroundList(d / "bg.txt");
  ASSERT_EQ(l.size(), 1u);
  EXPECT_EQ(l[0], d / "neg/x.png");
  writeFileAtomic(d / "bg2.txt", "neg/x.png\nneg/y.png\n");
  try {
    readBackgroundList(d / "bg2.txt");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bg2.txt: line 2"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace projmark
