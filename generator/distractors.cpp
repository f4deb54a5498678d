#include "generator/distractors.h"

#include <algorithm>
#include <cmath>

#include "core/math.h"
#include "scenes/coded_marker.h"

namespace projmark {
namespace {

// The shapes a distractor may take: every built-in shape but the dataset's
// own (the same shape at another size is the marker at another scale, which
// a multi-scale detector must find, not reject).
std::vector<MarkerShape> otherShapes(const MarkerSpec& marker) {
  std::vector<MarkerShape> all = {MarkerShape::Square, MarkerShape::Circle, MarkerShape::Cross,
                                  MarkerShape::Coded};
  std::vector<MarkerShape> out;
  for (MarkerShape s : all)
    if (s != marker.shape) out.push_back(s);
  return out;
}

// A point of the view on the panel, `radius` clear of every labelled marker;
// false after a few tries (a crowded view gets fewer distractors).
bool placeInView(const DistractorRegion& region, double radius, Rng& rng, Eigen::Vector2d& at) {
  for (int attempt = 0; attempt < 16; ++attempt) {
    const Eigen::Vector2d p(region.centerPx.x() + rng.uniform(-1, 1) * region.halfWidthPx,
                            region.centerPx.y() + rng.uniform(-1, 1) * region.halfHeightPx);
    bool clear = true;
    for (const Eigen::Vector2d& m : region.keepClear)
      clear = clear && (p - m).norm() > radius + 3 * region.keepClearRadiusPx;
    if (!clear) continue;
    at = p;
    return true;
  }
  return false;
}

int count(const Distribution& d, Rng& rng) {
  return std::max(0, static_cast<int>(std::lround(d.sample(rng))));
}

// Max-combines a marker's coverage, cut by a line when keep < 1, into the panel.
void drawCutMarker(const PanelDistractor& d, cv::Mat& panel) {
  const double fx = d.centerPx.x() - std::floor(d.centerPx.x());
  const double fy = d.centerPx.y() - std::floor(d.centerPx.y());
  const cv::Mat cover = rasterizeMarker(d.shape, fx, fy);
  const int n = cover.cols;
  const int x0 = static_cast<int>(std::floor(d.centerPx.x())) - n / 2;
  const int y0 = static_cast<int>(std::floor(d.centerPx.y())) - n / 2;
  // The kept side of the cut: local points with p . dir <= offset, where
  // offset runs over the marker's extent along dir from -r (nothing) to +r.
  const Eigen::Vector2d dir(std::cos(d.angleDeg * kDegToRad), std::sin(d.angleDeg * kDegToRad));
  const double r = markerBoundingRadius(d.shape);
  const double offset = (2 * d.keep - 1) * r;
  for (int j = 0; j < n; ++j) {
    const int y = y0 + j;
    if (y < 0 || y >= panel.rows) continue;
    const float* c = cover.ptr<float>(j);
    float* p = panel.ptr<float>(y);
    for (int i = 0; i < n; ++i) {
      const int x = x0 + i;
      if (x < 0 || x >= panel.cols || c[i] <= 0) continue;
      const Eigen::Vector2d local(i + 0.5 - (n / 2 + fx), j + 0.5 - (n / 2 + fy));
      if (d.keep < 1 && local.dot(dir) > offset) continue;
      p[x] = std::max(p[x], static_cast<float>(d.level * c[i]));
    }
  }
}

// Fringe fields and patches: a rotated rectangle, constant or modulated.
void drawRectangle(const PanelDistractor& d, cv::Mat& panel) {
  const double c = std::cos(d.angleDeg * kDegToRad), s = std::sin(d.angleDeg * kDegToRad);
  const double reach = std::hypot(d.halfWidthPx, d.halfHeightPx);
  const int x0 = std::max(0, static_cast<int>(std::floor(d.centerPx.x() - reach)));
  const int x1 = std::min(panel.cols, static_cast<int>(std::ceil(d.centerPx.x() + reach)));
  const int y0 = std::max(0, static_cast<int>(std::floor(d.centerPx.y() - reach)));
  const int y1 = std::min(panel.rows, static_cast<int>(std::ceil(d.centerPx.y() + reach)));
  for (int y = y0; y < y1; ++y) {
    float* p = panel.ptr<float>(y);
    for (int x = x0; x < x1; ++x) {
      const double dx = x + 0.5 - d.centerPx.x(), dy = y + 0.5 - d.centerPx.y();
      const double u = c * dx + s * dy, v = -s * dx + c * dy;
      if (std::abs(u) > d.halfWidthPx || std::abs(v) > d.halfHeightPx) continue;
      double value = d.level;
      if (d.kind == PanelDistractor::Kind::Fringe) {
        const double wave = std::cos(2 * kPi * u / d.periodPx + d.phase);
        if (d.checker) {
          const double across = std::cos(2 * kPi * v / d.periodPx + d.phase);
          value *= (wave >= 0) == (across >= 0) ? 1.0 : 0.0;
        } else {
          value *= d.binary ? (wave >= 0 ? 1.0 : 0.0) : 0.5 + 0.5 * wave;
        }
      }
      p[x] = std::max(p[x], static_cast<float>(value));
    }
  }
}

// Lines: each bar a rotated rectangle of constant level.
void drawLines(const PanelDistractor& d, cv::Mat& panel) {
  for (int k = 0; k < d.lineCount; ++k) {
    const double a = d.lineAngleDeg[k] * kDegToRad;
    const Eigen::Vector2d dir(std::cos(a), std::sin(a));
    PanelDistractor bar;
    bar.kind = PanelDistractor::Kind::Patch;
    bar.centerPx = d.centerPx + (0.5 - d.lineAt[k]) * d.lineLengthPx[k] * dir;
    bar.halfWidthPx = 0.5 * d.lineLengthPx[k];
    bar.halfHeightPx = 0.5 * d.lineWidthPx;
    bar.angleDeg = d.lineAngleDeg[k];
    bar.level = d.level;
    drawRectangle(bar, panel);
  }
}

// How far a line figure reaches from its junction.
double linesReach(const PanelDistractor& d) {
  double r = 0;
  for (int k = 0; k < d.lineCount; ++k)
    r = std::max(r, std::max(d.lineAt[k], 1 - d.lineAt[k]) * d.lineLengthPx[k]);
  return r + 0.5 * d.lineWidthPx;
}

// Where a line meets the junction: at one of its ends (a T or an L) in 30 %
// of the lines, else anywhere along it.
double junctionAt(Rng& rng) {
  const double u = rng.uniform();
  if (u < 0.15) return 0;
  if (u < 0.3) return 1;
  return rng.uniform();
}

}  // namespace

const char* panelDistractorKindName(PanelDistractor::Kind k) {
  switch (k) {
    case PanelDistractor::Kind::Fringe:
      return "fringe";
    case PanelDistractor::Kind::Shape:
      return "shape";
    case PanelDistractor::Kind::PartialMarker:
      return "partial_marker";
    case PanelDistractor::Kind::Patch:
      return "patch";
    case PanelDistractor::Kind::Lines:
      return "lines";
  }
  return "?";
}

nlohmann::json PanelDistractor::toJson() const {
  auto r4 = [](double v) { return std::round(v * 1e4) / 1e4; };
  nlohmann::json j = {{"kind", panelDistractorKindName(kind)},
                      {"center_px", {r4(centerPx.x()), r4(centerPx.y())}},
                      {"level", r4(level)},
                      {"angle_deg", r4(angleDeg)}};
  switch (kind) {
    case Kind::Fringe:
      j["size_px"] = {r4(2 * halfWidthPx), r4(2 * halfHeightPx)};
      j["period_px"] = r4(periodPx);
      j["binary"] = binary;
      if (checker) j["checker"] = true;
      break;
    case Kind::Patch:
      j["size_px"] = {r4(2 * halfWidthPx), r4(2 * halfHeightPx)};
      break;
    case Kind::Shape:
      j["shape"] = markerShapeName(shape.shape);
      j["size_px"] = r4(shape.sizePx);
      break;
    case Kind::PartialMarker:
      j["keep"] = r4(keep);
      break;
    case Kind::Lines: {
      j["width_px"] = r4(lineWidthPx);
      nlohmann::json ls = nlohmann::json::array();
      for (int k = 0; k < lineCount; ++k)
        ls.push_back({{"angle_deg", r4(lineAngleDeg[k])},
                      {"length_px", r4(lineLengthPx[k])},
                      {"at", r4(lineAt[k])}});
      j["lines"] = ls;
      j.erase("angle_deg");
      break;
    }
  }
  return j;
}

void drawPanelDistractor(const PanelDistractor& d, cv::Mat& panel) {
  CV_Assert(panel.type() == CV_32FC1);
  switch (d.kind) {
    case PanelDistractor::Kind::Shape:
    case PanelDistractor::Kind::PartialMarker:
      drawCutMarker(d, panel);
      break;
    case PanelDistractor::Kind::Fringe:
    case PanelDistractor::Kind::Patch:
      drawRectangle(d, panel);
      break;
    case PanelDistractor::Kind::Lines:
      drawLines(d, panel);
      break;
  }
}

std::vector<PanelDistractor> samplePanelDistractors(const DistractorSpec& spec,
                                                    const MarkerSpec& marker,
                                                    const DistractorRegion& region, Rng& rng) {
  std::vector<PanelDistractor> out;
  // Each kind's draws in a fixed order; a kind at 0 draws only its count.
  if (spec.fringeFraction > 0 && rng.uniform() < spec.fringeFraction) {
    PanelDistractor d;
    d.kind = PanelDistractor::Kind::Fringe;
    const double coverage = spec.fringeCoverage.sample(rng);
    d.halfWidthPx = coverage * region.halfWidthPx;
    d.halfHeightPx = coverage * region.halfHeightPx;
    d.periodPx = spec.fringePeriodPx.sample(rng);
    d.binary = rng.uniform() < spec.fringeBinaryFraction;
    d.level = spec.fringeLevel.sample(rng);
    d.angleDeg = rng.uniform(0, 180);
    d.phase = rng.uniform(0, 2 * kPi);
    // A checkerboard (drawn only when asked for, so that specs without
    // them keep their draws): squares of about the marker's size.
    if (spec.fringeCheckerFraction > 0 && rng.uniform() < spec.fringeCheckerFraction) {
      d.checker = true;
      d.binary = true;
      d.periodPx = std::max(2.0, 2 * spec.checkerSquare.sample(rng) * marker.sizePx);
    }
    // In a frame with labelled markers the field keeps clear of them,
    // halving its size until it fits (or is dropped).
    bool placed = false;
    for (int shrink = 0; shrink < 4 && !placed; ++shrink) {
      placed = placeInView(region, std::hypot(d.halfWidthPx, d.halfHeightPx), rng, d.centerPx);
      if (!placed) {
        d.halfWidthPx *= 0.5;
        d.halfHeightPx *= 0.5;
      }
    }
    if (placed) out.push_back(d);
  }
  const std::vector<MarkerShape> shapes = otherShapes(marker);
  const int nShapes = count(spec.shapes, rng);
  for (int i = 0; i < nShapes; ++i) {
    PanelDistractor d;
    d.kind = PanelDistractor::Kind::Shape;
    d.shape = MarkerSpec{};
    d.shape.shape = shapes[rng.below(shapes.size())];
    d.shape.sizePx = std::max(4.0, spec.shapeSize.sample(rng) * marker.sizePx);
    d.shape.rotationDeg = rng.uniform(0, 360);
    if (d.shape.shape == MarkerShape::Coded)
      d.shape.codeId =
          static_cast<int>(rng.below(static_cast<std::uint64_t>(codedMarkerIdCount())));
    d.level = rng.uniform(0.5, 1.0);
    if (placeInView(region, markerBoundingRadius(d.shape), rng, d.centerPx)) out.push_back(d);
  }
  const int nPartial = count(spec.partialMarkers, rng);
  for (int i = 0; i < nPartial; ++i) {
    PanelDistractor d;
    d.kind = PanelDistractor::Kind::PartialMarker;
    d.shape = marker;
    d.shape.rotationDeg = marker.rotationDeg + rng.uniform(-10, 10);
    d.keep = spec.partialKeep.sample(rng);
    d.angleDeg = rng.uniform(0, 360);
    d.level = rng.uniform(0.5, 1.0);
    if (placeInView(region, markerBoundingRadius(d.shape), rng, d.centerPx)) out.push_back(d);
  }
  const int nPatches = count(spec.patches, rng);
  for (int i = 0; i < nPatches; ++i) {
    PanelDistractor d;
    d.kind = PanelDistractor::Kind::Patch;
    d.halfWidthPx = 0.5 * spec.patchSize.sample(rng) * marker.sizePx;
    d.halfHeightPx = 0.5 * spec.patchSize.sample(rng) * marker.sizePx;
    d.angleDeg = rng.uniform(0, 90);
    d.level = spec.patchLevel.sample(rng);
    if (placeInView(region, std::hypot(d.halfWidthPx, d.halfHeightPx), rng, d.centerPx))
      out.push_back(d);
  }
  const int nLines = count(spec.lines, rng);
  for (int i = 0; i < nLines; ++i) {
    PanelDistractor d;
    d.kind = PanelDistractor::Kind::Lines;
    d.lineCount = rng.uniform() < spec.linePairFraction ? 2 : 1;
    d.lineWidthPx = std::max(1.0, spec.lineWidth.sample(rng) * marker.sizePx);
    d.level = spec.lineLevel.sample(rng);
    d.lineAngleDeg[0] = rng.uniform(0, 180);
    // The second line at 20-160 degrees to the first: crossings of any
    // angle, not only right ones.
    d.lineAngleDeg[1] = d.lineAngleDeg[0] + rng.uniform(20, 160);
    for (int k = 0; k < 2; ++k) {
      d.lineLengthPx[k] = std::max(2.0, spec.lineLength.sample(rng) * marker.sizePx);
      d.lineAt[k] = junctionAt(rng);
    }
    if (d.lineCount == 1) d.lineAt[0] = 0.5;
    // Two lines crossing near both midpoints at near right angles are a
    // cross (at some size and rotation): for a cross dataset, a cross
    // marker to find, not a negative. Such a junction moves out to
    // 0-0.2 or 0.8-1 of the first line.
    const double between = std::abs(std::remainder(d.lineAngleDeg[1] - d.lineAngleDeg[0], 180.0));
    if (marker.shape == MarkerShape::Cross && d.lineCount == 2 && between > 70 &&
        std::abs(d.lineAt[0] - 0.5) < 0.2 && std::abs(d.lineAt[1] - 0.5) < 0.2)
      d.lineAt[0] += d.lineAt[0] < 0.5 ? -0.3 : 0.3;
    if (placeInView(region, linesReach(d), rng, d.centerPx)) out.push_back(d);
  }
  return out;
}

}  // namespace projmark
