#include "assets/tools/parts.h"

#include <cmath>

namespace projmark::assets {
namespace {

using V2 = Eigen::Vector2d;

// Door geometry (m). The door's front edge is at -x, its top at +y.
const std::vector<V2> kDoorOutline = {{-0.55, -0.45}, {-0.50, -0.50}, {0.50, -0.50}, {0.55, -0.45},
                                      {0.55, 0.42},   {0.47, 0.50},   {-0.15, 0.50}, {-0.55, 0.08}};
// The window opening leaves a 50 mm frame (A-pillar edge parallel to the
// outline's slanted front edge).
const std::vector<V2> kWindowOpening = {
    {-0.4335, 0.13}, {0.50, 0.13}, {0.50, 0.40}, {0.44, 0.45}, {-0.1285, 0.45}};

// Outer skin crown: 4 m horizontal, 2.5 m vertical radius (tumblehome).
double doorCrown(const V2& p) {
  return -p.x() * p.x() / (2 * 4.0) - (p.y() + 0.1) * (p.y() + 0.1) / (2 * 2.5);
}

double doorOuterOutline(const V2& p) {
  double d = sdSubtract(sdPolygon(p, kDoorOutline), sdPolygon(p, kWindowOpening));
  d = sdSubtract(d, sdRoundedRect(p, {0.30, 0.03}, {0.045, 0.015}, 0.012));  // handle
  d = sdSubtract(d, sdCircle(p, {0.40, 0.03}, 0.011));                       // lock cylinder
  return d;
}

double doorOuterHeight(const V2& p) {
  // Character line: a 4 mm step over 40 mm below the belt.
  double z = doorCrown(p) + 0.004 * smoothstep(-0.07, -0.03, p.y());
  // Hem flange turned back (-z) by 15 mm along the outer edge, 8 mm along the
  // window opening.
  double dEdge = -sdPolygon(p, kDoorOutline);
  double dWindow = sdPolygon(p, kWindowOpening);
  z -= 0.015 * (1 - smoothstep(0.0, 0.035, dEdge));
  z -= 0.008 * (1 - smoothstep(0.0, 0.025, dWindow));
  return z;
}

const std::vector<V2>& doorInnerOutline() {
  // The inner panel sits 5 mm inside the outer skin's edge.
  static const std::vector<V2> v = [] {
    std::vector<V2> o;
    V2 c(0.0, 0.0);
    for (const V2& p : kDoorOutline) o.push_back(p + (c - p).normalized() * 0.005);
    return o;
  }();
  return v;
}

double doorInnerOutlineSdf(const V2& p) {
  double d = sdSubtract(sdPolygon(p, doorInnerOutline()), sdPolygon(p, kWindowOpening));
  // Access holes in the pan and small assembly holes.
  d = sdSubtract(d, sdRoundedRect(p, {-0.18, -0.20}, {0.10, 0.06}, 0.03));
  d = sdSubtract(d, sdRoundedRect(p, {0.24, -0.29}, {0.08, 0.05}, 0.025));
  for (V2 c : {V2(-0.40, -0.36), V2(0.40, -0.10), V2(-0.40, -0.02), V2(0.05, -0.40)})
    d = sdSubtract(d, sdCircle(p, c, 0.014));
  return d;
}

double doorInnerHeight(const V2& p) {
  // Flange 18 mm behind the crown; deep-drawn pan 80 mm further towards the
  // cabin (-z) where the panel is wider than ~0.2 m (not in the window frame).
  double dIn = -sdSubtract(sdPolygon(p, doorInnerOutline()), sdPolygon(p, kWindowOpening));
  double z = doorCrown(p) - 0.018 - 0.080 * smoothstep(0.04, 0.10, dIn);
  // Two stiffening beads (6 mm, 40 mm wide) pressed into the pan floor,
  // fading out towards their ends.
  for (double yb : {-0.05, -0.40}) {
    double across = std::abs(p.y() - yb);
    double along = smoothstep(0.42, 0.32, std::abs(p.x()));
    z += 0.006 * (1 - smoothstep(0.0, 0.02, across)) * along * smoothstep(0.09, 0.11, dIn);
  }
  return z;
}

// B-pillar: hat profile along y (1.3 m), crown towards +z.
double pillarTopHalfWidth(double y) {
  return 0.5 * (0.06 + 0.04 * (0.65 - y) / 1.3);
}
constexpr double kPillarWall = 0.025, kPillarFlange = 0.02, kPillarDepth = 0.04;

double pillarHalfWidth(double y) {
  return pillarTopHalfWidth(y) + kPillarWall + kPillarFlange + 0.05 * smoothstep(-0.45, -0.65, y) +
         0.03 * smoothstep(0.50, 0.65, y);
}

double pillarOutline(const V2& p) {
  double d = std::max(std::abs(p.x()) - pillarHalfWidth(p.y()), std::abs(p.y()) - 0.65);
  for (double y : {-0.40, -0.12, 0.22, 0.46}) d = sdSubtract(d, sdCircle(p, {0.0, y}, 0.012));
  d = sdSubtract(d, sdRoundedRect(p, {0.0, 0.05}, {0.015, 0.03}, 0.008));  // hinge slot
  return d;
}

double pillarHeight(const V2& p) {
  double s = std::abs(p.x()), w = pillarTopHalfWidth(p.y());
  double z = kPillarDepth * (1 - smoothstep(w, w + kPillarWall, s));
  // The pillar bows outwards (+z) by 50 mm over its length.
  double t = p.y() / 0.65;
  return z + 0.05 * (1 - t * t);
}

}  // namespace

PartAsset makePlate(const SheetMaterial& material) {
  SheetSpec s;
  s.domainMin = {-0.30, -0.225};
  s.domainMax = {0.30, 0.225};
  s.cellM = 0.025;
  s.thicknessM = kSheetThicknessM;
  s.outline = [](const V2& p) { return std::max(std::abs(p.x()) - 0.30, std::abs(p.y()) - 0.225); };
  s.height = [](const V2&) { return 0.0; };
  PartAsset a{"plate", {{"plate", buildSheet(s)}}, material, {0.60, 0.45, kSheetThicknessM}};
  return a;
}

PartAsset makeDoor(const SheetMaterial& material) {
  SheetSpec outer;
  outer.domainMin = {-0.56, -0.51};
  outer.domainMax = {0.56, 0.51};
  outer.cellM = 0.01;
  outer.thicknessM = kSheetThicknessM;
  outer.outline = doorOuterOutline;
  outer.height = doorOuterHeight;
  SheetSpec inner = outer;
  inner.cellM = 0.0125;
  inner.outline = doorInnerOutlineSdf;
  inner.height = doorInnerHeight;
  // 1.10 m long, 1.00 m high, ~0.16 m deep (crown + flanges + 80 mm pan).
  return PartAsset{"door",
                   {{"door_outer", buildSheet(outer)}, {"door_inner", buildSheet(inner)}},
                   material,
                   {1.10, 1.00, 0.16}};
}

PartAsset makeBPillar(const SheetMaterial& material) {
  SheetSpec s;
  s.domainMin = {-0.16, -0.655};
  s.domainMax = {0.16, 0.655};
  s.cellM = 0.005;
  s.thicknessM = kSheetThicknessM;
  s.outline = pillarOutline;
  s.height = pillarHeight;
  PartAsset a{"bpillar", {{"bpillar", buildSheet(s)}}, material, {}};
  a.nominalSize = {2 * pillarHalfWidth(-0.65), 1.30, kPillarDepth + 0.05};
  return a;
}

std::vector<PartAsset> makeAllParts(const SheetMaterial& material) {
  return {makePlate(material), makeDoor(material), makeBPillar(material)};
}

}  // namespace projmark::assets
