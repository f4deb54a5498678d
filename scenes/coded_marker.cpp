#include "scenes/coded_marker.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "core/math.h"

namespace projmark {
namespace {

constexpr std::uint32_t kMask = (1u << kCodedMarkerBits) - 1u;

std::uint32_t rotateLeft(std::uint32_t w, int k) {
  k %= kCodedMarkerBits;
  if (k == 0) return w & kMask;
  return ((w << k) | (w >> (kCodedMarkerBits - k))) & kMask;
}

// Longest cyclic run of equal bits.
int longestCyclicRun(std::uint32_t w) {
  int best = 0;
  for (int start = 0; start < kCodedMarkerBits; ++start) {
    int bit = (w >> start) & 1u;
    int run = 0;
    while (run < kCodedMarkerBits &&
           (((w >> ((start + run) % kCodedMarkerBits)) & 1u) == static_cast<unsigned>(bit)))
      ++run;
    best = std::max(best, run);
  }
  return best;
}

// The table of canonical words, built once.
const std::vector<std::uint32_t>& codeTable() {
  static const std::vector<std::uint32_t> table = [] {
    std::vector<std::uint32_t> t;
    for (std::uint32_t w = 1; w < kMask; ++w) {
      if (canonicalRotation(w) != w) continue;
      if (longestCyclicRun(w) > kCodedMarkerMaxRun) continue;
      t.push_back(w);
    }
    return t;
  }();
  return table;
}

}  // namespace

std::uint32_t canonicalRotation(std::uint32_t code) {
  code &= kMask;
  std::uint32_t best = code;
  for (int k = 1; k < kCodedMarkerBits; ++k) best = std::min(best, rotateLeft(code, k));
  return best;
}

int codedMarkerIdCount() {
  return static_cast<int>(codeTable().size());
}

std::uint32_t codedMarkerCode(int id) {
  const auto& t = codeTable();
  if (id < 0 || id >= static_cast<int>(t.size()))
    throw std::out_of_range("coded marker id " + std::to_string(id) + " outside [0, " +
                            std::to_string(t.size()) + ")");
  return t[static_cast<std::size_t>(id)];
}

std::optional<int> codedMarkerIdFromCode(std::uint32_t code) {
  if (code > kMask) return std::nullopt;
  const auto& t = codeTable();
  std::uint32_t c = canonicalRotation(code);
  auto it = std::lower_bound(t.begin(), t.end(), c);
  if (it == t.end() || *it != c) return std::nullopt;
  return static_cast<int>(it - t.begin());
}

bool codedMarkerInside(std::uint32_t code, double x, double y) {
  double r2 = x * x + y * y;
  if (r2 <= kCodedDotRadius * kCodedDotRadius) return true;
  if (r2 < kCodedRingInner * kCodedRingInner || r2 > 1.0) return false;
  return (code >> codedMarkerSector(x, y)) & 1u;
}

int codedMarkerSector(double x, double y) {
  // Counter-clockwise in the image: y points down, so the angle uses -y.
  double a = std::atan2(-y, x);
  if (a < 0) a += 2 * kPi;
  int sector = static_cast<int>(a / (2 * kPi) * kCodedMarkerBits);
  return std::clamp(sector, 0, kCodedMarkerBits - 1);
}

}  // namespace projmark

// ---- decoder ----

namespace projmark {
namespace {

constexpr int kSamplesPerSector = 32;

double bilinear(const cv::Mat& img, double x, double y) {
  x = std::clamp(x, 0.0, img.cols - 1.0);
  y = std::clamp(y, 0.0, img.rows - 1.0);
  int x0 = std::min(static_cast<int>(x), img.cols - 2 < 0 ? 0 : img.cols - 2);
  int y0 = std::min(static_cast<int>(y), img.rows - 2 < 0 ? 0 : img.rows - 2);
  int x1 = std::min(x0 + 1, img.cols - 1), y1 = std::min(y0 + 1, img.rows - 1);
  double fx = x - x0, fy = y - y0;
  return (1 - fy) * ((1 - fx) * img.at<float>(y0, x0) + fx * img.at<float>(y0, x1)) +
         fy * ((1 - fx) * img.at<float>(y1, x0) + fx * img.at<float>(y1, x1));
}

}  // namespace

std::optional<CodedMarkerReading> readCodedMarker(const cv::Mat& greyImage,
                                                  cv::Point2d approxCenter, double approxRadiusPx) {
  if (greyImage.empty() || greyImage.channels() != 1 || !(approxRadiusPx > 1)) return std::nullopt;
  // Window around the marker (whole image coordinates kept via `origin`).
  int half = static_cast<int>(std::ceil(1.6 * approxRadiusPx)) + 2;
  cv::Rect win(static_cast<int>(std::floor(approxCenter.x)) - half,
               static_cast<int>(std::floor(approxCenter.y)) - half, 2 * half + 1, 2 * half + 1);
  win &= cv::Rect(0, 0, greyImage.cols, greyImage.rows);
  if (win.width < 8 || win.height < 8) return std::nullopt;
  cv::Mat roi;
  greyImage(win).convertTo(roi, CV_32F);
  cv::Point2d origin(win.x, win.y);

  // Mild smoothing against pixel noise (sigma grows with the marker size but
  // stays below a fraction of the gap width R/3).
  double sigma = std::clamp(approxRadiusPx / 30.0, 0.5, 1.5);
  cv::Mat smooth;
  cv::GaussianBlur(roi, smooth, cv::Size(0, 0), sigma);
  double lo, hi;
  cv::minMaxLoc(smooth, &lo, &hi);
  if (!(hi > lo)) return std::nullopt;
  cv::Mat bytes;
  smooth.convertTo(bytes, CV_8U, 255.0 / (hi - lo), -255.0 * lo / (hi - lo));
  cv::Mat binary;
  cv::threshold(bytes, binary, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);

  // The dot: the component whose centroid is nearest the expected centre.
  cv::Mat labels, stats, centroids;
  int n = cv::connectedComponentsWithStats(binary, labels, stats, centroids, 8, CV_32S);
  cv::Point2d c0 = approxCenter - origin;
  double expectedDotArea = CV_PI * std::pow(approxRadiusPx * kCodedDotRadius, 2);
  int best = -1;
  double bestDist = 0.6 * approxRadiusPx;
  for (int k = 1; k < n; ++k) {
    double area = stats.at<int>(k, cv::CC_STAT_AREA);
    if (area < 0.1 * expectedDotArea || area > 4.0 * expectedDotArea || area < 3) continue;
    cv::Point2d c(centroids.at<double>(k, 0), centroids.at<double>(k, 1));
    double d = cv::norm(c - c0);
    if (d < bestDist) {
      bestDist = d;
      best = k;
    }
  }
  if (best < 0) return std::nullopt;

  // Ellipse of the dot from its second moments.
  cv::Mat mask = labels == best;
  cv::Moments mo = cv::moments(mask, true);
  if (mo.m00 <= 0) return std::nullopt;
  cv::Point2d c(mo.m10 / mo.m00, mo.m01 / mo.m00);
  double cxx = mo.mu20 / mo.m00, cyy = mo.mu02 / mo.m00, cxy = mo.mu11 / mo.m00;
  // A binary blob of a filled ellipse has variance a^2/4 along an axis; the
  // 1/12 px^2 of pixel quantisation is removed.
  double tr = cxx + cyy, det = cxx * cyy - cxy * cxy;
  double disc = std::sqrt(std::max(0.0, tr * tr / 4 - det));
  double l1 = tr / 2 + disc, l2 = tr / 2 - disc;
  if (!(l2 > 0)) return std::nullopt;
  double a = 2 * std::sqrt(std::max(1e-6, l1 - 1.0 / 12)),
         b = 2 * std::sqrt(std::max(1e-6, l2 - 1.0 / 12));
  double theta = 0.5 * std::atan2(2 * cxy, cxx - cyy);  // major axis direction
  cv::Matx22d A(std::cos(theta) * a, -std::sin(theta) * b, std::sin(theta) * a,
                std::cos(theta) * b);
  if (b < 0.8) return std::nullopt;  // dot too small to read the ring
  // Keep the map orientation-preserving (det > 0) so "counter-clockwise"
  // is the same in the panel and the image.
  auto at = [&](double rho, double t) {
    // Counter-clockwise in a y-down image: (cos t, -sin t).
    cv::Vec2d u(rho * std::cos(t), -rho * std::sin(t));
    cv::Vec2d p = A * u;
    return bilinear(roi, c.x + p[0], c.y + p[1]);
  };

  auto atSmooth = [&](double rho, double t) {
    cv::Vec2d u(rho * std::cos(t), -rho * std::sin(t));
    cv::Vec2d p = A * u;
    return bilinear(smooth, c.x + p[0], c.y + p[1]);
  };

  // Levels: dot (inside 0.5 dot radii) and gap (1.5 dot radii, all around).
  constexpr int kAngles = kCodedMarkerBits * kSamplesPerSector;
  double dotLevel = 0, gapLevel = 0;
  for (int k = 0; k < kAngles; ++k) {
    double t = 2 * CV_PI * (k + 0.5) / kAngles;
    dotLevel += at(0.4, t);
    gapLevel += at(1.5, t);
  }
  dotLevel /= kAngles;
  gapLevel /= kAngles;
  double contrast = (dotLevel - gapLevel) / std::max(1e-12, std::abs(dotLevel));
  if (!(contrast > 0.2)) return std::nullopt;
  double mid = 0.5 * (dotLevel + gapLevel);

  // Ring profile: the brightest smoothed value along each ray across the ring
  // band (1.9 .. 3.1 dot radii; the ring spans 2 .. 3). Taking the maximum
  // rather than fixed radii tolerates the offset and scale difference between
  // the dot's and the ring's ellipses under perspective.
  std::vector<double> ring(kAngles);
  for (int k = 0; k < kAngles; ++k) {
    double t = 2 * CV_PI * (k + 0.5) / kAngles;
    double best = -1e300;
    for (int q = 0; q <= 8; ++q) best = std::max(best, atSmooth(1.9 + 0.15 * q, t));
    ring[k] = best;
  }
  // Phase search: sector centres (the middle half of each sector) should be
  // far from the mid level.
  double bestScore = -1;
  std::uint32_t bestCode = 0;
  for (int phase = 0; phase < kSamplesPerSector; ++phase) {
    double score = 0;
    std::uint32_t code = 0;
    for (int s = 0; s < kCodedMarkerBits; ++s) {
      double sum = 0;
      int cnt = 0;
      for (int q = kSamplesPerSector / 4; q < 3 * kSamplesPerSector / 4; ++q, ++cnt)
        sum += ring[(phase + s * kSamplesPerSector + q) % kAngles];
      double mean = sum / cnt;
      if (mean > mid) code |= 1u << s;
      score += std::abs(mean - mid);
    }
    if (score > bestScore) {
      bestScore = score;
      bestCode = code;
    }
  }
  auto id = codedMarkerIdFromCode(bestCode);
  if (!id) return std::nullopt;
  CodedMarkerReading r;
  r.id = *id;
  r.code = bestCode;
  r.center = c + origin;
  r.dotAxes = {a, b};
  r.contrast = contrast;
  return r;
}

std::optional<int> decodeCodedMarker(const cv::Mat& greyImage, cv::Point2d approxCenter,
                                     double approxRadiusPx) {
  auto r = readCodedMarker(greyImage, approxCenter, approxRadiusPx);
  if (!r) return std::nullopt;
  return r->id;
}

}  // namespace projmark
