// Inside of SceneGeometry: the Embree device and scene and the world-space
// meshes. Included by the integrator (for the hot single-ray queries in float)
// and the benchmark; everything else uses renderer/scene_geometry.h.
#pragma once

#include <cmath>
#include <limits>
#include <vector>

#include <embree3/rtcore.h>

#include "renderer/material_gltf.h"
#include "renderer/mesh.h"
#include "renderer/scene_geometry.h"

namespace projmark {

inline constexpr float kInfinity = std::numeric_limits<float>::infinity();
// Offset for rays leaving a surface, relative to the coordinate magnitude (m):
// float positions near 1 m are exact to ~6e-8 m.
inline constexpr float kRayEpsilon = 2e-5f;

struct SurfaceHit {
  float t = 0;
  Eigen::Vector3f ng = Eigen::Vector3f::Zero();  // unit, facing the ray origin
  Eigen::Vector3f ns = Eigen::Vector3f::Zero();  // unit, interpolated, flipped to ng's side
  unsigned part = 0;
  unsigned primitive = 0;
  float u = 0, v = 0;  // barycentric coordinates of vertices 1 and 2 of the triangle
  int lamp = -1;       // a TraceScene lamp hit: only t is set then (renderer/trace_scene.h)
};

struct SceneGeometry::Impl {
  explicit Impl(const Scene& scene);
  ~Impl();
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  RTCDevice device = nullptr;
  RTCScene rtc = nullptr;
  // One triangle geometry per part (geometry id = part index), retained so
  // that a TraceScene can attach them to its own flat scene (no copy).
  std::vector<RTCGeometry> geometries;
  std::vector<TriangleMesh> meshes;  // world space, indexed by part (= geomID)
  // Per part: its glTF material with opened textures when the scene gives
  // it material {"type": "gltf"}, else null.
  std::vector<std::shared_ptr<const GltfSurface>> surfaces;
  Eigen::AlignedBox3d bounds;
  std::size_t triangles = 0;

  static void initRay(RTCRay& r, const Eigen::Vector3f& o, const Eigen::Vector3f& d, float tnear,
                      float tfar) {
    r.org_x = o.x();
    r.org_y = o.y();
    r.org_z = o.z();
    r.tnear = tnear;
    r.dir_x = d.x();
    r.dir_y = d.y();
    r.dir_z = d.z();
    r.time = 0.0f;
    r.tfar = tfar;
    r.mask = 0xFFFFFFFFu;
    r.id = 0;
    r.flags = 0;
  }
  // initRay() plus a hit record that says "no hit yet".
  static void initRayHit(RTCRayHit& rh, const Eigen::Vector3f& o, const Eigen::Vector3f& d,
                         float tnear, float tfar) {
    initRay(rh.ray, o, d, tnear, tfar);
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  }

  bool intersect(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float tnear, float tfar,
                 SurfaceHit& hit) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh;
    initRayHit(rh, o, d, tnear, tfar);
    rh.hit.u = rh.hit.v = 0.0f;
    rh.hit.Ng_x = rh.hit.Ng_y = rh.hit.Ng_z = 0.0f;
    rtcIntersect1(rtc, &ctx, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
    resolveHit(rh, d, hit);
    return true;
  }

  // Fills `hit` from Embree's record of a hit on part rh.hit.geomID.
  void resolveHit(const RTCRayHit& rh, const Eigen::Vector3f& d, SurfaceHit& hit) const {
    hit.t = rh.ray.tfar;
    hit.part = rh.hit.geomID;
    hit.primitive = rh.hit.primID;
    hit.lamp = -1;
    Eigen::Vector3f ng(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
    // One division per normal, not three (Eigen's normalize divides each).
    ng *= (ng.dot(d) > 0 ? -1.0f : 1.0f) / std::sqrt(ng.squaredNorm());
    const TriangleMesh& m = meshes[rh.hit.geomID];
    const std::uint32_t* tri = &m.indices[3 * std::size_t(rh.hit.primID)];
    float u = rh.hit.u, v = rh.hit.v;
    hit.u = u;
    hit.v = v;
    Eigen::Vector3f ns =
        (1.0f - u - v) * m.normals[tri[0]] + u * m.normals[tri[1]] + v * m.normals[tri[2]];
    float len2 = ns.squaredNorm();
    ns = len2 > 0 ? Eigen::Vector3f(ns * (1.0f / std::sqrt(len2))) : ng;
    if (ns.dot(ng) < 0) ns = -ns;
    hit.ng = ng;
    hit.ns = ns;
  }

  bool occluded(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float tnear, float tfar) const {
    if (!(tfar > tnear)) return false;
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRay r;
    initRay(r, o, d, tnear, tfar);
    rtcOccluded1(rtc, &ctx, &r);
    return r.tfar < 0.0f;  // Embree sets tfar = -inf on a hit
  }
};

}  // namespace projmark
