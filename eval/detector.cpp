#include "eval/detector.h"

#include <algorithm>
#include <array>
#include <cstdint>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/opencv_xml.h"

namespace projmark {

namespace {

// Writes `node` into `out` as `name` ("" inside a sequence), with the
// cascade's "stages" sequence cut to its first `stages` entries and
// "stageNum" set to match. A generic copy (not the trainer's writer: eval/
// reads any OpenCV cascade and depends on core/ only); numbers keep their
// type and value.
void copyCutNode(cv::FileStorage& out, const std::string& name, const cv::FileNode& node,
                 int stages) {
  auto key = [&] {
    if (!name.empty()) out << name;
  };
  if (node.isMap() || node.isSeq()) {
    key();
    out << (node.isMap() ? "{" : "[");
    int i = 0;
    for (cv::FileNodeIterator it = node.begin(); it != node.end(); ++it, ++i) {
      const cv::FileNode child = *it;
      if (node.isSeq() && name == "stages" && i >= stages) break;
      const std::string childName = node.isMap() ? child.name() : "";
      if (node.isMap() && childName == "stageNum") {
        out << childName << stages;
        continue;
      }
      copyCutNode(out, childName, child, stages);
    }
    out << (node.isMap() ? "}" : "]");
  } else if (node.isInt()) {
    key();
    out << static_cast<int>(node);
  } else if (node.isReal()) {
    key();
    out << static_cast<double>(node);
  } else if (node.isString()) {
    key();
    out << static_cast<std::string>(node);
  }
}

}  // namespace

CascadeDetector::CascadeDetector(const std::filesystem::path& cascadeXml, DetectorOptions options)
    : cascade_(std::make_unique<cv::CascadeClassifier>()), options_(options) {
  if (!(options_.scaleFactor > 1.0)) throwInputError("", "--scale-factor", "expected a number > 1");
  if (options_.minNeighbors < 0) throwInputError("", "--min-neighbors", "expected >= 0");
  if (!(options_.stretchPercentile >= 0 && options_.stretchPercentile <= 100))
    throwInputError("", "--stretch", "expected a percentile in (0, 100], or 0 for off");
  if (!std::filesystem::exists(cascadeXml))
    throwInputError(cascadeXml.string(), "", "cascade file does not exist");
  // Text OpenCV's parser would crash on is refused first (core/opencv_xml.h).
  if (const std::string problem = openCvXmlProblem(readFile(cascadeXml)); !problem.empty())
    throwInputError(cascadeXml.string(), "", problem);
  bool ok = false;
  try {
    ok = cascade_->load(cascadeXml.string());
  } catch (const cv::Exception& e) {
    throwInputError(cascadeXml.string(), "",
                    std::string("OpenCV cannot load the cascade: ") + e.what());
  }
  if (!ok || cascade_->empty())
    throwInputError(cascadeXml.string(), "",
                    "OpenCV cannot load this as a cascade classifier (expected an OpenCV "
                    "cascade XML)");
  if (options_.stages < 0) throwInputError("", "--stages", "expected a number of stages >= 0");
  // The stages are counted (and cut) in OpenCV's current format; the old
  // one (opencv_haartraining's) loads above but is not cut.
  cv::FileStorage in(cascadeXml.string(), cv::FileStorage::READ);
  const cv::FileNode top = in.getFirstTopLevelNode();
  const bool current =
      !top.empty() && top.isMap() && !top["stageType"].empty() && top["stages"].isSeq();
  fileStages_ = current ? static_cast<int>(top["stages"].size()) : 0;
  stages_ = fileStages_;
  if (options_.stages == 0 || options_.stages == fileStages_) return;
  if (!current)
    throwInputError(cascadeXml.string(), "--stages",
                    "a cascade is cut to its first stages only in OpenCV's current format "
                    "(stageType, stages); this file is in the old one");
  if (options_.stages > fileStages_)
    throwInputError(cascadeXml.string(), "--stages",
                    "expected at most the cascade's " + std::to_string(fileStages_) +
                        " stages, got " + std::to_string(options_.stages));
  cv::FileStorage cut(".xml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  copyCutNode(cut, top.name(), top, options_.stages);
  const std::string text = cut.releaseAndGetString();
  cv::FileStorage back(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
  auto shallow = std::make_unique<cv::CascadeClassifier>();
  if (!shallow->read(back.getFirstTopLevelNode()) || shallow->empty())
    throwInputError(cascadeXml.string(), "--stages",
                    "OpenCV cannot read the cascade cut to its first " +
                        std::to_string(options_.stages) + " stages");
  cascade_ = std::move(shallow);
  stages_ = options_.stages;
}

CascadeDetector::~CascadeDetector() = default;
CascadeDetector::CascadeDetector(CascadeDetector&&) noexcept = default;

cv::Size CascadeDetector::windowSize() const {
  return cascade_->getOriginalWindowSize();
}

bool CascadeDetector::isHaar() const {
  return cascade_->getFeatureType() == 0;  // cv::FeatureEvaluator::HAAR
}

cv::Mat prepareForDetection(const cv::Mat& grey, const DetectorOptions& options) {
  CV_Assert(grey.type() == CV_8UC1);
  if (!(options.stretchPercentile > 0) || grey.empty()) return grey;
  std::array<std::uint64_t, 256> hist{};
  for (int y = 0; y < grey.rows; ++y) {
    const unsigned char* row = grey.ptr<unsigned char>(y);
    for (int x = 0; x < grey.cols; ++x) ++hist[row[x]];
  }
  const double want = options.stretchPercentile / 100.0 * static_cast<double>(grey.total());
  double cumulative = 0;
  int level = 255;
  for (int v = 0; v < 256; ++v) {
    cumulative += static_cast<double>(hist[static_cast<std::size_t>(v)]);
    if (cumulative >= want) {
      level = v;
      break;
    }
  }
  const double gain = std::clamp(255.0 / std::max(level, 1), 1.0, 16.0);
  if (gain == 1.0) return grey;
  cv::Mat out;
  grey.convertTo(out, CV_8U, gain);
  return out;
}

std::vector<Detection> CascadeDetector::detect(const cv::Mat& grey, std::int64_t imageId,
                                               std::int64_t categoryId) {
  return detectPrepared(prepareForDetection(grey, options_), imageId, categoryId);
}

std::vector<Detection> CascadeDetector::detectPrepared(const cv::Mat& grey, std::int64_t imageId,
                                                       std::int64_t categoryId) {
  CV_Assert(grey.type() == CV_8UC1);
  std::vector<cv::Rect> rects;
  std::vector<int> neighbours;
  cascade_->detectMultiScale(grey, rects, neighbours, options_.scaleFactor, options_.minNeighbors,
                             0, options_.minSize, options_.maxSize);
  std::vector<Detection> out;
  for (std::size_t i = 0; i < rects.size(); ++i) {
    const cv::Rect& r = rects[i];
    out.push_back({imageId,
                   categoryId,
                   {double(r.x), double(r.y), double(r.width), double(r.height)},
                   double(i < neighbours.size() ? neighbours[i] : 0)});
  }
  std::stable_sort(out.begin(), out.end(), [](const Detection& a, const Detection& b) {
    if (a.score != b.score) return a.score > b.score;
    if (a.bbox.y != b.bbox.y) return a.bbox.y < b.bbox.y;
    if (a.bbox.x != b.bbox.x) return a.bbox.x < b.bbox.x;
    return a.bbox.w < b.bbox.w;
  });
  return out;
}

cv::Mat loadGrey8(const std::filesystem::path& file) {
  if (!std::filesystem::exists(file))
    throwInputError(file.string(), "", "image file does not exist");
  cv::Mat img = cv::imread(file.string(), cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
  if (img.empty()) throwInputError(file.string(), "", "cannot decode image");
  if (img.channels() == 4) cv::cvtColor(img, img, cv::COLOR_BGRA2GRAY);
  if (img.channels() == 3) cv::cvtColor(img, img, cv::COLOR_BGR2GRAY);
  if (img.depth() == CV_16U) {
    img.convertTo(img, CV_8U, 255.0 / 65535.0);
  } else if (img.depth() != CV_8U) {
    cv::Mat tmp;
    cv::normalize(img, tmp, 0, 255, cv::NORM_MINMAX, CV_8U);
    img = tmp;
  }
  return img;
}

std::vector<Detection> detectDataset(CascadeDetector& detector, const CocoDataset& dataset,
                                     std::int64_t categoryId, const ProgressCallback& progress,
                                     const DetectedImageCallback& onImage) {
  std::vector<Detection> all;
  std::uint64_t done = 0;
  for (std::size_t i = 0; i < dataset.images.size(); ++i) {
    const CocoImage& image = dataset.images[i];
    cv::Mat grey = loadGrey8(dataset.imagePath(image));
    if ((image.width && grey.cols != image.width) || (image.height && grey.rows != image.height))
      throwInputError(dataset.file.string(), "/images/" + std::to_string(i),
                      "width x height " + std::to_string(image.width) + "x" +
                          std::to_string(image.height) + " differ from the image file " +
                          dataset.imagePath(image).string() + " (" + std::to_string(grey.cols) +
                          "x" + std::to_string(grey.rows) + ")");
    const cv::Mat seen = prepareForDetection(grey, detector.options());
    std::vector<Detection> d = detector.detectPrepared(seen, image.id, categoryId);
    if (onImage) onImage(image, seen);
    all.insert(all.end(), d.begin(), d.end());
    if (progress) progress({"detect", ++done, dataset.images.size(), "images"});
  }
  return all;
}

std::vector<DepthPoint> scoreShallowerDepths(const std::filesystem::path& cascadeXml,
                                             const DetectorOptions& options, int stages,
                                             const CocoDataset& dataset, std::int64_t categoryId,
                                             const MatchRule& rule,
                                             const std::function<void(const DepthPoint&)>& onDepth,
                                             const ProgressCallback& progress) {
  std::vector<DepthPoint> curve;
  for (int k = 1; k < stages; ++k) {
    DetectorOptions cut = options;
    cut.stages = k;
    CascadeDetector shallow(cascadeXml, cut);
    const std::vector<Detection> d = detectDataset(shallow, dataset, categoryId, progress);
    curve.push_back({k, accumulate(matchDataset(dataset, d, rule)).overall});
    if (onDepth) onDepth(curve.back());
  }
  return curve;
}

}  // namespace projmark
