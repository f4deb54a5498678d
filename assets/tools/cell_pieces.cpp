#include "assets/tools/cell_pieces.h"

#include "assets/tools/gltf_model.h"

#include <cmath>
#include <stdexcept>

#include <tiny_gltf.h>

#include "core/atomic_file.h"
#include "core/math.h"

namespace projmark::assets {
namespace {

using V3 = Eigen::Vector3d;

void pushVertex(SheetMesh& m, const V3& p, const V3& n) {
  m.positions.push_back(p.cast<float>());
  m.normals.push_back(n.normalized().cast<float>());
}

// Two unit vectors completing w (unit) to a right-handed frame u x v = w.
void frameAround(const V3& w, V3& u, V3& v) {
  const V3 any = std::abs(w.x()) < 0.9 ? V3::UnitX() : V3::UnitY();
  u = any.cross(w).normalized();
  v = w.cross(u);
}

// A flat disc cap of `ring` (vertex indices) around `centre`, facing n.
void addCap(SheetMesh& m, const V3& centre, const std::vector<V3>& ring, const V3& n,
            bool reverse) {
  const auto c = static_cast<std::uint32_t>(m.positions.size());
  pushVertex(m, centre, n);
  for (const V3& p : ring) pushVertex(m, p, n);
  const auto k = static_cast<std::uint32_t>(ring.size());
  for (std::uint32_t i = 0; i < k; ++i) {
    const std::uint32_t a = c + 1 + i, b = c + 1 + (i + 1) % k;
    if (reverse)
      m.indices.insert(m.indices.end(), {c, b, a});
    else
      m.indices.insert(m.indices.end(), {c, a, b});
  }
}

// Rings of `sides` vertices around each path point (frames u_k, v_k with
// u x v = tangent), joined into a smooth closed surface with flat caps.
void addSweep(SheetMesh& m, const std::vector<V3>& path, const std::vector<V3>& us,
              const std::vector<V3>& vs, double r, int sides) {
  const auto base = static_cast<std::uint32_t>(m.positions.size());
  const auto n = static_cast<std::uint32_t>(sides);
  for (std::size_t k = 0; k < path.size(); ++k)
    for (int i = 0; i < sides; ++i) {
      const double th = 2 * kPi * i / sides;
      const V3 d = std::cos(th) * us[k] + std::sin(th) * vs[k];
      pushVertex(m, path[k] + r * d, d);
    }
  for (std::uint32_t k = 0; k + 1 < path.size(); ++k)
    for (std::uint32_t i = 0; i < n; ++i) {
      const std::uint32_t j = (i + 1) % n;
      const std::uint32_t a0 = base + k * n + i, a1 = base + k * n + j;
      const std::uint32_t b0 = base + (k + 1) * n + i, b1 = base + (k + 1) * n + j;
      m.indices.insert(m.indices.end(), {a0, a1, b1, a0, b1, b0});
    }
  auto ring = [&](std::size_t k) {
    std::vector<V3> pts;
    for (int i = 0; i < sides; ++i) {
      const double th = 2 * kPi * i / sides;
      pts.push_back(path[k] + r * (std::cos(th) * us[k] + std::sin(th) * vs[k]));
    }
    return pts;
  };
  const V3 t0 = us[0].cross(vs[0]), t1 = us.back().cross(vs.back());
  addCap(m, path.front(), ring(0), -t0, true);
  addCap(m, path.back(), ring(path.size() - 1), t1, false);
}

// Catenary-like sag (a parabola) between two points, `sag` below their chord.
std::vector<V3> hangingPath(const V3& a, const V3& b, double sag, int points) {
  std::vector<V3> p;
  for (int i = 0; i < points; ++i) {
    const double t = double(i) / (points - 1);
    p.push_back(a + t * (b - a) - V3(0, sag * 4 * t * (1 - t), 0));
  }
  return p;
}

}  // namespace

void addBox(SheetMesh& m, const Eigen::Vector3d& centre, const Eigen::Vector3d& size) {
  const V3 h = 0.5 * size;
  for (int a = 0; a < 3; ++a)
    for (int s : {-1, 1}) {
      const int u = (a + 1) % 3, v = (a + 2) % 3;
      V3 n = V3::Zero(), eu = V3::Zero(), ev = V3::Zero();
      n[a] = s;
      eu[u] = h[u];
      ev[v] = h[v];
      const V3 c = centre + s * h[a] * V3::Unit(a);
      const auto b = static_cast<std::uint32_t>(m.positions.size());
      pushVertex(m, c - eu - ev, n);
      pushVertex(m, c + eu - ev, n);
      pushVertex(m, c + eu + ev, n);
      pushVertex(m, c - eu + ev, n);
      // eu x ev points along +axis a: counter-clockwise for s = +1.
      if (s > 0)
        m.indices.insert(m.indices.end(), {b, b + 1, b + 2, b, b + 2, b + 3});
      else
        m.indices.insert(m.indices.end(), {b, b + 2, b + 1, b, b + 3, b + 2});
    }
}

void addCylinder(SheetMesh& m, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r,
                 int segments) {
  const V3 w = (b - a).normalized();
  V3 u, v;
  frameAround(w, u, v);
  addSweep(m, {a, b}, {u, u}, {v, v}, r, segments);
}

void addTube(SheetMesh& m, const std::vector<Eigen::Vector3d>& path, double r, int sides) {
  if (path.size() < 2) throw std::invalid_argument("addTube: a path needs 2 points");
  std::vector<V3> us, vs;
  V3 u, v;
  for (std::size_t k = 0; k < path.size(); ++k) {
    const V3 t = (path[std::min(k + 1, path.size() - 1)] - path[k == 0 ? 0 : k - 1]).normalized();
    if (k == 0)
      frameAround(t, u, v);
    else
      u = (u - u.dot(t) * t).normalized();  // parallel transport: no twist
    v = t.cross(u);
    us.push_back(u);
    vs.push_back(v);
  }
  addSweep(m, path, us, vs, r, sides);
}

std::vector<CellPiece> makeCellPieces() {
  const CellMaterial concrete{"painted_concrete", 0.25, 0, 0.9};
  const CellMaterial wallPaint{"painted_wall", 0.6, 0, 0.95};
  const CellMaterial anodised{"anodised_aluminium", 0.8, 1, 0.35};
  const CellMaterial steelPaint{"painted_steel", 0.3, 0, 0.5};
  const CellMaterial profile{"aluminium_profile", 0.85, 1, 0.45};
  const CellMaterial clampPaint{"painted_clamp", 0.2, 0, 0.4};
  const CellMaterial robotPaint{"robot_paint", 0.45, 0, 0.35};
  const CellMaterial machined{"machined_steel", 0.7, 1, 0.3};
  const CellMaterial rubber{"cable_rubber", 0.05, 0, 0.6};
  const CellMaterial white{"white_paint", 0.75, 0, 0.5};
  std::vector<CellPiece> out;
  auto piece = [&](const std::string& name, const CellMaterial& mat, V3 size) -> SheetMesh& {
    out.push_back({name, {}, mat, size});
    return out.back().mesh;
  };

  addBox(piece("floor", concrete, {8, 0.02, 8}), {0, -0.01, 0}, {8, 0.02, 8});
  addBox(piece("wall", wallPaint, {6, 3, 0.1}), {0, 1.5, -0.05}, {6, 3, 0.1});
  {
    // A 1.6 x 1.0 m opening at y 1.2-2.2 m; the generator puts a lamp (the
    // daylight) behind it.
    SheetMesh& m = piece("wall_window", wallPaint, {6, 3, 0.1});
    addBox(m, {0, 0.6, -0.05}, {6, 1.2, 0.1});
    addBox(m, {0, 2.6, -0.05}, {6, 0.8, 0.1});
    addBox(m, {-1.9, 1.7, -0.05}, {2.2, 1.0, 0.1});
    addBox(m, {1.9, 1.7, -0.05}, {2.2, 1.0, 0.1});
  }
  {
    SheetMesh& m = piece("window_frame", anodised, {1.6, 1.0, 0.06});
    addBox(m, {0, 0.475, -0.03}, {1.6, 0.05, 0.06});
    addBox(m, {0, -0.475, -0.03}, {1.6, 0.05, 0.06});
    addBox(m, {-0.775, 0, -0.03}, {0.05, 0.9, 0.06});
    addBox(m, {0.775, 0, -0.03}, {0.05, 0.9, 0.06});
    addBox(m, {0, 0, -0.03}, {0.04, 0.9, 0.06});  // mullion
  }
  {
    SheetMesh& m = piece("table", steelPaint, {1.8, 0.85, 1.2});
    addBox(m, {0, -0.02, 0}, {1.8, 0.04, 1.2});
    for (double x : {-0.84, 0.84})
      for (double z : {-0.54, 0.54}) addBox(m, {x, -0.445, z}, {0.06, 0.81, 0.06});
    for (double z : {-0.57, 0.57}) addBox(m, {0, -0.08, z}, {1.62, 0.08, 0.03});
    for (double z : {-0.54, 0.54}) addBox(m, {0, -0.70, z}, {1.62, 0.04, 0.04});
  }
  {
    // A 40 mm aluminium profile with a V-block on top; the generator puts the
    // block under the part's lower edge and lets the post run down through
    // the table top.
    SheetMesh& m = piece("fixture_post", profile, {0.08, 1.03, 0.06});
    addBox(m, {0, -0.015, 0}, {0.08, 0.03, 0.06});
    addBox(m, {0, -0.53, 0}, {0.04, 1.0, 0.04});
  }
  {
    // A toggle clamp: pad and spindle on the part's face, arm over the edge,
    // base and handle outside it (-x).
    SheetMesh& m = piece("clamp", clampPaint, {0.175, 0.10, 0.09});
    addCylinder(m, {0, 0, 0}, {0, 0, 0.012}, 0.01, 16);
    addCylinder(m, {0, 0, 0.012}, {0, 0, 0.03}, 0.004, 12);
    addBox(m, {-0.0525, 0, 0.0375}, {0.135, 0.015, 0.015});
    addBox(m, {-0.135, 0, 0}, {0.05, 0.04, 0.09});
    addBox(m, {-0.135, 0.045, 0.03}, {0.015, 0.07, 0.015});
  }
  {
    SheetMesh& m = piece("robot_base", robotPaint, {0.40, 0.60, 0.40});
    addBox(m, {0, 0.025, 0}, {0.4, 0.05, 0.4});
    addCylinder(m, {0, 0.05, 0}, {0, 0.45, 0}, 0.15, 32);
    addCylinder(m, {-0.12, 0.5, 0}, {0.12, 0.5, 0}, 0.1, 32);  // shoulder housing
  }
  {
    SheetMesh& m = piece("robot_upper_arm", robotPaint, {0.18, 0.78, 0.16});
    addBox(m, {0, 0.35, 0}, {0.16, 0.7, 0.16});
    addCylinder(m, {-0.09, 0.7, 0}, {0.09, 0.7, 0}, 0.08, 32);  // elbow
  }
  {
    SheetMesh& m = piece("robot_forearm", robotPaint, {0.14, 0.67, 0.14});
    addCylinder(m, {0, 0, 0}, {0, 0.6, 0}, 0.06, 32);
    addCylinder(m, {-0.07, 0.6, 0}, {0.07, 0.6, 0}, 0.07, 32);  // wrist
  }
  {
    SheetMesh& m = piece("robot_flange", machined, {0.12, 0.10, 0.10});
    addCylinder(m, {0, 0, 0}, {0, 0.02, 0}, 0.05, 32);
    addBox(m, {0, 0.06, 0}, {0.12, 0.08, 0.06});  // sensor bracket
  }
  addTube(piece("cable_loop", rubber, {0.8, 0.3, 0.012}),
          hangingPath({0, 0, 0}, {0.8, 0, 0}, 0.3, 33), 0.006);
  {
    std::vector<V3> path;
    for (int i = 0; i <= 40; ++i) {
      const double x = i / 40.0;
      path.push_back({x, 0.006, 0.2 * std::sin(2 * kPi * x)});
    }
    addTube(piece("cable_floor", rubber, {1.0, 0.012, 0.4}), path, 0.006);
  }
  {
    // Open at the bottom (y = 0), where the generator puts its 1.2 x 0.2 m lamp.
    SheetMesh& m = piece("ceiling_light", white, {1.3, 0.08, 0.25});
    addBox(m, {0, 0.075, 0}, {1.3, 0.01, 0.25});
    for (double z : {-0.12, 0.12}) addBox(m, {0, 0.04, z}, {1.3, 0.08, 0.01});
    for (double x : {-0.645, 0.645}) addBox(m, {x, 0.04, 0}, {0.01, 0.08, 0.23});
  }
  return out;
}

std::filesystem::path writeCellGltf(const CellPiece& piece, const std::filesystem::path& dir) {
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "projmark make_assets";
  model.buffers.resize(1);
  model.buffers[0].uri = piece.name + ".bin";
  tinygltf::Material mat;
  mat.name = piece.material.name;
  const double c = piece.material.baseColor;
  mat.pbrMetallicRoughness.baseColorFactor = {c, c, c, 1.0};
  mat.pbrMetallicRoughness.metallicFactor = piece.material.metallic;
  mat.pbrMetallicRoughness.roughnessFactor = piece.material.roughness;
  model.materials.push_back(mat);

  tinygltf::Primitive prim;
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  prim.material = 0;
  prim.attributes["POSITION"] = addVec3Accessor(model, piece.mesh.positions, true);
  prim.attributes["NORMAL"] = addVec3Accessor(model, piece.mesh.normals, false);
  prim.indices = addIndexAccessor(model, piece.mesh.indices);
  tinygltf::Mesh mesh;
  mesh.name = piece.name;
  mesh.primitives.push_back(prim);
  model.meshes.push_back(mesh);
  tinygltf::Node node;
  node.name = piece.name;
  node.mesh = 0;
  model.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.name = piece.name;
  scene.nodes.push_back(0);
  model.scenes.push_back(scene);
  model.defaultScene = 0;

  return writeModelAtomic(model, dir, piece.name);
}

}  // namespace projmark::assets
