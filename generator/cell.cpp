#include "generator/cell.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "core/math.h"
#include "renderer/mesh.h"
#include "renderer/scene_geometry.h"

namespace projmark {

namespace {

using V3 = Eigen::Vector3d;
using M3 = Eigen::Matrix3d;

M3 rotY(double a) {
  return Eigen::AngleAxisd(a, V3::UnitY()).toRotationMatrix();
}

Transform pose(const M3& r, const V3& t) {
  Transform x = Transform::Identity();
  x.linear() = r;
  x.translation() = t;
  return x;
}

// Columns x, y and x cross y (x, y unit and orthogonal).
M3 frameXY(const V3& x, const V3& y) {
  M3 r;
  r.col(0) = x;
  r.col(1) = y;
  r.col(2) = x.cross(y);
  return r;
}

nlohmann::json vec(const V3& v) {
  return {round4(v.x()), round4(v.y()), round4(v.z())};
}

int count(const Distribution& d, Rng& rng) {
  return std::max(0, static_cast<int>(std::lround(d.sample(rng))));
}

struct Builder {
  const CellSpec& spec;
  Scene& scene;
  PartCache& cache;
  nlohmann::json pieces = nlohmann::json::array();
  nlohmann::json lamps = nlohmann::json::array();

  void piece(const std::string& name, const Transform& worldFromPiece, const Material& m) {
    Part p;
    p.name = "cell_" + name + "_" + std::to_string(scene.parts.size());
    p.gltf = spec.assetDir / (name + ".gltf");
    p.mesh = cache.mesh(p.gltf);
    p.worldFromPart = worldFromPiece;
    p.material = m;
    scene.parts.push_back(std::move(p));
    pieces.push_back({{"piece", name}, {"position_m", vec(worldFromPiece.translation())}});
  }
  void lamp(const std::string& kind, const Transform& worldFromLamp, double w, double h,
            double radianceLsat, double lSat) {
    AreaLamp l;
    l.worldFromLamp = worldFromLamp;
    l.widthM = w;
    l.heightM = h;
    l.radiance = radianceLsat * lSat;
    scene.lamps.push_back(l);
    lamps.push_back({{"kind", kind},
                     {"position_m", vec(worldFromLamp.translation())},
                     {"radiance_lsat", round4(radianceLsat)}});
  }
};

// The first point of the part along a ray (part-only geometry).
std::optional<Hit> probe(const SceneGeometry& geo, const V3& origin, const V3& dir) {
  Ray r;
  r.origin = origin;
  r.direction = dir;
  return geo.intersect(r);
}

}  // namespace

bool cellAppliesTo(const CellSpec& spec, SetKind set) {
  return spec.enabled && setSelected(spec, set);
}

nlohmann::json addCell(const CellSpec& spec, const LoadedPart& part, double lSat, Scene& scene,
                       PartCache& cache, Rng& rng) {
  if (rng.uniform() >= spec.fraction) return nullptr;
  const SceneGeometry& geo = *part.geometry;
  const Eigen::AlignedBox3d& b = part.bounds;
  const V3 c = b.center(), size = b.sizes();
  const V3 up = V3::UnitY();
  const V3 camPos = scene.camera.worldFromCamera.translation();
  // The camera's side of the part (+z: front, -z: a NAME_inside view); the
  // cell is laid out with its back wall on the far side.
  const double s = camPos.z() >= c.z() ? 1.0 : -1.0;
  const M3 side = s > 0 ? M3::Identity() : rotY(kPi);
  const Material partMaterial = scene.parts.at(0).material;
  scene.parts[0].mesh = cache.mesh(scene.parts[0].gltf);

  // Draw order (part of the dataset format): room, then the part's
  // fixture, clamps, cables, neighbours, robot, lights.
  const double yaw = spec.yawDeg.sample(rng) * kDegToRad;
  const double backdrop = spec.backdropMm.sample(rng) * 1e-3;
  const double sideWall = spec.sideWallMm.sample(rng) * 1e-3;
  const double sideSign = rng.uniform() < 0.5 ? -1.0 : 1.0;
  const double drop = spec.fixtureDropMm.sample(rng) * 1e-3;
  const double wallAlbedo = spec.wallAlbedo.sample(rng);
  const double floorAlbedo = spec.floorAlbedo.sample(rng);
  const bool window = count(spec.windows, rng) > 0;
  const double tableTop = b.min().y() - drop;
  const double floorY = tableTop - 0.85;
  const M3 room = side * rotY(yaw);
  const V3 origin(c.x(), floorY, c.z());
  auto inRoom = [&](const V3& p) { return V3(origin + room * p); };

  Builder out{spec, scene, cache};
  out.piece("floor", pose(room, origin), LambertianMaterial{floorAlbedo});
  const Transform backWall = pose(room, inRoom(V3(0, 0, -(0.5 * size.z() + backdrop))));
  out.piece(window ? "wall_window" : "wall", backWall, LambertianMaterial{wallAlbedo});
  if (window) {
    const Transform frame = backWall * Eigen::Translation3d(0, 1.7, 0);
    out.piece("window_frame", frame, ConductorMaterial{0.12, 0.9});
    out.lamp("window", backWall * Eigen::Translation3d(0, 1.7, -0.07), 1.5, 0.9,
             spec.windowRadiance.sample(rng), lSat);
  }
  out.piece("wall",
            pose(room * rotY(-sideSign * 0.5 * kPi),
                 inRoom(V3(sideSign * (0.5 * size.x() + sideWall), 0, 0))),
            LambertianMaterial{wallAlbedo});

  // The table under the part, the fixture posts under its lower edge.
  out.piece("table", pose(side, V3(c.x(), tableTop, c.z())),
            DiffuseSpecularMaterial{0.3, 0.15, 0.25, 0.9});
  const V3 toPart(0, 0, -s);
  const double front = c.z() + s * (0.5 * size.z() + 0.2);
  for (double fx : {-0.3, 0.3}) {
    const double x = c.x() + fx * size.x();
    for (double y = b.min().y(); y < b.min().y() + 0.3 * size.y(); y += 0.004) {
      if (auto h = probe(geo, V3(x, y, front), toPart)) {
        out.piece("fixture_post", pose(side, V3(x, y - 0.004, h->position.z())),
                  ConductorMaterial{0.2, 0.9});
        break;
      }
    }
  }
  // Toggle clamps on the left, right and top edges: found by stepping in
  // from the part's box until the ray meets the sheet; the pad sits 15 mm
  // inside the edge on the camera's face, the body outside.
  const int clamps = count(spec.clamps, rng);
  for (int i = 0; i < clamps; ++i) {
    const int edge = static_cast<int>(rng.below(3));  // 0 left, 1 right, 2 top
    const double t = rng.uniform(0.2, 0.8);
    V3 outward = edge == 0 ? V3(-1, 0, 0) : edge == 1 ? V3(1, 0, 0) : V3(0, 1, 0);
    for (double d = 0; d < 0.4 * (edge == 2 ? size.y() : size.x()); d += 0.004) {
      V3 o;
      if (edge == 2)
        o = V3(b.min().x() + t * size.x(), b.max().y() - d, front);
      else
        o = V3(edge == 0 ? b.min().x() + d : b.max().x() - d, b.min().y() + t * size.y(), front);
      auto h = probe(geo, o, toPart);
      if (!h) continue;
      const V3 n = h->geometricNormal;
      const V3 inward = -outward;
      const V3 x = (inward - inward.dot(n) * n).normalized();
      const V3 y = n.cross(x);
      const M3 r = frameXY(x, y);
      out.piece("clamp", pose(r, V3(h->position + 0.015 * x + 5e-4 * n)),
                DiffuseSpecularMaterial{0.2, 0.3, 0.16, 0.9});
      break;
    }
  }
  // Cables: lying on the table in front of the part, or hanging off the
  // table's front edge.
  const int cables = count(spec.cables, rng);
  for (int i = 0; i < cables; ++i) {
    const bool lying = rng.uniform() < 0.5;
    const double u = rng.uniform(), v = rng.uniform(), w = rng.uniform();
    const DiffuseSpecularMaterial rubber{0.05, 0.2, 0.36, 0.9};
    if (lying)
      out.piece("cable_floor",
                pose(side * rotY(2 * kPi * w),
                     V3(c.x() + (u - 0.65) * 0.9, tableTop, c.z() + s * (0.05 + 0.3 * v))),
                rubber);
    else
      out.piece("cable_loop",
                pose(side, V3(c.x() + (u - 1.0) * 0.8, tableTop - 0.01, c.z() + s * 0.61)), rubber);
  }
  // Neighbouring parts beside the part, on the same table.
  const int neighbours = std::min(2, count(spec.neighbours, rng));
  const double firstSide = neighbours > 0 && rng.uniform() < 0.5 ? -1.0 : 1.0;
  for (int i = 0; i < neighbours; ++i) {
    const std::size_t k = rng.below(spec.neighbourParts.size());
    const double gap = spec.neighbourGapMm.sample(rng) * 1e-3;
    const double turn = rng.uniform(-15, 15) * kDegToRad;
    const double dz = rng.uniform(-0.15, 0.15);
    auto mesh = cache.mesh(spec.neighbourPaths.at(k));
    const Eigen::AlignedBox3d nb = mesh->bounds().cast<double>();
    const double sideOf = i == 0 ? firstSide : -firstSide;  // the second on the other side
    const V3 at(c.x() + sideOf * (0.5 * size.x() + gap + 0.5 * nb.sizes().x()),
                b.min().y() + 0.5 * nb.sizes().y(), c.z() + dz);
    Part p;
    p.name = "cell_neighbour_" + spec.neighbourParts[k] + "_" + std::to_string(scene.parts.size());
    p.gltf = spec.neighbourPaths[k];
    p.mesh = mesh;
    p.worldFromPart = pose(rotY(turn), at) * Eigen::Translation3d(-nb.center());
    p.material = partMaterial;
    scene.parts.push_back(std::move(p));
    out.pieces.push_back(
        {{"piece", "neighbour"}, {"part", spec.neighbourParts[k]}, {"position_m", vec(at)}});
  }
  // The robot holding the sensor: its flange 120 mm behind the camera, its
  // base on the floor behind it, a two-link arm (0.7 m, 0.6 m) between,
  // elbow up.
  if (rng.uniform() < spec.robot) {
    const double lateral = rng.uniform(-0.2, 0.2);
    const V3 f = scene.camera.worldFromCamera.linear().col(2);
    V3 fh(f.x(), 0, f.z());
    fh = fh.norm() > 1e-3 ? fh.normalized() : toPart;
    const V3 wrist = camPos - 0.12 * f;
    const double L1 = 0.7, L2 = 0.6;
    const double dy = wrist.y() - (floorY + 0.5);
    const double reach = std::sqrt(std::max(0.09, 1.1 * 1.1 - dy * dy));
    const V3 perp = up.cross(fh);
    const V3 baseAt = V3(wrist.x(), floorY, wrist.z()) - reach * fh + lateral * perp;
    const V3 shoulder = baseAt + 0.5 * up;
    V3 e = wrist - shoulder;
    const double d = std::clamp(e.norm(), 0.15, L1 + L2 - 0.01);
    e.normalize();
    const double a = (L1 * L1 - L2 * L2 + d * d) / (2 * d);
    const double hgt = std::sqrt(std::max(0.0, L1 * L1 - a * a));
    V3 p = up - up.dot(e) * e;
    p = p.norm() > 1e-6 ? p.normalized() : perp;
    const V3 elbow = shoulder + a * e + hgt * p;
    const V3 reached = shoulder + d * e;
    V3 axis = up.cross(e);
    axis = axis.norm() > 1e-6 ? axis.normalized() : perp;
    const DiffuseSpecularMaterial paint{0.45, 0.3, 0.12, 0.9};
    out.piece("robot_base", pose(frameXY(axis, up), baseAt), paint);
    out.piece("robot_upper_arm", pose(frameXY(axis, (elbow - shoulder).normalized()), shoulder),
              paint);
    out.piece("robot_forearm", pose(frameXY(axis, (reached - elbow).normalized()), elbow), paint);
    const V3 fx = (axis - axis.dot(f) * f).normalized();
    out.piece("robot_flange", pose(frameXY(fx, f), reached), ConductorMaterial{0.09, 0.7});
  }
  // Ceiling light fittings over the cell, each with a lamp in its open
  // bottom facing down.
  const int lights = count(spec.ceilingLights, rng);
  const double height = spec.ceilingHeightMm.sample(rng) * 1e-3;
  for (int i = 0; i < lights; ++i) {
    const double x = rng.uniform(-2.0, 2.0), z = rng.uniform(-2.0, 1.5);
    const double turn = rng.uniform(0, kPi);
    const double radiance = spec.ceilingLightRadiance.sample(rng);
    const M3 r = room * rotY(turn);
    const V3 at = inRoom(V3(x, height, z));
    out.piece("ceiling_light", pose(r, at), LambertianMaterial{0.75});
    const V3 lx = r.col(0), lz = -up;
    out.lamp("ceiling", pose(frameXY(lx, lz.cross(lx)), at - 1e-3 * up), 1.2, 0.2, radiance, lSat);
  }
  return {{"yaw_deg", round4(yaw / kDegToRad)},
          {"backdrop_mm", round4(backdrop * 1e3)},
          {"side_wall_mm", round4(sideWall * 1e3)},
          {"fixture_drop_mm", round4(drop * 1e3)},
          {"wall_albedo", round4(wallAlbedo)},
          {"floor_albedo", round4(floorAlbedo)},
          {"window", window},
          {"pieces", out.pieces},
          {"lamps", out.lamps}};
}

}  // namespace projmark
