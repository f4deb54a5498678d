#include "renderer/panel_footprint.h"

#include <algorithm>
#include <cmath>

namespace projmark {

namespace {

// The integral over an interval of length dy of max(0, z), z linear from
// za to zb; invDiff = 1 / |za - zb| (used only when z changes sign, so
// never infinite there). No division by the slope: nearly constant z (a
// footprint edge almost parallel to the axis) stays exact.
inline double integralOfRamp(double za, double zb, double dy, double invDiff) {
  if (za >= 0 && zb >= 0) return 0.5 * dy * (za + zb);
  if (za <= 0 && zb <= 0) return 0.0;
  const double p = std::max(za, zb);  // only one end is positive
  return 0.5 * dy * p * p * invDiff;
}

// A horizontal slice of the parallelogram between two heights where both
// sides are straight: x from lo to hi, lo and hi linear in y from their
// values at the slice's bottom (a) to its top (b).
struct Slice {
  double loA, loB, hiA, hiB, dy;
  double invLo, invHi;  // 1 / |loB - loA|, 1 / |hiB - hiA|
  double loMin, hiMax, whole;
  void finish() {
    invLo = 1.0 / std::abs(loB - loA);
    invHi = 1.0 / std::abs(hiB - hiA);
    loMin = std::min(loA, loB);
    hiMax = std::max(hiA, hiB);
    whole = 0.5 * dy * ((hiA - loA) + (hiB - loB));
  }
  // The area of the slice left of x = X: the integral over y of
  // max(0, X - lo) - max(0, X - hi).
  double areaLeftOf(double X) const {
    if (X >= hiMax) return whole;
    if (X <= loMin) return 0.0;
    return integralOfRamp(X - loA, X - loB, dy, invLo) -
           integralOfRamp(X - hiA, X - hiB, dy, invHi);
  }
};

// The cell range [lo, hi] of panel rows or columns that [a, b] touches.
void cellRange(double a, double b, int size, int& lo, int& hi) {
  lo = int(std::floor(std::max(a, 0.0)));
  hi = int(std::floor(std::min(b, double(size) - 1e-9)));
}

}  // namespace

// Each lit square is a rectangle [x0, x1] x [y0, y1]; its overlap with P is
// integrated row by row: the rows' band [y0, y1] cuts P's horizontal
// sections, whose ends lo(y) and hi(y) are piecewise linear with breaks at
// the vertices' heights, into at most three slices, and a slice's area
// between x0 and x1 is a difference of two closed-form integrals of ramps
// (Slice::areaLeftOf). No polygon is built.
FootprintMean meanOverParallelogram(const PanelGrid& grid, const PanelParallelogram& p) {
  FootprintMean out;
  const double total = p.area();
  if (!(total > 0)) return out;
  // P is symmetric about its centre: with both edges pointing up (y >= 0),
  // a the lower, its corners are B (bottom), B + a, B + b, B + a + b (top).
  Eigen::Vector2d a = p.e1.y() >= 0 ? p.e1 : Eigen::Vector2d(-p.e1);
  Eigen::Vector2d b = p.e2.y() >= 0 ? p.e2 : Eigen::Vector2d(-p.e2);
  if (a.y() > b.y()) std::swap(a, b);
  const Eigen::Vector2d B = p.centre - 0.5 * (a + b);
  // b.y() > 0 (a positive area). The sections at the four corners' heights:
  // at B + a the far end lies on the edge from B to B + b, at B + b on the
  // edge from B + a to the top.
  const double ys[4] = {B.y(), B.y() + a.y(), B.y() + b.y(), B.y() + a.y() + b.y()};
  const double far1 = B.x() + b.x() * (a.y() / b.y());
  const double far2 = B.x() + a.x() + b.x() * ((b.y() - a.y()) / b.y());
  const double lo[4] = {B.x(), std::min(B.x() + a.x(), far1), std::min(B.x() + b.x(), far2),
                        B.x() + a.x() + b.x()};
  const double hi[4] = {B.x(), std::max(B.x() + a.x(), far1), std::max(B.x() + b.x(), far2),
                        B.x() + a.x() + b.x()};
  // Per piece between two heights: the sides' slopes dx/dy.
  double dlo[3], dhi[3];
  for (int k = 0; k < 3; ++k) {
    const double height = ys[k + 1] - ys[k];
    const double inv = height > 0 ? 1.0 / height : 0.0;
    dlo[k] = (lo[k + 1] - lo[k]) * inv;
    dhi[k] = (hi[k + 1] - hi[k]) * inv;
  }
  const double h = grid.halfSide;
  int j0, j1;
  cellRange(ys[0], ys[3], grid.height, j0, j1);
  double litArea = 0, valueArea = 0;
  for (int j = j0; j <= j1; ++j) {
    const double y0 = j + 0.5 - h, y1 = j + 0.5 + h;
    Slice slices[3];
    int n = 0;
    double xMin = HUGE_VAL, xMax = -HUGE_VAL;
    for (int k = 0; k < 3; ++k) {
      const double ya = std::max(ys[k], y0), yb = std::min(ys[k + 1], y1);
      if (!(yb > ya)) continue;
      Slice& s = slices[n++];
      s.loA = lo[k] + (ya - ys[k]) * dlo[k];
      s.loB = lo[k] + (yb - ys[k]) * dlo[k];
      s.hiA = hi[k] + (ya - ys[k]) * dhi[k];
      s.hiB = hi[k] + (yb - ys[k]) * dhi[k];
      s.dy = yb - ya;
      s.finish();
      xMin = std::min(xMin, s.loMin);
      xMax = std::max(xMax, s.hiMax);
    }
    if (n == 0) continue;
    int i0, i1;
    cellRange(xMin, xMax, grid.width, i0, i1);
    out.cells += std::max(0, i1 - i0 + 1);
    const float* values = grid.values ? grid.values->ptr<float>(j) : nullptr;
    for (int i = i0; i <= i1; ++i) {
      const double x0 = i + 0.5 - h, x1 = i + 0.5 + h;
      double a = 0;
      for (int k = 0; k < n; ++k) a += slices[k].areaLeftOf(x1) - slices[k].areaLeftOf(x0);
      if (!(a > 0)) continue;
      litArea += a;
      valueArea += values ? a * double(values[i]) : a;
    }
  }
  if (!(litArea > 0)) return out;
  out.transmission =
      grid.invFill * (grid.blackLevel * litArea + (1.0 - grid.blackLevel) * valueArea) / total;
  out.blackOnly = valueArea == 0;
  return out;
}

}  // namespace projmark
