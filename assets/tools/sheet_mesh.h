// Closed sheet-metal solids from a 2-D outline and a height field.
//
// A sheet is the region {p in R^2 : outline(p) < 0} (a signed distance,
// negative inside the material, holes included) lifted to z = height(p), and
// thickened by +-thickness/2 along the surface normal. It is meshed on a
// regular grid: a cell belongs to the sheet when its centre is inside;
// vertices on the boundary are then moved onto the zero level of the outline
// (Newton steps along its gradient, at most 0.75 cell) so edges and holes
// follow the intended curves instead of a staircase. Top and bottom faces
// share their vertices with the side walls, so the mesh is watertight by index
// (every edge in exactly two triangles, opposite directions), which the asset
// tests check. Sizes in metres.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include <Eigen/Core>

namespace projmark::assets {

struct SheetMesh {
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3f> normals;  // unit, per vertex
  std::vector<std::uint32_t> indices;    // 3 per triangle, counter-clockwise seen from outside
};

struct SheetSpec {
  Eigen::Vector2d domainMin{-0.5, -0.5};  // m, grid bounds (must contain the outline)
  Eigen::Vector2d domainMax{0.5, 0.5};    // m
  double cellM = 0.01;                    // m, grid cell size (adjusted to fit the domain)
  double thicknessM = 0.001;              // m, sheet thickness
  std::function<double(const Eigen::Vector2d&)> outline;  // signed distance, < 0 in material
  std::function<double(const Eigen::Vector2d&)> height;   // m, mid-surface z
};

SheetMesh buildSheet(const SheetSpec& spec);

// Appends `b` to `a` (indices offset).
void appendMesh(SheetMesh& a, const SheetMesh& b);

// ---- 2-D signed distance helpers (negative inside) ----
double sdCircle(const Eigen::Vector2d& p, const Eigen::Vector2d& c, double r);
// Axis-aligned rectangle with centre c, half sizes h, corner radius r.
double sdRoundedRect(const Eigen::Vector2d& p, const Eigen::Vector2d& c, const Eigen::Vector2d& h,
                     double r);
// Simple polygon (either winding).
double sdPolygon(const Eigen::Vector2d& p, const std::vector<Eigen::Vector2d>& poly);
inline double sdUnion(double a, double b) {
  return a < b ? a : b;
}
inline double sdSubtract(double a, double hole) {
  return a > -hole ? a : -hole;
}

// Smooth step from 0 at e0 to 1 at e1 (cubic Hermite), clamped.
double smoothstep(double e0, double e1, double x);

}  // namespace projmark::assets
