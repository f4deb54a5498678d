#include "scenes/marker.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "core/math.h"
#include "core/rng.h"
#include "scenes/coded_marker.h"

namespace projmark {
namespace {

// Scale from template pixels to projector pixels (longer side = sizePx).
double templateScale(const MarkerSpec& m) {
  return m.sizePx / std::max(m.templateImage.cols, m.templateImage.rows);
}

// Half extents of the unrotated marker along its local x and y axes.
cv::Point2d localHalfExtents(const MarkerSpec& m) {
  if (m.shape == MarkerShape::Template) {
    double s = templateScale(m);
    return {0.5 * s * m.templateImage.cols, 0.5 * s * m.templateImage.rows};
  }
  return {0.5 * m.sizePx, 0.5 * m.sizePx};
}

// Half extents of the rotated marker along the panel's x and y axes.
cv::Point2d panelHalfExtents(const MarkerSpec& m) {
  if (m.shape == MarkerShape::Circle || m.shape == MarkerShape::Coded)
    return {0.5 * m.sizePx, 0.5 * m.sizePx};
  cv::Point2d h = localHalfExtents(m);
  double t = m.rotationDeg * kPi / 180.0;
  double c = std::abs(std::cos(t)), s = std::abs(std::sin(t));
  // Round away float noise so that 90-degree rotations keep the exact extent.
  auto clean = [](double v) { return std::round(v * 1e9) / 1e9; };
  if (m.shape == MarkerShape::Cross) {
    // The two bars' corners, not the enclosing square's: a cross rotated by
    // 35 degrees reaches 0.5 size (cos + bar sin), not 0.5 size (cos + sin),
    // so the placement margin (its bounding radius) keeps it on the panel.
    double a = 0.5 * m.sizePx, b = 0.5 * m.crossBarFraction * m.sizePx;
    double e = clean(std::max(a * c + b * s, b * c + a * s));
    return {e, e};
  }
  return {clean(h.x * c + h.y * s), clean(h.x * s + h.y * c)};
}

// Area of the convex polygon `poly` clipped to the pixel [px, px+1) x [py, py+1)
// (Sutherland-Hodgman against the four pixel edges, then the shoelace formula).
double clippedArea(std::vector<cv::Point2d> poly, double px, double py) {
  auto clip = [&](auto insideFn, auto intersect) {
    std::vector<cv::Point2d> out;
    for (std::size_t i = 0; i < poly.size(); ++i) {
      cv::Point2d a = poly[i], b = poly[(i + 1) % poly.size()];
      bool ia = insideFn(a), ib = insideFn(b);
      if (ia) out.push_back(a);
      if (ia != ib) out.push_back(intersect(a, b));
    }
    poly = std::move(out);
  };
  auto atX = [](double x) {
    return [x](cv::Point2d a, cv::Point2d b) {
      double t = (x - a.x) / (b.x - a.x);
      return cv::Point2d(x, a.y + t * (b.y - a.y));
    };
  };
  auto atY = [](double y) {
    return [y](cv::Point2d a, cv::Point2d b) {
      double t = (y - a.y) / (b.y - a.y);
      return cv::Point2d(a.x + t * (b.x - a.x), y);
    };
  };
  clip([&](cv::Point2d p) { return p.x >= px; }, atX(px));
  clip([&](cv::Point2d p) { return p.x <= px + 1; }, atX(px + 1));
  clip([&](cv::Point2d p) { return p.y >= py; }, atY(py));
  clip([&](cv::Point2d p) { return p.y <= py + 1; }, atY(py + 1));
  double area = 0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const cv::Point2d& a = poly[i];
    const cv::Point2d& b = poly[(i + 1) % poly.size()];
    area += a.x * b.y - b.x * a.y;
  }
  return 0.5 * std::abs(area);
}

// Evaluates area coverage of panel pixels for one marker. Squares and crosses
// are polygons and get exact areas (their centroids are exact, which the
// placement accuracy relies on); circles, coded markers and templates use a
// 16 x 16 stratified grid with a fixed jitter, so edges are not quantised to
// a regular sub-grid (error well below 1/100 of a pixel area on average).
class CoverageSampler {
 public:
  explicit CoverageSampler(const MarkerSpec& m) : m_(m) {
    double t = m.rotationDeg * kPi / 180.0;
    cos_ = std::cos(t);
    sin_ = std::sin(t);
    if (m.shape == MarkerShape::Coded) code_ = codedMarkerCode(m.codeId);
    radius_ = markerBoundingRadius(m);
    for (int k = 0; k < kGrid * kGrid; ++k) {
      Rng rng{0x6d61726bull, static_cast<std::uint64_t>(k)};
      jitter_[k] = {((k % kGrid) + rng.uniform()) / kGrid, ((k / kGrid) + rng.uniform()) / kGrid};
    }
  }

  // Coverage of the pixel [px, px+1) x [py, py+1) for a marker centred at c.
  float pixel(double px, double py, cv::Point2d c) const {
    // Skip pixels whose nearest point is beyond the bounding circle.
    double nx = std::clamp(c.x, px, px + 1) - c.x, ny = std::clamp(c.y, py, py + 1) - c.y;
    if (nx * nx + ny * ny > radius_ * radius_) return 0.0f;
    if (m_.shape == MarkerShape::Square) {
      double h = 0.5 * m_.sizePx;
      return static_cast<float>(std::min(1.0, clippedArea(rectangle(c, h, h), px, py)));
    }
    if (m_.shape == MarkerShape::Cross) {
      double h = 0.5 * m_.sizePx, w = 0.5 * m_.crossBarFraction * m_.sizePx;
      double a = clippedArea(rectangle(c, h, w), px, py) + clippedArea(rectangle(c, w, h), px, py) -
                 clippedArea(rectangle(c, w, w), px, py);
      return static_cast<float>(std::clamp(a, 0.0, 1.0));
    }
    if (m_.shape == MarkerShape::Coded) {
      // Most pixels lie wholly in the dot, the gap, outside, or inside one
      // ring sector: decide those from the radial range and corner sectors.
      double r = 0.5 * m_.sizePx;
      double fx = std::max(std::abs(px - c.x), std::abs(px + 1 - c.x));
      double fy = std::max(std::abs(py - c.y), std::abs(py + 1 - c.y));
      double rNear = std::sqrt(nx * nx + ny * ny) / r, rFar = std::hypot(fx, fy) / r;
      if (rFar <= kCodedDotRadius) return 1.0f;
      if (rNear >= 1.0 || (rNear > kCodedDotRadius && rFar < kCodedRingInner)) return 0.0f;
      if (rNear > kCodedRingInner && rFar < 1.0) {
        bool first = true, same = true, value = false;
        int firstSector = 0;
        for (auto [ox, oy] : {std::pair{0, 0}, {1, 0}, {0, 1}, {1, 1}}) {
          double dx = px + ox - c.x, dy = py + oy - c.y;
          double lx = dx * cos_ - dy * sin_, ly = dx * sin_ + dy * cos_;
          bool v = codedMarkerInside(code_, lx / r, ly / r);
          int sector = codedMarkerSector(lx, ly);
          if (first) {
            value = v;
            firstSector = sector;
            first = false;
          } else if (sector != firstSector) {
            same = false;
          }
        }
        // A pixel is far smaller than a 30-degree sector here, so equal corner
        // sectors mean the whole pixel is in that sector.
        if (same) return value ? 1.0f : 0.0f;
      }
    }
    if (m_.shape == MarkerShape::Circle) {
      // Whole pixel inside: its farthest corner is within the radius.
      double fx = std::max(std::abs(px - c.x), std::abs(px + 1 - c.x));
      double fy = std::max(std::abs(py - c.y), std::abs(py + 1 - c.y));
      double r = 0.5 * m_.sizePx;
      if (fx * fx + fy * fy <= r * r) return 1.0f;
    }
    double sum = 0;
    for (const cv::Point2d& j : jitter_) {
      double dx = px + j.x - c.x, dy = py + j.y - c.y;
      // Panel offset -> marker-local point (inverse of the counter-clockwise
      // rotation in a y-down image).
      sum += inside(dx * cos_ - dy * sin_, dx * sin_ + dy * cos_);
    }
    return static_cast<float>(sum / (kGrid * kGrid));
  }

 private:
  static constexpr int kGrid = 16;

  // Corners of the rotated rectangle with local half extents (hx, hy).
  std::vector<cv::Point2d> rectangle(cv::Point2d c, double hx, double hy) const {
    std::vector<cv::Point2d> p;
    for (auto [sx, sy] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
      double x = sx * hx, y = sy * hy;
      p.emplace_back(c.x + x * cos_ + y * sin_, c.y - x * sin_ + y * cos_);
    }
    return p;
  }

  double inside(double x, double y) const {
    if (m_.shape == MarkerShape::Coded) {
      double r = 0.5 * m_.sizePx;
      return codedMarkerInside(code_, x / r, y / r) ? 1.0 : 0.0;
    }
    return markerInside(m_, x, y);
  }

  const MarkerSpec& m_;
  double cos_ = 1, sin_ = 0, radius_ = 0;
  std::uint32_t code_ = 0;
  std::array<cv::Point2d, kGrid * kGrid> jitter_;
};

}  // namespace

cv::Mat loadMarkerTemplate(const std::filesystem::path& file) {
  if (!std::filesystem::is_regular_file(file))
    throw InputError(file.string() + ": marker template file not found");
  cv::Mat raw = cv::imread(file.string(), cv::IMREAD_GRAYSCALE | cv::IMREAD_ANYDEPTH);
  if (raw.empty())
    throw InputError(file.string() + ": cannot read marker template (expected a PNG image)");
  double scale = raw.depth() == CV_16U ? 1.0 / 65535.0 : raw.depth() == CV_8U ? 1.0 / 255.0 : 1.0;
  cv::Mat out;
  raw.convertTo(out, CV_32FC1, scale);
  return out;
}

MarkerSpec parseMarkerSpec(const JsonReader& r) {
  MarkerSpec m;
  m.shape = parseMarkerShape(r.choice("shape", kMarkerShapeNames.names(), std::string("square")));
  m.sizePx = r.number("size_px", 26.0, {.min = 0.5, .max = 4096});
  m.rotationDeg = r.number("rotation_deg", 0.0, {.min = -360, .max = 360});
  switch (m.shape) {
    case MarkerShape::Cross:
      m.crossBarFraction =
          r.number("cross_bar_fraction", 0.3, {.min = 0, .max = 1, .exclusiveMin = true});
      break;
    case MarkerShape::Coded:
      m.codeId =
          static_cast<int>(r.integer("code_id", 0, {.min = 0, .max = codedMarkerIdCount() - 1}));
      break;
    case MarkerShape::Template: {
      m.templatePath = r.filePath("template");
      try {
        m.templateImage = loadMarkerTemplate(m.templatePath);
      } catch (const InputError& e) {
        r.failAt("template", e.what());
      }
      break;
    }
    default:
      break;
  }
  r.finish();
  return m;
}

void validateMarkerSpec(const MarkerSpec& m) {
  auto bad = [](const std::string& what) { throw InputError("marker: " + what); };
  if (!(m.sizePx > 0) || !std::isfinite(m.sizePx)) bad("size_px must be > 0");
  if (!std::isfinite(m.rotationDeg)) bad("rotation_deg must be finite");
  if (m.shape == MarkerShape::Cross && !(m.crossBarFraction > 0 && m.crossBarFraction <= 1))
    bad("cross_bar_fraction must be in (0, 1]");
  if (m.shape == MarkerShape::Coded && (m.codeId < 0 || m.codeId >= codedMarkerIdCount()))
    bad("code_id " + std::to_string(m.codeId) + " outside [0, " +
        std::to_string(codedMarkerIdCount() - 1) + "]");
  if (m.shape == MarkerShape::Template &&
      (m.templateImage.empty() || m.templateImage.type() != CV_32FC1))
    bad("template marker without a loaded CV_32FC1 template image");
}

double markerBoundingRadius(const MarkerSpec& m) {
  switch (m.shape) {
    case MarkerShape::Circle:
    case MarkerShape::Coded:
      return 0.5 * m.sizePx;
    case MarkerShape::Cross:
      return 0.5 * m.sizePx * std::hypot(1.0, m.crossBarFraction);
    default: {
      cv::Point2d h = localHalfExtents(m);
      return std::hypot(h.x, h.y);
    }
  }
}

double markerInside(const MarkerSpec& m, double x, double y) {
  double h = 0.5 * m.sizePx;
  switch (m.shape) {
    case MarkerShape::Square:
      return (std::abs(x) <= h && std::abs(y) <= h) ? 1.0 : 0.0;
    case MarkerShape::Circle:
      return (x * x + y * y <= h * h) ? 1.0 : 0.0;
    case MarkerShape::Cross: {
      double w = 0.5 * m.crossBarFraction * m.sizePx;
      bool horizontal = std::abs(x) <= h && std::abs(y) <= w;
      bool vertical = std::abs(y) <= h && std::abs(x) <= w;
      return (horizontal || vertical) ? 1.0 : 0.0;
    }
    case MarkerShape::Coded:
      return codedMarkerInside(codedMarkerCode(m.codeId), x / h, y / h) ? 1.0 : 0.0;
    case MarkerShape::Template: {
      const cv::Mat& t = m.templateImage;
      double s = templateScale(m);
      // Template pixel coordinates with pixel centres at integer + 0.5.
      double u = x / s + 0.5 * t.cols - 0.5, v = y / s + 0.5 * t.rows - 0.5;
      if (u < -0.5 || v < -0.5 || u > t.cols - 0.5 || v > t.rows - 0.5) return 0.0;
      int u0 = static_cast<int>(std::floor(u)), v0 = static_cast<int>(std::floor(v));
      double fu = u - u0, fv = v - v0;
      auto at = [&](int uu, int vv) {
        uu = std::clamp(uu, 0, t.cols - 1);
        vv = std::clamp(vv, 0, t.rows - 1);
        return static_cast<double>(t.at<float>(vv, uu));
      };
      return (1 - fv) * ((1 - fu) * at(u0, v0) + fu * at(u0 + 1, v0)) +
             fv * ((1 - fu) * at(u0, v0 + 1) + fu * at(u0 + 1, v0 + 1));
    }
  }
  return 0.0;
}

cv::Mat rasterizeMarker(const MarkerSpec& m, double subpixelShiftX, double subpixelShiftY) {
  validateMarkerSpec(m);
  if (std::abs(subpixelShiftX) > 1 || std::abs(subpixelShiftY) > 1)
    throw std::invalid_argument("rasterizeMarker: subpixel shifts must lie in [-1, 1]");
  cv::Point2d e = panelHalfExtents(m);
  int n = static_cast<int>(std::ceil(2 * std::max(e.x, e.y) - 1e-9)) + 2;
  cv::Mat out(n, n, CV_32FC1, cv::Scalar(0));
  cv::Point2d c(0.5 * n + subpixelShiftX, 0.5 * n + subpixelShiftY);
  CoverageSampler sampler(m);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) out.at<float>(j, i) = sampler.pixel(i, j, c);
  return out;
}

void drawMarker(const MarkerSpec& m, cv::Point2d centerPx, int id, cv::Mat& panel, cv::Mat& idMap) {
  validateMarkerSpec(m);
  if (panel.type() != CV_32FC1 || idMap.type() != CV_32SC1 || panel.size() != idMap.size())
    throw std::invalid_argument(
        "drawMarker: panel must be CV_32FC1 and idMap CV_32SC1 of one size");
  cv::Point2d e = panelHalfExtents(m);
  double x0 = centerPx.x - e.x, x1 = centerPx.x + e.x;
  double y0 = centerPx.y - e.y, y1 = centerPx.y + e.y;
  if (!std::isfinite(x0) || !std::isfinite(y0) || x0 < 0 || y0 < 0 || x1 > panel.cols ||
      y1 > panel.rows) {
    std::ostringstream msg;
    msg << "marker " << id << " (" << markerShapeName(m.shape) << ", " << m.sizePx
        << " px) centred at (" << centerPx.x << ", " << centerPx.y << ") extends outside the "
        << panel.cols << " x " << panel.rows << " projector panel";
    throw InputError(msg.str());
  }
  int i0 = static_cast<int>(std::floor(x0)),
      i1 = std::min(panel.cols, static_cast<int>(std::ceil(x1)));
  int j0 = static_cast<int>(std::floor(y0)),
      j1 = std::min(panel.rows, static_cast<int>(std::ceil(y1)));
  CoverageSampler sampler(m);
  for (int j = j0; j < j1; ++j) {
    float* p = panel.ptr<float>(j);
    int* ids = idMap.ptr<int>(j);
    for (int i = i0; i < i1; ++i) {
      float c = sampler.pixel(i, j, centerPx);
      if (c <= 0) continue;
      p[i] = std::max(p[i], c);
      if (c >= 0.5f) ids[i] = id;
    }
  }
}

cv::Point2d markerPanelHalfExtents(const MarkerSpec& m) {
  validateMarkerSpec(m);
  return panelHalfExtents(m);
}

}  // namespace projmark
