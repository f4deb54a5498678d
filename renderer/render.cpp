// The integrator: unidirectional path tracing from a thin-lens camera. At
// each vertex the emission of what the ray met, next-event estimation to
// the lights (renderer/light.h: every projector aperture and area lamp, or
// one lamp picked by intensity, RenderSettings::lampSampling), combined with
// BSDF sampling by the power heuristic (the dome is reached by BSDF
// sampling only), then a BSDF sample, optional Russian roulette. Lamps are
// quads (two triangles) in the flat traced Embree scene
// (renderer/trace_scene.h): they occlude. A pixel's camera rays are
// intersected as one coherent stream, its shadow rays as deferred streams
// (ShadowQueue); the rest of each path is traced one ray at a time.
// Fixed samples per pixel, or per-pixel adaptive counts that stop where the
// Monte Carlo error is below the sensor's noise (AdaptiveSampling, render.h);
// every random number comes from a stream keyed by
// (seed, imageIndex, pixel, sample), and each pixel is written by exactly one
// task, so the bytes do not depend on the thread count.

#include "renderer/render.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <variant>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "core/cli.h"
#include "core/error.h"
#include "core/limits.h"
#include "core/rng.h"
#include "renderer/area_lamp.h"
#include "renderer/distortion.h"
#include "renderer/dome_light.h"
#include "renderer/light.h"
#include "renderer/material_anisotropic_conductor.h"
#include "renderer/material_conductor.h"
#include "renderer/material_diffuse_specular.h"
#include "renderer/material_gltf.h"
#include "renderer/material_lambertian.h"
#include "renderer/projector.h"
#include "renderer/ray_observer.h"
#include "renderer/sampler.h"
#include "renderer/scene_geometry_impl.h"
#include "renderer/trace_scene.h"

namespace projmark {

namespace {

constexpr int kTileSize = 16;
constexpr int kCameraBatch = 16;  // camera rays intersected as one stream

using Bsdf = std::variant<LambertianBsdf, ConductorBsdf, DiffuseSpecularBsdf,
                          AnisotropicConductorBsdf, GltfBsdf>;

// A part's BSDF where it is the same at every point; a glTF material's from
// its factors (`surface`: the part's, required for GltfMaterialRef).
Bsdf makeBsdf(const Material& m, const GltfSurface* surface) {
  return std::visit(
      [&](const auto& mat) -> Bsdf {
        using T = std::decay_t<decltype(mat)>;
        if constexpr (std::is_same_v<T, LambertianMaterial>) return LambertianBsdf(mat);
        if constexpr (std::is_same_v<T, ConductorMaterial>) return ConductorBsdf(mat);
        if constexpr (std::is_same_v<T, DiffuseSpecularMaterial>) return DiffuseSpecularBsdf(mat);
        if constexpr (std::is_same_v<T, AnisotropicConductorMaterial>)
          return AnisotropicConductorBsdf(mat);
        if constexpr (std::is_same_v<T, GltfMaterialRef>) {
          // SceneGeometry loads it for every part whose material is "gltf"
          // when it is built: a geometry built for other materials has none.
          if (!surface)
            throw InputError(
                "material \"gltf\": the scene geometry was built without the part's glTF "
                "material (build it from a scene whose part has material \"gltf\")");
          const GltfPbrParams& p = surface->params();
          GltfTexel t;
          t.base = 0.2126 * p.baseColorFactor[0] + 0.7152 * p.baseColorFactor[1] +
                   0.0722 * p.baseColorFactor[2];
          t.metallic = p.metallicFactor;
          t.roughness = p.roughnessFactor;
          t.anisotropy = p.anisotropyStrength;
          return GltfBsdf(t);
        }
      },
      m);
}

// A path's random numbers: SplitMix64 (one mix per draw) from a key hashed
// once per pixel and mixed with the sample index. Core's Rng mixes twice per
// draw and hashes its four-word key per construction; per camera sample that
// cost as much as a ray cast.
// With a SobolBatch (Sampler::Sobol) the depth-0 dimension pairs (pair())
// come instead from the pixel's scrambled (0,2)-sequence
// (renderer/sampler.h), this sample's point of each pair; everything else,
// and every pair at depth >= 1, from the stream. Without one
// (Sampler::Independent) pair() draws two numbers from the stream, in the
// order the integrator draws them.
class PathRng {
 public:
  PathRng() = default;
  explicit PathRng(std::uint64_t key) : state_(key) {}
  // `sobol`: the batch holding this sample as its point `inBatch`, or nullptr.
  PathRng(std::uint64_t key, SobolBatch* sobol, int inBatch)
      : state_(key), sobol_(sobol), inBatch_(inBatch) {}
  double uniform() {
    const std::uint64_t z = mix64(state_);  // core/rng.h's SplitMix64 step
    state_ += 0x9E3779B97F4A7C15ull;
    return double(z >> 11) * 0x1.0p-53;
  }
  // A point in [0, 1)^2 for pair `pair` (sample_pair::...) at path vertex `depth`.
  std::array<double, 2> pair(int depth, std::uint32_t pair) {
    if (sobol_ && depth == 0) return sobol_->point(pair, inBatch_);
    const double a = uniform();
    return {a, uniform()};
  }

 private:
  std::uint64_t state_ = 0;
  SobolBatch* sobol_ = nullptr;
  int inBatch_ = 0;
};

// A camera ray's change per pixel step (Integrator::cameraRay).
struct CameraDifferential {
  Eigen::Vector3d dddx, dddy;  // direction per pixel step in x and y, in the scale of the unit d
  Eigen::Vector2d offset;      // the sample's position relative to the pixel centre, pixels
};

// Lamps one-sample NEE chooses among (more: every lamp gets a ray).
constexpr int kMaxSelectedLamps = 16;

struct PixelResult {
  double radiance = 0, projector = 0;
};

// Next-event shadow rays, deferred: whether a shadow ray is blocked only
// decides whether its contribution is added, never how the path goes on, so
// a pixel's paths queue them and they are traced together at the end of
// the pixel's batch of samples: the rays from the camera hits (depth 0)
// toward each light (projector aperture or lamp) as a coherent stream of
// that light's own, the rest as one incoherent stream (rtcOccluded1M). Why
// one stream per light: Embree builds packets from consecutive rays of a
// coherent stream, and rays alternating between a projector and a lamp
// make every packet diverge. Each entry remembers its sample (its index in
// the batch), so that every sample's value is known per sample (adaptive
// sampling needs them) and is the same whatever the batch size.
class ShadowQueue {
 public:
  // Coherent streams for lights 0 .. lights - 1 (the integrator numbers
  // projectors first, then lamps, in the order it samples them).
  void setLights(int lights) { coherent_.resize(std::size_t(std::max(lights, 0))); }
  // The sample (index in the current batch) whose rays push() queues next.
  void setSample(int sample) { sample_ = sample; }
  // `light` >= 0: a camera-hit ray to light `light` (its coherent stream);
  // -1: incoherent.
  void push(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float tfar, double radiance,
            double projector, std::uint64_t* blockedCounter, int light) {
    std::vector<Entry>& q = light >= 0 ? coherent_[std::size_t(light)] : incoherent_;
    // Every member set here: emplace_back() would zero the entry first.
    Entry e;
    SceneGeometry::Impl::initRay(e.ray, o, d, 0.0f, tfar);
    e.radiance = radiance;
    e.projector = projector;
    e.blocked = blockedCounter;
    e.sample = sample_;
    q.push_back(e);
  }
  // Traces the queued rays, adds each unblocked contribution to its sample's
  // radiance[sample] and projector[sample] stream by stream (light 0's,
  // light 1's, ..., then the incoherent one), so per sample in the order
  // its rays were queued (a sample queues its camera-hit rays light by
  // light, before any other), and empties the queue.
  void resolve(const TraceScene& scene, double* radiance, double* projector) {
    for (std::size_t pass = 0; pass <= coherent_.size(); ++pass) {
      const bool coherent = pass < coherent_.size();
      std::vector<Entry>& q = coherent ? coherent_[pass] : incoherent_;
      if (q.empty()) continue;
      RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      ctx.flags =
          coherent ? RTC_INTERSECT_CONTEXT_FLAG_COHERENT : RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
      rtcOccluded1M(scene.embree(), &ctx, &q[0].ray, unsigned(q.size()), sizeof(Entry));
      for (const Entry& e : q) {
        if (e.ray.tfar < 0.0f) {  // Embree sets tfar = -inf on a hit
          ++*e.blocked;
          continue;
        }
        radiance[e.sample] += e.radiance;
        projector[e.sample] += e.projector;
      }
      q.clear();
    }
  }

 private:
  struct Entry {
    RTCRay ray;  // first: the stream's stride is sizeof(Entry)
    double radiance, projector;
    std::uint64_t* blocked;
    int sample;
  };
  std::vector<std::vector<Entry>> coherent_;
  std::vector<Entry> incoherent_;
  int sample_ = 0;
};

class Integrator {
 public:
  Integrator(const Scene& scene, const TraceScene& traced, const RenderSettings& settings)
      : scene_(scene), geo_(traced), settings_(settings), dome_(scene.dome) {
    for (const auto& p : scene.projectors)
      projectors_.emplace_back(p, settings.projectorLensPoints);
    // Every lamp is geometry (it occludes); only bright ones are sampled.
    for (const auto& l : scene.lamps) lamps_.emplace_back(l);
    const SceneGeometry::Impl& parts = traced.parts();
    for (std::size_t i = 0; i < scene.parts.size(); ++i) {
      const Part& part = scene.parts[i];
      const GltfSurface* surface = i < parts.surfaces.size() ? parts.surfaces[i].get() : nullptr;
      bsdfs_.push_back(makeBsdf(part.material, surface));
      PartShading ps;
      if (const auto* a = std::get_if<AnisotropicConductorMaterial>(&part.material)) {
        ps.kind = PartShading::Tangent;
        ps.tangent = part.worldFromPart.linear() * a->tangent;
      } else if (surface && !parts.meshes[i].uvs.empty()) {
        ps.kind = PartShading::Textured;
        ps.surface = surface;
      }
      partShading_.push_back(ps);
    }
    pixelAngle_ = 1.0 / scene.camera.fxPx();
    oneLampSample_ = settings.lampSampling == LampSampling::OneByIntensity && lamps_.size() > 1 &&
                     lamps_.size() <= std::size_t(kMaxSelectedLamps);
    bounceCanSeeEmission_ = dome_.reachableByRays();
    for (const auto& l : lamps_)
      bounceCanSeeEmission_ = bounceCanSeeEmission_ || l.reachableByRays();
    for (const auto& p : projectors_)
      bounceCanSeeEmission_ = bounceCanSeeEmission_ || p.reachableByRays();
    const CameraModel& c = scene.camera;
    fx_ = c.fxPx();
    fy_ = c.fyPx();
    invFx_ = 1.0 / fx_;
    invFy_ = 1.0 / fy_;
    cx_ = c.cxPx();
    cy_ = c.cyPx();
    lensRadius_ = c.apertureRadiusM();
    focus_ = c.focusDistanceM;
    camR_ = c.worldFromCamera.linear();
    camT_ = c.worldFromCamera.translation();
    footprint_ = settings.projectorFootprint && !projectors_.empty();
    if (!c.distortion.isIdentity()) buildUndistortionTable();
  }

  const TraceScene& geometry() const { return geo_; }
  // The lights next-event estimation samples: projectors, then lamps.
  int lightCount() const { return int(projectors_.size() + lamps_.size()); }

  // Normalized (undistorted) camera coordinates of image point (u, v).
  Eigen::Vector2d normalized(double u, double v) const {
    // Multiplies by the inverse focal lengths: no division per camera sample.
    double x = (u - cx_) * invFx_, y = (v - cy_) * invFy_;
    if (table_.empty()) return {x, y};
    // Bilinear in a table sampled at pixel corners (i - 0.5, j - 0.5).
    double gx = std::clamp(u + 0.5, 0.0, double(tw_ - 1) - 1e-9);
    double gy = std::clamp(v + 0.5, 0.0, double(th_ - 1) - 1e-9);
    int i = int(gx), j = int(gy);
    double a = gx - i, b = gy - j;
    const Eigen::Vector2d* r0 = &table_[std::size_t(j) * tw_ + i];
    const Eigen::Vector2d* r1 = r0 + tw_;
    return (1 - b) * ((1 - a) * r0[0] + a * r0[1]) + b * ((1 - a) * r1[0] + a * r1[1]);
  }

  // Camera sample s of pixel (px, py): its random numbers (the pixel and
  // lens points first) and its ray, unit direction. `sobol`: the pixel's
  // batch of Sobol' points holding sample s as point `inBatch` (nullptr with
  // Sampler::Independent: the stream's first four numbers).
  // `diff`: the ray's pixel differential (set when footprint_).
  void cameraRay(int px, int py, std::uint64_t pixelKey, int s, SobolBatch* sobol, int inBatch,
                 PathRng& rng, Eigen::Vector3d& o, Eigen::Vector3d& d,
                 CameraDifferential& diff) const {
    rng = PathRng(mix64(pixelKey + std::uint64_t(s)), sobol, inBatch);
    const auto [ju, jv] = rng.pair(0, sample_pair::kPixelJitter);
    Eigen::Vector2d xy = normalized(px + ju - 0.5, py + jv - 0.5);
    Eigen::Vector3d dirCam(xy.x(), xy.y(), 1.0), orgCam(0, 0, 0);
    const auto [l1, l2] = rng.pair(0, sample_pair::kLens);
    if (lensRadius_ > 0) {
      Eigen::Vector2d d = sampleUnitDisc(l1, l2) * lensRadius_;
      orgCam = {d.x(), d.y(), 0.0};
      dirCam = dirCam * focus_ - orgCam;
    }
    o = camT_ + camR_ * orgCam;
    d = camR_ * dirCam;
    const double invLen = 1.0 / std::sqrt(d.squaredNorm());
    d *= invLen;
    if (!footprint_) return;
    // The ray's direction per pixel step at the fixed lens point, scaled
    // like d (renderer/projector.h PixelFootprint): the image point moves
    // by (1, 0) or (0, 1), the lens point stays.
    const double u = px + ju - 0.5, v = py + jv - 0.5;
    Eigen::Vector2d dx(invFx_, 0), dy(0, invFy_);
    if (!table_.empty()) {
      dx = normalized(u + 0.5, v) - normalized(u - 0.5, v);
      dy = normalized(u, v + 0.5) - normalized(u, v - 0.5);
    }
    const double scale = (lensRadius_ > 0 ? focus_ : 1.0) * invLen;
    diff.dddx = camR_ * Eigen::Vector3d(scale * dx.x(), scale * dx.y(), 0.0);
    diff.dddy = camR_ * Eigen::Vector3d(scale * dy.x(), scale * dy.y(), 0.0);
    diff.offset = {ju - 0.5, jv - 0.5};
  }

  // The camera pixel's footprint at the camera hit x = o + t d with
  // geometric normal n (on the hit's plane: x moves by
  // t (dd - d (n . dd) / (n . d)) per pixel step); false at grazing hits.
  static bool footprintAt(const CameraDifferential& c, const Eigen::Vector3d& d, double t,
                          const Eigen::Vector3d& n, PixelFootprint& fp) {
    const double nd = n.dot(d);
    if (!(std::abs(nd) > 1e-6)) return false;
    const double inv = 1.0 / nd;
    fp.dpdx = t * (c.dddx - d * (n.dot(c.dddx) * inv));
    fp.dpdy = t * (c.dddy - d * (n.dot(c.dddy) * inv));
    fp.offset = c.offset;
    return true;
  }

  // A path between two vertices: the ray it goes on along and what it has
  // collected so far.
  struct Path {
    Eigen::Vector3d o, d;
    // The camera ray's pixel differential (depth 0, when footprint_).
    const CameraDifferential* camera = nullptr;
    double beta = 1.0;
    double prevPdf = 0;    // solid-angle pdf of the BSDF sample that made `d` (0 at the camera)
    double travelled = 0;  // length of the path so far (m): the texture footprint's ray cone
    // One-sample lamp selection: each lamp's selection probability at the
    // current (after next-event estimation: the previous) vertex.
    // Zeroed only when used (one-sample selection): clearing it on every
    // path costs a noticeable share of the tracing.
    double selectP[kMaxSelectedLamps];
    PixelResult out;
  };

  // A path from the camera ray (o, d).
  void start(Path& p, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
             const CameraDifferential* camera) const {
    p.o = o;
    p.d = d;
    p.camera = footprint_ ? camera : nullptr;
    p.beta = 1.0;
    p.prevPdf = 0;
    p.travelled = 0;
    p.out = {};
    if (oneLampSample_) std::fill(p.selectP, p.selectP + kMaxSelectedLamps, 0.0);
  }

  // Vertex `depth` of path p: `hit` is where p's ray (p.o, p.d) ends
  // (`found`: whether it meets a surface at all). The emission of what the
  // ray met, then at a surface next-event estimation toward the lights and
  // a BSDF sample for the ray the path goes on along. Returns whether the
  // path goes on. Per vertex, not one loop per path: renderTile shades the
  // camera hits (depth 0) of a pixel's batch one after another, then follows
  // each path further. Flattened: every call below it is inlined, the
  // lights' and the BSDFs' small ones too, which GCC would otherwise leave
  // out of line in a function this large.
  [[gnu::flatten]] bool vertex(Path& p, int depth, const SurfaceHit& hit, bool found, PathRng& rng,
                               std::vector<RecordedRay>* log, RenderStats& stats,
                               ShadowQueue& shadows, RayCall call) const {
    DepthRays& ds = stats.byDepth[std::min(depth, kStatDepths - 1)];
    ++stats.intersectRays;
    ++ds.intersect;
    ds.escaped += !found;
    ds.lowThroughput += p.beta < 0.1;
    if (log)
      log->push_back(record(p.o.cast<float>(), p.d.cast<float>(), 0.0f, kInfinity, false, call));

    if (collectEmission(p, depth, hit, found)) return false;
    if (depth >= settings_.maxDepth) return false;

    Surface v;
    v.x = p.o + double(hit.t) * p.d;
    v.ng = hit.ng.cast<double>();
    const double eps = kRayEpsilon * (1.0 + v.x.cwiseAbs().maxCoeff());
    v.xo = v.x + eps * v.ng;
    EarlySamples early;
    drawEarlySamples(v, depth, rng, early);
    p.travelled += double(hit.t);
    std::optional<Bsdf> texel;
    const Shading sh = shadingAt(hit, p, texel);
    // The camera pixel's footprint (renderer/projector.h): for the
    // projectors' next-event estimates at the camera hit.
    PixelFootprint fp;
    v.footprint =
        depth == 0 && p.camera && footprintAt(*p.camera, p.d, hit.t, v.ng, fp) ? &fp : nullptr;
    nextEventEstimation(p, v, sh, early, depth, rng, log, stats, ds, shadows);

    // The last vertex's BSDF ray only collects emission: none can reach
    // it when no light can be met by a ray (black dome, no emitting lamp,
    // pinhole projectors).
    if (depth + 1 >= settings_.maxDepth && !bounceCanSeeEmission_) return false;
    return sampleBsdf(p, v, sh, depth, rng, stats);
  }

  // Follows path p from vertex 1 on (vertex() shaded its camera hit), one
  // ray at a time.
  void follow(Path& p, PathRng& rng, std::vector<RecordedRay>* log, RenderStats& stats,
              ShadowQueue& shadows) const {
    for (int depth = 1;; ++depth) {
      SurfaceHit hit;
      const bool found = geo_.intersect(p.o.cast<float>(), p.d.cast<float>(), 0.0f, kInfinity, hit);
      if (!vertex(p, depth, hit, found, rng, log, stats, shadows, RayCall::Single)) return;
    }
  }

  // The chief ray through the pixel centre and the lens centre: AOVs.
  // Its rays count (and are logged) like the paths' rays: the benchmark's
  // integrator rate includes them.
  // One ray at a time: coherent streams of a tile row's chief rays and
  // their projector rays are no faster.
  void aovs(int px, int py, RenderResult& r, std::vector<RecordedRay>* log,
            RenderStats& stats) const {
    Eigen::Vector2d xy = normalized(px, py);
    Eigen::Vector3d dirCam = Eigen::Vector3d(xy.x(), xy.y(), 1.0).normalized();
    Eigen::Vector3d d = camR_ * dirCam;
    SurfaceHit hit;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    r.projectorPx.at<cv::Vec2f>(py, px) = {nan, nan};
    const Eigen::Vector3f of = camT_.cast<float>(), df = d.cast<float>();
    ++stats.intersectRays;
    ++stats.aovRays;
    if (log) log->push_back(record(of, df, 0.0f, kInfinity, false));
    if (!geo_.intersect(of, df, 0.0f, kInfinity, hit) || hit.lamp >= 0) return;
    r.depth.at<float>(py, px) = float(hit.t * dirCam.z());
    r.normal.at<cv::Vec3f>(py, px) = {hit.ns.x(), hit.ns.y(), hit.ns.z()};
    Eigen::Vector3d x = camT_ + double(hit.t) * d;
    Eigen::Vector3d ng = hit.ng.cast<double>();
    double eps = kRayEpsilon * (1.0 + x.cwiseAbs().maxCoeff());
    Eigen::Vector3d xo = x + eps * ng;
    int id = -1;
    for (std::size_t k = 0; k < projectors_.size(); ++k) {
      const ProjectorLight& proj = projectors_[k];
      Eigen::Vector3d a = proj.position();
      Eigen::Vector3d wi = a - xo;
      double dist = wi.norm();
      wi /= dist;
      ProjectorLight::Emission e = proj.emission(a, x);
      if (!(e.cosTheta > 0 && proj.insidePanel(e.panelPx)) || wi.dot(ng) <= 0) continue;
      const Eigen::Vector3f sof = xo.cast<float>(), sdf = wi.cast<float>();
      const float tfar = float(dist) * (1.0f - 1e-5f);
      ++stats.shadowRays;
      ++stats.aovRays;
      if (log) log->push_back(record(sof, sdf, 0.0f, tfar, true));
      if (geo_.occluded(sof, sdf, 0.0f, tfar)) continue;
      if (k == 0)
        r.projectorPx.at<cv::Vec2f>(py, px) = {float(e.panelPx.x()), float(e.panelPx.y())};
      if (id < 0) id = proj.markerId(e.panelPx);
    }
    r.markerId.at<int>(py, px) = id;
  }

 private:
  // The surface point a vertex shades: x, its geometric normal, and xo, x
  // lifted off the surface along ng (the origin of the vertex's rays).
  struct Surface {
    Eigen::Vector3d x, ng, xo;
    const PixelFootprint* footprint = nullptr;  // the camera hit's pixel footprint, or nullptr
  };
  // The BSDF at a vertex in the shading frame, with wo's terms shared by the
  // light samples' evaluations and the BSDF sample.
  struct Shading {
    ShadingFrame frame;
    const Bsdf& bsdf;
    BsdfView view;
    Shading(const ShadingFrame& f, const Eigen::Vector3d& d, const Bsdf& b) : frame(f), bsdf(b) {
      Eigen::Vector3d woL = frame.toLocal(-d);
      if (woL.z() <= 1e-9) woL.z() = 1e-9;  // shading normal bent away from the viewer
      view = std::visit([&](const auto& m) { return m.view(woL); }, bsdf);
    }
  };

  // How a part's shading frame and BSDF are found at a hit: the part's BSDF
  // in a frame about the shading normal (Plain), with its x axis along the
  // part's tangent (Tangent: anisotropic), or from the glTF material's
  // textures at the hit's UV (Textured).
  struct PartShading {
    enum Kind { Plain, Tangent, Textured } kind = Plain;
    Eigen::Vector3d tangent = Eigen::Vector3d::UnitX();  // world
    const GltfSurface* surface = nullptr;
  };

  // The shading frame and BSDF at hit `hit` of path p (p.d the ray that met
  // it); a textured part's BSDF is built in `texel`.
  Shading shadingAt(const SurfaceHit& hit, const Path& p, std::optional<Bsdf>& texel) const {
    const PartShading& ps = partShading_[hit.part];
    const Eigen::Vector3d ns = hit.ns.cast<double>();
    if (ps.kind == PartShading::Plain) return Shading(ShadingFrame(ns), p.d, bsdfs_[hit.part]);
    if (ps.kind == PartShading::Tangent)
      return Shading(ShadingFrame(ns, ps.tangent), p.d, bsdfs_[hit.part]);
    const TriangleMesh& m = geo_.parts().meshes[hit.part];
    const std::uint32_t* tri = &m.indices[3 * std::size_t(hit.primitive)];
    const double b1 = hit.u, b2 = hit.v, b0 = 1.0 - b1 - b2;
    const Eigen::Vector2d uv0 = m.uvs[tri[0]].cast<double>(), uv1 = m.uvs[tri[1]].cast<double>(),
                          uv2 = m.uvs[tri[2]].cast<double>();
    const Eigen::Vector2d uv = b0 * uv0 + b1 * uv1 + b2 * uv2;
    const Eigen::Vector4d tan4 = b0 * m.tangents[tri[0]].cast<double>() +
                                 b1 * m.tangents[tri[1]].cast<double>() +
                                 b2 * m.tangents[tri[2]].cast<double>();
    // Footprint: a ray cone of the camera pixel's angle over the path's
    // length, stretched by 1 / cos along the view direction projected onto
    // the surface, mapped to UVs through the triangle's own UV map.
    const Eigen::Vector3d ng = hit.ng.cast<double>();
    const Eigen::Vector3d p0 = m.positions[tri[0]].cast<double>();
    Eigen::Matrix<double, 3, 2> e;
    e.col(0) = m.positions[tri[1]].cast<double>() - p0;
    e.col(1) = m.positions[tri[2]].cast<double>() - p0;
    Eigen::Matrix2d duvdb;
    duvdb.col(0) = uv1 - uv0;
    duvdb.col(1) = uv2 - uv0;
    const Eigen::Matrix2d ete = e.transpose() * e;
    Eigen::Vector2d duvA = Eigen::Vector2d::Zero(), duvB = Eigen::Vector2d::Zero();
    if (std::abs(ete.determinant()) > 0) {
      const Eigen::Matrix<double, 2, 3> toUv = duvdb * ete.inverse() * e.transpose();
      const double cosv = std::max(std::abs(p.d.dot(ng)), 1e-3);
      const double w = p.travelled * pixelAngle_;
      Eigen::Vector3d a = ng.cross(p.d);
      a = a.squaredNorm() > 1e-18 ? Eigen::Vector3d(a.normalized()) : ShadingFrame(ng).s;
      const Eigen::Vector3d b = ng.cross(a);
      duvA = toUv * (w * a);
      duvB = toUv * ((w / cosv) * b);
    }
    const GltfTexel t = ps.surface->lookup(uv, duvA, duvB);
    // Tangent frame of the normal map: +u and the bitangent up the image.
    Eigen::Vector3d tu = tan4.head<3>() - ns * ns.dot(tan4.head<3>());
    tu = tu.squaredNorm() > 1e-18 ? Eigen::Vector3d(tu.normalized()) : ShadingFrame(ns).s;
    const Eigen::Vector3d bt = (tan4.w() < 0 ? -1.0 : 1.0) * ns.cross(tu);
    Eigen::Vector3d n = perturbNormal(ns, tu, bt, t.normal);
    if (n.dot(ng) <= 0) n = ns;  // a normal map tilting past the facet
    texel.emplace(GltfBsdf(t));
    return Shading(ShadingFrame(n, t.anisotropyDir.x() * tu + t.anisotropyDir.y() * bt), p.d,
                   *texel);
  }

  // Light samples drawn before the shading frame and the BSDF view, which
  // they do not need: their chains (disc point, division, transform, square
  // root, division) then run beside the frame's. The first kEarlyLights
  // projectors, and the first emitting lamps when every lamp gets a sample
  // and no projector's sample is drawn later, so the draws keep their order
  // (projectors, then lamps; a black-level roulette number comes after
  // them). One-sample selection draws its choice first and samples its lamp
  // in place.
  static constexpr std::size_t kEarlyLights = 4;
  struct EarlySamples {
    LightSample projector[kEarlyLights], lamp[kEarlyLights];
    std::size_t projectors = 0, lamps = 0;
  };

  // The sample of light `light` from its pair of numbers at this vertex.
  template <Light L>
  static LightSample drawSample(const L& light, std::uint32_t pair, const Surface& v, int depth,
                                PathRng& rng) {
    const auto [u1, u2] = rng.pair(depth, pair);
    return light.sample(v.xo, u1, u2);
  }
  static std::uint32_t projectorPair(std::size_t k) {
    return sample_pair::kProjector + std::uint32_t(k);
  }
  static std::uint32_t lampPair(std::size_t k) { return sample_pair::kLamp + std::uint32_t(k); }

  void drawEarlySamples(const Surface& v, int depth, PathRng& rng, EarlySamples& e) const {
    e.projectors = std::min(projectors_.size(), kEarlyLights);
    for (std::size_t k = 0; k < e.projectors; ++k)
      e.projector[k] = drawSample(projectors_[k], projectorPair(k), v, depth, rng);
    e.lamps = settings_.lampNextEvent && !oneLampSample_ && projectors_.size() <= kEarlyLights
                  ? std::min(lamps_.size(), kEarlyLights)
                  : 0;
    for (std::size_t k = 0; k < e.lamps; ++k)
      if (lamps_[k].sampledByNextEvent())
        e.lamp[k] = drawSample(lamps_[k], lampPair(k), v, depth, rng);
  }

  // The emission of what p's ray meets, MIS-weighted where next-event
  // estimation could have sampled it; true when the path ends there: at a
  // projector lens in front of the surface (it absorbs), a lamp (its front
  // emits, its back is the black housing), or the dome when the ray meets
  // nothing.
  bool collectEmission(Path& p, int depth, const SurfaceHit& hit, bool found) const {
    double tHit = found ? hit.t : std::numeric_limits<double>::infinity();
    bool absorbed = false;
    for (const auto& proj : projectors_) {
      LightPoint lp;
      if (proj.intersect(p.o, p.d, tHit, lp)) {
        addEmission(p, proj, lp, depth, 1.0);
        absorbed = true;
        tHit = lp.dist;
      }
    }
    if (absorbed) return true;
    if (found && hit.lamp >= 0) {
      // The previous vertex's chance of having picked this lamp (0 without
      // lamp next-event estimation: BSDF sampling alone reaches it).
      const double pick = !settings_.lampNextEvent ? 0.0
                          : oneLampSample_         ? p.selectP[hit.lamp]
                                                   : 1.0;
      const AreaLampEmitter& lamp = lamps_[hit.lamp];
      addEmission(p, lamp, lamp.hitAt(p.d, tHit), depth, pick);
      return true;
    }
    if (!found) {
      LightPoint lp;
      if (dome_.intersect(p.o, p.d, tHit, lp)) addEmission(p, dome_, lp, depth, 0.0);
      return true;
    }
    return false;
  }

  // Light `light`'s emission lp reaching p, weighted by the power heuristic
  // against next-event estimation's pdf (pick: its chance of sampling the
  // light at the previous vertex; 0 or the camera ray: weight 1).
  template <Light L>
  static void addEmission(Path& p, const L& light, const LightPoint& lp, int depth, double pick) {
    if (!(lp.value > 0)) return;
    const double le = light.emitted(lp);
    const double w = depth > 0 && pick > 0 ? powerHeuristic(p.prevPdf, light.pdf(lp, pick)) : 1.0;
    p.out.radiance += p.beta * le * w;
    if constexpr (L::kKind == LightKind::Projector) p.out.projector += p.beta * le * w;
  }

  // Next-event estimation: a sample of every projector, and of every
  // emitting lamp or (one-sample selection) of one lamp picked with
  // probability selectP[k], whose estimate carries 1 / selectP[k].
  void nextEventEstimation(Path& p, const Surface& v, const Shading& sh, const EarlySamples& early,
                           int depth, PathRng& rng, std::vector<RecordedRay>* log,
                           RenderStats& stats, DepthRays& ds, ShadowQueue& shadows) const {
    LightSample later;
    for (std::size_t k = 0; k < projectors_.size(); ++k) {
      if (k >= early.projectors)
        later = drawSample(projectors_[k], projectorPair(k), v, depth, rng);
      const LightSample& s = k < early.projectors ? early.projector[k] : later;
      shadowRay(p, projectors_[k], int(k), s, 1.0, v, sh, depth, rng, log, stats, ds, shadows);
    }
    if (!settings_.lampNextEvent || lamps_.empty()) return;
    if (!oneLampSample_) {
      for (std::size_t k = 0; k < lamps_.size(); ++k)
        if (lamps_[k].sampledByNextEvent())
          lampShadowRay(p, k, 1.0, v, sh, early, depth, rng, log, stats, ds, shadows);
      return;
    }
    double* selectP = p.selectP;
    double sum = 0;
    for (std::size_t k = 0; k < lamps_.size(); ++k) {
      selectP[k] = lamps_[k].selectionWeight(v.xo, v.ng);
      sum += selectP[k];
    }
    for (std::size_t k = 0; k < lamps_.size(); ++k) selectP[k] = sum > 0 ? selectP[k] / sum : 0;
    if (!(sum > 0)) return;
    const double u = rng.uniform();
    std::size_t k = 0;
    for (double c = selectP[0]; k + 1 < lamps_.size() && (u >= c || selectP[k] <= 0);)
      c += selectP[++k];
    if (selectP[k] > 0)
      lampShadowRay(p, k, selectP[k], v, sh, early, depth, rng, log, stats, ds, shadows);
  }
  void lampShadowRay(Path& p, std::size_t k, double pick, const Surface& v, const Shading& sh,
                     const EarlySamples& early, int depth, PathRng& rng,
                     std::vector<RecordedRay>* log, RenderStats& stats, DepthRays& ds,
                     ShadowQueue& shadows) const {
    LightSample later;
    if (k >= early.lamps) later = drawSample(lamps_[k], lampPair(k), v, depth, rng);
    const LightSample& s = k < early.lamps ? early.lamp[k] : later;
    const int stream = int(projectors_.size() + k);
    shadowRay(p, lamps_[k], stream, s, pick, v, sh, depth, rng, log, stats, ds, shadows);
  }

  // One light sample's MIS-weighted contribution, queued behind its shadow
  // ray: to the light's coherent stream `stream` from a camera hit, else to
  // the incoherent one.
  template <Light L>
  void shadowRay(Path& p, const L& light, int stream, const LightSample& s, double pick,
                 const Surface& v, const Shading& sh, int depth, PathRng& rng,
                 std::vector<RecordedRay>* log, RenderStats& stats, DepthRays& ds,
                 ShadowQueue& shadows) const {
    if (s.wi.dot(v.ng) <= 0) return;
    // Black-level light only (RenderSettings::blackLevelRayRate): traced
    // with probability q, then carrying 1 / q of its contribution. Decided
    // once per sample: before the footprint's integral where the panel is
    // black around it, else once the light is known.
    double survival = 1.0;
    const double blackRate = settings_.blackLevelRayRate;
    bool decided = blackRate >= 1.0;
    LightPoint lp;
    if constexpr (L::kKind == LightKind::Projector) {
      if (v.footprint) {
        bool pointed = false, skipped = false;
        auto keepBlack = [&] {
          if (decided) return true;
          decided = true;
          if (rng.uniform() >= blackRate) return !(skipped = true);
          survival = blackRate;
          return true;
        };
        lp = light.arrivingOverFootprint(s, v.x, *v.footprint, &pointed,
                                         decided ? nullptr : &keepBlack);
        ++stats.footprintSamples;
        stats.footprintPointed += pointed;
        if (skipped) {
          ++stats.blackLevelSkipped;
          return;
        }
      } else {
        lp = light.arriving(s, v.x);
      }
    } else {
      lp = light.arriving(s, v.x);
    }
    if (lp.value <= 0) return;
    if (lp.blackLevelOnly && !decided) {
      if (rng.uniform() >= blackRate) {
        ++stats.blackLevelSkipped;
        return;
      }
      survival = blackRate;
    }
    const Eigen::Vector3d wiL = sh.frame.toLocal(s.wi);
    if (wiL.z() <= 0) return;
    double pb;
    const double f =
        std::visit([&](const auto& b) { return b.evalPdf(sh.view, wiL, pb); }, sh.bsdf);
    if (f <= 0) return;
    const double c = light.estimate(lp, s, p.beta, wiL.z(), f, pb, pick) / survival;
    const Eigen::Vector3f sof = v.xo.cast<float>(), sdf = s.wi.cast<float>();
    const float tfar = float(s.dist) * (1.0f - 1e-5f);
    constexpr bool projector = L::kKind == LightKind::Projector;
    ++stats.shadowRays;
    ++(projector ? ds.projectorShadow : ds.lampShadow);
    const int queue = depth == 0 ? stream : -1;
    if (log) log->push_back(record(sof, sdf, 0.0f, tfar, true, shadowCall(depth), queue));
    shadows.push(sof, sdf, tfar, c, projector ? c : 0.0,
                 projector ? &ds.projectorOccluded : &ds.lampOccluded, queue);
  }

  // Continues p by sampling the BSDF; false when the path ends (no sample,
  // below the geometric surface, Russian roulette).
  bool sampleBsdf(Path& p, const Surface& v, const Shading& sh, int depth, PathRng& rng,
                  RenderStats& stats) const {
    // Not a structured binding: the lambda below captures u1 and u2, which
    // clang 14 (the fuzz build's compiler) cannot do with bindings.
    const std::array<double, 2> ub = rng.pair(depth, sample_pair::kBsdf);
    const double u1 = ub[0], u2 = ub[1];
    double u3 = rng.uniform();
    BsdfSample bs;
    bool ok = std::visit([&](const auto& b) { return b.sample(sh.view, u1, u2, u3, bs); }, sh.bsdf);
    if (!ok || !(bs.weight > 0)) return false;
    Eigen::Vector3d wi = sh.frame.toWorld(bs.wi);
    if (wi.dot(v.ng) <= 0) return false;  // below the geometric surface
    p.beta *= bs.weight;
    // Russian roulette from the second bounce on (RenderSettings): survive
    // with probability q = min(1, beta), then carry beta / q.
    if (depth >= 1 && settings_.russianRoulette && p.beta < 1.0) {
      if (rng.uniform() >= p.beta) {
        ++stats.rouletteStops;
        return false;
      }
      p.beta = 1.0;
    }
    p.prevPdf = bs.pdf;
    p.o = v.xo;
    p.d = wi * (1.0 / std::sqrt(wi.squaredNorm()));
    return true;
  }

  static RecordedRay record(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float tnear,
                            float tfar, bool shadow, RayCall call = RayCall::Single,
                            int stream = 0) {
    return {{o.x(), o.y(), o.z()},
            {d.x(), d.y(), d.z()},
            tnear,
            tfar,
            shadow,
            call,
            std::uint8_t(std::clamp(stream, 0, 255)),
            0};
  }
  static RayCall shadowCall(int depth) {
    return depth == 0 ? RayCall::CoherentShadowStream : RayCall::IncoherentShadowStream;
  }

  void buildUndistortionTable() {
    const CameraModel& c = scene_.camera;
    BrownConrady k{c.distortion.k1, c.distortion.k2, c.distortion.k3, c.distortion.p1,
                   c.distortion.p2};
    tw_ = c.width + 1;
    th_ = c.height + 1;
    table_.resize(std::size_t(tw_) * th_);
    tbb::parallel_for(0, th_, [&](int j) {
      for (int i = 0; i < tw_; ++i) {
        Eigen::Vector2d xd((i - 0.5 - cx_) / fx_, (j - 0.5 - cy_) / fy_);
        table_[std::size_t(j) * tw_ + i] = undistortNormalized(xd, k);
      }
    });
  }

  const Scene& scene_;
  const TraceScene& geo_;
  const RenderSettings& settings_;
  DomeEmitter dome_;
  std::vector<ProjectorLight> projectors_;
  std::vector<AreaLampEmitter> lamps_;
  std::vector<Bsdf> bsdfs_;
  std::vector<PartShading> partShading_;  // per part
  double pixelAngle_ = 0;                 // rad, one camera pixel at the image centre
  bool bounceCanSeeEmission_ = true;
  bool oneLampSample_ = false;
  bool footprint_ = false;  // RenderSettings::projectorFootprint, with a projector
  double fx_, fy_, invFx_, invFy_, cx_, cy_, lensRadius_, focus_;
  Eigen::Matrix3d camR_;
  Eigen::Vector3d camT_;
  std::vector<Eigen::Vector2d> table_;
  int tw_ = 0, th_ = 0;
};

void validate(const Scene& scene, const RenderSettings& s) {
  const CameraModel& c = scene.camera;
  if (c.width <= 0 || c.height <= 0) throw InputError("camera resolution must be positive");
  if (s.spp < 1) throw InputError("samples per pixel must be >= 1");
  // Before any image is allocated (core/limits.h).
  checkLimit(Limit::ImagePixels, double(c.width) * c.height, scene.sourceFile.string(),
             "/camera/resolution", "camera width x height");
  checkLimit(Limit::SamplesPerPixel, s.spp, "", "spp", "samples per pixel of one render");
  checkLimit(Limit::CameraSamples, double(c.width) * c.height * s.spp, "", "spp",
             "camera width x height x samples per pixel");
  if (s.maxDepth < 0) throw InputError("max depth must be >= 0");
  if (!(s.blackLevelRayRate > 0 && s.blackLevelRayRate <= 1))
    throw InputError("black-level ray rate must be in (0, 1]");
  if (s.projectorLensPoints < 1 || s.projectorLensPoints > ProjectorLight::kMaxLensPoints)
    throw InputError("projector lens points must be in [1, " +
                     std::to_string(ProjectorLight::kMaxLensPoints) + "]");
  const AdaptiveSampling& a = s.adaptive;
  if (a.minSpp < 0) throw InputError("adaptive sampling: minSpp must be >= 0 (0: off)");
  if (a.minSpp > 0 && a.criterion == AdaptiveCriterion::NetHalves &&
      (a.minSpp % 2 != 0 || !(a.pixelFactor >= 1) || !std::isfinite(a.pixelFactor)))
    throw InputError(
        "adaptive sampling (net halves): minSpp must be even and pixelFactor finite and >= 1");
  auto finiteNonNegative = [](double v) { return std::isfinite(v) && v >= 0; };
  if (!finiteNonNegative(a.tolerance) || !finiteNonNegative(a.varConst) ||
      !finiteNonNegative(a.varPerRadiance) || !finiteNonNegative(a.markerTolerance))
    throw InputError(
        "adaptive sampling: tolerance, markerTolerance, varConst and varPerRadiance must be finite "
        "and >= 0");
  if (a.markerSpp < 0) throw InputError("adaptive sampling: markerSpp must be >= 0 (0: spp)");
  checkLimit(Limit::CameraSamples, double(c.width) * c.height * std::max(s.spp, a.markerSpp), "",
             "markerSpp", "camera width x height x marker samples per pixel");
  if (!s.sampleCap.empty() && (s.sampleCap.type() != CV_8UC1 || s.sampleCap.cols != c.width ||
                               s.sampleCap.rows != c.height))
    throw InputError("sample cap: must be CV_8UC1 of the camera's " + std::to_string(c.width) +
                     "x" + std::to_string(c.height) + " pixels");
  for (std::size_t i = 0; i < scene.projectors.size(); ++i) {
    const ProjectorModel& p = scene.projectors[i];
    if (!p.panel.empty() && (p.panel.type() != CV_32FC1 || p.panel.cols != p.panelWidth ||
                             p.panel.rows != p.panelHeight))
      throw InputError("projector " + std::to_string(i) + ": panel image must be CV_32FC1 of " +
                       std::to_string(p.panelWidth) + "x" + std::to_string(p.panelHeight));
    if (!p.markerIds.empty() &&
        (p.markerIds.type() != CV_32SC1 || p.markerIds.size() != p.panel.size()))
      throw InputError("projector " + std::to_string(i) +
                       ": marker id map must be CV_32SC1 of the panel size");
    if (!(p.fillFactor > 0 && p.fillFactor <= 1))
      throw InputError("projector " + std::to_string(i) + ": fill factor must be in (0, 1]");
  }
}

// One tile's pixels: every sample, then the AOVs.
struct TileJob {
  const Integrator* integrator;
  RenderResult* r;
  RayLog* rayLog;
  int w, h, tilesX, spp;
  std::uint64_t imageKey;  // hash of (seed, imageIndex)
  AdaptiveSampling adaptive;
  Sampler sampler = Sampler::Sobol;    // RenderSettings::sampler
  const cv::Mat* sampleCap = nullptr;  // RenderSettings::sampleCap, nullptr if empty
  bool aovs = true;                    // RenderSettings::aovs
};

// Whether a pixel with n samples of sum `sum` and sum of squares `sumSq`
// may stop (AdaptiveCriterion::SampleVariance): s^2 / n <= tolerance^2 sigma^2(mean).
bool converged(const AdaptiveSampling& a, double tolerance, int n, double sum, double sumSq) {
  if (n < 2) return false;
  const double mean = sum / n;
  const double sigma2 = a.varConst + a.varPerRadiance * std::max(mean, 0.0);
  if (!(sigma2 > 0)) return false;
  const double s2 = std::max(0.0, (sumSq - sum * mean) / (n - 1));
  return s2 / n <= tolerance * tolerance * sigma2;
}

// A pixel's running sums while it is sampled.
struct PixelSums {
  double sum = 0, sumProj = 0, sumSq = 0;
  int n = 0;  // samples traced
  // AdaptiveCriterion::NetHalves: the radiance sum of each run of minSpp / 2
  // consecutive samples.
  std::vector<double> runs;
};

// AdaptiveCriterion::NetHalves: a pixel's squared error over sigma^2(mean),
// estimated from the means A and B of the first and second half of its n
// samples as (A - B)^2 / 4 (the squared error of the mean of two
// independent halves; the halves of a scrambled net are negatively
// correlated, so this overestimates it: at most 2^1.5 - 1 = 1.8x for an
// error falling as n^-3/4). +inf where sigma = 0: such a pixel never stops.
double halvesErrorRatio(const AdaptiveSampling& a, const PixelSums& p) {
  const std::size_t half = p.runs.size() / 2;
  double first = 0, second = 0;
  for (std::size_t i = 0; i < half; ++i) first += p.runs[i];
  for (std::size_t i = half; i < p.runs.size(); ++i) second += p.runs[i];
  const double d = (first - second) / (0.5 * p.n);  // A - B
  const double sigma2 = a.varConst + a.varPerRadiance * std::max(p.sum / p.n, 0.0);
  return sigma2 > 0 ? d * d / (4 * sigma2) : std::numeric_limits<double>::infinity();
}

// AdaptiveCriterion::NetHalves: a block stops when the mean of its pixels'
// ratios is at most tolerance^2 and none exceeds pixelFactor x tolerance^2.
bool blockConverged(const AdaptiveSampling& a, double tolerance, const PixelSums* pixels,
                    int count) {
  const double t2 = tolerance * tolerance;
  double sum = 0;
  for (int i = 0; i < count; ++i) {
    const double r = halvesErrorRatio(a, pixels[i]);
    if (!(r <= a.pixelFactor * t2)) return false;
    sum += r;
  }
  return sum <= t2 * count;
}

constexpr int kAdaptiveBlock = 4;  // NetHalves: pixels pooled in aligned 4 x 4 blocks

void renderTile(const TileJob& job, int tile, RenderStats& stats) {
  std::vector<RecordedRay>* log = job.rayLog ? &job.rayLog->perTile[tile] : nullptr;
  const int x0 = (tile % job.tilesX) * kTileSize, y0 = (tile / job.tilesX) * kTileSize;
  const int x1 = std::min(job.w, x0 + kTileSize), y1 = std::min(job.h, y0 + kTileSize);
  RenderResult& r = *job.r;
  const bool adaptive = job.adaptive.minSpp > 0;
  const bool byBlock = adaptive && job.adaptive.criterion == AdaptiveCriterion::NetHalves;
  const int run = byBlock ? job.adaptive.minSpp / 2 : 0;  // samples per PixelSums::runs entry
  // Samples traced before their shadow rays are resolved (and, adaptive,
  // before the pixel is checked): minSpp, or the camera stream's 16.
  const int batch = std::min(job.spp, adaptive ? job.adaptive.minSpp : kCameraBatch);
  std::vector<double> value(batch), valueProj(batch);  // per sample of the batch
  ShadowQueue shadows;
  shadows.setLights(job.integrator->lightCount());
  static_assert(SobolBatch::kMaxCount >= kCameraBatch);
  SobolBatch sobolBatch;
  SobolBatch* sobol = job.sampler == Sampler::Sobol ? &sobolBatch : nullptr;
  // One batch of camera samples (traceBatch), constructed once per tile:
  // SurfaceHit zeroes its normals on construction.
  PathRng rngs[kCameraBatch];
  Eigen::Vector3d o[kCameraBatch], d[kCameraBatch];
  Eigen::Vector3f of[kCameraBatch], df[kCameraBatch];
  CameraDifferential diffs[kCameraBatch];
  SurfaceHit hits[kCameraBatch];
  bool found[kCameraBatch], goesOn[kCameraBatch];
  Integrator::Path paths[kCameraBatch];
  auto pixelLogOf = [&](std::uint64_t pixel) {
    return log && pixel % job.rayLog->pixelStride == 0 ? log : nullptr;
  };
  // Traces samples [p.n, p.n + m) of pixel (x, y) and adds them to p in
  // sample order.
  auto traceBatch = [&](int x, int y, int m, PixelSums& p) {
    const std::uint64_t pixel = std::uint64_t(y) * job.w + x;
    std::vector<RecordedRay>* pixelLog = pixelLogOf(pixel);
    const std::size_t logStart = pixelLog ? pixelLog->size() : 0;
    const std::uint64_t pixelKey = mix64(job.imageKey ^ mix64(pixel));
    // The camera rays leave one lens towards one pixel: they are
    // intersected together as coherent streams of up to 16
    // (rtcIntersect1M), then each path goes on alone, in sample order.
    for (int b0 = 0; b0 < m; b0 += kCameraBatch) {
      const int k = std::min(kCameraBatch, m - b0);
      if (sobol) sobol->reset(pixelKey, std::uint32_t(p.n + b0), k);
      for (int i = 0; i < k; ++i) {
        job.integrator->cameraRay(x, y, pixelKey, p.n + b0 + i, sobol, i, rngs[i], o[i], d[i],
                                  diffs[i]);
        of[i] = o[i].cast<float>();
        df[i] = d[i].cast<float>();
      }
      job.integrator->geometry().intersectCoherent(k, of, df, hits, found);
      // The camera hits first, then each path on from its second vertex
      // (Integrator::vertex says why). Each sample's random numbers, its
      // additions and its shadow rays' order are those of tracing it alone.
      for (int i = 0; i < k; ++i) {
        shadows.setSample(b0 + i);
        job.integrator->start(paths[i], o[i], d[i], &diffs[i]);
        goesOn[i] = job.integrator->vertex(paths[i], 0, hits[i], found[i], rngs[i], pixelLog, stats,
                                           shadows, RayCall::CameraStream);
      }
      for (int i = 0; i < k; ++i) {
        if (goesOn[i]) {
          shadows.setSample(b0 + i);
          job.integrator->follow(paths[i], rngs[i], pixelLog, stats, shadows);
        }
        value[b0 + i] = paths[i].out.radiance;
        valueProj[b0 + i] = paths[i].out.projector;
      }
    }
    shadows.resolve(job.integrator->geometry(), value.data(), valueProj.data());
    for (int i = 0; i < m; ++i) {
      p.sum += value[i];
      p.sumProj += valueProj[i];
      p.sumSq += value[i] * value[i];
      if (run > 0) {
        const std::size_t j = std::size_t((p.n + i) / run);
        if (j >= p.runs.size()) p.runs.resize(j + 1, 0.0);
        p.runs[j] += value[i];
      }
    }
    p.n += m;
    if (pixelLog)
      for (std::size_t i = logStart; i < pixelLog->size(); ++i)
        (*pixelLog)[i].pixel = std::uint32_t(pixel);
  };
  // AdaptiveSampling::markerTolerance / markerSpp: a marker pixel's AOVs are
  // traced before its samples, to know it is one.
  const double markerTolerance =
      job.adaptive.markerTolerance > 0 ? job.adaptive.markerTolerance : job.adaptive.tolerance;
  const int markerSpp = std::max(job.spp, job.adaptive.markerSpp);
  const bool markersFirst =
      adaptive && job.aovs && (markerSpp > job.spp || markerTolerance != job.adaptive.tolerance);
  auto traceAovs = [&](int x, int y) {
    const std::uint64_t pixel = std::uint64_t(y) * job.w + x;
    std::vector<RecordedRay>* pixelLog = pixelLogOf(pixel);
    const std::size_t logStart = pixelLog ? pixelLog->size() : 0;
    job.integrator->aovs(x, y, r, pixelLog, stats);
    if (pixelLog)
      for (std::size_t i = logStart; i < pixelLog->size(); ++i)
        (*pixelLog)[i].pixel = std::uint32_t(pixel);
  };
  auto finish = [&](int x, int y, const PixelSums& p) {
    stats.cameraSamples += std::uint64_t(p.n);
    const double invN = 1.0 / p.n;
    r.radiance.at<float>(y, x) = float(p.sum * invN);
    r.projectorLight.at<float>(y, x) = float(p.sumProj * invN);
    // Off: the AOV images keep renderInto's "no hit" fill.
    if (job.aovs && !markersFirst) traceAovs(x, y);
  };
  // Traces the AOVs first where markers sample differently; true for a
  // marker pixel then.
  auto markerPixel = [&](int x, int y) {
    if (!markersFirst) return false;
    traceAovs(x, y);
    return r.markerId.at<std::int32_t>(y, x) >= 0;
  };
  // RenderSettings::sampleCap: the most samples pixel (x, y) may take; a
  // marker pixel's own most is markerSpp.
  auto sampleLimit = [&](int x, int y, bool marker) {
    const int most = marker ? markerSpp : job.spp;
    if (!job.sampleCap) return most;
    const int cap = job.sampleCap->at<std::uint8_t>(y, x);
    return cap > 0 ? std::min(cap, most) : most;
  };
  if (!byBlock) {
    // Pixel by pixel, each stopping on its own.
    for (int y = y0; y < y1; ++y) {
      for (int x = x0; x < x1; ++x) {
        PixelSums p;
        const bool marker = markerPixel(x, y);
        const int limit = sampleLimit(x, y, marker);
        const double tolerance = marker ? markerTolerance : job.adaptive.tolerance;
        while (p.n < limit) {
          traceBatch(x, y, std::min(batch, limit - p.n), p);
          if (adaptive && p.n < limit && converged(job.adaptive, tolerance, p.n, p.sum, p.sumSq))
            break;
        }
        finish(x, y, p);
      }
    }
    return;
  }
  // Block by block: every pixel of a block gets each batch, then the block
  // is checked as a whole (tiles are aligned to blocks, so which pixels
  // pool does not depend on the tiling's thread schedule).
  PixelSums pixels[kAdaptiveBlock * kAdaptiveBlock];
  for (int by = y0; by < y1; by += kAdaptiveBlock) {
    for (int bx = x0; bx < x1; bx += kAdaptiveBlock) {
      const int bw = std::min(kAdaptiveBlock, x1 - bx), bh = std::min(kAdaptiveBlock, y1 - by);
      const int count = bw * bh;
      for (int i = 0; i < count; ++i) {
        PixelSums& p = pixels[i];
        p.sum = p.sumProj = p.sumSq = 0;
        p.n = 0;
        p.runs.clear();  // keeps its capacity from block to block
      }
      // The block's pixels share the largest of their caps; a block holding
      // a marker pixel is a marker block.
      bool marker = false;
      for (int i = 0; i < count; ++i) marker |= markerPixel(bx + i % bw, by + i / bw);
      int limit = 0;
      for (int i = 0; i < count; ++i)
        limit = std::max(limit, sampleLimit(bx + i % bw, by + i / bw, marker));
      const double tolerance = marker ? markerTolerance : job.adaptive.tolerance;
      int n = 0;
      while (n < limit) {
        const int m = std::min(batch, limit - n);
        for (int i = 0; i < count; ++i) traceBatch(bx + i % bw, by + i / bw, m, pixels[i]);
        n += m;
        if (n < limit && blockConverged(job.adaptive, tolerance, pixels, count)) break;
      }
      for (int i = 0; i < count; ++i) finish(bx + i % bw, by + i / bw, pixels[i]);
    }
  }
}

}  // namespace

RenderResult render(const Scene& scene, const RenderSettings& settings) {
  SceneGeometry geometry(scene);
  return render(scene, geometry, settings);
}

RenderResult render(const Scene& scene, const SceneGeometry& geometry,
                    const RenderSettings& settings) {
  RenderResult r;
  renderInto(scene, geometry, settings, r);
  return r;
}

void RenderResult::allocate(int width, int height) {
  radiance.create(height, width, CV_32FC1);
  projectorLight.create(height, width, CV_32FC1);
  markerId.create(height, width, CV_32SC1);
  projectorPx.create(height, width, CV_32FC2);
  depth.create(height, width, CV_32FC1);
  normal.create(height, width, CV_32FC3);
}

void renderInto(const Scene& scene, const SceneGeometry& geometry, const RenderSettings& settings,
                RenderResult& r) {
  validate(scene, settings);
  const int w = scene.camera.width, h = scene.camera.height;
  r.allocate(w, h);  // a fresh 1632 x 1088 result is 64 MB of new pages
  r.radiance.setTo(cv::Scalar(0));
  r.projectorLight.setTo(cv::Scalar(0));
  r.markerId.setTo(cv::Scalar(-1));
  r.projectorPx.setTo(cv::Scalar::all(std::numeric_limits<float>::quiet_NaN()));
  r.depth.setTo(cv::Scalar(std::numeric_limits<float>::infinity()));
  r.normal.setTo(cv::Scalar::all(0));
  r.stats = RenderStats{};

  int threads = resolveThreads(settings.threads);
  tbb::task_arena arena(threads);
  bool builtBvh = false;  // false: SceneGeometry's cache had these lamps
  const std::shared_ptr<const TraceScene> traced = geometry.traceScene(scene.lamps, &builtBvh);
  Integrator integrator(scene, *traced, settings);  // may build a table in parallel
  const int tilesX = (w + kTileSize - 1) / kTileSize, tilesY = (h + kTileSize - 1) / kTileSize;
  const int tiles = tilesX * tilesY;

  // An observer's record of every recordStride()-th pixel's rays.
  RayLog observed;
  RayLog* rayLog = nullptr;
  if (settings.observer) {
    if (const int stride = settings.observer->recordStride(); stride > 0) {
      observed.pixelStride = stride;
      observed.perTile.assign(tiles, {});
      rayLog = &observed;
    }
    observed.scene = traced;
  }
  TileJob job{&integrator,
              &r,
              rayLog,
              w,
              h,
              tilesX,
              settings.spp,
              hashKey({settings.seed, settings.imageIndex}),
              settings.adaptive,
              settings.sampler,
              settings.sampleCap.empty() ? nullptr : &settings.sampleCap,
              settings.aovs};
  std::atomic<std::uint64_t> done{0};
  std::vector<RenderStats> tileStats(tiles);
  auto start = std::chrono::steady_clock::now();
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<int>(0, tiles, 1),
                      [&](const tbb::blocked_range<int>& range) {
                        for (int tile = range.begin(); tile != range.end(); ++tile) {
                          renderTile(job, tile, tileStats[tile]);
                          std::uint64_t n = ++done;
                          if (settings.progress)
                            settings.progress({"render", n, std::uint64_t(tiles), "tiles"});
                        }
                      });
  });
  r.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (const RenderStats& t : tileStats) r.stats.add(t);
  r.stats.bvhBuildSeconds = builtBvh ? traced->buildSeconds() : 0.0;
  r.stats.bvhBuilds = builtBvh ? 1 : 0;
  if (settings.observer) settings.observer->rendered(r.stats, std::move(observed));
}

void RenderStats::add(const RenderStats& o) {
  intersectRays += o.intersectRays;
  shadowRays += o.shadowRays;
  cameraSamples += o.cameraSamples;
  aovRays += o.aovRays;
  rouletteStops += o.rouletteStops;
  blackLevelSkipped += o.blackLevelSkipped;
  footprintSamples += o.footprintSamples;
  footprintPointed += o.footprintPointed;
  bvhBuildSeconds += o.bvhBuildSeconds;
  bvhBuilds += o.bvhBuilds;
  for (int d = 0; d < kStatDepths; ++d) {
    DepthRays& a = byDepth[d];
    const DepthRays& b = o.byDepth[d];
    a.intersect += b.intersect;
    a.escaped += b.escaped;
    a.lowThroughput += b.lowThroughput;
    a.projectorShadow += b.projectorShadow;
    a.projectorOccluded += b.projectorOccluded;
    a.lampShadow += b.lampShadow;
    a.lampOccluded += b.lampOccluded;
  }
}

}  // namespace projmark
