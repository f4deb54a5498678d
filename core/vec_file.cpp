#include "core/vec_file.h"

#include <cstring>
#include <fstream>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/limits.h"

namespace projmark {

namespace {

constexpr std::size_t kHeaderBytes = 12;

void appendI32(std::string& out, std::int32_t v) {
  unsigned char b[4];
  for (int i = 0; i < 4; ++i)
    b[i] = static_cast<unsigned char>((static_cast<std::uint32_t>(v) >> (8 * i)) & 0xFF);
  out.append(reinterpret_cast<const char*>(b), 4);
}

std::int32_t readI32(const unsigned char* p) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(p[i]) << (8 * i);
  return static_cast<std::int32_t>(v);
}

std::string header(int count, int vecSize) {
  std::string h;
  appendI32(h, count);
  appendI32(h, vecSize);
  h.append(4, '\0');  // int16 min, int16 max: always 0 as createsamples writes them
  return h;
}

void appendSample(std::string& out, const cv::Mat& s) {
  out.push_back('\0');
  for (int r = 0; r < s.rows; ++r) {
    const unsigned char* row = s.ptr<unsigned char>(r);
    for (int c = 0; c < s.cols; ++c) {
      out.push_back(static_cast<char>(row[c]));
      out.push_back('\0');
    }
  }
}

std::string sizeText(int w, int h) {
  return std::to_string(w) + "x" + std::to_string(h);
}

std::filesystem::path resolve(const std::filesystem::path& list, const std::string& entry) {
  std::filesystem::path p(entry);
  if (p.is_absolute()) return p;
  return list.parent_path() / p;
}

std::string relativeTo(const std::filesystem::path& list, const std::filesystem::path& image) {
  std::filesystem::path base = list.parent_path();
  if (base.empty()) base = ".";
  std::error_code ec;
  auto absBase = std::filesystem::weakly_canonical(base, ec);
  auto absImage = std::filesystem::weakly_canonical(image, ec);
  if (!ec) {
    auto rel = absImage.lexically_relative(absBase);
    if (!rel.empty() && *rel.begin() != "..") return rel.generic_string();
  }
  return image.generic_string();
}

std::vector<std::string> readLines(const std::filesystem::path& path) {
  std::string text = readFile(path);
  std::vector<std::string> lines;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(line);
  }
  return lines;
}

bool blank(const std::string& s) {
  return s.find_first_not_of(" \t") == std::string::npos;
}

}  // namespace

void writeVecFile(const std::filesystem::path& path, const std::vector<cv::Mat>& samples) {
  if (samples.empty()) {
    writeFileAtomic(path, header(0, 0));
    return;
  }
  VecWriter w(path, samples[0].cols, samples[0].rows);
  for (const cv::Mat& s : samples) w.add(s);
  w.commit();
}

VecWriter::VecWriter(std::filesystem::path path, int w, int h)
    : path_(std::move(path)), w_(w), h_(h) {
  if (w <= 0 || h <= 0) throw std::invalid_argument("VecWriter: sample size must be positive");
}

void VecWriter::add(const cv::Mat& s) {
  if (s.type() != CV_8UC1 || s.cols != w_ || s.rows != h_)
    throw std::invalid_argument("VecWriter: sample " + std::to_string(count_) +
                                " must be CV_8UC1 " + sizeText(w_, h_) + ", got " +
                                sizeText(s.cols, s.rows) + " type " + std::to_string(s.type()));
  appendSample(body_, s);
  ++count_;
}

void VecWriter::commit() {
  AtomicFile f(path_);
  f.write(header(count_, w_ * h_));
  f.write(body_);
  f.commit();
}

namespace {

VecHeader parseHeader(const std::filesystem::path& path, const std::string& bytes) {
  const std::string file = path.string();
  if (bytes.size() < kHeaderBytes)
    throwInputError(file, "",
                    "not a .vec file: " + std::to_string(bytes.size()) +
                        " bytes, expected a 12-byte header (count, vecSize, 0, 0)");
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
  VecHeader h{readI32(p), readI32(p + 4)};
  if (h.count < 0 || h.vecSize < 0 || (h.count > 0 && h.vecSize == 0))
    throwInputError(file, "",
                    "bad .vec header: count " + std::to_string(h.count) + ", vecSize " +
                        std::to_string(h.vecSize));
  checkLimit(Limit::VecSamples, h.count, file, "header", "samples the .vec header claims");
  const std::size_t expected = kHeaderBytes + static_cast<std::size_t>(h.count) *
                                                  (1 + 2 * static_cast<std::size_t>(h.vecSize));
  if (bytes.size() != expected)
    throwInputError(file, "",
                    "size " + std::to_string(bytes.size()) + " bytes does not match the header (" +
                        std::to_string(h.count) + " samples of " + std::to_string(h.vecSize) +
                        " values need " + std::to_string(expected) + " bytes)");
  return h;
}

}  // namespace

VecHeader readVecHeader(const std::filesystem::path& path) {
  return parseHeader(path, readFile(path));
}

std::vector<cv::Mat> readVecFile(const std::filesystem::path& path, int w, int h, int maxCount) {
  const std::string bytes = readFile(path);
  VecHeader hd = parseHeader(path, bytes);
  if (hd.count > 0 && hd.vecSize != w * h)
    throwInputError(path.string(), "",
                    "vecSize " + std::to_string(hd.vecSize) + " does not match the window " +
                        sizeText(w, h) + " (expected " + std::to_string(w * h) +
                        "): pass the -w/-h the samples were made with");
  int n = maxCount >= 0 ? std::min(maxCount, hd.count) : hd.count;
  std::vector<cv::Mat> out;
  out.reserve(n);
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data()) + kHeaderBytes;
  for (int i = 0; i < n; ++i) {
    ++p;  // the per-sample zero byte
    cv::Mat s(h, w, CV_8UC1);
    for (int k = 0; k < w * h; ++k, p += 2) {
      int v = static_cast<std::int16_t>(p[0] | (p[1] << 8));
      if (v < 0 || v > 255)
        throwInputError(path.string(), "",
                        "sample " + std::to_string(i) + " value " + std::to_string(v) +
                            " at pixel " + std::to_string(k) + " is outside 0..255");
      s.data[k] = static_cast<unsigned char>(v);
    }
    out.push_back(std::move(s));
  }
  return out;
}

std::vector<InfoEntry> readInfoFile(const std::filesystem::path& path) {
  std::vector<InfoEntry> out;
  const auto lines = readLines(path);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (blank(lines[i])) continue;
    const std::string where = "line " + std::to_string(i + 1);
    std::istringstream in(lines[i]);
    std::string image;
    long long n = -1;
    in >> image;
    if (!(in >> n) || n < 0 || n > 100000)
      throwInputError(path.string(), where,
                      "expected 'PATH N x y w h ...' with a marker count N >= 0");
    InfoEntry e;
    e.image = resolve(path, image);
    for (long long k = 0; k < n; ++k) {
      long long x, y, w, h;
      if (!(in >> x >> y >> w >> h))
        throwInputError(
            path.string(), where,
            "expected " + std::to_string(n) + " boxes 'x y w h', found " + std::to_string(k));
      if (x < 0 || y < 0 || w <= 0 || h <= 0 || x + w > (1 << 30) || y + h > (1 << 30))
        throwInputError(path.string(), where,
                        "box " + std::to_string(k + 1) + ": expected x, y >= 0 and w, h > 0");
      e.boxes.emplace_back(static_cast<int>(x), static_cast<int>(y), static_cast<int>(w),
                           static_cast<int>(h));
    }
    std::string extra;
    if (in >> extra)
      throwInputError(path.string(), where,
                      "unexpected '" + extra + "' after " + std::to_string(n) + " boxes");
    out.push_back(std::move(e));
  }
  return out;
}

void writeInfoFile(const std::filesystem::path& path, const std::vector<InfoEntry>& entries) {
  std::string text;
  for (const InfoEntry& e : entries) {
    std::string rel = relativeTo(path, e.image);
    if (rel.find_first_of(" \t\n") != std::string::npos)
      throw std::invalid_argument(
          std::string("writeInfoFile: image path contains whitespace: ").append(rel));
    text += rel + " " + std::to_string(e.boxes.size());
    for (const cv::Rect& b : e.boxes)
      for (int v : {b.x, b.y, b.width, b.height}) text.append(" ").append(std::to_string(v));
    text += "\n";
  }
  writeFileAtomic(path, text);
}

std::vector<std::filesystem::path> readBackgroundList(const std::filesystem::path& path) {
  std::vector<std::filesystem::path> out;
  const auto lines = readLines(path);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& line = lines[i];
    if (blank(line)) continue;
    auto b = line.find_first_not_of(" \t"), e = line.find_last_not_of(" \t");
    auto image = resolve(path, line.substr(b, e - b + 1));
    std::error_code ec;
    if (!std::filesystem::is_regular_file(image, ec))
      throwInputError(path.string(), "line " + std::to_string(i + 1),
                      "background image '" + image.string() + "' does not exist");
    out.push_back(std::move(image));
  }
  if (out.empty())
    throwInputError(path.string(), "", "expected at least one background image path");
  return out;
}

std::vector<cv::Mat> readBackgroundImages(const std::vector<std::filesystem::path>& images,
                                          const std::filesystem::path& listFile) {
  std::vector<cv::Mat> out;
  out.reserve(images.size());
  for (const auto& p : images) {
    cv::Mat img = cv::imread(p.string(), cv::IMREAD_GRAYSCALE);
    if (img.empty())
      throwInputError(listFile.string(), "", "cannot read background image '" + p.string() + "'");
    out.push_back(img);
  }
  return out;
}

void writeBackgroundList(const std::filesystem::path& path,
                         const std::vector<std::filesystem::path>& images) {
  std::string text;
  for (const auto& p : images) text += relativeTo(path, p) + "\n";
  writeFileAtomic(path, text);
}

}  // namespace projmark
