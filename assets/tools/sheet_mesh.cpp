#include "assets/tools/sheet_mesh.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace projmark::assets {
namespace {

Eigen::Vector2d gradient(const std::function<double(const Eigen::Vector2d&)>& f,
                         const Eigen::Vector2d& p, double h) {
  return {(f(p + Eigen::Vector2d(h, 0)) - f(p - Eigen::Vector2d(h, 0))) / (2 * h),
          (f(p + Eigen::Vector2d(0, h)) - f(p - Eigen::Vector2d(0, h))) / (2 * h)};
}

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
}

}  // namespace

double smoothstep(double e0, double e1, double x) {
  double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

double sdCircle(const Eigen::Vector2d& p, const Eigen::Vector2d& c, double r) {
  return (p - c).norm() - r;
}

double sdRoundedRect(const Eigen::Vector2d& p, const Eigen::Vector2d& c, const Eigen::Vector2d& h,
                     double r) {
  Eigen::Vector2d q = (p - c).cwiseAbs() - h + Eigen::Vector2d(r, r);
  return q.cwiseMax(0.0).norm() + std::min(std::max(q.x(), q.y()), 0.0) - r;
}

double sdPolygon(const Eigen::Vector2d& p, const std::vector<Eigen::Vector2d>& v) {
  double d = (p - v[0]).squaredNorm();
  bool inside = false;
  for (std::size_t i = 0, j = v.size() - 1; i < v.size(); j = i++) {
    Eigen::Vector2d e = v[j] - v[i], w = p - v[i];
    Eigen::Vector2d b = w - e * std::clamp(w.dot(e) / e.dot(e), 0.0, 1.0);
    d = std::min(d, b.squaredNorm());
    // Even-odd crossing test for the sign.
    if ((v[i].y() > p.y()) != (v[j].y() > p.y()) &&
        p.x() < (v[j].x() - v[i].x()) * (p.y() - v[i].y()) / (v[j].y() - v[i].y()) + v[i].x())
      inside = !inside;
  }
  return inside ? -std::sqrt(d) : std::sqrt(d);
}

void appendMesh(SheetMesh& a, const SheetMesh& b) {
  auto offset = static_cast<std::uint32_t>(a.positions.size());
  a.positions.insert(a.positions.end(), b.positions.begin(), b.positions.end());
  a.normals.insert(a.normals.end(), b.normals.begin(), b.normals.end());
  for (std::uint32_t i : b.indices) a.indices.push_back(i + offset);
}

SheetMesh buildSheet(const SheetSpec& s) {
  if (!s.outline || !s.height) throw std::invalid_argument("buildSheet: outline and height needed");
  Eigen::Vector2d size = s.domainMax - s.domainMin;
  int nx = std::max(1, static_cast<int>(std::ceil(size.x() / s.cellM - 1e-9)));
  int ny = std::max(1, static_cast<int>(std::ceil(size.y() / s.cellM - 1e-9)));
  double dx = size.x() / nx, dy = size.y() / ny;
  auto vid = [&](int i, int j) { return j * (nx + 1) + i; };
  auto cellCentre = [&](int i, int j) {
    return Eigen::Vector2d(s.domainMin.x() + (i + 0.5) * dx, s.domainMin.y() + (j + 0.5) * dy);
  };

  // Active cells; cells outside the grid count as inactive.
  std::vector<char> active(static_cast<std::size_t>(nx) * ny, 0);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) active[j * nx + i] = s.outline(cellCentre(i, j)) < 0;
  auto isActive = [&](int i, int j) {
    return i >= 0 && j >= 0 && i < nx && j < ny && active[j * nx + i];
  };

  // Two cells touching only at a corner would make the walls non-manifold
  // there: fill one of the other two cells.
  for (bool changed = true; changed;) {
    changed = false;
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i) {
        bool a = isActive(i - 1, j - 1), b = isActive(i, j - 1), c = isActive(i - 1, j),
             d = isActive(i, j);
        if (a && d && !b && !c) {
          active[(j - 1) * nx + i] = 1;
          changed = true;
        } else if (b && c && !a && !d) {
          active[j * nx + i] = 1;
          changed = true;
        }
      }
  }

  // Grid vertices and which of them lie on the boundary.
  int nv = (nx + 1) * (ny + 1);
  std::vector<Eigen::Vector2d> grid(nv), xy(nv);
  std::vector<char> used(nv, 0), boundary(nv, 0);
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      int v = vid(i, j);
      grid[v] = {s.domainMin.x() + i * dx, s.domainMin.y() + j * dy};
      int n = isActive(i - 1, j - 1) + isActive(i, j - 1) + isActive(i - 1, j) + isActive(i, j);
      used[v] = n > 0;
      boundary[v] = n > 0 && n < 4;
    }

  // Snap boundary vertices onto the outline's zero level.
  double cell = std::min(dx, dy), maxMove = 0.75 * cell;
  xy = grid;
  for (int v = 0; v < nv; ++v) {
    if (!boundary[v]) continue;
    Eigen::Vector2d p = grid[v];
    for (int it = 0; it < 4; ++it) {
      double d = s.outline(p);
      Eigen::Vector2d g = gradient(s.outline, p, 1e-3 * cell);
      double g2 = g.squaredNorm();
      if (g2 < 1e-12) break;
      p -= d * g / g2;
    }
    Eigen::Vector2d move = p - grid[v];
    if (move.norm() > maxMove) move *= maxMove / move.norm();
    xy[v] = grid[v] + move;
  }

  // Per cell, the diagonal giving the better triangles; cells whose snapped
  // corners fold over get their corners restored.
  std::vector<char> diagonal(static_cast<std::size_t>(nx) * ny, 0);
  double minArea = 0.05 * dx * dy;
  for (int pass = 0; pass < 20; ++pass) {
    bool changed = false;
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        if (!isActive(i, j)) continue;
        int v0 = vid(i, j), v1 = vid(i + 1, j), v2 = vid(i + 1, j + 1), v3 = vid(i, j + 1);
        double a = std::min(cross2(xy[v0], xy[v1], xy[v2]), cross2(xy[v0], xy[v2], xy[v3]));
        double b = std::min(cross2(xy[v0], xy[v1], xy[v3]), cross2(xy[v1], xy[v2], xy[v3]));
        diagonal[j * nx + i] = b > a;
        if (std::max(a, b) < minArea) {
          for (int v : {v0, v1, v2, v3})
            if (xy[v] != grid[v]) {
              xy[v] = grid[v];
              changed = true;
            }
        }
      }
    if (!changed) break;
  }

  // Top (+normal side) and bottom vertices.
  SheetMesh m;
  std::vector<std::uint32_t> top(nv, 0), bottom(nv, 0);
  double h = 1e-4;
  for (int v = 0; v < nv; ++v) {
    if (!used[v]) continue;
    double z = s.height(xy[v]);
    Eigen::Vector2d g = gradient(s.height, xy[v], h);
    Eigen::Vector3d n = Eigen::Vector3d(-g.x(), -g.y(), 1.0).normalized();
    Eigen::Vector3d p(xy[v].x(), xy[v].y(), z);
    top[v] = static_cast<std::uint32_t>(m.positions.size());
    m.positions.push_back((p + 0.5 * s.thicknessM * n).cast<float>());
    m.normals.push_back(n.cast<float>());
    bottom[v] = static_cast<std::uint32_t>(m.positions.size());
    m.positions.push_back((p - 0.5 * s.thicknessM * n).cast<float>());
    m.normals.push_back((-n).cast<float>());
  }

  auto tri = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    m.indices.insert(m.indices.end(), {a, b, c});
  };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      if (!isActive(i, j)) continue;
      int v[4] = {vid(i, j), vid(i + 1, j), vid(i + 1, j + 1), vid(i, j + 1)};
      if (!diagonal[j * nx + i]) {
        tri(top[v[0]], top[v[1]], top[v[2]]);
        tri(top[v[0]], top[v[2]], top[v[3]]);
        tri(bottom[v[0]], bottom[v[2]], bottom[v[1]]);
        tri(bottom[v[0]], bottom[v[3]], bottom[v[2]]);
      } else {
        tri(top[v[0]], top[v[1]], top[v[3]]);
        tri(top[v[1]], top[v[2]], top[v[3]]);
        tri(bottom[v[0]], bottom[v[3]], bottom[v[1]]);
        tri(bottom[v[1]], bottom[v[3]], bottom[v[2]]);
      }
      // Walls on edges to inactive neighbours; the cell boundary runs
      // counter-clockwise v0 -> v1 -> v2 -> v3, so the outside is on the right.
      const int ni[4] = {i, i + 1, i, i - 1}, nj[4] = {j - 1, j, j + 1, j};
      for (int e = 0; e < 4; ++e) {
        if (isActive(ni[e], nj[e])) continue;
        int a = v[e], b = v[(e + 1) % 4];
        tri(top[a], bottom[a], bottom[b]);
        tri(top[a], bottom[b], top[b]);
      }
    }

  // Drop unused vertices is unnecessary: every used vertex is referenced.
  return m;
}

}  // namespace projmark::assets
