#include "generator/frame_builder.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <numeric>
#include <utility>

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/rng.h"
#include "generator/dataset_writer.h"
#include "renderer/effects.h"
#include "renderer/placement.h"
#include "renderer/projection.h"

namespace projmark {

namespace fs = std::filesystem;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// Stream tags: different random streams of one item never share a key.
constexpr std::uint64_t kTagFrame = 0x4652414D45ull;  // "FRAME"
constexpr std::uint64_t kTagPose = 0x504F5345ull;     // "POSE"
constexpr std::uint64_t kTagRender = 0x52454E44ull;   // "REND"
constexpr std::uint64_t kTagSensor = 0x53454E53ull;   // "SENS"
constexpr std::uint64_t kTagProbe = 0x50524F42ull;    // "PROB"
constexpr std::uint64_t kTagRotation = 0x524F54ull;   // "ROT"
constexpr std::uint64_t kTagLit = 0x4C4954ull;        // "LIT"
constexpr std::uint64_t kTagGrid = 0x47524944ull;     // "GRID"
constexpr std::uint64_t kTagSpot = 0x53504F54ull;     // "SPOT"

// Samples per pixel of a positive window's context: the pixels outside every
// marker's crop rectangle (the gaps of the grid, its empty cells). They are
// never written; they reach the crops only through veiling glare (a share
// stray_light_fraction <= 0.03 by default, spread by a Gaussian of 8-40 px,
// which averages their Monte Carlo error away) and blooming (charge of
// saturated regions, pooled per region before it spreads). A 4-sample
// scrambled Sobol' net gives them an unbiased radiance at a quarter of the
// 16-spp cost. RenderSettings::sampleCap; FrameOptions::fullWindow turns it
// off.
constexpr int kWindowContextSpp = 4;

double secondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

double round4(double v) {
  return std::round(v * 1e4) / 1e4;
}

// Camera-style frame: columns x right, y down, z forward.
Eigen::Matrix3d frameFromForward(const Eigen::Vector3d& forward, const Eigen::Vector3d& rightHint) {
  Eigen::Vector3d z = forward.normalized();
  Eigen::Vector3d x = rightHint - rightHint.dot(z) * z;
  if (x.norm() < 1e-9) x = z.unitOrthogonal();
  x.normalize();
  Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d m;
  m.col(0) = x;
  m.col(1) = y;
  m.col(2) = z;
  return m;
}

struct PartAxes {
  int thin = 2, major = 0, minor = 1;  // indices of the bounding box axes
};

PartAxes partAxes(const Eigen::AlignedBox3d& b) {
  Eigen::Vector3d e = b.sizes();
  PartAxes a;
  std::array<int, 3> idx = {0, 1, 2};
  std::sort(idx.begin(), idx.end(), [&](int i, int j) { return e[i] < e[j]; });
  a.thin = idx[0];
  a.minor = idx[1];
  a.major = idx[2];
  return a;
}

struct Target {
  Eigen::Vector3d point, normal;
  bool found = false;
};

// A point on the part seen from its +thin side (or -thin side if `back`).
Target findTarget(const LoadedPart& part, Rng& rng, bool back) {
  const auto& b = part.bounds;
  PartAxes ax = partAxes(b);
  Eigen::Vector3d lo = b.min(), hi = b.max(), size = b.sizes();
  for (int attempt = 0; attempt < 64; ++attempt) {
    // Later attempts widen the search from the central 70% to the whole part.
    double spread = attempt < 32 ? 0.7 : 0.95;
    Eigen::Vector3d o = b.center();
    o[ax.major] += (rng.uniform() - 0.5) * spread * size[ax.major];
    o[ax.minor] += (rng.uniform() - 0.5) * spread * size[ax.minor];
    Eigen::Vector3d dir = Eigen::Vector3d::Zero();
    if (!back) {
      o[ax.thin] = hi[ax.thin] + 0.1;
      dir[ax.thin] = -1;
    } else {
      o[ax.thin] = lo[ax.thin] - 0.1;
      dir[ax.thin] = 1;
    }
    Ray r;
    r.origin = o;
    r.direction = dir;
    auto hit = part.geometry->intersect(r);
    if (!hit) continue;
    // Facing the viewing side within 45 degrees: a usable view.
    if (-hit->geometricNormal.dot(dir) < std::cos(45 * kDeg)) continue;
    return {hit->position, hit->geometricNormal, true};
  }
  return {};
}

// The marker site check of region-specific projection: the marker's centre
// and corners land on one flat, camera-visible piece of the part.
bool markerSiteOk(const ProjectorModel& proj, const CameraModel& cam, const SceneGeometry& geo,
                  const Eigen::Vector2d& q, double radiusPx, int marginPx,
                  Eigen::Vector3d* centre = nullptr) {
  if (!insidePanel(proj, q + Eigen::Vector2d(radiusPx, radiusPx)) ||
      !insidePanel(proj, q - Eigen::Vector2d(radiusPx, radiusPx)))
    return false;
  auto h0 = geo.intersect(panelRay(proj, q));
  if (!h0) return false;
  const Eigen::Vector3d n0 = h0->geometricNormal;
  for (auto [dx, dy] : {std::pair{1, 1}, {1, -1}, {-1, 1}, {-1, -1}}) {
    auto h = geo.intersect(panelRay(proj, q + Eigen::Vector2d(dx * radiusPx, dy * radiusPx)));
    if (!h || h->part != h0->part) return false;
    if (h->geometricNormal.dot(n0) < std::cos(10 * kDeg)) return false;
    Eigen::Vector3d d = h->position - h0->position;
    if (std::abs(d.dot(n0)) > 0.02 * d.norm() + 2e-4) return false;
  }
  auto px = projectToImage(cam, h0->position);
  if (!px) return false;
  if (px->x() < marginPx || px->y() < marginPx || px->x() > cam.width - 1 - marginPx ||
      px->y() > cam.height - 1 - marginPx)
    return false;
  Eigen::Vector3d camPos = cam.worldFromCamera.translation();
  if (geo.occluded(camPos, h0->position)) return false;
  if (n0.dot(camPos - h0->position) <= 0) return false;
  if (centre) *centre = h0->position;
  return true;
}

// Camera pixels per panel pixel near a world point (for crop and window sizes).
double cameraPxPerPanelPx(const ProjectorModel& proj, const CameraModel& cam,
                          const SceneGeometry& geo, const Eigen::Vector2d& q) {
  auto a = geo.intersect(panelRay(proj, q - Eigen::Vector2d(5, 0)));
  auto b = geo.intersect(panelRay(proj, q + Eigen::Vector2d(5, 0)));
  auto c = geo.intersect(panelRay(proj, q - Eigen::Vector2d(0, 5)));
  auto d = geo.intersect(panelRay(proj, q + Eigen::Vector2d(0, 5)));
  if (!a || !b || !c || !d) return 1.0;
  auto pa = projectToImage(cam, a->position), pb = projectToImage(cam, b->position);
  auto pc = projectToImage(cam, c->position), pd = projectToImage(cam, d->position);
  if (!pa || !pb || !pc || !pd) return 1.0;
  return std::max((*pb - *pa).norm(), (*pd - *pc).norm()) / 10.0;
}

// Restricts a camera to the pixel window `w` of its image (same field of
// view per pixel): fewer pixels to render, identical rays.
CameraModel cameraWindow(const CameraModel& full, const cv::Rect& w) {
  CameraModel c = full;
  c.width = w.width;
  c.height = w.height;
  c.sensorWidthMm = full.sensorWidthMm * w.width / full.width;
  c.sensorHeightMm = full.sensorHeightMm * w.height / full.height;
  c.principalOffsetPx = Eigen::Vector2d(full.cxPx() - w.x - 0.5 * (w.width - 1),
                                        full.cyPx() - w.y - 0.5 * (w.height - 1));
  return c;
}

// Largest panel half extent (x or y) of the marker over rotations added in
// [lo, hi] degrees (sampled every degree plus the ends; the extent is smooth).
double maxPanelHalfExtent(const MarkerSpec& marker, double lo, double hi) {
  double e = 0;
  for (double a = lo;; a += 1.0) {
    const double rot = std::min(a, hi);
    MarkerSpec m = marker;
    m.rotationDeg += rot;
    const cv::Point2d h = markerPanelHalfExtents(m);
    e = std::max({e, h.x, h.y});
    if (rot >= hi) break;
  }
  return e;
}

}  // namespace

void ItemTiming::add(const ItemTiming& o) {
  setup += o.setup;
  render += o.render;
  sensor += o.sensor;
  write += o.write;
  embreeRays += o.embreeRays;
  cameraSamples += o.cameraSamples;
  fixedSppSamples += o.fixedSppSamples;
}

const LoadedPart& PartCache::get(const std::string& name, const fs::path& gltf) {
  std::lock_guard lock(mutex_);
  std::string key = gltf.string();
  auto it = parts_.find(key);
  if (it != parts_.end()) return *it->second;
  auto p = std::make_unique<LoadedPart>();
  p->name = name;
  Part part;
  part.name = name;
  part.gltf = gltf;
  p->scene.parts.push_back(part);
  p->geometry = std::make_unique<SceneGeometry>(p->scene);
  p->bounds = p->geometry->bounds();
  return *parts_.emplace(key, std::move(p)).first->second;
}

namespace {

// The effects a set uses: positives follow the spec's preset (the paper's
// synthetic training sets); negatives, validation and test stand in for
// real photographs and so have every effect on, with the spec's ranges.
EffectSwitches effectsFor(const DatasetSpec& spec, SetKind set) {
  if (set == SetKind::Positives) return spec.effects;
  EffectSwitches e = effectPreset("full");
  e.ranges = spec.effects.ranges;
  e.preset = spec.effects.preset;
  return e;
}

// The scene before effects: camera looking straight at the target along the
// surface normal, projector beside it aimed at and focused on the target,
// lamps and dome at their nominal levels. Effects (renderer/effects.h) then
// tilt and roll the camera, move focus, scale powers and so on.
struct BaseFrame {
  Scene scene;
  SensorParams sensor;
  double nominalExposureS = 0.25;
  Eigen::Vector3d target;
  nlohmann::json parameters;
};

BaseFrame buildBaseFrame(const DatasetSpec& spec, const LoadedPart& part,
                         const std::string& partName, const std::string& sensorName,
                         double resolutionScale, Rng& poseRng, Rng* spotRng) {
  BaseFrame b;
  const Variation& v = spec.variation;
  // Sensor and camera: the preset's optics at resolution_scale of its pixels,
  // same field of view; the per-pixel radiometry stays the full sensor's, so
  // exposure classes mean the same at every scale.
  SensorParams sp = sensorPreset(sensorName);
  b.nominalExposureS = sp.exposureTimeS;
  CameraModel cam;
  cam.width = std::max(8, static_cast<int>(std::lround(sp.width * resolutionScale)));
  cam.height = std::max(8, static_cast<int>(std::lround(sp.height * resolutionScale)));
  cam.sensorWidthMm = sp.sensorWidthMm();
  cam.sensorHeightMm = sp.sensorHeightMm();
  cam.focalLengthMm = sp.focalLengthMm;
  cam.fNumber = sp.fNumber;
  sp.width = cam.width;
  sp.height = cam.height;

  Target t = findTarget(part, poseRng, partSeenFromBack(partName));
  if (!t.found)
    throw std::runtime_error("part " + partName + ": no surface found to look at (is it empty?)");
  b.target = t.point;
  PartAxes ax = partAxes(part.bounds);
  Eigen::Vector3d major = Eigen::Vector3d::Zero(), minor = Eigen::Vector3d::Zero();
  major[ax.major] = 1;
  minor[ax.minor] = 1;
  const double distance = v.distanceMm.sample(poseRng) * 1e-3;
  const double baseline = v.projectorBaselineMm.sample(poseRng) * 1e-3;
  Eigen::Matrix3d camR = frameFromForward(-t.normal, major);
  Eigen::Vector3d camPos = t.point - distance * camR.col(2);
  cam.worldFromCamera = Transform::Identity();
  cam.worldFromCamera.linear() = camR;
  cam.worldFromCamera.translation() = camPos;
  cam.focusDistanceM = distance;

  ProjectorModel proj;
  proj.panelWidth = spec.projector.panelWidth;
  proj.panelHeight = spec.projector.panelHeight;
  proj.horizontalFovDeg = spec.projector.horizontalFovDeg;
  proj.contrastRatio = spec.projector.contrastRatio;
  proj.apertureRadiusM = spec.projector.apertureRadiusMm * 1e-3;
  Eigen::Vector3d projPos = camPos + baseline * camR.col(0);
  Eigen::Matrix3d projR = frameFromForward(t.point - projPos, camR.col(0));
  proj.worldFromProjector = Transform::Identity();
  proj.worldFromProjector.linear() = projR;
  proj.worldFromProjector.translation() = projPos;
  proj.focusDistanceM = (t.point - projPos).dot(projR.col(2));
  proj.color = sensorName == "zeiss" ? ProjectorColor::Blue : ProjectorColor::White;
  proj.powerW = 1.0;
  proj.clearPanel();

  // Untreated sheet metal: a diffuse base under a GGX layer (the effects set
  // the layer's weight and the roughness).
  DiffuseSpecularMaterial mat;
  mat.roughness = v.roughness ? v.roughness->sample(poseRng) : 0.2;
  mat.f0 = v.f0.sample(poseRng);
  mat.diffuseAlbedo = 0.35;

  Scene& s = b.scene;
  s.camera = cam;
  s.parts = part.scene.parts;
  s.parts[0].material = mat;
  s.projectors.push_back(proj);
  // Light levels in units of the saturation radiance at the nominal
  // exposure, so "bright lamp" means the same for every sensor.
  const double lSat = SensorModel(sp).saturationRadiance();
  s.dome.radiance = v.ambientRadiance.sample(poseRng) * lSat;
  // Ceiling tube lamps placed by their mirror image: a lamp is put on the
  // mirror ray of a random point near the view, so on a flat part its
  // specular highlight falls at that point. Points are drawn in
  // lamp_view_spread fields of view around the target, so some lamps are
  // seen in reflection (the paper's bright reflections) and the others light
  // the part from off to the side.
  const int lamps = static_cast<int>(std::lround(v.lamps.sample(poseRng)));
  const double fovW = distance * cam.sensorWidthMm / cam.focalLengthMm;
  const double fovH = distance * cam.sensorHeightMm / cam.focalLengthMm;
  // A lamp on the mirror ray of a point (u, w) of the target's tangent
  // plane (camera x, y), `lampDistance` from it, facing it, its long side
  // (`length`) at angle phi in the ceiling plane.
  auto hangLamp = [&](double u, double w, double lampDistance, double phi, double length,
                      double width, double radiance, nlohmann::json& list) {
    const Eigen::Vector3d mirror = t.point + u * camR.col(0) + w * camR.col(1);
    const Eigen::Vector3d view = (mirror - camPos).normalized();
    const Eigen::Vector3d reflected = view - 2 * view.dot(t.normal) * t.normal;
    const Eigen::Vector3d pos = mirror + lampDistance * reflected;
    AreaLamp l;
    l.worldFromLamp = Transform::Identity();
    const Eigen::Vector3d along = std::cos(phi) * major + std::sin(phi) * minor;
    l.worldFromLamp.linear() = frameFromForward(mirror - pos, along);
    l.worldFromLamp.translation() = pos;
    l.widthM = length;
    l.heightM = width;
    l.radiance = radiance * lSat;
    s.lamps.push_back(l);
    list.push_back({{"mirror_offset_mm", {round4(u * 1e3), round4(w * 1e3)}},
                    {"distance_mm", round4(lampDistance * 1e3)},
                    {"size_mm", {round4(l.widthM * 1e3), round4(l.heightM * 1e3)}},
                    {"radiance_lsat", round4(radiance)}});
  };
  nlohmann::json lampJson = nlohmann::json::array();
  for (int i = 0; i < lamps; ++i) {
    // Draw order kept from the first version (same bytes for old specs).
    const double u = (poseRng.uniform() - 0.5) * v.lampViewSpread * fovW;
    const double w = (poseRng.uniform() - 0.5) * v.lampViewSpread * fovH;
    const double lampDistance = v.lampDistanceMm.sample(poseRng) * 1e-3;
    const double phi = poseRng.uniform(0, kPi);
    const double length = v.lampLengthMm.sample(poseRng) * 1e-3;
    const double width = v.lampWidthMm.sample(poseRng) * 1e-3;
    hangLamp(u, w, lampDistance, phi, length, width, v.lampRadiance.sample(poseRng), lampJson);
  }
  // Spot lamps (downlights, strip lights): small and bright, hung at the
  // specular angle of points inside the view, so their highlights are
  // compact, sharp, marker-sized bright squares and bars on a smooth part:
  // what fools a Haar cascade in a real workshop. Their own stream, so
  // spot_lamps 0 draws nothing and changes no byte.
  nlohmann::json spotJson = nlohmann::json::array();
  const int spots = spotRng ? static_cast<int>(std::lround(v.spotLamps.sample(*spotRng))) : 0;
  for (int i = 0; i < spots; ++i) {
    Rng& r = *spotRng;
    const double u = (r.uniform() - 0.5) * v.spotLampViewSpread * fovW;
    const double w = (r.uniform() - 0.5) * v.spotLampViewSpread * fovH;
    const double lampDistance = v.spotLampDistanceMm.sample(r) * 1e-3;
    const double phi = r.uniform(0, kPi);
    const double width = v.spotLampSizeMm.sample(r) * 1e-3;
    const double length = width * v.spotLampAspect.sample(r);
    hangLamp(u, w, lampDistance, phi, length, width, v.spotLampRadiance.sample(r), spotJson);
  }
  const double ambient = s.dome.radiance / lSat;
  b.sensor = sp;
  b.parameters = {{"part", partName},
                  {"sensor", sensorName},
                  {"distance_mm", round4(distance * 1e3)},
                  {"baseline_mm", round4(baseline * 1e3)},
                  {"lamps", lamps},
                  {"lamp", lampJson},
                  {"ambient_lsat", round4(ambient)},
                  {"target", {round4(t.point.x()), round4(t.point.y()), round4(t.point.z())}}};
  if (spots > 0) b.parameters["spot_lamp"] = spotJson;
  return b;
}

// Projector power that puts a white panel pixel at the target to
// marker_level x saturation radiance at the nominal exposure, measured with
// an 8 x 8 probe at the image point of the target, direct light only.
double calibrateProjectorPower(const DatasetSpec& spec, const Scene& scene,
                               const SensorParams& sensor, double nominalExposureS,
                               const Eigen::Vector3d& target, const SceneGeometry& geo,
                               std::uint64_t seed, const FrameOptions& options) {
  Scene probe = scene;
  probe.lamps.clear();
  probe.dome = DomeLight{};
  const CameraModel& full = scene.camera;
  auto px = projectToImage(full, target);
  Eigen::Vector2d c = px ? *px : Eigen::Vector2d(full.cxPx(), full.cyPx());
  probe.camera = cameraWindow(full, cv::Rect(static_cast<int>(std::lround(c.x())) - 4,
                                             static_cast<int>(std::lround(c.y())) - 4, 8, 8));
  ProjectorModel& p = probe.projectors[0];
  p.powerW = 1.0;
  // A white panel with no markers: an empty panel is full white and an
  // empty id map gives every pixel -1 (ProjectorLight::panelTransmission,
  // the integrator's marker AOV), the same light as a panel of 1.0 and an id
  // map of -1, without filling two panel-sized images per frame (~18 MB at
  // 1920 x 1200). (cv::Mat copies share pixels: the frame keeps its panel.)
  p.panel = cv::Mat();
  p.markerIds = cv::Mat();
  RenderSettings rs;
  rs.spp = 4;
  rs.maxDepth = 1;
  rs.seed = seed;
  rs.threads = options.threads;
  options.applyTo(rs);
  rs.aovs = false;  // only projectorLight is read
  RenderResult r = render(probe, geo, rs);
  double k = cv::mean(r.projectorLight)[0];  // radiance per watt
  SensorParams nominal = sensor;
  nominal.exposureTimeS = nominalExposureS;
  double lSat = SensorModel(nominal).saturationRadiance();
  if (!(k > 0)) return 1.0;
  return spec.projector.markerLevel * lSat / k;
}

}  // namespace

RenderedFrame renderItemFrame(const DatasetSpec& spec, const WorkItem& item, std::uint64_t seed,
                              PartCache& parts, const FrameOptions& options) {
  const auto tStart = std::chrono::steady_clock::now();
  const std::uint64_t setKey = static_cast<std::uint64_t>(item.set);
  const std::uint64_t idx = static_cast<std::uint64_t>(item.index);
  Rng rng{seed, setKey, idx, kTagFrame};
  const EffectSwitches fx = effectsFor(spec, item.set);

  std::string partName, sensorName;
  fs::path partPath;
  double scale = 0.25;
  int markers = 0;
  std::array<double, 2> rotationRange{0, 0};
  std::uint64_t poseKey = hashKey({seed, setKey, idx, kTagPose});
  switch (item.set) {
    case SetKind::Positives:
      partName = spec.positives.part;
      partPath = spec.positives.partPath;
      sensorName = spec.positives.sensor;
      scale = spec.positives.resolutionScale;
      markers = spec.positives.markersPerFrame;
      rotationRange = spec.positives.rotationDeg;
      break;
    case SetKind::Negatives: {
      std::size_t k = rng.below(spec.negatives.parts.size());
      partName = spec.negatives.parts[k];
      partPath = spec.negatives.partPaths[k];
      sensorName = spec.negatives.sensor;
      scale = spec.negatives.resolutionScale;
      break;
    }
    case SetKind::Validation:
    case SetKind::Test: {
      const auto& sessions = item.set == SetKind::Validation ? spec.validation : spec.test;
      const FrameSession& s = sessions.at(item.session);
      partName = s.part;
      partPath = s.partPath;
      sensorName = s.sensor;
      scale = s.resolutionScale;
      markers = s.markersPerFrame;
      rotationRange = s.rotationDeg;
      poseKey = hashKey({seed, setKey, static_cast<std::uint64_t>(item.session),
                         static_cast<std::uint64_t>(item.pose), kTagPose});
      break;
    }
  }
  Rng poseRng(poseKey);
  const LoadedPart& part = parts.get(partName, partPath);
  const SceneGeometry& geo = *part.geometry;
  // Spot lamps stand in for a real workshop's lights: in the sets that
  // stand in for photographs (negatives, validation, test), not in the
  // positives (the paper's synthetic training crops).
  Rng spotRng(hashKey({poseKey, kTagSpot}));
  BaseFrame base = buildBaseFrame(spec, part, partName, sensorName, scale, poseRng,
                                  item.set == SetKind::Positives ? nullptr : &spotRng);

  // One draw of the effect parameters, then the set's own factors.
  EffectValues values = sampleEffectValues(fx, rng);
  // Markers are projected upright and the cascade is not rotation invariant
  // (paper Sect. 5.2): roll comes from variation.roll_deg, not 0-360 deg.
  values.rollDeg = fx.perspective ? spec.variation.rollDeg.sample(rng) : 0.0;
  if (item.set == SetKind::Validation || item.set == SetKind::Test) {
    values.exposureMs = item.exposureMs;
    values.overexposureFactor = 1;
    values.tiltDeg = item.tiltDeg;
    values.rollDeg = spec.variation.rollDeg.sample(poseRng);
  } else if (item.set == SetKind::Negatives) {
    values.exposureMs = spec.negatives.exposureMs.sample(rng);
    values.overexposureFactor = 1;
    values.tiltDeg = spec.negatives.tiltDeg.sample(rng);
  } else {
    if (spec.positives.exposureMs) values.exposureMs = spec.positives.exposureMs->sample(rng);
    if (spec.positives.tiltDeg && fx.perspective)
      values.tiltDeg = spec.positives.tiltDeg->sample(rng);
    // Half the frames at the nominal exposure length, half overexposed.
    if (fx.overexposure && rng.uniform() < 0.5) values.overexposureFactor = 1;
  }
  if (values.tiltDeg != 0 && rng.uniform() < 0.5 && item.set != SetKind::Validation &&
      item.set != SetKind::Test)
    values.tiltDeg = -values.tiltDeg;

  // The view after the effects (tilt, roll), for placing the markers.
  // It needs no panel: the camera effects do not read it, and the
  // placement below gets a copy of the base panel. An empty panel skips the
  // lens blur and the binarisation of a blank 1920 x 1200 image.
  Scene view = base.scene;
  for (ProjectorModel& p : view.projectors) {
    p.panel = cv::Mat();
    p.markerIds = cv::Mat();
  }
  {
    SensorParams tmp = base.sensor;
    applyEffectValues(values, view, tmp, &geo);
    applyEffects(fx, view, tmp, &geo);
  }
  const CameraModel& viewCam = view.camera;
  ProjectorModel& baseProj = base.scene.projectors[0];

  // Markers, drawn into the panel before the effects blur it.
  const double radius = markerBoundingRadius(spec.marker);
  std::vector<Eigen::Vector2d> sites;
  std::vector<double> markerRotation;
  std::vector<double> siteHalfExtent;  // panel px, per site at its rotation
  if (markers > 0) {
    const double spacing = 3.0 * spec.marker.sizePx;
    auto qt = projectToPanel(baseProj, base.target);
    Eigen::Vector2d c = qt ? *qt : Eigen::Vector2d(baseProj.cxPx(), baseProj.cyPx());
    if (item.set == SetKind::Positives) {
      // A compact grid around the target, cropped afterwards. The pitch is
      // grid_spacing x the marker's longest panel extent at the worst
      // rotation of the range, so the crops (primitive_to_background x that
      // extent wide) keep a gap to every neighbour (docs/dataset-spec.md).
      const double pitch = spec.positives.gridSpacing * 2 *
                           maxPanelHalfExtent(spec.marker, rotationRange[0], rotationRange[1]);
      int cols = static_cast<int>(std::ceil(std::sqrt(markers * 1.5)));
      int rows = (markers + cols - 1) / cols;
      for (int r = 0; r < rows; ++r)
        for (int k = 0; k < cols && r * cols + k < markers; ++k) {
          Eigen::Vector2d q =
              c + Eigen::Vector2d((k - 0.5 * (cols - 1)) * pitch, (r - 0.5 * (rows - 1)) * pitch);
          // Sub-pixel jitter: every phase of the panel grid occurs.
          q += Eigen::Vector2d(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5));
          if (markerSiteOk(baseProj, viewCam, geo, q, radius * 1.2, 2)) sites.push_back(q);
        }
    } else {
      // Region-specific projection (renderer/placement.h, issue 4): places on
      // the part where the marker's footprint is flat, lit and visible from
      // the camera after the effects (tilt, roll), in the pose's seeded order,
      // at least 3 marker sizes apart.
      MarkerPlacementSpec ps;
      ps.marker = spec.marker;
      ps.count = markers;
      ps.allowFewer = true;
      ps.seed = poseKey;
      ps.footprintScale = 1.2;
      ps.imageMarginPx = std::ceil(2 * radius * cameraPxPerPanelPx(baseProj, viewCam, geo, c));
      ps.candidateStepPx = std::max(4.0, 0.5 * spec.marker.sizePx);
      const double metresPerPanelPx =
          (base.target - baseProj.worldFromProjector.translation()).norm() * 2 *
          std::tan(0.5 * baseProj.horizontalFovDeg * kDeg) / baseProj.panelWidth;
      ps.minSpacingM = 0.9 * spacing * metresPerPanelPx;
      Scene placing = view;
      // placeMarkers reads the scene only (const): the base panel itself,
      // no copy.
      placing.projectors[0].panel = baseProj.panel;
      placing.projectors[0].markerIds = baseProj.markerIds;
      for (const PlacedMarker& pm : placeMarkers(placing, geo, 0, ps)) sites.push_back(pm.panelPx);
    }
    // In-plane rotation per marker, from its own stream keyed by the pose, so
    // every exposure and tilt of a validation/test pose shows the same
    // markers, and a [0, 0] range leaves every other draw untouched.
    // markerBoundingRadius holds the marker at any rotation, so the site
    // checks above stay valid.
    for (std::size_t i = 0; i < sites.size(); ++i) {
      MarkerSpec m = spec.marker;
      double rot = rotationRange[0];
      if (rotationRange[1] > rotationRange[0]) {
        Rng rotRng{poseKey, kTagRotation, static_cast<std::uint64_t>(i)};
        rot = rotRng.uniform(rotationRange[0], rotationRange[1]);
      }
      m.rotationDeg += rot;
      markerRotation.push_back(rot);
      siteHalfExtent.push_back(maxPanelHalfExtent(m, 0, 0));
      // Measurement hook (FrameOptions::onlyMarker): the other markers stay
      // off the panel, everything else (sites, window, seeds) is unchanged.
      if (options.onlyMarker >= 0 && options.onlyMarker != static_cast<int>(i)) continue;
      drawMarker(m, cv::Point2d(sites[i].x(), sites[i].y()), static_cast<int>(i), baseProj.panel,
                 baseProj.markerIds);
    }
  }

  // Hard negatives: the projector's blank light. A flat panel lights the part
  // as a marker would (edges, holes, highlights) with no marker in it. Its
  // own stream: lit_fraction 0 draws nothing.
  double litLevel = -1;
  if (item.set == SetKind::Negatives && spec.negatives.litFraction > 0) {
    Rng litRng{seed, setKey, idx, kTagLit};
    if (litRng.uniform() < spec.negatives.litFraction) {
      litLevel = spec.negatives.litLevel.sample(litRng);
      baseProj.panel.setTo(cv::Scalar(litLevel));
    }
  }

  // The frame: base + effect values + switched-off effects removed.
  // The base scene is not used again: the frame takes its panel as it is
  // (no copy; the effects blur it in place).
  Scene scene = std::move(base.scene);
  SensorParams sensor = base.sensor;
  applyEffectValues(values, scene, sensor, &geo);
  applyEffects(fx, scene, sensor, &geo);
  CameraModel& cam = scene.camera;
  ProjectorModel& proj = scene.projectors[0];
  proj.powerW =
      values.projectorPowerScale *
      calibrateProjectorPower(spec, scene, sensor, base.nominalExposureS, base.target, geo,
                              hashKey({seed, setKey, idx, kTagProbe}), options);

  nlohmann::json parameters = base.parameters;
  // Positives render only the window around their grid, and its pixels
  // outside every marker's crop rectangle at kWindowContextSpp.
  std::vector<cv::Rect> cropRects;  // frame pixels, before the window
  cv::Mat windowCap;                // RenderSettings::sampleCap of the window
  if (item.set == SetKind::Positives && !sites.empty()) {
    cv::Rect win;
    bool first = true;
    for (std::size_t i = 0; i < sites.size(); ++i) {
      const Eigen::Vector2d& q = sites[i];
      auto h = geo.intersect(panelRay(proj, q));
      if (!h) continue;
      auto px = projectToImage(cam, h->position);
      if (!px) continue;
      // The crop is primitive_to_background x the marker box's longer side,
      // centred on the box: the marker's own extent at its rotation, not its
      // bounding radius (1.41x larger for a square), sizes it; 5 px of margin
      // hold the box's rounding and the change of scale across the marker.
      double extent = 2 * siteHalfExtent[i] * cameraPxPerPanelPx(proj, cam, geo, q);
      double half = 0.5 * spec.primitiveToBackground * extent *
                        std::max(spec.sampleSize.width, spec.sampleSize.height) /
                        std::min(spec.sampleSize.width, spec.sampleSize.height) +
                    5;
      cv::Rect r(static_cast<int>(std::floor(px->x() - half)),
                 static_cast<int>(std::floor(px->y() - half)),
                 static_cast<int>(std::ceil(2 * half)) + 1,
                 static_cast<int>(std::ceil(2 * half)) + 1);
      win = first ? r : (win | r);
      first = false;
      cropRects.push_back(r);
    }
    win &= cv::Rect(0, 0, cam.width, cam.height);
    if (win.area() > 0) {
      cam = cameraWindow(cam, win);
      parameters["window"] = {win.x, win.y, win.width, win.height};
      // Not with overexposure off: applyRadianceEffects then sets the
      // exposure from the window's peak radiance, which a noisier context
      // would raise.
      if (!options.fullWindow && fx.overexposure && spec.spp > kWindowContextSpp) {
        windowCap = cv::Mat(win.size(), CV_8UC1, cv::Scalar(kWindowContextSpp));
        for (const cv::Rect& r : cropRects)
          windowCap((r - win.tl()) & cv::Rect(0, 0, win.width, win.height)).setTo(0);
      }
    }
  }
  sensor.width = cam.width;
  sensor.height = cam.height;

  RenderSettings rs;
  rs.spp = spec.spp;
  rs.maxDepth = effectMaxDepth(fx, spec.maxDepth);
  rs.blackLevelRayRate = spec.blackLevelRayRate;
  rs.seed = options.renderSeedSalt == 0
                ? hashKey({seed, setKey, idx, kTagRender})
                : hashKey({seed, setKey, idx, kTagRender, options.renderSeedSalt});
  rs.imageIndex = static_cast<std::uint64_t>(item.ordinal);
  rs.threads = options.threads;
  options.applyTo(rs);
  // The AOVs feed the labels (and the positive crops, the masks and the
  // class windows, which exist only with labels): a frame without markers
  // (the negatives) has no reader of them, and its radiance is the same
  // bytes without them.
  rs.aovs = markers > 0 || options.allAovs;
  RenderedFrame out;
  out.markerRotationDeg = markerRotation;
  out.rotated = rotationRange[0] != 0 || rotationRange[1] != 0;
  out.setupSeconds = secondsSince(tStart);
  out.sensorNoise = sensorRadianceNoise(sensor, sensorNoiseSwitches(fx));
  const bool glare = fx.overexposure && values.strayLightFraction > 0 && values.glareSigmaPx > 0;
  if (spec.adaptive.minSpp > 0) {
    // Against the sensor this frame is exposed with; the class windows below
    // copy these settings (same per-pixel radiometry at full resolution).
    rs.adaptive.minSpp = spec.adaptive.minSpp;
    rs.adaptive.tolerance = spec.adaptive.tolerance;
    rs.adaptive.criterion = spec.adaptive.criterion;
    rs.adaptive.varConst = out.sensorNoise.varConst;
    rs.adaptive.varPerRadiance = out.sensorNoise.varPerRadiance;
    // No early stop for blocks surely past the full well (tried in session
    // 9 and dropped): the exposure stays as rendered
    // only with overexposure on, and then blooming is on too, which spreads
    // a saturated region's excess charge (its radiance above the full well)
    // into its neighbours, so a pixel past the full well still needs its
    // radiance. On Full (session 9, bench_generate --stride 307 --threads
    // 2) it saved 1 % of the negatives' and validation frames' samples.
  }
  const SensorParams sensorAsRendered = sensor;  // applyRadianceEffects may shorten the exposure
  const bool valTest = item.set == SetKind::Validation || item.set == SetKind::Test;
  cv::Mat unglared;
  LabelInputs in;
  bool rerendered = false;
  for (bool capped = !windowCap.empty();;) {
    const auto tPass = std::chrono::steady_clock::now();
    rs.sampleCap = capped ? windowCap : cv::Mat();
    sensor = sensorAsRendered;
    out.aov = render(scene, geo, rs);
    out.cameraRays += double(out.aov.stats.cameraSamples);
    out.fixedSppCameraRays = double(cam.width) * cam.height * rs.spp;
    unglared = valTest && glare ? out.aov.radiance.clone() : cv::Mat();
    out.aov.radiance = applyRadianceEffects(fx, values, out.aov.radiance, sensor);
    out.embreeRays += double(out.aov.stats.intersectRays + out.aov.stats.shadowRays);
    out.renderSeconds += secondsSince(tPass);
    const auto tLabels = std::chrono::steady_clock::now();
    SensorModel model(sensor);
    out.dn = model.expose(out.aov.radiance, hashKey({seed, setKey, idx, kTagSensor}),
                          sensorNoiseSwitches(fx));
    out.output = model.toOutput(out.dn);

    in.dn = out.dn;
    in.radiance = out.aov.radiance;
    in.projectorLight = out.aov.projectorLight;
    in.markerId = out.aov.markerId;
    in.projectorPx = out.aov.projectorPx;
    in.blackDn = sensor.blackOffsetDn;
    double satDn = std::min<double>(sensor.adcMax(),
                                    sensor.blackOffsetDn + sensor.fullWellE / sensor.gainEPerDn);
    in.saturationDn = satDn - 3 * sensor.readNoiseE / sensor.gainEPerDn - 1;
    in.fillFactor = proj.fillFactor;
    if (markers > 0) out.labels = labelMarkers(in, options.thresholds);
    out.sensorSeconds += secondsSince(tLabels);
    if (!capped) break;
    // Every crop that becomes a positive must lie in the pixels rendered at
    // spp. The crop rectangles above come from the marker's predicted
    // extent (5 px of margin); should a measured box outgrow its rectangle,
    // the window is rendered again without the cap (same seeds: the bytes
    // of FrameOptions::fullWindow).
    bool inside = true;
    for (const PositiveCrop& pc : positiveCrops(spec, out, options.thresholds))
      inside = inside && cv::countNonZero(windowCap(pc.crop)) == 0;
    if (inside) break;
    capped = false;
    rerendered = true;
  }
  if (item.set == SetKind::Positives && parameters.contains("window")) {
    parameters["context_spp"] = windowCap.empty() ? spec.spp : kWindowContextSpp;
    if (rerendered) parameters["context_rerendered"] = true;
  }
  const auto tSensor = std::chrono::steady_clock::now();

  // The grid rule at the sensor's own pixel pitch. At resolution_scale 0.25 a
  // frame pixel spans about two projector pixels, so no grid can show in it,
  // but the paper labelled what the real (full-resolution) camera saw: each
  // validation/test marker's box is rendered again at full sensor resolution
  // (same scene, optics and per-pixel radiometry; a few pixels of margin) and
  // its grid contrast measured there. Every other rule keeps the frame's
  // evidence.
  if (valTest && scale < 0.999 && !out.labels.empty()) {
    const double k = 1.0 / scale;
    // Veiling glare spreads light over 8-40 frame pixels, far wider than a
    // window, so a window cannot blur itself: it gets the frame's glare
    // term, recovered from the frame before and after the effect
    // (after = (1 - f) before + f spread), resampled to sensor pixels.
    cv::Mat spread;
    const double f = values.strayLightFraction;
    if (!unglared.empty()) spread = (out.aov.radiance - (1.0 - f) * unglared) / f;
    CameraModel sensorCam = cam;
    sensorCam.width = static_cast<int>(std::lround(cam.width * k));
    sensorCam.height = static_cast<int>(std::lround(cam.height * k));
    sensorCam.principalOffsetPx = cam.principalOffsetPx * k;
    for (MarkerLabel& l : out.labels) {
      // The window only replaces the grid evidence, and the grid rule comes
      // after the exclusion and overexposure rules, which read the frame's
      // evidence alone (classifyExposure): such a marker keeps its class
      // whatever the window shows. Full: 100 of 240 validation markers,
      // ~2.9 of ~7 item-seconds of windows.
      if (!options.zoomEveryMarker && classPrecedesGridRule(l.exposure)) continue;
      const cv::Rect& b = l.region.box;
      constexpr int kMargin = 4;  // full-resolution px around the box
      cv::Rect w(static_cast<int>(std::floor(b.x * k)) - kMargin,
                 static_cast<int>(std::floor(b.y * k)) - kMargin,
                 static_cast<int>(std::ceil(b.width * k)) + 2 * kMargin,
                 static_cast<int>(std::ceil(b.height * k)) + 2 * kMargin);
      w &= cv::Rect(0, 0, sensorCam.width, sensorCam.height);
      if (w.area() <= 0) continue;
      Scene zoom = scene;
      zoom.camera = cameraWindow(sensorCam, w);
      RenderSettings zs = rs;
      zs.seed = hashKey({seed, setKey, idx, kTagGrid, static_cast<std::uint64_t>(l.region.id)});
      if (options.renderSeedSalt != 0) zs.seed = hashKey({zs.seed, options.renderSeedSalt});
      RenderResult z = render(zoom, geo, zs);
      out.embreeRays += double(z.stats.intersectRays + z.stats.shadowRays);
      if (!spread.empty())
        z.radiance = (1.0 - f) * z.radiance + f * resampleToSensorWindow(spread, w, scale);
      SensorParams zsp = sensor;
      zsp.width = w.width;
      zsp.height = w.height;
      SensorModel zm(zsp);
      LabelInputs zin = in;
      zin.dn = zm.expose(z.radiance,
                         hashKey({seed, setKey, idx, kTagGrid, kTagSensor,
                                  static_cast<std::uint64_t>(l.region.id)}),
                         sensorNoiseSwitches(fx));
      zin.radiance = z.radiance;
      zin.projectorLight = z.projectorLight;
      zin.markerId = z.markerId;
      zin.projectorPx = z.projectorPx;
      for (const MarkerRegion& r : markerRegions(z.markerId)) {
        if (r.id != l.region.id) continue;
        const ExposureEvidence ze = measureMarker(zin, r, options.thresholds);
        l.evidence.gridContrast = ze.gridContrast;
        l.evidence.gridZ = ze.gridZ;
        l.evidence.gridMeasuredAtSensorResolution = true;
        l.exposure = classifyExposure(l.evidence, options.thresholds);
      }
    }
  }
  out.sensorSeconds += secondsSince(tSensor);

  const double exposureMs = sensor.exposureTimeS * 1e3;
  out.parameters = parameters;
  out.parameters["effects"] = nlohmann::json::parse(values.toJson());
  out.parameters["exposure_ms"] = round4(exposureMs);
  out.parameters["markers_placed"] = static_cast<int>(sites.size());
  out.parameters["projector_power_w"] = proj.powerW;
  out.parameters["fill_factor"] = round4(proj.fillFactor);
  if (item.set == SetKind::Negatives && spec.negatives.litFraction > 0)
    out.parameters["panel_level"] = litLevel < 0 ? 0.0 : round4(litLevel);
  out.attributes = {{"part", partName},
                    {"sensor", sensorName},
                    {"exposure_ms", round4(exposureMs)},
                    {"tilt_deg", round4(values.tiltDeg)},
                    {"preset", spec.effects.preset}};
  if (item.pose >= 0) {
    out.attributes["pose"] = item.pose;
    out.attributes["session"] = item.session;
  }
  return out;
}

namespace {

nlohmann::json evidenceJson(const ExposureEvidence& e) {
  return {{"pixels", e.pixels},
          {"touches_border", e.touchesBorder},
          {"reflection_ratio", round4(e.reflectionRatio)},
          {"ring_projector_ratio", round4(e.ringProjectorRatio)},
          {"saturated_marker", round4(e.saturatedMarker)},
          {"saturated_ring", round4(e.saturatedRing)},
          {"grid_contrast", round4(e.gridContrast)},
          {"grid_z", round4(std::min(e.gridZ, 1e6))},
          {"signal_fraction", round4(e.signalFraction)},
          {"grid_at_sensor_resolution", e.gridMeasuredAtSensorResolution}};
}

cv::Mat resizeTo(const cv::Mat& crop, cv::Size size) {
  if (crop.size() == size) return crop.clone();
  cv::Mat out;
  bool shrink = crop.cols >= size.width && crop.rows >= size.height;
  cv::resize(crop, out, size, 0, 0, shrink ? cv::INTER_AREA : cv::INTER_LINEAR);
  return out;
}

// 95th percentile of an 8- or 16-bit tile as a fraction of full scale.
// Full-scale grey value of an output image (8- or 16-bit PNG).
double fullScale(const cv::Mat& tile) {
  return tile.depth() == CV_16U ? 65535.0 : 255.0;
}

double percentile95(const cv::Mat& tile) {
  std::vector<double> v;
  v.reserve(tile.total());
  for (int y = 0; y < tile.rows; ++y)
    for (int x = 0; x < tile.cols; ++x)
      v.push_back(tile.depth() == CV_16U ? tile.at<std::uint16_t>(y, x)
                                         : tile.at<std::uint8_t>(y, x));
  std::size_t k = static_cast<std::size_t>(0.95 * (v.size() - 1));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k] / fullScale(tile);
}

}  // namespace

cv::Mat resampleToSensorWindow(const cv::Mat& frameImage, const cv::Rect& sensorWindow,
                               double scale) {
  // Sensor pixel (x, y) of the window has its centre at frame pixel
  // ((w.x + x + 0.5) scale - 0.5, ...): pixel centres, not corners, align.
  const cv::Rect& w = sensorWindow;
  cv::Matx23d m(scale, 0, (w.x + 0.5) * scale - 0.5, 0, scale, (w.y + 0.5) * scale - 0.5);
  cv::Mat up;
  cv::warpAffine(frameImage, up, m, w.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                 cv::BORDER_REFLECT);
  return up;
}

std::vector<PositiveCrop> positiveCrops(const DatasetSpec& spec, const RenderedFrame& fr,
                                        const LabelThresholds& thresholds) {
  std::vector<PositiveCrop> out;
  const cv::Rect frame(0, 0, fr.output.cols, fr.output.rows);
  for (std::size_t i = 0; i < fr.labels.size(); ++i) {
    const MarkerLabel& l = fr.labels[i];
    if (l.exposure == ExposureClass::Excluded) continue;
    // A positive must show its marker: one drowned in saturation (or too
    // dark) stands less than minSignalFraction out of its ring.
    if (l.evidence.signalFraction < thresholds.minSignalFraction) continue;
    cv::Rect crop = positiveCropRect(l.region.box, spec.primitiveToBackground, spec.sampleSize);
    if ((crop & frame) != crop) continue;
    // A positive shows exactly one marker.
    cv::Mat ids = fr.aov.markerId(crop);
    bool alone = true;
    for (int y = 0; y < ids.rows && alone; ++y)
      for (int x = 0; x < ids.cols; ++x) {
        int id = ids.at<int>(y, x);
        if (id >= 0 && id != l.region.id) {
          alone = false;
          break;
        }
      }
    if (alone) out.push_back({i, crop});
  }
  return out;
}

nlohmann::json runItem(const DatasetSpec& spec, const WorkItem& item, std::uint64_t seed,
                       PartCache& parts, const FrameOptions& options, const fs::path& dir,
                       ItemTiming* timing) {
  RenderedFrame fr = renderItemFrame(spec, item, seed, parts, options);
  const auto tWrite = std::chrono::steady_clock::now();
  nlohmann::json rec = {{"set", setName(item.set)},
                        {"index", item.index},
                        {"parameters", fr.parameters},
                        {"files", nlohmann::json::object()}};
  const std::string stem = frameStem(item);
  auto write = [&](const std::string& rel, const cv::Mat& img) {
    rec["files"][rel] = writePngAtomic(dir / rel, img);
  };
  switch (item.set) {
    case SetKind::Positives: {
      nlohmann::json list = nlohmann::json::array();
      for (const PositiveCrop& pc : positiveCrops(spec, fr, options.thresholds)) {
        const MarkerLabel& l = fr.labels[pc.label];
        const cv::Rect& crop = pc.crop;
        char name[48];
        std::snprintf(name, sizeof name, "train/pos/p%s_%02d.png", stem.c_str(), l.region.id);
        cv::Mat sample = resizeTo(fr.output(crop), spec.sampleSize);
        write(name, sample);
        double sx = double(spec.sampleSize.width) / crop.width;
        double sy = double(spec.sampleSize.height) / crop.height;
        const cv::Rect& b = l.region.box;
        nlohmann::json attrs = fr.attributes;
        list.push_back({{"file", name},
                        {"bbox",
                         {round4((b.x - crop.x) * sx), round4((b.y - crop.y) * sy),
                          round4(b.width * sx), round4(b.height * sy)}},
                        {"frame_bbox", {b.x, b.y, b.width, b.height}},
                        {"crop", {crop.x, crop.y, crop.width, crop.height}},
                        {"exposure", exposureClassName(l.exposure)},
                        {"marker_id", l.region.id},
                        {"attributes", attrs},
                        {"evidence", evidenceJson(l.evidence)}});
        if (fr.rotated) list.back()["rotation_deg"] = round4(fr.markerRotationDeg.at(l.region.id));
      }
      rec["positives"] = list;
      break;
    }
    case SetKind::Negatives: {
      nlohmann::json list = nlohmann::json::array();
      const int tw = spec.sampleSize.width, th = spec.sampleSize.height;
      int tile = 0, black = 0;
      for (int y = 0; y + th <= fr.output.rows; y += th)
        for (int x = 0; x + tw <= fr.output.cols; x += tw, ++tile) {
          cv::Mat t = fr.output(cv::Rect(x, y, tw, th));
          // Black crops (nothing lit) teach the cascade nothing: omitted.
          const double p95 = percentile95(t);
          if (p95 <= spec.negatives.blackLevel) {
            ++black;
            continue;
          }
          char name[48];
          std::snprintf(name, sizeof name, "train/neg/n%s_%03d.png", stem.c_str(), tile);
          write(name, t);
          list.push_back({{"file", name},
                          {"tile", {x, y, tw, th}},
                          {"mean", round4(cv::mean(t)[0] / fullScale(t))},
                          {"p95", round4(p95)}});
        }
      rec["negatives"] = list;
      // Grey-level evidence of the set (docs/dataset-spec.md, Lighting).
      rec["black_tiles_omitted"] = black;
      // The whole frame as a background for the trainer's sliding-window
      // mining (all positions and scales, not just the tiles).
      if (item.index < spec.negatives.fullFrames) {
        const std::string name = "train/neg/f" + stem + ".png";
        write(name, fr.output);
        rec["background"] = {{"file", name}, {"width", fr.output.cols}, {"height", fr.output.rows}};
      }
      break;
    }
    case SetKind::Validation:
    case SetKind::Test: {
      std::string folder = item.set == SetKind::Validation ? "val" : "test";
      std::string rel = "images/" + stem + ".png";
      write(folder + "/" + rel, fr.output);
      nlohmann::json anns = nlohmann::json::array();
      for (const MarkerLabel& l : fr.labels) {
        const cv::Rect& b = l.region.box;
        // The true mask (the pixels the marker lights directly), so feature
        // extraction is scored against the marker's shape, not its box.
        anns.push_back({{"bbox", {b.x, b.y, b.width, b.height}},
                        {"exposure", exposureClassName(l.exposure)},
                        {"marker_id", l.region.id},
                        {"pixels", l.region.pixels},
                        {"segmentation",
                         {{"counts", markerRleCounts(fr.aov.markerId, l.region.id)},
                          {"size", {fr.output.rows, fr.output.cols}}}},
                        {"evidence", evidenceJson(l.evidence)}});
        if (fr.rotated) anns.back()["rotation_deg"] = round4(fr.markerRotationDeg.at(l.region.id));
      }
      rec["frame"] = {{"file_name", rel},
                      {"width", fr.output.cols},
                      {"height", fr.output.rows},
                      {"attributes", fr.attributes},
                      {"annotations", anns}};
      break;
    }
  }
  if (timing) {
    timing->setup += fr.setupSeconds;
    timing->render += fr.renderSeconds;
    timing->sensor += fr.sensorSeconds;
    timing->write += secondsSince(tWrite);
    timing->embreeRays += fr.embreeRays;
    timing->cameraSamples += fr.cameraRays;
    timing->fixedSppSamples += fr.fixedSppCameraRays;
  }
  return rec;
}

}  // namespace projmark
