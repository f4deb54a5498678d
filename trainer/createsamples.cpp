#include "trainer/createsamples.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/limits.h"
#include "core/png_chunks.h"
#include "trainer/background_reader.h"

namespace projmark::trainer {

int infoInterpolation(cv::Size box, cv::Size window) {
  return box.width >= window.width && box.height >= window.height ? cv::INTER_AREA
                                                                  : cv::INTER_LINEAR_EXACT;
}

cv::Mat infoSample(const cv::Mat& image, const cv::Rect& box, cv::Size window) {
  cv::Mat out;
  cv::resize(image(box), out, window, 0, 0, infoInterpolation(box.size(), window));
  return out;
}

cv::Mat decodeTemplate(std::string_view bytes, const std::string& file) {
  if (bytes.empty()) throwInputError(file, "", "-img: the image file is empty");
  if (bytes.size() > std::size_t(INT_MAX))
    throwInputError(file, "", "-img: the image file is larger than 2 GiB");
  // Before the decoder: libpng allocates what a chunk declares (core/png_chunks.h).
  if (const std::string problem = pngChunkProblem(bytes); !problem.empty())
    throwInputError(file, "", "-img: " + problem);
  cv::Mat img;
  try {
    const cv::Mat buf(1, static_cast<int>(bytes.size()), CV_8UC1,
                      const_cast<char*>(bytes.data()));  // read only
    img = cv::imdecode(buf, cv::IMREAD_GRAYSCALE);
  } catch (const cv::Exception& e) {
    throwInputError(file, "", std::string("-img: cannot decode the image: ") + e.what());
  }
  if (img.empty()) throwInputError(file, "", "-img: cannot read the image");
  checkLimit(Limit::ImagePixels, double(img.cols) * img.rows, file, "-img",
             "marker template width x height");
  return img;
}

SampleDistorter::SampleDistorter(const cv::Mat& marker, const DistortParams& params) : p_(params) {
  if (marker.empty() || marker.type() != CV_8UC1)
    throw std::invalid_argument("SampleDistorter: expected a CV_8UC1 template");
  src_ = marker.clone();
  mask_.create(marker.size(), CV_8UC1);
  for (int r = 0; r < marker.rows; ++r)
    for (int c = 0; c < marker.cols; ++c) {
      const int v = marker.at<uchar>(r, c);
      mask_.at<uchar>(r, c) = std::abs(v - p_.bgColor) <= p_.bgThresh ? 0 : 255;
    }
  cv::Mat eroded, dilated;
  cv::erode(marker, eroded, cv::Mat());
  cv::dilate(marker, dilated, cv::Mat());
  for (int r = 0; r < marker.rows; ++r)
    for (int c = 0; c < marker.cols; ++c) {
      if (mask_.at<uchar>(r, c)) continue;
      // Differences wrap as the tool's unsigned bytes do: a neighbour on the
      // other side of bgColor never counts.
      const auto de = static_cast<uchar>(p_.bgColor - eroded.at<uchar>(r, c));
      const auto dd = static_cast<uchar>(dilated.at<uchar>(r, c) - p_.bgColor);
      if (de >= dd && de > p_.bgThresh) src_.at<uchar>(r, c) = eroded.at<uchar>(r, c);
      if (dd > de && dd > p_.bgThresh) src_.at<uchar>(r, c) = dilated.at<uchar>(r, c);
    }
}

void SampleDistorter::place(cv::Mat& target, cv::RNG& rng, bool inverse, bool inscribe) const {
  const int w = src_.cols, h = src_.rows, dx = w / 2, dy = h / 2;
  // The rotation and the viewing distance.
  const double ax = rng.uniform(-p_.maxXAngle, p_.maxXAngle);
  const double ay = (p_.maxYAngle - std::abs(ax)) * rng.uniform(-1.0, 1.0);
  const double az = rng.uniform(-p_.maxZAngle, p_.maxZAngle);
  const double dist = (3.0 + rng.uniform(-1.0, 1.0)) * w;
  cv::Matx33d R;
  cv::Rodrigues(cv::Vec3d(ax, ay, az), R);
  const double hw = 0.5 * w, hh = 0.5 * h;
  const cv::Vec3d corner[4] = {{-hw, -hh, 0}, {hw, -hh, 0}, {hw, hh, 0}, {-hw, hh, 0}};
  cv::Point2f quad[4];
  auto unplaceable = [&](const std::string& why) {
    char angles[96];
    std::snprintf(angles, sizeof angles, " (rotation %.3g, %.3g, %.3g rad, distance %.3g px)", ax,
                  ay, az, dist);
    return TemplateError("the " + std::to_string(w) + "x" + std::to_string(h) + " template " + why +
                         angles + ": the viewing distance is 2 to 4 template widths, so " +
                         "use a template less tall against its width or smaller -maxxangle");
  };
  for (int i = 0; i < 4; ++i) {
    const cv::Vec3d v = R * corner[i];
    // A corner at or behind the viewpoint has no projection (the tool's
    // formula would flip or blow it up).
    if (!(dist + v[2] > 0)) throw unplaceable("passes behind the viewpoint at a drawn rotation");
    const double f = dist / (dist + v[2]);
    quad[i] =
        cv::Point2f(static_cast<float>(v[0] * f + hw + dx), static_cast<float>(v[1] * f + hh + dy));
  }
  // The template's corner pixels go to the quad on a canvas of twice its size.
  const cv::Point2f from[4] = {{0.f, 0.f},
                               {static_cast<float>(w - 1), 0.f},
                               {static_cast<float>(w - 1), static_cast<float>(h - 1)},
                               {0.f, static_cast<float>(h - 1)}};
  const cv::Mat H = cv::getPerspectiveTransform(from, quad);
  const cv::Size canvas(w + 2 * dx, h + 2 * dy);
  cv::Mat img(canvas, CV_8UC1, cv::Scalar(p_.bgColor)), alpha;
  cv::warpPerspective(src_, img, H, canvas, cv::INTER_LINEAR, cv::BORDER_TRANSPARENT);
  cv::warpPerspective(mask_, alpha, H, canvas, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
  cv::GaussianBlur(alpha, alpha, cv::Size(3, 3), 0, 0);

  cv::Rect cr(dx, dy, w, h);
  if (inscribe) {
    cr.x = static_cast<int>(std::min(quad[0].x, quad[3].x));
    cr.y = static_cast<int>(std::min(quad[0].y, quad[1].y));
    cr.width = static_cast<int>(std::max(quad[1].x, quad[2].x) + 0.5f) - cr.x;
    cr.height = static_cast<int>(std::max(quad[2].y, quad[3].y) + 0.5f) - cr.y;
  }
  // The tool draws a shift and a scale of the box here, both with a range of
  // zero in its two modes: the draws keep its sequence, the box is unchanged.
  rng.uniform(0., 0.);
  rng.uniform(0., 0.);
  rng.uniform(0., 0.);
  // The target's aspect around the box's centre, clipped to the canvas.
  const float scale = std::max(static_cast<float>(cr.width) / target.cols,
                               static_cast<float>(cr.height) / target.rows);
  cv::Rect roi(static_cast<int>(-0.5f * (scale * target.cols - cr.width) + cr.x),
               static_cast<int>(-0.5f * (scale * target.rows - cr.height) + cr.y),
               static_cast<int>(scale * target.cols), static_cast<int>(scale * target.rows));
  roi &= cv::Rect(cv::Point(0, 0), canvas);
  if (roi.empty()) throw unplaceable("projects outside its canvas at a drawn rotation");
  cv::Mat fg, a;
  cv::resize(img(roi), fg, target.size(), 0, 0, cv::INTER_LINEAR_EXACT);
  cv::resize(alpha(roi), a, target.size(), 0, 0, cv::INTER_LINEAR_EXACT);
  const int dev = rng.uniform(-p_.maxIntensityDev, p_.maxIntensityDev);
  for (int r = 0; r < target.rows; ++r) {
    uchar* t = target.ptr<uchar>(r);
    const uchar* f = fg.ptr<uchar>(r);
    const uchar* al = a.ptr<uchar>(r);
    for (int c = 0; c < target.cols; ++c) {
      int v = std::clamp(dev + f[c], 0, 255);
      if (inverse) v ^= 0xFF;
      t[c] = static_cast<uchar>((v * al[c] + (255 - al[c]) * t[c]) / 255);
    }
  }
}

namespace {

bool drawInverse(const DistortParams& p, cv::RNG& rng) {
  if (p.invert == Invert::Random) return rng.uniform(0, 2) != 0;
  return p.invert == Invert::Yes;
}

}  // namespace

cv::Mat padTemplate(const cv::Mat& marker, double context, int bgColor) {
  CV_Assert(marker.type() == CV_8UC1 && context >= 1);
  if (context == 1) return marker;
  const int w = std::max(marker.cols, static_cast<int>(std::lround(context * marker.cols)));
  const int h = std::max(marker.rows, static_cast<int>(std::lround(context * marker.rows)));
  cv::Mat out(h, w, CV_8UC1, cv::Scalar(bgColor));
  marker.copyTo(
      out(cv::Rect((w - marker.cols) / 2, (h - marker.rows) / 2, marker.cols, marker.rows)));
  return out;
}

std::vector<cv::Mat> distortedSamples(const cv::Mat& marker, const DistortParams& params,
                                      const std::vector<cv::Mat>& backgrounds, int count,
                                      cv::Size window, int rngSeed) {
  SampleDistorter d(marker, params);
  cv::RNG rng(static_cast<std::uint64_t>(static_cast<std::int64_t>(rngSeed)));  // as cv::setRNGSeed
  BackgroundWindowReader reader(backgrounds, window, BackgroundWindowReader::Order::Random, &rng);
  std::vector<cv::Mat> out;
  out.reserve(count);
  for (int i = 0; i < count; ++i) {
    cv::Mat sample;
    if (backgrounds.empty()) {
      sample = cv::Mat(window, CV_8UC1, cv::Scalar(params.bgColor));
    } else if (!reader.next(sample)) {
      throw std::invalid_argument("no background image holds a " + std::to_string(window.width) +
                                  "x" + std::to_string(window.height) + " window");
    }
    const bool inverse = drawInverse(params, rng);
    d.place(sample, rng, inverse, false);
    out.push_back(sample);
  }
  return out;
}

std::string TestSample::fileName() const {
  char name[64];
  std::snprintf(name, sizeof name, "%04d_%04d_%04d_%04d_%04d.jpg", number, box.x, box.y, box.width,
                box.height);
  return name;
}

std::vector<TestSample> testSamples(const cv::Mat& marker, const DistortParams& params,
                                    const std::vector<cv::Mat>& backgrounds, int count,
                                    cv::Size window, double maxScale, int rngSeed) {
  SampleDistorter d(marker, params);
  cv::RNG rng(static_cast<std::uint64_t>(static_cast<std::int64_t>(rngSeed)));  // as cv::setRNGSeed
  // The tool opens its background reader for 10 x 10 windows in this mode.
  BackgroundWindowReader reader(backgrounds, {10, 10}, BackgroundWindowReader::Order::Random, &rng);
  std::vector<TestSample> out;
  count = std::min<int>(count, static_cast<int>(backgrounds.size()));
  for (int i = 0; i < count; ++i) {
    if (!reader.nextImage())
      throw std::invalid_argument("no background image is at least 10x10 pixels");
    cv::Mat img = reader.source().clone();
    if (maxScale < 0)  // once, from the first image, as the tool does
      maxScale = std::min(0.7f * img.cols / window.width, 0.7f * img.rows / window.height);
    if (maxScale < 1.0) continue;
    const float scale = rng.uniform(1.0f, static_cast<float>(maxScale));
    TestSample s;
    s.number = i + 1;
    s.box.width = static_cast<int>(scale * window.width);
    s.box.height = static_cast<int>(scale * window.height);
    s.box.x = static_cast<int>(rng.uniform(0.1, 0.8) * (img.cols - s.box.width));
    s.box.y = static_cast<int>(rng.uniform(0.1, 0.8) * (img.rows - s.box.height));
    const bool inverse = drawInverse(params, rng);
    if (s.box.x < 0 || s.box.y < 0 || s.box.br().x > img.cols || s.box.br().y > img.rows)
      continue;  // the marker at this scale does not fit this image
    cv::Mat part = img(s.box);
    d.place(part, rng, inverse, true);
    s.image = img;
    out.push_back(std::move(s));
  }
  return out;
}

cv::Mat sampleMosaic(const std::vector<cv::Mat>& samples, double scale) {
  if (samples.empty()) return {};
  const cv::Size tile(std::max(1, static_cast<int>(std::ceil(scale * samples[0].cols))),
                      std::max(1, static_cast<int>(std::ceil(scale * samples[0].rows))));
  const int n = static_cast<int>(samples.size());
  const int cols = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n))));
  const int rows = (n + cols - 1) / cols;
  cv::Mat out(rows * (tile.height + 1) - 1, cols * (tile.width + 1) - 1, CV_8UC1, cv::Scalar(128));
  for (int k = 0; k < n; ++k) {
    cv::Mat t = samples[k];
    if (t.size() != tile) cv::resize(samples[k], t, tile, 0, 0, cv::INTER_LINEAR_EXACT);
    t.copyTo(out(cv::Rect((k % cols) * (tile.width + 1), (k / cols) * (tile.height + 1), tile.width,
                          tile.height)));
  }
  return out;
}

}  // namespace projmark::trainer
