#include "core/png_chunks.h"

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

namespace projmark {
namespace {

std::string encoded(const char* ext) {
  cv::Mat img(6, 9, CV_8UC1);
  cv::randu(img, 0, 256);
  std::vector<uchar> out;
  EXPECT_TRUE(cv::imencode(ext, img, out));
  return std::string(out.begin(), out.end());
}

std::string be32(std::uint32_t v) {
  return {char(v >> 24), char(v >> 16), char(v >> 8), char(v)};
}

// `png` with a chunk of type `type` declaring `length` bytes (and holding
// `data`) inserted after the signature and IHDR (8 + 25 bytes).
std::string withChunk(const std::string& png, const char* type, std::uint32_t length,
                      const std::string& data) {
  return png.substr(0, 33) + be32(length) + type + data + be32(0) + png.substr(33);
}

TEST(PngChunks, ValidFilesAndOtherFormatsPass) {
  const std::string png = encoded(".png");
  EXPECT_EQ(pngChunkProblem(png), "");
  EXPECT_EQ(pngChunkProblem(png + "trailing bytes after IEND"), "");
  EXPECT_EQ(pngChunkProblem(withChunk(png, "tEXt", 5, "abcde")), "");
  EXPECT_EQ(pngChunkProblem(encoded(".jpg")), "");
  EXPECT_EQ(pngChunkProblem(""), "");
  EXPECT_EQ(pngChunkProblem(png.substr(0, 8)), "");  // nothing after the signature: the decoder's
}

TEST(PngChunks, AChunkLongerThanTheFileIsNamedWithItsOffsetAndLength) {
  // The fuzz finding: a text chunk declaring 1426063455 bytes in a small file.
  const std::string png = encoded(".png");
  const std::string bad = withChunk(png, "tEXt", 1426063455u, "Exif");
  const std::string problem = pngChunkProblem(bad);
  EXPECT_NE(problem.find("PNG chunk 'tEXt' at byte 33 declares 1426063455 bytes of data"),
            std::string::npos)
      << problem;
  EXPECT_NE(problem.find("truncated or corrupt"), std::string::npos) << problem;
  // A cut file: IDAT's data runs past the end.
  const std::size_t idat = png.find("IDAT") - 4;
  const std::string cut = png.substr(0, idat + 10);
  EXPECT_NE(pngChunkProblem(cut).find("PNG chunk 'IDAT' at byte " + std::to_string(idat)),
            std::string::npos)
      << pngChunkProblem(cut);
}

TEST(PngChunks, LengthsOverTheFormatsMaximumAndUnprintableTypes) {
  const std::string png = encoded(".png");
  const std::string problem = pngChunkProblem(withChunk(png, "zTXt", 0x80000000u, ""));
  EXPECT_NE(problem.find("declares 2147483648 bytes, over the format's maximum"), std::string::npos)
      << problem;
  const std::string binary = withChunk(png, "\x01\x02\xfe\xff", 1000, "");
  EXPECT_NE(pngChunkProblem(binary).find("PNG chunk 0x0102feff at byte 33"), std::string::npos)
      << pngChunkProblem(binary);
}

TEST(PngChunks, AFileIsWalkedAsItsBytesAre) {
  const std::filesystem::path dir = std::filesystem::path(PROJMARK_TEST_OUTPUT_DIR) / "png_chunks";
  std::filesystem::create_directories(dir);
  const std::string png = encoded(".png");
  const std::string bad = withChunk(png, "tEXt", 1426063455u, "Exif");
  const std::string cut = png.substr(0, png.find("IDAT") + 6);  // inside IDAT
  for (const std::string& bytes : {png, bad, cut}) {
    std::ofstream(dir / "t.png", std::ios::binary) << bytes;
    EXPECT_EQ(pngFileChunkProblem(dir / "t.png"), pngChunkProblem(bytes));
  }
  EXPECT_NE(pngFileChunkProblem(dir / "t.png"), "");        // the last, cut one
  EXPECT_EQ(pngFileChunkProblem(dir / "missing.png"), "");  // the decoder's to report
}

}  // namespace
}  // namespace projmark
