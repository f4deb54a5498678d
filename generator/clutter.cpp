#include "generator/clutter.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "core/enum_names.h"
#include "core/math.h"
#include "generator/frame_recipe.h"
#include "renderer/mesh.h"
#include "renderer/projection.h"

namespace projmark {

namespace {

enum class ObjectKind { Box, Cylinder, Label };
constexpr EnumNames<ObjectKind, 3> kObjectKindNames{
    "clutter object",
    {{{ObjectKind::Box, "box"}, {ObjectKind::Cylinder, "cylinder"}, {ObjectKind::Label, "label"}}}};

enum class PrintKind { Marks, Checker, Text, Barcode };
constexpr EnumNames<PrintKind, 4> kPrintKindNames{"label print",
                                                  {{{PrintKind::Marks, "marks"},
                                                    {PrintKind::Checker, "checker"},
                                                    {PrintKind::Text, "text"},
                                                    {PrintKind::Barcode, "barcode"}}}};

// What is printed on a label: rectangles in the label's face coordinates
// (centre, half sides, m), in one ink.
struct Print {
  PrintKind kind = PrintKind::Marks;
  std::vector<Eigen::Vector4d> rects;  // cx, cy, hx, hy
  double albedo = 0;
};

// One object, fully drawn before it is placed (so a failed placement leaves
// the stream where a successful one would).
struct Object {
  ObjectKind kind = ObjectKind::Box;
  Eigen::Vector3d sides = Eigen::Vector3d::Zero();  // x, y footprint; z along the normal; m
  double yaw = 0;
  Material material;
  nlohmann::json materialJson;
  std::optional<Print> print;  // labels only
};

// The print of a w x h label face: marks (1-4 rectangles of 10-40 % of the
// face), a chessboard (a calibration target: 3-9 x 3-7 squares over 70-95 %
// of the face), text (2-6 lines of words) or a barcode (15-40 bars), in an
// ink that contrasts with the label.
Print drawPrint(double w, double h, double labelAlbedo, Rng& rng) {
  Print p;
  p.kind = static_cast<PrintKind>(rng.below(4));
  p.albedo = labelAlbedo > 0.45 ? rng.uniform(0.02, 0.1) : rng.uniform(0.6, 0.9);
  const double margin = rng.uniform(0.05, 0.15);
  const double fw = (1 - 2 * margin) * w, fh = (1 - 2 * margin) * h;  // printable area
  switch (p.kind) {
    case PrintKind::Marks: {
      const int n = 1 + static_cast<int>(rng.below(4));
      for (int i = 0; i < n; ++i) {
        const double hx = 0.5 * rng.uniform(0.1, 0.4) * fw, hy = 0.5 * rng.uniform(0.1, 0.4) * fh;
        p.rects.emplace_back(rng.uniform(-0.5 * fw + hx, 0.5 * fw - hx),
                             rng.uniform(-0.5 * fh + hy, 0.5 * fh - hy), hx, hy);
      }
      break;
    }
    case PrintKind::Checker: {
      const int cols = 3 + static_cast<int>(rng.below(7)),
                rows = 3 + static_cast<int>(rng.below(5));
      const double cell = std::min(fw / cols, fh / rows) * rng.uniform(0.75, 1.0);
      for (int j = 0; j < rows; ++j)
        for (int i = 0; i < cols; ++i)
          if ((i + j) % 2 == 0)
            p.rects.emplace_back((i - 0.5 * (cols - 1)) * cell, (j - 0.5 * (rows - 1)) * cell,
                                 0.5 * cell, 0.5 * cell);
      break;
    }
    case PrintKind::Text: {
      const int lines = 2 + static_cast<int>(rng.below(5));
      const double pitch = fh / lines, glyph = pitch * rng.uniform(0.4, 0.7);
      for (int l = 0; l < lines; ++l) {
        double x = -0.5 * fw;
        const double end = x + fw * rng.uniform(0.5, 1.0);
        while (x < end) {
          const double word = std::min(end - x, fw * rng.uniform(0.08, 0.3));
          p.rects.emplace_back(x + 0.5 * word, 0.5 * fh - (l + 0.5) * pitch, 0.5 * word,
                               0.5 * glyph);
          x += word + glyph;
        }
      }
      break;
    }
    case PrintKind::Barcode: {
      const int bars = 15 + static_cast<int>(rng.below(26));
      const double unit = fw / (2.5 * bars);
      double x = -0.5 * fw;
      for (int b = 0; b < bars && x < 0.5 * fw; ++b) {
        const double bar = unit * (1 + static_cast<int>(rng.below(3)));
        p.rects.emplace_back(x + 0.5 * bar, 0.1 * fh, 0.5 * bar, 0.4 * fh);
        x += bar + unit * (1 + static_cast<int>(rng.below(3)));
      }
      break;
    }
  }
  return p;
}

// The ink of a print as one mesh in the label's coordinates: a 0.1 mm layer
// on its top face (z = top), sunk 0.02 mm into it.
TriangleMesh printMesh(const Print& p, double top) {
  TriangleMesh m;
  constexpr double kInk = 1e-4, kSink = 2e-5;
  for (const Eigen::Vector4d& r : p.rects) {
    TriangleMesh box = makeBoxMesh(2 * r[2], 2 * r[3], kInk);
    Eigen::Isometry3d at = Eigen::Isometry3d::Identity();
    at.translation() = Eigen::Vector3d(r[0], r[1], top + 0.5 * kInk - kSink);
    transformMesh(box, at);
    const auto base = static_cast<std::uint32_t>(m.positions.size());
    m.positions.insert(m.positions.end(), box.positions.begin(), box.positions.end());
    m.normals.insert(m.normals.end(), box.normals.begin(), box.normals.end());
    for (std::uint32_t i : box.indices) m.indices.push_back(base + i);
  }
  return m;
}

Object drawObject(const ClutterSpec& spec, Rng& rng) {
  Object o;
  const double u = rng.uniform();
  o.kind = u < spec.labelFraction                           ? ObjectKind::Label
           : u < spec.labelFraction + spec.cylinderFraction ? ObjectKind::Cylinder
                                                            : ObjectKind::Box;
  const double longest = spec.sizeMm.sample(rng) * 1e-3;
  const double a1 = spec.aspect.sample(rng), a2 = spec.aspect.sample(rng);
  const double thickness = rng.uniform(0.5e-3, 1.5e-3);
  const bool tall = rng.uniform() < 0.5;
  switch (o.kind) {
    case ObjectKind::Box:
      o.sides = {longest, longest * a1, longest * a2};
      break;
    case ObjectKind::Cylinder:
      // Plugs and caps (flat) or pins and bolts (tall): the longest side is
      // the diameter or the height.
      o.sides = tall ? Eigen::Vector3d(longest * a1, longest * a1, longest)
                     : Eigen::Vector3d(longest, longest, longest * a1);
      break;
    case ObjectKind::Label:
      o.sides = {longest, longest * a1, thickness};
      break;
  }
  o.yaw = rng.uniform(0, 2 * kPi);
  const bool metal = o.kind != ObjectKind::Label && rng.uniform() < spec.metalFraction;
  // Both materials' numbers are drawn, so the stream does not depend on which.
  const double albedo = spec.albedo.sample(rng);
  const double weight = rng.uniform(0, 0.3), paintAlpha = rng.uniform(0.1, 0.5);
  const double metalAlpha = rng.uniform(0.05, 0.4), f0 = rng.uniform(0.5, 0.95);
  if (metal) {
    o.material = ConductorMaterial{metalAlpha, f0};
    o.materialJson = {{"type", "conductor"}, {"roughness", round4(metalAlpha)}, {"f0", round4(f0)}};
  } else {
    o.material = DiffuseSpecularMaterial{albedo, weight, paintAlpha, 0.9};
    o.materialJson = {{"type", "diffuse_specular"},
                      {"albedo", round4(albedo)},
                      {"specular_weight", round4(weight)},
                      {"roughness", round4(paintAlpha)}};
  }
  // The print from a stream of its own: switching prints on or off leaves
  // every object where it was.
  const double printU = rng.uniform();
  Rng printRng(rng.nextU64());
  if (o.kind == ObjectKind::Label && printU < spec.printFraction)
    o.print = drawPrint(o.sides.x(), o.sides.y(), albedo, printRng);
  return o;
}

nlohmann::json vec(const Eigen::Vector3d& v) {
  return {round4(v.x()), round4(v.y()), round4(v.z())};
}

}  // namespace

bool clutterAppliesTo(const ClutterSpec& spec, SetKind set) {
  return spec.enabled && setSelected(spec, set);
}

nlohmann::json addClutter(const ClutterSpec& spec, const SceneGeometry& geo,
                          const std::vector<ClutterKeepClear>& keepClear, Scene& scene, Rng& rng) {
  nlohmann::json record = nlohmann::json::array();
  const int n = std::max(0, static_cast<int>(std::lround(spec.objects.sample(rng))));
  const CameraModel& cam = scene.camera;
  const Eigen::Vector3d camPos = cam.worldFromCamera.translation();
  const ProjectorModel* proj = scene.projectors.empty() ? nullptr : &scene.projectors[0];
  for (int i = 0; i < n; ++i) {
    const Object o = drawObject(spec, rng);
    const double reach = 0.5 * o.sides.norm();  // the object's bounding radius, m
    for (int attempt = 0; attempt < 16; ++attempt) {
      const Eigen::Vector2d px(rng.uniform(0, cam.width), rng.uniform(0, cam.height));
      const std::optional<Hit> hit = geo.intersect(cameraRay(cam, px));
      if (!hit) continue;
      const double radiusPx = reach * cam.fxPx() / std::max(1e-6, (hit->position - camPos).norm());
      const std::optional<Eigen::Vector2d> q =
          proj ? projectToPanel(*proj, hit->position) : std::nullopt;
      const double panelRadiusPx =
          proj ? reach * proj->focalPx() /
                     std::max(1e-6, (hit->position - proj->worldFromProjector.translation()).norm())
               : 0;
      bool clear = true;
      for (const ClutterKeepClear& k : keepClear) {
        clear = clear && (px - k.centerPx).norm() > 3 * k.radiusPx + radiusPx;
        // Off the panel (behind the projector, say) it cannot catch the light.
        if (q) clear = clear && (*q - k.panelPx).norm() > 3 * k.panelRadiusPx + panelRadiusPx;
      }
      if (!clear) continue;
      // Standing on the surface: z along the normal (facing the camera), x
      // turned by the yaw; sunk 0.2 mm so a curved surface leaves no gap.
      const Eigen::Vector3d z = hit->geometricNormal;
      const Eigen::Vector3d any =
          std::abs(z.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
      const Eigen::Vector3d x0 = z.cross(any).normalized(), y0 = z.cross(x0);
      const Eigen::Vector3d x = std::cos(o.yaw) * x0 + std::sin(o.yaw) * y0;
      Transform pose = Transform::Identity();
      pose.linear().col(0) = x;
      pose.linear().col(1) = z.cross(x);
      pose.linear().col(2) = z;
      const double sink = std::min(2e-4, 0.25 * o.sides.z());
      pose.translation() = hit->position + (0.5 * o.sides.z() - sink) * z;
      Part p;
      p.name = std::string("clutter_") + kObjectKindNames.name(o.kind) + "_" + std::to_string(i);
      p.mesh = std::make_shared<const TriangleMesh>(
          o.kind == ObjectKind::Cylinder ? makeCylinderMesh(0.5 * o.sides.x(), o.sides.z())
                                         : makeBoxMesh(o.sides.x(), o.sides.y(), o.sides.z()));
      p.worldFromPart = pose;
      p.material = o.material;
      const std::string on = scene.parts.at(static_cast<std::size_t>(hit->part)).name;
      scene.parts.push_back(std::move(p));
      nlohmann::json entry = {{"kind", kObjectKindNames.name(o.kind)},
                              {"size_mm", vec(o.sides * 1e3)},
                              {"position_m", vec(pose.translation())},
                              {"normal", vec(z)},
                              {"on", on},
                              {"material", o.materialJson}};
      if (o.print && !o.print->rects.empty()) {
        Part ink;
        ink.name = std::string("clutter_print_") + std::to_string(i);
        ink.mesh = std::make_shared<const TriangleMesh>(printMesh(*o.print, 0.5 * o.sides.z()));
        ink.worldFromPart = pose;
        ink.material = DiffuseSpecularMaterial{o.print->albedo, 0.05, 0.3, 0.9};
        scene.parts.push_back(std::move(ink));
        entry["print"] = {{"kind", kPrintKindNames.name(o.print->kind)},
                          {"marks", o.print->rects.size()},
                          {"albedo", round4(o.print->albedo)}};
      }
      record.push_back(entry);
      break;
    }
  }
  return record;
}

}  // namespace projmark
