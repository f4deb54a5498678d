// OpenCV's sample lists, read and written by one piece of code so that the
// generator (which writes them) and the trainer (which reads them) agree:
//
//   .vec     as opencv_createsamples writes it, little-endian:
//              int32 count, int32 vecSize (= w*h), int16 0, int16 0,
//              then per sample one zero byte and vecSize int16 grey values
//              (0..255, row-major). The file does not store w and h.
//   info.dat one image per line: "PATH N x1 y1 w1 h1 ... xN yN wN hN"; PATH is
//              relative to the folder of the info file (or absolute).
//   bg.txt   one background image path per line, relative to the folder of
//              the list (or absolute). Blank lines are skipped.
//
// Readers throw InputError naming the file (and the line or sample) and what
// was expected; writers go through core/atomic_file.h.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace projmark {

struct VecHeader {
  int count = 0;
  int vecSize = 0;
};

// Writes `samples` (CV_8UC1, all of the same size) as a .vec file, atomically.
void writeVecFile(const std::filesystem::path& path, const std::vector<cv::Mat>& samples);

// Reads and validates the header only (and that the file size matches it).
VecHeader readVecHeader(const std::filesystem::path& path);

// Reads all samples (or the first maxCount if maxCount >= 0) as w x h CV_8UC1
// images. Throws InputError if vecSize != w*h, the size does not match the
// header, or a value lies outside 0..255.
std::vector<cv::Mat> readVecFile(const std::filesystem::path& path, int w, int h,
                                 int maxCount = -1);

// Collects samples in memory (2 bytes per pixel) and writes the .vec file on
// commit(), since the count comes first in the header.
class VecWriter {
 public:
  VecWriter(std::filesystem::path path, int w, int h);
  void add(const cv::Mat& sample);  // CV_8UC1 of exactly w x h
  int count() const { return count_; }
  void commit();

 private:
  std::filesystem::path path_;
  int w_, h_;
  int count_ = 0;
  std::string body_;
};

struct InfoEntry {
  std::filesystem::path image;  // as resolved: info folder / PATH
  std::vector<cv::Rect> boxes;
};

// Parses an info.dat. Image paths are resolved against the info file's folder.
std::vector<InfoEntry> readInfoFile(const std::filesystem::path& path);

// Writes an info.dat; each entry's image is made relative to the info file's
// folder when it lies below it. Paths must not contain whitespace.
void writeInfoFile(const std::filesystem::path& path, const std::vector<InfoEntry>& entries);

// Parses a bg.txt; paths are resolved against the list's folder.
std::vector<std::filesystem::path> readBackgroundList(const std::filesystem::path& path);

// Decodes each listed background image as 8-bit grey (cv::IMREAD_GRAYSCALE,
// as opencv_traincascade reads them). Throws InputError naming `listFile`
// and the image when one cannot be read.
std::vector<cv::Mat> readBackgroundImages(const std::vector<std::filesystem::path>& images,
                                          const std::filesystem::path& listFile);

// Writes a bg.txt, paths made relative to the list's folder when below it.
void writeBackgroundList(const std::filesystem::path& path,
                         const std::vector<std::filesystem::path>& images);

}  // namespace projmark
