#include "generator/frame_recipe.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

#include <Eigen/Geometry>

#include "core/error.h"
#include "core/math.h"
#include "core/rng.h"
#include "generator/cell.h"
#include "generator/clutter.h"
#include "generator/stream_tags.h"
#include "renderer/material_gltf.h"
#include "renderer/mesh.h"
#include "renderer/placement.h"
#include "renderer/projection.h"

namespace projmark {

namespace fs = std::filesystem;

namespace {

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
    if (-hit->geometricNormal.dot(dir) < std::cos(45 * kDegToRad)) continue;
    return {hit->position, hit->geometricNormal, true};
  }
  return {};
}

// The marker site check of the positives' grid: the marker's centre and
// corners land on one flat, camera-visible piece of the part.
bool markerSiteOk(const ProjectorModel& proj, const CameraModel& cam, const SceneGeometry& geo,
                  const Eigen::Vector2d& q, double radiusPx, int marginPx) {
  if (!insidePanel(proj, q + Eigen::Vector2d(radiusPx, radiusPx)) ||
      !insidePanel(proj, q - Eigen::Vector2d(radiusPx, radiusPx)))
    return false;
  auto h0 = geo.intersect(panelRay(proj, q));
  // On the part itself (index 0), not on the cell around it.
  if (!h0 || h0->part != 0) return false;
  const Eigen::Vector3d n0 = h0->geometricNormal;
  for (auto [dx, dy] : {std::pair{1, 1}, {1, -1}, {-1, 1}, {-1, -1}}) {
    auto h = geo.intersect(panelRay(proj, q + Eigen::Vector2d(dx * radiusPx, dy * radiusPx)));
    if (!h || h->part != h0->part) return false;
    if (h->geometricNormal.dot(n0) < std::cos(10 * kDegToRad)) return false;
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

// The effects a set uses: positives follow the spec's preset (the paper's
// synthetic training sets); negatives, validation and test stand in for
// real photographs and so have every paper effect on, with the spec's
// ranges, and the spec's camera defects switch.
EffectSwitches effectsFor(const DatasetSpec& spec, SetKind set) {
  if (set == SetKind::Positives) return spec.effects;
  EffectSwitches e = effectPreset("full");
  e.ranges = spec.effects.ranges;
  e.preset = spec.effects.preset;
  // The camera's own defects are the spec's camera in every set.
  e.cameraDefects = spec.effects.cameraDefects;
  return e;
}

// What the item's set asks for.
struct SetChoice {
  std::string partName, sensorName;
  fs::path partPath;
  double scale = 0.25;
  int markers = 0;
  std::array<double, 2> rotationRange{0, 0};
  std::uint64_t poseKey = 0;
};

SetChoice chooseForSet(const DatasetSpec& spec, const WorkItem& item, std::uint64_t seed,
                       Rng& rng) {
  const std::uint64_t setKey = static_cast<std::uint64_t>(item.set);
  SetChoice c;
  c.poseKey = hashKey({seed, setKey, static_cast<std::uint64_t>(item.index), kTagPose});
  switch (item.set) {
    case SetKind::Positives:
      c.partName = spec.positives.part;
      c.partPath = spec.positives.partPath;
      if (!spec.positives.parts.empty()) {
        // One of the listed parts per frame, from its own stream (the
        // frame's other draws stay those of a single part).
        Rng partRng{seed, setKey, static_cast<std::uint64_t>(item.index), kTagPart};
        const std::size_t k = partRng.below(spec.positives.parts.size());
        c.partName = spec.positives.parts[k];
        c.partPath = spec.positives.partPaths[k];
      }
      c.sensorName = spec.positives.sensor;
      c.scale = spec.positives.resolutionScale;
      c.markers = spec.positives.markersPerFrame;
      c.rotationRange = spec.positives.rotationDeg;
      break;
    case SetKind::Negatives: {
      std::size_t k = rng.below(spec.negatives.parts.size());
      c.partName = spec.negatives.parts[k];
      c.partPath = spec.negatives.partPaths[k];
      c.sensorName = spec.negatives.sensor;
      c.scale = spec.negatives.resolutionScale;
      break;
    }
    case SetKind::Validation:
    case SetKind::Test: {
      const auto& sessions = item.set == SetKind::Validation ? spec.validation : spec.test;
      const FrameSession& s = sessions.at(item.session);
      c.partName = s.part;
      c.partPath = s.partPath;
      c.sensorName = s.sensor;
      c.scale = s.resolutionScale;
      c.markers = s.markersPerFrame;
      c.rotationRange = s.rotationDeg;
      c.poseKey = hashKey({seed, setKey, static_cast<std::uint64_t>(item.session),
                           static_cast<std::uint64_t>(item.pose), kTagPose});
      break;
    }
  }
  return c;
}

// The scene before effects: camera looking straight at the target along the
// surface normal, projector beside it aimed at and focused on the target
// with a blank panel, lamps and dome at their nominal levels.
struct BaseFrame {
  Scene scene;
  SensorParams sensor;
  double nominalExposureS = 0.25;
  Eigen::Vector3d target, targetNormal;
  double lSat = 0;  // the sensor's saturation radiance at its nominal exposure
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
  b.targetNormal = t.normal;
  PartAxes ax = partAxes(part.bounds);
  Eigen::Vector3d major = Eigen::Vector3d::Zero(), minor = Eigen::Vector3d::Zero();
  major[ax.major] = 1;
  minor[ax.minor] = 1;
  const double distance = v.distanceMm.sample(poseRng) * 1e-3;
  const double baseline = v.projectorBaselineMm.sample(poseRng) * 1e-3;
  Eigen::Matrix3d camR = worldFromForward(-t.normal, major);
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
  Eigen::Matrix3d projR = worldFromForward(t.point - projPos, camR.col(0));
  proj.worldFromProjector = Transform::Identity();
  proj.worldFromProjector.linear() = projR;
  proj.worldFromProjector.translation() = projPos;
  proj.focusDistanceM = (t.point - projPos).dot(projR.col(2));
  proj.color = sensorName == "zeiss" ? ProjectorColor::Blue : ProjectorColor::White;
  proj.powerW = 1.0;  // the panel is drawn after the effects (planFrame)

  // Untreated sheet metal: a diffuse base under a GGX layer (the effects set
  // the layer's weight and the roughness).
  DiffuseSpecularMaterial mat;
  mat.roughness = v.roughness ? v.roughness->sample(poseRng) : 0.2;
  mat.f0 = v.f0.sample(poseRng);
  mat.diffuseAlbedo = 0.35;

  Scene& s = b.scene;
  s.camera = cam;
  s.parts = part.scene.parts;
  // A textured part keeps its glTF material (PartCache::get); the sampled
  // roughness and f0 are for the untextured ones.
  if (!std::holds_alternative<GltfMaterialRef>(s.parts[0].material)) s.parts[0].material = mat;
  s.projectors.push_back(proj);
  // Light levels in units of the saturation radiance at the nominal
  // exposure, so "bright lamp" means the same for every sensor.
  const double lSat = SensorModel(sp).saturationRadiance();
  b.lSat = lSat;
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
    l.worldFromLamp.linear() = worldFromForward(mirror - pos, along);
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
    // This draw order is part of the dataset format: the same spec and seed
    // give the same lamps.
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

// The frame's draw of the effect parameters, then the set's own factors.
EffectValues frameEffectValues(const DatasetSpec& spec, const WorkItem& item,
                               const EffectSwitches& fx, Rng& rng, Rng& poseRng) {
  EffectValues values = sampleEffectValues(fx, rng);
  // Markers are projected upright and the cascade is not rotation invariant
  // (paper Sect. 5.2): roll comes from variation.roll_deg, not 0-360 deg.
  values.rollDeg =
      fx.perspective ? std::optional<double>(spec.variation.rollDeg.sample(rng)) : std::nullopt;
  const bool valTest = item.set == SetKind::Validation || item.set == SetKind::Test;
  if (valTest) {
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
  // Half the training frames tilted the other way. The number is drawn for
  // validation/test too (and not used), as the dataset format has it.
  if (values.tiltDeg.value_or(0) != 0 && rng.uniform() < 0.5 && !valTest)
    values.tiltDeg = -*values.tiltDeg;
  return values;
}

// The panel: blank (new images: copies of the recipe keep theirs), the
// sites' markers (or only one of them), a lit negative's flat level, then
// the panel effects.
void drawPanel(FrameRecipe& r, int onlyId, bool clear) {
  ProjectorModel& proj = r.scene.projectors[0];
  if (clear) proj.clearPanel();
  if (r.surroundLevel > 0) proj.panel.setTo(cv::Scalar(r.surroundLevel));
  for (std::size_t i = 0; i < r.sites.size(); ++i) {
    if (onlyId >= 0 && onlyId != static_cast<int>(i)) continue;
    MarkerSpec m = r.marker;
    m.rotationDeg += r.sites[i].rotationDeg;
    drawMarker(m, cv::Point2d(r.sites[i].panelPx.x(), r.sites[i].panelPx.y()), static_cast<int>(i),
               proj.panel, proj.markerIds);
  }
  if (r.litLevel >= 0) proj.panel.setTo(cv::Scalar(r.litLevel));
  for (const PanelDistractor& d : r.distractors) drawPanelDistractor(d, proj.panel);
  applyPanelEffects(r.effects, r.values, proj);
}

// The frame's clutter (generator/clutter.h): the labelled markers' places in
// the image to keep clear of, the objects into the scene, the frame's own
// geometry rebuilt with them.
void addObjects(const DatasetSpec& spec, const CameraModel& cam, const SceneGeometry& geo,
                PartCache& parts, FrameRecipe& r, Rng& rng) {
  const ProjectorModel& proj = r.scene.projectors[0];
  std::vector<ClutterKeepClear> keep;
  for (const MarkerSite& s : r.sites) {
    auto hit = geo.intersect(panelRay(proj, s.panelPx));
    if (!hit) continue;
    auto px = projectToImage(cam, hit->position);
    if (!px) continue;
    const double radius = std::sqrt(2.0) * s.halfExtentPx;  // panel px
    keep.push_back(
        {*px, radius * cameraPxPerPanelPx(proj, cam, geo, s.panelPx), s.panelPx, radius});
  }
  const std::size_t before = r.scene.parts.size();
  nlohmann::json record = addClutter(spec.clutter, geo, keep, r.scene, rng);
  r.parameters["clutter"] = record;
  if (r.scene.parts.size() == before) return;
  // One geometry holds the part (its cached mesh), the cell and the objects.
  if (!r.scene.parts[0].mesh) r.scene.parts[0].mesh = parts.mesh(r.scene.parts[0].gltf);
  r.sceneGeometry = std::make_shared<const SceneGeometry>(r.scene);
}

// The frame's distractors: projected ones into r.distractors, LEDs into the
// scene's lamps, both listed in the record.
void addDistractors(const DatasetSpec& spec, const BaseFrame& base, const CameraModel& cam,
                    const SceneGeometry& geo, FrameRecipe& r, Rng& rng) {
  const ProjectorModel& proj = r.scene.projectors[0];
  auto qt = projectToPanel(proj, base.target);
  DistractorRegion region;
  region.centerPx = qt ? *qt : Eigen::Vector2d(proj.cxPx(), proj.cyPx());
  const double metresPerPanelPx = (base.target - proj.worldFromProjector.translation()).norm() * 2 *
                                  std::tan(0.5 * proj.horizontalFovDeg * kDegToRad) /
                                  proj.panelWidth;
  const double camDistance = (base.target - cam.worldFromCamera.translation()).norm();
  region.halfWidthPx = 0.5 * camDistance * cam.sensorWidthMm / cam.focalLengthMm / metresPerPanelPx;
  region.halfHeightPx =
      0.5 * camDistance * cam.sensorHeightMm / cam.focalLengthMm / metresPerPanelPx;
  region.panelWidth = proj.panelWidth;
  region.panelHeight = proj.panelHeight;
  for (const MarkerSite& s : r.sites) region.keepClear.push_back(s.panelPx);
  region.keepClearRadiusPx = markerBoundingRadius(spec.marker);
  r.distractors = samplePanelDistractors(spec.distractors, spec.marker, region, rng);
  nlohmann::json list = nlohmann::json::array();
  for (const PanelDistractor& d : r.distractors) list.push_back(d.toJson());
  r.parameters["distractors"] = list;

  // LEDs: small emitters on the part where the camera sees them, clear of
  // the markers, facing out of the surface.
  const DistractorSpec& ds = spec.distractors;
  const int leds = std::max(0, static_cast<int>(std::lround(ds.leds.sample(rng))));
  nlohmann::json ledJson = nlohmann::json::array();
  const Eigen::Vector3d camPos = cam.worldFromCamera.translation();
  for (int i = 0; i < leds; ++i) {
    const double size = ds.ledSizeMm.sample(rng) * 1e-3;
    const double radiance = ds.ledRadiance.sample(rng);
    const double phi = rng.uniform(0, kPi);
    for (int attempt = 0; attempt < 16; ++attempt) {
      const Eigen::Vector2d q(region.centerPx.x() + rng.uniform(-1, 1) * region.halfWidthPx,
                              region.centerPx.y() + rng.uniform(-1, 1) * region.halfHeightPx);
      bool clear = true;
      for (const Eigen::Vector2d& m : region.keepClear)
        clear = clear && (q - m).norm() > 4 * region.keepClearRadiusPx;
      if (!clear) continue;
      auto hit = geo.intersect(panelRay(proj, q));
      if (!hit) continue;
      auto px = projectToImage(cam, hit->position);
      if (!px || px->x() < 2 || px->y() < 2 || px->x() > cam.width - 3 || px->y() > cam.height - 3)
        continue;
      Eigen::Vector3d n = hit->geometricNormal;
      if (n.dot(camPos - hit->position) < 0) n = -n;
      const Eigen::Vector3d pos = hit->position + 5e-4 * n;
      if (geo.occluded(camPos, pos)) continue;
      AreaLamp led;
      led.worldFromLamp = Transform::Identity();
      const Eigen::Vector3d any =
          std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
      const Eigen::Vector3d u = n.cross(any).normalized(), w = n.cross(u);
      led.worldFromLamp.linear() = worldFromForward(n, std::cos(phi) * u + std::sin(phi) * w);
      led.worldFromLamp.translation() = pos;
      led.widthM = led.heightM = size;
      led.radiance = radiance * base.lSat;
      r.scene.lamps.push_back(led);
      ledJson.push_back({{"position_m", {round4(pos.x()), round4(pos.y()), round4(pos.z())}},
                         {"size_mm", round4(size * 1e3)},
                         {"radiance_lsat", round4(radiance)}});
      break;
    }
  }
  if (leds > 0) r.parameters["leds"] = ledJson;
}

// The marker sites of a frame where the recipe's camera (effects applied)
// sees them, with their rotations; none for a set without markers.
void placeSites(const DatasetSpec& spec, const SetChoice& set, const BaseFrame& base,
                const SceneGeometry& geo, Rng& rng, FrameRecipe& r) {
  const ProjectorModel& proj = r.scene.projectors[0];
  const CameraModel& cam = r.scene.camera;
  const SetKind kind = r.item.set;
  // The frame's marker: the spec's, at the positives' drawn size.
  const MarkerSpec& marker = r.marker;
  const double radius = markerBoundingRadius(marker);
  std::vector<Eigen::Vector2d> sites;
  if (set.markers > 0) {
    const double spacing = 3.0 * marker.sizePx;
    auto qt = projectToPanel(proj, base.target);
    Eigen::Vector2d c = qt ? *qt : Eigen::Vector2d(proj.cxPx(), proj.cyPx());
    if (kind == SetKind::Positives) {
      // A compact grid around the target, cropped afterwards. The pitch is
      // grid_spacing x the marker's longest panel extent at the worst
      // rotation of the range, so the crops (primitive_to_background x that
      // extent wide) keep a gap to every neighbour (docs/dataset-spec.md).
      const double pitch = spec.positives.gridSpacing * 2 *
                           maxPanelHalfExtent(marker, set.rotationRange[0], set.rotationRange[1]);
      int cols = static_cast<int>(std::ceil(std::sqrt(set.markers * 1.5)));
      int rows = (set.markers + cols - 1) / cols;
      for (int y = 0; y < rows; ++y)
        for (int k = 0; k < cols && y * cols + k < set.markers; ++k) {
          Eigen::Vector2d q =
              c + Eigen::Vector2d((k - 0.5 * (cols - 1)) * pitch, (y - 0.5 * (rows - 1)) * pitch);
          // Sub-pixel jitter: every phase of the panel grid occurs.
          q += Eigen::Vector2d(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5));
          if (markerSiteOk(proj, cam, geo, q, radius * 1.2, 2)) sites.push_back(q);
        }
    } else {
      // Region-specific projection (renderer/placement.h): places on the
      // part where the marker's footprint is flat, lit and visible from the
      // camera, in the pose's seeded order, at least 3 marker sizes apart.
      MarkerPlacementSpec ps;
      ps.marker = marker;
      ps.count = set.markers;
      ps.allowFewer = true;
      ps.seed = set.poseKey;
      ps.footprintScale = 1.2;
      // On the part, not on the cell's pieces around it.
      if (r.sceneGeometry) ps.parts = {r.scene.parts[0].name};
      ps.imageMarginPx = std::ceil(2 * radius * cameraPxPerPanelPx(proj, cam, geo, c));
      ps.candidateStepPx = std::max(4.0, 0.5 * marker.sizePx);
      const double metresPerPanelPx = (base.target - proj.worldFromProjector.translation()).norm() *
                                      2 * std::tan(0.5 * proj.horizontalFovDeg * kDegToRad) /
                                      proj.panelWidth;
      ps.minSpacingM = 0.9 * spacing * metresPerPanelPx;
      for (const PlacedMarker& pm : placeMarkers(r.scene, geo, 0, ps)) sites.push_back(pm.panelPx);
    }
    // In-plane rotation per marker, from its own stream keyed by the pose, so
    // every exposure and tilt of a validation/test pose shows the same
    // markers, and a [0, 0] range leaves every other draw untouched.
    // markerBoundingRadius holds the marker at any rotation, so the site
    // checks above stay valid.
    for (std::size_t i = 0; i < sites.size(); ++i) {
      MarkerSite s;
      s.panelPx = sites[i];
      s.rotationDeg = set.rotationRange[0];
      if (set.rotationRange[1] > set.rotationRange[0]) {
        Rng rotRng{set.poseKey, kTagRotation, static_cast<std::uint64_t>(i)};
        s.rotationDeg = rotRng.uniform(set.rotationRange[0], set.rotationRange[1]);
      }
      MarkerSpec m = marker;
      m.rotationDeg += s.rotationDeg;
      s.halfExtentPx = maxPanelHalfExtent(m, 0, 0);
      r.sites.push_back(s);
    }
  }
}

// Positives render only the window around their grid, and its pixels
// outside every marker's crop rectangle at kWindowContextSpp.
void positiveWindow(const DatasetSpec& spec, const SceneGeometry& geo, FrameRecipe& r) {
  const ProjectorModel& proj = r.scene.projectors[0];
  const CameraModel& cam = r.scene.camera;
  if (r.item.set != SetKind::Positives || r.sites.empty()) return;
  {
    cv::Rect win;
    bool first = true;
    for (const MarkerSite& s : r.sites) {
      auto h = geo.intersect(panelRay(proj, s.panelPx));
      if (!h) continue;
      auto px = projectToImage(cam, h->position);
      if (!px) continue;
      // The crop is primitive_to_background x the marker box's longer side,
      // centred on the box: the marker's own extent at its rotation, not its
      // bounding radius (1.41x larger for a square), sizes it; 5 px of margin
      // hold the box's rounding and the change of scale across the marker.
      double extent = 2 * s.halfExtentPx * cameraPxPerPanelPx(proj, cam, geo, s.panelPx);
      double half = 0.5 * spec.primitiveToBackground * extent *
                        std::max(spec.sampleSize.width, spec.sampleSize.height) /
                        std::min(spec.sampleSize.width, spec.sampleSize.height) +
                    5;
      cv::Rect c(static_cast<int>(std::floor(px->x() - half)),
                 static_cast<int>(std::floor(px->y() - half)),
                 static_cast<int>(std::ceil(2 * half)) + 1,
                 static_cast<int>(std::ceil(2 * half)) + 1);
      win = first ? c : (win | c);
      first = false;
      r.cropRects.push_back(c);
    }
    win &= cv::Rect(0, 0, cam.width, cam.height);
    if (win.area() > 0) {
      r.window = win;
      r.parameters["window"] = {win.x, win.y, win.width, win.height};
      // Not with overexposure off: applyRadianceEffects then sets the
      // exposure from the window's peak radiance, which a noisier context
      // would raise.
      if (r.effects.overexposure && spec.spp > kWindowContextSpp) {
        r.windowCap = cv::Mat(win.size(), CV_8UC1, cv::Scalar(kWindowContextSpp));
        for (const cv::Rect& c : r.cropRects)
          r.windowCap((c - win.tl()) & cv::Rect(0, 0, win.width, win.height)).setTo(0);
      }
    }
  }
}

}  // namespace

std::uint64_t fixedPatternSeed(std::uint64_t seed, const std::string& sensorName) {
  std::uint64_t name = 0;
  for (unsigned char c : sensorName) name = hashKey({name, c});
  return hashKey({seed, kTagFixedPattern, name});
}

double round4(double v) {
  return std::round(v * 1e4) / 1e4;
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
  // A part whose glTF material has textures (assets/parts/*_textured.gltf)
  // renders with it: its geometry then holds the opened textures.
  if (std::filesystem::exists(gltf))
    if (const auto m = findGltfPbr(gltf); m && m->hasTextures()) part.material = GltfMaterialRef{};
  p->scene.parts.push_back(part);
  p->geometry = std::make_unique<SceneGeometry>(p->scene);
  p->bounds = p->geometry->bounds();
  return *parts_.emplace(key, std::move(p)).first->second;
}

std::shared_ptr<const TriangleMesh> PartCache::mesh(const fs::path& gltf) {
  std::lock_guard lock(mutex_);
  auto& m = meshes_[gltf.string()];
  if (!m) m = std::make_shared<const TriangleMesh>(loadGltfMesh(gltf));
  return m;
}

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

FrameRecipe planFrame(const DatasetSpec& spec, const WorkItem& item, std::uint64_t seed,
                      PartCache& parts) {
  const std::uint64_t setKey = static_cast<std::uint64_t>(item.set);
  const std::uint64_t idx = static_cast<std::uint64_t>(item.index);
  Rng rng{seed, setKey, idx, kTagFrame};
  FrameRecipe r;
  r.item = item;
  r.seed = seed;
  r.effects = effectsFor(spec, item.set);
  r.marker = spec.marker;
  // Positives: the frame's marker size on the panel, from its own stream
  // (absent: nothing drawn, the spec's size).
  if (item.set == SetKind::Positives && spec.positives.markerSizePx) {
    Rng sizeRng{seed, setKey, idx, kTagSize};
    r.marker.sizePx = spec.positives.markerSizePx->sample(sizeRng);
  }
  const SetChoice set = chooseForSet(spec, item, seed, rng);
  r.partName = set.partName;
  r.sensorName = set.sensorName;
  r.resolutionScale = set.scale;
  r.markersWanted = set.markers;
  r.rotated = set.rotationRange[0] != 0 || set.rotationRange[1] != 0;
  Rng poseRng(set.poseKey);
  r.part = &parts.get(set.partName, set.partPath);
  const SceneGeometry& geo = *r.part->geometry;
  // Spot lamps stand in for a real workshop's lights: in the sets that
  // stand in for photographs (negatives, validation, test), not in the
  // positives (the paper's synthetic training crops).
  Rng spotRng(hashKey({set.poseKey, kTagSpot}));
  BaseFrame base = buildBaseFrame(spec, *r.part, set.partName, set.sensorName, set.scale, poseRng,
                                  item.set == SetKind::Positives ? nullptr : &spotRng);
  r.values = frameEffectValues(spec, item, r.effects, rng, poseRng);

  // The effects, once, on a blank panel (the panel effects come after the
  // markers are drawn; an empty panel skips them here).
  r.scene = std::move(base.scene);
  r.sensor = base.sensor;
  r.sensor.fixedPatternSeed = fixedPatternSeed(seed, set.sensorName);
  r.nominalExposureS = base.nominalExposureS;
  r.target = base.target;
  ProjectorModel& proj = r.scene.projectors[0];
  applyEffects(r.effects, r.values, r.scene, r.sensor, &geo);
  proj.clearPanel();  // blank for the placement, then drawn
  const CameraModel& cam = r.scene.camera;

  // The cell around the part, after the effects (the frame's camera and
  // projector are those without it), from its own stream keyed by the pose:
  // a spec without a cell draws nothing and changes no byte.
  nlohmann::json cellRecord;
  if (cellAppliesTo(spec.cell, item.set)) {
    Rng cellRng(hashKey({set.poseKey, kTagCell}));
    cellRecord = addCell(spec.cell, *r.part, base.lSat, r.scene, parts, cellRng);
    if (!cellRecord.is_null()) r.sceneGeometry = std::make_shared<const SceneGeometry>(r.scene);
  }
  const SceneGeometry& frameGeo = r.geometry();
  // The clutter below replaces r.sceneGeometry; frameGeo (the cell's, if
  // any) stays alive for the rest of the plan.
  const std::shared_ptr<const SceneGeometry> frameGeoOwner = r.sceneGeometry;

  placeSites(spec, set, base, frameGeo, rng, r);

  // Hard negatives: the projector's blank light. A flat panel lights the part
  // as a marker would (edges, holes, highlights) with no marker in it. Its
  // own stream: lit_fraction 0 draws nothing.
  if (item.set == SetKind::Negatives && spec.negatives.litFraction > 0) {
    Rng litRng{seed, setKey, idx, kTagLit};
    if (litRng.uniform() < spec.negatives.litFraction)
      r.litLevel = spec.negatives.litLevel.sample(litRng);
  }
  r.parameters = base.parameters;
  if (!cellRecord.is_null()) r.parameters["cell"] = cellRecord;
  // Positives: the frame's marker level and lit surround, from their own
  // stream (absent fields draw nothing).
  if (item.set == SetKind::Positives && spec.positives.markerSizePx)
    r.parameters["marker_size_px"] = round4(r.marker.sizePx);
  r.markerLevel = spec.projector.markerLevel;
  if (item.set == SetKind::Positives &&
      (spec.positives.markerLevel || spec.positives.surroundLevel.maxValue() > 0)) {
    Rng levelRng{seed, setKey, idx, kTagLevel};
    if (spec.positives.markerLevel) {
      r.markerLevel = spec.positives.markerLevel->sample(levelRng);
      r.parameters["marker_level"] = round4(r.markerLevel);
    }
    if (spec.positives.surroundLevel.maxValue() > 0) {
      r.surroundLevel = spec.positives.surroundLevel.sample(levelRng);
      r.parameters["surround_level"] = round4(r.surroundLevel);
    }
  }
  // Distractors in the frames that stand in for photographs.
  if (item.set != SetKind::Positives && spec.distractors.any()) {
    Rng clutterRng{item.set == SetKind::Negatives ? hashKey({seed, setKey, idx}) : set.poseKey,
                   kTagClutter};
    addDistractors(spec, base, cam, frameGeo, r, clutterRng);
  }
  // Objects on the surfaces in view, after the markers are placed (they
  // keep clear of them), from their own stream keyed as the distractors'.
  if (clutterAppliesTo(spec.clutter, item.set)) {
    Rng objectRng{item.set == SetKind::Negatives ? hashKey({seed, setKey, idx}) : set.poseKey,
                  kTagObjects};
    addObjects(spec, cam, frameGeo, parts, r, objectRng);
  }
  drawPanel(r, -1, false);  // still blank from the placement

  positiveWindow(spec, r.geometry(), r);

  RenderSettings& rs = r.render;
  rs.spp = spec.spp;
  rs.maxDepth = effectMaxDepth(r.effects, spec.maxDepth);
  rs.blackLevelRayRate = spec.blackLevelRayRate;
  rs.projectorFootprint = spec.projectorFootprint;
  rs.projectorLensPoints = spec.projectorLensPoints;
  rs.lampSampling = spec.lampSampling;
  rs.imageIndex = static_cast<std::uint64_t>(item.ordinal);
  // The AOVs feed the labels (and the positive crops, the masks and the
  // class windows, which exist only with labels): a frame without markers
  // (the negatives) has no reader of them, and its radiance is the same
  // bytes without them.
  rs.aovs = set.markers > 0;
  rs.adaptive.minSpp = spec.adaptive.minSpp;
  rs.adaptive.tolerance = spec.adaptive.tolerance;
  rs.adaptive.criterion = spec.adaptive.criterion;
  rs.adaptive.markerTolerance = spec.adaptive.markerTolerance;
  rs.adaptive.markerSpp = spec.adaptive.markerSpp;
  r.probeSeed = hashKey({seed, setKey, idx, kTagProbe});
  r.sensorSeed = hashKey({seed, setKey, idx, kTagSensor});
  reseedRender(r, 0);
  return r;
}

void drawOnlyMarker(FrameRecipe& recipe, int id) {
  drawPanel(recipe, id, true);
}

void reseedRender(FrameRecipe& recipe, std::uint64_t salt) {
  recipe.renderSeedSalt = salt;
  const std::uint64_t setKey = static_cast<std::uint64_t>(recipe.item.set);
  const std::uint64_t idx = static_cast<std::uint64_t>(recipe.item.index);
  recipe.render.seed = salt == 0 ? hashKey({recipe.seed, setKey, idx, kTagRender})
                                 : hashKey({recipe.seed, setKey, idx, kTagRender, salt});
}

std::uint64_t gridRenderSeed(const FrameRecipe& recipe, int id) {
  const std::uint64_t setKey = static_cast<std::uint64_t>(recipe.item.set);
  const std::uint64_t idx = static_cast<std::uint64_t>(recipe.item.index);
  std::uint64_t s = hashKey({recipe.seed, setKey, idx, kTagGrid, static_cast<std::uint64_t>(id)});
  if (recipe.renderSeedSalt != 0) s = hashKey({s, recipe.renderSeedSalt});
  return s;
}

std::uint64_t gridSensorSeed(const FrameRecipe& recipe, int id) {
  const std::uint64_t setKey = static_cast<std::uint64_t>(recipe.item.set);
  const std::uint64_t idx = static_cast<std::uint64_t>(recipe.item.index);
  return hashKey({recipe.seed, setKey, idx, kTagGrid, kTagSensor, static_cast<std::uint64_t>(id)});
}

}  // namespace projmark
