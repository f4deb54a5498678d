#include "trainer/drawn_markers.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "core/math.h"
#include "core/rng.h"

namespace projmark::trainer {

namespace {

constexpr int kSuper = 4;  // supersampling of the drawn shapes (anti-aliasing)

// Draws a filled shape into a float canvas at 4x resolution; centre and size
// in output pixels.
void drawShape(cv::Mat& big, DrawnShape shape, cv::Point2d c, double size, double value,
               double angleDeg) {
  const double s = size * kSuper;
  const cv::Point2d C = c * kSuper;
  const int shift = 4;  // sub-pixel bits for cv::fillPoly
  auto P = [&](double x, double y) {
    const double a = angleDeg * kPi / 180, ca = std::cos(a), sa = std::sin(a);
    return cv::Point(static_cast<int>(std::lround((C.x + ca * x - sa * y) * (1 << shift))),
                     static_cast<int>(std::lround((C.y + sa * x + ca * y) * (1 << shift))));
  };
  const cv::Scalar v(value);
  switch (shape) {
    case DrawnShape::Square: {
      std::vector<cv::Point> p = {P(-s / 2, -s / 2), P(s / 2, -s / 2), P(s / 2, s / 2),
                                  P(-s / 2, s / 2)};
      cv::fillPoly(big, std::vector<std::vector<cv::Point>>{p}, v, cv::LINE_8, shift);
      break;
    }
    case DrawnShape::Circle:
      cv::circle(big, P(0, 0), static_cast<int>(std::lround(s / 2 * (1 << shift))), v, cv::FILLED,
                 cv::LINE_8, shift);
      break;
    case DrawnShape::Cross: {
      const double t = s * 0.18;
      std::vector<cv::Point> h = {P(-s / 2, -t), P(s / 2, -t), P(s / 2, t), P(-s / 2, t)};
      std::vector<cv::Point> vv = {P(-t, -s / 2), P(t, -s / 2), P(t, s / 2), P(-t, s / 2)};
      cv::fillPoly(big, std::vector<std::vector<cv::Point>>{h, vv}, v, cv::LINE_8, shift);
      break;
    }
  }
}

// Smooth background: a base level, a linear gradient and low-frequency blobs.
cv::Mat baseBackground(cv::Size size, Rng& rng, double& level) {
  level = rng.uniform(15, 110);
  cv::Mat bg(size, CV_32FC1);
  const double gx = rng.uniform(-40, 40) / size.width, gy = rng.uniform(-40, 40) / size.height;
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      bg.at<float>(y, x) =
          static_cast<float>(level + gx * (x - size.width / 2) + gy * (y - size.height / 2));
  cv::Mat blobs(std::max(2, size.height / 16), std::max(2, size.width / 16), CV_32FC1);
  for (int k = 0; k < blobs.rows * blobs.cols; ++k)
    blobs.at<float>(k) = static_cast<float>(rng.uniform(-12, 12));
  cv::resize(blobs, blobs, size, 0, 0, cv::INTER_CUBIC);
  return bg + blobs;
}

void finish(cv::Mat& img, Rng& rng, cv::Mat& out) {
  const double blur = rng.uniform(0, 1.2);
  if (blur > 0.3) cv::GaussianBlur(img, img, cv::Size(0, 0), blur);
  const double noise = rng.uniform(2, 10);
  for (int k = 0; k < img.rows * img.cols; ++k)
    img.at<float>(k) += static_cast<float>(noise * rng.normal());
  img.convertTo(out, CV_8UC1);  // saturating
}

// Marker-free clutter in `img` (float, output resolution).
void addClutter(cv::Mat& img, DrawnShape shape, Rng& rng, double level) {
  const int n = 3 + static_cast<int>(rng.below(6 + img.cols * img.rows / 4000));
  for (int k = 0; k < n; ++k) {
    const cv::Point a(static_cast<int>(rng.below(img.cols)), static_cast<int>(rng.below(img.rows)));
    const cv::Point b(static_cast<int>(rng.below(img.cols)), static_cast<int>(rng.below(img.rows)));
    const double v = level + rng.uniform(-60, 140);
    switch (rng.below(5)) {
      case 0:
        cv::line(img, a, b, cv::Scalar(v), 1 + static_cast<int>(rng.below(3)), cv::LINE_AA);
        break;
      case 1:
        cv::rectangle(
            img, a,
            a + cv::Point(5 + static_cast<int>(rng.below(60)), 5 + static_cast<int>(rng.below(60))),
            cv::Scalar(v), 1 + static_cast<int>(rng.below(2)), cv::LINE_AA);
        break;
      case 2:
        cv::ellipse(
            img, a,
            cv::Size(4 + static_cast<int>(rng.below(40)), 4 + static_cast<int>(rng.below(40))),
            rng.uniform(0, 180), 0, 360, cv::Scalar(v), 1 + static_cast<int>(rng.below(2)),
            cv::LINE_AA);
        break;
      case 3:
        cv::putText(img, std::string(1, static_cast<char>('A' + rng.below(26))), a,
                    cv::FONT_HERSHEY_SIMPLEX, rng.uniform(0.4, 1.5), cv::Scalar(v),
                    1 + static_cast<int>(rng.below(2)), cv::LINE_AA);
        break;
      default: {
        // A bright marker of another shape: the detector must tell them apart.
        DrawnShape other =
            static_cast<DrawnShape>((static_cast<int>(shape) + 1 + rng.below(2)) % 3);
        cv::Mat big;
        cv::resize(img, big, img.size() * kSuper, 0, 0, cv::INTER_NEAREST);
        drawShape(big, other, cv::Point2d(a), rng.uniform(8, 40), level + rng.uniform(60, 170),
                  rng.uniform(0, 90));
        cv::resize(big, img, img.size(), 0, 0, cv::INTER_AREA);
      }
    }
  }
}

cv::Mat drawMarkerOn(cv::Mat bg, DrawnShape shape, cv::Point2d c, double size, double level,
                     Rng& rng) {
  cv::Mat big;
  cv::resize(bg, big, bg.size() * kSuper, 0, 0, cv::INTER_NEAREST);
  const double value = std::min(255.0, level + rng.uniform(60, 200));
  drawShape(big, shape, c, size, value, shape == DrawnShape::Circle ? 0 : rng.uniform(-4, 4));
  cv::Mat out;
  cv::resize(big, out, bg.size(), 0, 0, cv::INTER_AREA);
  return out;
}

}  // namespace

cv::Mat drawPositive(DrawnShape shape, cv::Size window, std::uint64_t seed, std::uint64_t index) {
  Rng rng{seed, 0x706F73ull, index};
  double level;
  cv::Mat bg = baseBackground(window, rng, level);
  if (rng.below(3) == 0) addClutter(bg, shape, rng, level);  // background clutter around the marker
  const double size = std::min(window.width, window.height) * kDrawnFill * rng.uniform(0.9, 1.1);
  const cv::Point2d c(window.width / 2.0 + rng.uniform(-1, 1),
                      window.height / 2.0 + rng.uniform(-1, 1));
  cv::Mat img = drawMarkerOn(bg, shape, c, size, level, rng), out;
  finish(img, rng, out);
  return out;
}

cv::Mat drawBackground(DrawnShape shape, cv::Size size, std::uint64_t seed, std::uint64_t index) {
  Rng rng{seed, 0x6267ull, index};
  double level;
  cv::Mat img = baseBackground(size, rng, level), out;
  addClutter(img, shape, rng, level);
  finish(img, rng, out);
  return out;
}

DrawnScene drawScene(DrawnShape shape, cv::Size size, int markers, int minPx, int maxPx,
                     std::uint64_t seed, std::uint64_t index) {
  Rng rng{seed, 0x7363ull, index};
  double level;
  cv::Mat img = baseBackground(size, rng, level);
  addClutter(img, shape, rng, level);
  DrawnScene scene;
  for (int tries = 0; tries < 200 && static_cast<int>(scene.markers.size()) < markers; ++tries) {
    const double s = rng.uniform(minPx, maxPx);
    const double win = s / kDrawnFill;
    const cv::Point2d c(rng.uniform(win / 2 + 1, size.width - win / 2 - 1),
                        rng.uniform(win / 2 + 1, size.height - win / 2 - 1));
    cv::Rect w(static_cast<int>(std::lround(c.x - win / 2)),
               static_cast<int>(std::lround(c.y - win / 2)), static_cast<int>(std::lround(win)),
               static_cast<int>(std::lround(win)));
    bool overlaps = false;
    for (const cv::Rect& o : scene.windows) overlaps |= (o & w).area() > 0;
    if (overlaps) continue;
    img = drawMarkerOn(img, shape, c, s, level, rng);
    scene.windows.push_back(w);
    scene.markers.emplace_back(static_cast<int>(std::lround(c.x - s / 2)),
                               static_cast<int>(std::lround(c.y - s / 2)),
                               static_cast<int>(std::lround(s)), static_cast<int>(std::lround(s)));
  }
  finish(img, rng, scene.image);
  return scene;
}

DetectionScore scoreDetections(const std::vector<cv::Rect>& markers,
                               const std::vector<cv::Rect>& found, double minCover) {
  DetectionScore s;
  std::vector<bool> used(found.size(), false);
  for (const cv::Rect& m : markers) {
    int best = -1;
    double bestCover = minCover;
    for (std::size_t k = 0; k < found.size(); ++k) {
      if (used[k]) continue;
      const cv::Rect grown(found[k].x - 2, found[k].y - 2, found[k].width + 4, found[k].height + 4);
      if ((grown & m) != m) continue;
      const double cover = static_cast<double>(m.area()) / found[k].area();
      if (cover >= bestCover) {
        bestCover = cover;
        best = static_cast<int>(k);
      }
    }
    if (best >= 0) {
      used[best] = true;
      ++s.truePositives;
    } else {
      ++s.falseNegatives;
    }
  }
  for (bool u : used) s.falsePositives += !u;
  return s;
}

}  // namespace projmark::trainer
