#include "generator/labels.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <opencv2/imgproc.hpp>

namespace projmark {

std::vector<MarkerRegion> markerRegions(const cv::Mat& markerId) {
  CV_Assert(markerId.type() == CV_32SC1);
  std::map<int, MarkerRegion> regions;
  for (int y = 0; y < markerId.rows; ++y) {
    const int* row = markerId.ptr<int>(y);
    for (int x = 0; x < markerId.cols; ++x) {
      int id = row[x];
      if (id < 0) continue;
      auto [it, fresh] = regions.try_emplace(id);
      MarkerRegion& r = it->second;
      if (fresh) {
        r.id = id;
        r.box = cv::Rect(x, y, 1, 1);
      } else {
        r.box |= cv::Rect(x, y, 1, 1);
      }
      ++r.pixels;
    }
  }
  std::vector<MarkerRegion> out;
  for (auto& [id, r] : regions) out.push_back(r);
  return out;
}

namespace {

struct Stats {
  double sum = 0, sumSq = 0;
  int n = 0;
  void add(double v) {
    sum += v;
    sumSq += v * v;
    ++n;
  }
  double mean() const { return n ? sum / n : 0.0; }
  // Unbiased sample variance.
  double variance() const {
    if (n < 2) return 0.0;
    double m = mean();
    return std::max(0.0, (sumSq - n * m * m) / (n - 1));
  }
};

}  // namespace

ExposureEvidence measureMarker(const LabelInputs& in, const MarkerRegion& region,
                               const LabelThresholds& t) {
  ExposureEvidence e;
  e.pixels = region.pixels;
  const cv::Rect& b = region.box;
  const int W = in.markerId.cols, H = in.markerId.rows;
  int m = t.borderMarginPx;
  e.touchesBorder = b.x <= m || b.y <= m || b.x + b.width >= W - m || b.y + b.height >= H - m;

  // Local window: the box grown by the ring's outer distance.
  int side = std::max(b.width, b.height);
  int ringInner = std::max(2, static_cast<int>(std::lround(t.ringInnerFraction * side)));
  int ringOuter =
      ringInner + std::max(3, static_cast<int>(std::lround(t.ringWidthFraction * side)));
  cv::Rect win(b.x - ringOuter - 1, b.y - ringOuter - 1, b.width + 2 * ringOuter + 2,
               b.height + 2 * ringOuter + 2);
  win &= cv::Rect(0, 0, W, H);
  cv::Mat ids = in.markerId(win);
  cv::Mat notMask = (ids != region.id);  // 255 outside the marker
  cv::Mat dist;
  cv::distanceTransform(notMask, dist, cv::DIST_C, 3, CV_32F);  // Chebyshev px to the marker
  // Pixels at distance 1 touch the edge; the grid test uses the marker's
  // interior only, so edge blur is not mistaken for a grid.
  cv::Mat maskInv = (ids == region.id);
  cv::Mat interiorDist;
  cv::distanceTransform(maskInv, interiorDist, cv::DIST_C, 3, CV_32F);

  const double dnRange = std::max(1.0, in.saturationDn - in.blackDn);
  const double s =
      std::sqrt(std::clamp(in.fillFactor, 0.0, 1.0));  // lit square side in a panel pixel
  const bool haveGrid = !in.projectorPx.empty() && s < 0.999;
  Stats markerDn, ringDn, core, gap;
  double markerProj = 0, markerOther = 0, ringProj = 0;
  int markerSat = 0, ringSat = 0, ringN = 0;
  for (int y = 0; y < win.height; ++y) {
    const int gy = y + win.y;
    const int* idRow = in.markerId.ptr<int>(gy);
    const float* dRow = dist.ptr<float>(y);
    const float* iRow = interiorDist.ptr<float>(y);
    const std::uint16_t* dnRow = in.dn.ptr<std::uint16_t>(gy);
    const float* radRow = in.radiance.ptr<float>(gy);
    const float* projRow = in.projectorLight.ptr<float>(gy);
    for (int x = 0; x < win.width; ++x) {
      const int gx = x + win.x;
      const double dn = dnRow[gx];
      const bool saturated = dn >= in.saturationDn;
      if (idRow[gx] == region.id) {
        markerDn.add(dn);
        markerProj += projRow[gx];
        markerOther += std::max(0.0f, radRow[gx] - projRow[gx]);
        markerSat += saturated;
        if (haveGrid && iRow[x] >= 2 && !saturated) {
          cv::Vec2f p = in.projectorPx.at<cv::Vec2f>(gy, gx);
          if (std::isfinite(p[0]) && std::isfinite(p[1])) {
            // Distance of the sample from its panel pixel's centre, in
            // panel pixels (Chebyshev): beyond s/2 it lies in the dark grid.
            double du = std::abs(p[0] - std::floor(p[0]) - 0.5);
            double dv = std::abs(p[1] - std::floor(p[1]) - 0.5);
            double d = std::max(du, dv);
            if (d >= 0.5 * s)
              gap.add(dn);
            else if (d < 0.5 * s - 0.15)
              core.add(dn);
          }
        }
      } else if (dRow[x] > ringInner && dRow[x] <= ringOuter && idRow[gx] < 0) {
        ringDn.add(dn);
        ringProj += projRow[gx];
        ringSat += saturated;
        ++ringN;
      }
    }
  }
  const int n = std::max(1, markerDn.n);
  e.reflectionRatio = markerProj > 0 ? markerOther / markerProj : (markerOther > 0 ? 1e9 : 0.0);
  e.saturatedMarker = static_cast<double>(markerSat) / n;
  if (ringN > 0) {
    e.ringProjectorRatio = markerProj > 0 ? (ringProj / ringN) / (markerProj / n) : 0.0;
    e.saturatedRing = static_cast<double>(ringSat) / ringN;
    e.signalFraction = (markerDn.mean() - ringDn.mean()) / dnRange;
  } else {
    e.signalFraction = (markerDn.mean() - in.blackDn) / dnRange;
  }
  if (core.n >= 8 && gap.n >= 8) {
    double diff = core.mean() - gap.mean();
    double se = std::sqrt(core.variance() / core.n + gap.variance() / gap.n);
    e.gridContrast = diff / std::max(1.0, core.mean() - in.blackDn);
    e.gridZ = se > 0 ? diff / se : (diff > 0 ? 1e9 : 0.0);
  }
  return e;
}

ExposureClass classifyExposure(const ExposureEvidence& e, const LabelThresholds& t) {
  if (e.touchesBorder || e.pixels < t.minPixels || e.reflectionRatio >= t.reflectionRatio)
    return ExposureClass::Excluded;
  // Clipped into its surround: the marker and most of its ring saturated, so
  // that it barely stands out; no gain recovers what the ADC clipped.
  if (e.saturatedMarker >= t.saturatedMarkerFraction &&
      e.saturatedRing >= t.clippedSurroundFraction && e.signalFraction < t.minSignalFraction)
    return ExposureClass::Excluded;
  if (e.ringProjectorRatio >= t.ringProjectorFraction ||
      e.saturatedMarker >= t.saturatedMarkerFraction || e.saturatedRing >= t.saturatedRingFraction)
    return ExposureClass::Overexposed;
  if ((e.gridZ >= t.gridZ && e.gridContrast >= t.gridContrast) ||
      e.signalFraction < t.minSignalFraction)
    return ExposureClass::Underexposed;
  return ExposureClass::Normal;
}

std::vector<MarkerLabel> labelMarkers(const LabelInputs& in, const LabelThresholds& t) {
  CV_Assert(in.dn.type() == CV_16UC1 && in.radiance.type() == CV_32FC1 &&
            in.projectorLight.type() == CV_32FC1 && in.markerId.type() == CV_32SC1);
  CV_Assert(in.dn.size() == in.markerId.size() && in.radiance.size() == in.markerId.size() &&
            in.projectorLight.size() == in.markerId.size());
  CV_Assert(in.projectorPx.empty() ||
            (in.projectorPx.type() == CV_32FC2 && in.projectorPx.size() == in.markerId.size()));
  std::vector<MarkerLabel> out;
  for (const MarkerRegion& r : markerRegions(in.markerId)) {
    MarkerLabel l;
    l.region = r;
    l.evidence = measureMarker(in, r, t);
    l.exposure = classifyExposure(l.evidence, t);
    out.push_back(l);
  }
  return out;
}

std::vector<std::uint32_t> markerRleCounts(const cv::Mat& markerId, int id) {
  CV_Assert(markerId.type() == CV_32SC1);
  const std::uint64_t h = static_cast<std::uint64_t>(markerId.rows);
  const std::uint64_t total = h * static_cast<std::uint64_t>(markerId.cols);
  std::vector<std::uint32_t> counts;
  std::uint64_t runStart = 0;  // linear (column-major) index where the current run began
  bool inside = false;         // the current run is of mask pixels
  // Column-major scan; each run boundary closes the run before it.
  for (int x = 0; x < markerId.cols; ++x)
    for (int y = 0; y < markerId.rows; ++y) {
      const bool m = markerId.at<int>(y, x) == id;
      if (m == inside) continue;
      const std::uint64_t k = static_cast<std::uint64_t>(x) * h + static_cast<std::uint64_t>(y);
      counts.push_back(static_cast<std::uint32_t>(k - runStart));
      runStart = k;
      inside = m;
    }
  counts.push_back(static_cast<std::uint32_t>(total - runStart));
  return counts;
}

cv::Rect positiveCropRect(const cv::Rect& box, double primitiveToBackground, cv::Size sampleSize) {
  double side = primitiveToBackground * std::max(box.width, box.height);
  double unit = side / std::min(sampleSize.width, sampleSize.height);
  int w = std::max(1, static_cast<int>(std::lround(unit * sampleSize.width)));
  int h = std::max(1, static_cast<int>(std::lround(unit * sampleSize.height)));
  double cx = box.x + 0.5 * box.width, cy = box.y + 0.5 * box.height;
  return {static_cast<int>(std::lround(cx - 0.5 * w)), static_cast<int>(std::lround(cy - 0.5 * h)),
          w, h};
}

}  // namespace projmark
