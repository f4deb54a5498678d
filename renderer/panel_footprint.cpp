#include "renderer/panel_footprint.h"

#include <algorithm>
#include <cmath>

namespace projmark {

namespace {

// A convex polygon: a parallelogram clipped by up to four axis-aligned
// half-planes has at most 4 + 4 vertices.
struct Poly {
  double x[8], y[8];
  int n = 0;
};

// Keeps the part of `in` with sign * (coordinate axis) >= sign * c
// (axis 0: x, 1: y; sign +1: >= c, -1: <= c).
void clip(const Poly& in, int axis, double c, double sign, Poly& out) {
  out.n = 0;
  if (in.n == 0) return;
  const double* a = axis == 0 ? in.x : in.y;
  for (int k = 0; k < in.n; ++k) {
    const int l = k + 1 == in.n ? 0 : k + 1;
    const double dk = sign * (a[k] - c), dl = sign * (a[l] - c);
    if (dk >= 0) {
      out.x[out.n] = in.x[k];
      out.y[out.n] = in.y[k];
      ++out.n;
    }
    if ((dk >= 0) != (dl >= 0)) {  // the edge crosses the line
      const double s = dk / (dk - dl);
      out.x[out.n] = in.x[k] + s * (in.x[l] - in.x[k]);
      out.y[out.n] = in.y[k] + s * (in.y[l] - in.y[k]);
      ++out.n;
    }
  }
  if (out.n < 3) out.n = 0;
}

double area(const Poly& p) {
  double s = 0;
  for (int k = 0; k < p.n; ++k) {
    const int l = k + 1 == p.n ? 0 : k + 1;
    s += p.x[k] * p.y[l] - p.x[l] * p.y[k];
  }
  return 0.5 * std::abs(s);
}

// The cell range [lo, hi] of panel rows or columns that [a, b] touches.
void cellRange(double a, double b, int size, int& lo, int& hi) {
  lo = int(std::floor(std::max(a, 0.0)));
  hi = int(std::floor(std::min(b, double(size) - 1e-9)));
}

struct Bounds {
  double x0, x1, y0, y1;
};
Bounds bounds(const PanelParallelogram& p) {
  const double hx = 0.5 * (std::abs(p.e1.x()) + std::abs(p.e2.x()));
  const double hy = 0.5 * (std::abs(p.e1.y()) + std::abs(p.e2.y()));
  return {p.centre.x() - hx, p.centre.x() + hx, p.centre.y() - hy, p.centre.y() + hy};
}

}  // namespace

int footprintCells(const PanelGrid& grid, const PanelParallelogram& p) {
  const Bounds b = bounds(p);
  int i0, i1, j0, j1;
  cellRange(b.x0, b.x1, grid.width, i0, i1);
  cellRange(b.y0, b.y1, grid.height, j0, j1);
  if (i1 < i0 || j1 < j0) return 0;
  return (i1 - i0 + 1) * (j1 - j0 + 1);
}

FootprintMean meanOverParallelogram(const PanelGrid& grid, const PanelParallelogram& p) {
  FootprintMean out;
  const double total = p.area();
  if (!(total > 0)) return out;
  Poly par;
  par.n = 4;
  const Eigen::Vector2d h1 = 0.5 * p.e1, h2 = 0.5 * p.e2;
  const Eigen::Vector2d v[4] = {p.centre - h1 - h2, p.centre + h1 - h2, p.centre + h1 + h2,
                                p.centre - h1 + h2};
  for (int k = 0; k < 4; ++k) {
    par.x[k] = v[k].x();
    par.y[k] = v[k].y();
  }
  const Bounds b = bounds(p);
  int i0, i1;
  cellRange(b.x0, b.x1, grid.width, i0, i1);
  const double h = grid.halfSide;
  double litArea = 0, valueArea = 0;
  Poly strip, tmp, cell;
  for (int i = i0; i <= i1; ++i) {
    // The column's lit strip, once for all its rows.
    clip(par, 0, i + 0.5 - h, 1.0, tmp);
    clip(tmp, 0, i + 0.5 + h, -1.0, strip);
    if (strip.n == 0) continue;
    double ya = strip.y[0], yb = strip.y[0];
    for (int k = 1; k < strip.n; ++k) {
      ya = std::min(ya, strip.y[k]);
      yb = std::max(yb, strip.y[k]);
    }
    int j0, j1;
    cellRange(ya, yb, grid.height, j0, j1);
    out.cells += std::max(0, j1 - j0 + 1);
    for (int j = j0; j <= j1; ++j) {
      clip(strip, 1, j + 0.5 - h, 1.0, tmp);
      clip(tmp, 1, j + 0.5 + h, -1.0, cell);
      if (cell.n == 0) continue;
      const double a = area(cell);
      litArea += a;
      if (grid.values)
        valueArea += a * double(grid.values->at<float>(j, i));
      else
        valueArea += a;
    }
  }
  if (!(litArea > 0)) return out;
  out.transmission =
      grid.invFill * (grid.blackLevel * litArea + (1.0 - grid.blackLevel) * valueArea) / total;
  out.blackOnly = valueArea == 0;
  return out;
}

}  // namespace projmark
