// The scene-file parser: the only code that reads scene JSON keys (besides
// the delegated "sensor"/"effects" objects and marker specs). Every field, its
// unit and default is listed in docs/scene-format.md.
#include "scenes/scene.h"

#include <cmath>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/limits.h"
#include "core/math.h"
#include "scenes/marker.h"

namespace projmark {

namespace {

Eigen::Vector3d vec3(const std::vector<double>& v) {
  return {v[0], v[1], v[2]};
}

// A frame whose +z points from `position` to `target`, +y down (OpenCV camera
// convention) relative to `up` (core/math.h).
Transform lookAt(const JsonReader& r, const Eigen::Vector3d& position,
                 const Eigen::Vector3d& target, const Eigen::Vector3d& up) {
  const Eigen::Vector3d forward = target - position;
  if (forward.norm() < 1e-12) r.failAt("look_at", "expected a point different from \"position\"");
  auto worldFromFrame = worldFromLookAt(forward, up);
  if (!worldFromFrame) r.failAt("up", "expected an up vector not parallel to the view direction");
  Transform t = Transform::Identity();
  t.linear() = *worldFromFrame;
  t.translation() = position;
  return t;
}

double parseRadianceOrPower(const JsonReader& r, double area) {
  bool hasL = r.has("radiance"), hasP = r.has("power_w");
  if (hasL && hasP) r.fail("expected either \"radiance\" or \"power_w\", not both");
  if (hasP) return r.number("power_w", {.min = 0}) / (kPi * area);
  return r.number("radiance", 0.0, {.min = 0});
}

CameraModel parseCamera(const JsonReader& r) {
  CameraModel c;
  if (auto pose = r.optionalObject("pose")) c.worldFromCamera = parseTransform(*pose);
  auto res = r.numbers("resolution", 2, std::vector<double>{1632, 1088}, {.min = 1, .max = 65536});
  if (res[0] != std::floor(res[0]) || res[1] != std::floor(res[1]))
    r.failAt("resolution", "expected two integers (width, height in px)");
  checkLimit(Limit::ImagePixels, res[0] * res[1], r.file(), r.path() + "/resolution",
             "camera width x height");
  c.width = static_cast<int>(res[0]);
  c.height = static_cast<int>(res[1]);
  auto sensor = r.numbers("sensor_mm", 2, std::vector<double>{36.0, 36.0 * res[1] / res[0]},
                          {.min = 0, .exclusiveMin = true});
  c.sensorWidthMm = sensor[0];
  c.sensorHeightMm = sensor[1];
  c.focalLengthMm = r.number("focal_length_mm", 35.0, {.min = 0, .exclusiveMin = true});
  c.fNumber = r.number("f_number", 8.0, {.min = 0});
  c.focusDistanceM = r.number("focus_distance_m", 0.57, {.min = 0, .exclusiveMin = true});
  auto pp = r.numbers("principal_offset_px", 2, std::vector<double>{0, 0});
  c.principalOffsetPx = {pp[0], pp[1]};
  if (auto d = r.optionalObject("distortion")) {
    c.distortion.k1 = d->number("k1", 0.0);
    c.distortion.k2 = d->number("k2", 0.0);
    c.distortion.k3 = d->number("k3", 0.0);
    c.distortion.p1 = d->number("p1", 0.0);
    c.distortion.p2 = d->number("p2", 0.0);
    d->finish();
  }
  r.finish();
  return c;
}

void drawPattern(const JsonReader& r, ProjectorModel& p) {
  p.clearPanel();
  double background = r.number("background", 0.0, {.min = 0, .max = 1});
  p.panel.setTo(background);
  int kinds = int(r.has("image")) + int(r.has("markers")) + int(r.has("grid"));
  if (kinds > 1) r.fail("expected only one of \"image\", \"markers\", \"grid\"");
  if (r.has("image")) {
    std::filesystem::path file = r.filePath("image");
    cv::Mat img = cv::imread(file.string(), cv::IMREAD_GRAYSCALE | cv::IMREAD_ANYDEPTH);
    if (img.empty()) r.failAt("image", "cannot read image file " + file.string());
    if (img.cols != p.panelWidth || img.rows != p.panelHeight)
      r.failAt("image", "expected an image of the panel size " + std::to_string(p.panelWidth) +
                            "x" + std::to_string(p.panelHeight) + ", got " +
                            std::to_string(img.cols) + "x" + std::to_string(img.rows));
    double scale = img.depth() == CV_16U ? 1.0 / 65535.0 : 1.0 / 255.0;
    img.convertTo(p.panel, CV_32F, scale);
  }
  int nextId = 0;
  if (auto list = r.optionalArray("markers")) {
    for (std::size_t i = 0; i < list->size(); ++i) {
      JsonReader m = (*list)[i];
      if (!m.isObject()) m.fail("expected a marker object");
      auto c = m.numbers("center_px", 2);
      int id = static_cast<int>(m.integer("id", nextId, {.min = 0}));
      nextId = std::max(nextId, id + 1);
      MarkerSpec spec = parseMarkerSpec(m);  // reads the rest and finishes
      try {
        drawMarker(spec, {c[0], c[1]}, id, p.panel, p.markerIds);
      } catch (const InputError& e) {
        m.fail(e.what());
      }
    }
  }
  if (auto g = r.optionalObject("grid")) {
    int rows = static_cast<int>(g->integer("rows", {.min = 1}));
    int cols = static_cast<int>(g->integer("cols", {.min = 1}));
    auto pitch = g->numbers("pitch_px", 2, std::nullopt, {.min = 0, .exclusiveMin = true});
    auto center =
        g->numbers("center_px", 2, std::vector<double>{0.5 * p.panelWidth, 0.5 * p.panelHeight});
    MarkerSpec spec = parseMarkerSpec(g->object("marker"));
    g->finish();
    for (int row = 0; row < rows; ++row) {
      for (int col = 0; col < cols; ++col) {
        cv::Point2d c(center[0] + (col - 0.5 * (cols - 1)) * pitch[0],
                      center[1] + (row - 0.5 * (rows - 1)) * pitch[1]);
        try {
          drawMarker(spec, c, nextId++, p.panel, p.markerIds);
        } catch (const InputError& e) {
          g->fail(e.what());
        }
      }
    }
  }
  // Region-specific projection: resolved later against the geometry
  // (renderer/placement.h applyPlacements); ids continue after the above.
  if (auto pl = r.optionalObject("placement")) p.placement = parseMarkerPlacement(*pl);
  r.finish();
}

// Luminous efficacy of radiation, lm per in-band W: white = a phosphor-
// converted white LED projector spectrum (typically 280-330 lm/W); blue = a
// narrow 455 nm LED, 683 lm/W x V(455 nm) = 683 x 0.049.
constexpr double kWhiteLumensPerWatt = 300.0;
constexpr double kBlueLumensPerWatt = 33.5;

ProjectorModel parseProjector(const JsonReader& r) {
  ProjectorModel p;
  if (auto pose = r.optionalObject("pose")) p.worldFromProjector = parseTransform(*pose);
  auto panel = r.numbers("panel_px", 2, std::vector<double>{1920, 1200}, {.min = 1, .max = 16384});
  if (panel[0] != std::floor(panel[0]) || panel[1] != std::floor(panel[1]))
    r.failAt("panel_px", "expected two integers (width, height in px)");
  checkLimit(Limit::ImagePixels, panel[0] * panel[1], r.file(), r.path() + "/panel_px",
             "projector panel width x height");
  p.panelWidth = static_cast<int>(panel[0]);
  p.panelHeight = static_cast<int>(panel[1]);
  p.fillFactor = r.number("fill_factor", 0.85, {.min = 0, .max = 1, .exclusiveMin = true});
  p.contrastRatio = r.number("contrast_ratio", 2000.0, {.min = 1});
  p.apertureRadiusM = r.number("aperture_radius_m", 0.005, {.min = 0});
  p.focusDistanceM = r.number("focus_distance_m", 1.0, {.min = 0, .exclusiveMin = true});
  p.horizontalFovDeg = r.number("fov_deg", 40.0, {.min = 0, .max = 170, .exclusiveMin = true});
  auto shift = r.numbers("lens_shift", 2, std::vector<double>{0, 0}, {.min = -2, .max = 2});
  p.lensShift = {shift[0], shift[1]};
  p.color = r.choice("color", {"white", "blue"}, "white") == "blue" ? ProjectorColor::Blue
                                                                    : ProjectorColor::White;
  // Power as radiant flux (power_w) or luminous flux (power_lm, as projector
  // data sheets give it), converted with the luminous efficacy of the
  // colour's spectrum (docs/scene-format.md): the renderer works in watts.
  if (r.has("power_w") && r.has("power_lm"))
    r.fail("expected either \"power_w\" or \"power_lm\", not both");
  if (r.has("power_lm")) {
    double efficacy = p.color == ProjectorColor::Blue ? kBlueLumensPerWatt : kWhiteLumensPerWatt;
    p.powerW = r.number("power_lm", {.min = 0}) / efficacy;
  } else {
    p.powerW = r.number("power_w", 1.0, {.min = 0});
  }
  if (auto pattern = r.optionalObject("pattern")) {
    drawPattern(*pattern, p);
  } else {
    p.clearPanel();
    p.panel.setTo(1.0);  // no pattern: a full-white panel
  }
  r.finish();
  return p;
}

AreaLamp parseLamp(const JsonReader& r) {
  AreaLamp l;
  if (auto pose = r.optionalObject("pose")) l.worldFromLamp = parseTransform(*pose);
  auto size =
      r.numbers("size_m", 2, std::vector<double>{0.5, 0.5}, {.min = 0, .exclusiveMin = true});
  l.widthM = size[0];
  l.heightM = size[1];
  l.radiance = parseRadianceOrPower(r, l.widthM * l.heightM);
  r.finish();
  return l;
}

Part parsePart(const JsonReader& r, std::size_t index) {
  Part p;
  p.name = r.string("name", "part" + std::to_string(index));
  p.gltf = r.filePath("gltf");
  if (auto pose = r.optionalObject("pose")) p.worldFromPart = parseTransform(*pose);
  p.scale = r.number("scale", 1.0, {.min = 0, .exclusiveMin = true});
  if (auto m = r.optionalObject("material")) p.material = parseMaterial(*m);
  r.finish();
  return p;
}

}  // namespace

double ProjectorModel::focalPx() const {
  return 0.5 * panelWidth / std::tan(radians(0.5 * horizontalFovDeg));
}

void ProjectorModel::clearPanel() {
  panel = cv::Mat(panelHeight, panelWidth, CV_32FC1, cv::Scalar(0));
  markerIds = cv::Mat(panelHeight, panelWidth, CV_32SC1, cv::Scalar(-1));
}

Transform parseTransform(const JsonReader& r) {
  Eigen::Vector3d position = vec3(r.numbers("position", 3, std::vector<double>{0, 0, 0}));
  if (r.has("look_at") && r.has("rotation_deg"))
    r.fail("expected either \"look_at\" or \"rotation_deg\", not both");
  Transform t = Transform::Identity();
  if (r.has("look_at")) {
    Eigen::Vector3d target = vec3(r.numbers("look_at", 3));
    Eigen::Vector3d up = vec3(r.numbers("up", 3, std::vector<double>{0, 1, 0}));
    t = lookAt(r, position, target, up);
  } else {
    // Rotations about the world X, then Y, then Z axes (R = Rz Ry Rx).
    auto rot = r.numbers("rotation_deg", 3, std::vector<double>{0, 0, 0});
    t.linear() = (Eigen::AngleAxisd(radians(rot[2]), Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(radians(rot[1]), Eigen::Vector3d::UnitY()) *
                  Eigen::AngleAxisd(radians(rot[0]), Eigen::Vector3d::UnitX()))
                     .toRotationMatrix();
    t.translation() = position;
  }
  r.finish();
  return t;
}

Material parseMaterial(const JsonReader& r) {
  std::string type = r.choice(
      "type", {"lambertian", "conductor", "diffuse_specular", "anisotropic_conductor", "gltf"});
  Material m;
  if (type == "lambertian") {
    LambertianMaterial l;
    l.albedo = r.number("albedo", l.albedo, {.min = 0, .max = 1});
    m = l;
  } else if (type == "conductor") {
    ConductorMaterial c;
    c.roughness = r.number("roughness", c.roughness, {.min = 0.001, .max = 1});
    c.f0 = r.number("f0", c.f0, {.min = 0, .max = 1});
    m = c;
  } else if (type == "anisotropic_conductor") {
    AnisotropicConductorMaterial a;
    a.roughnessX = r.number("roughness_x", a.roughnessX, {.min = 0.001, .max = 1});
    a.roughnessY = r.number("roughness_y", a.roughnessY, {.min = 0.001, .max = 1});
    a.f0 = r.number("f0", a.f0, {.min = 0, .max = 1});
    a.tangent = vec3(r.numbers("tangent", 3, std::vector<double>{1, 0, 0}));
    if (!(a.tangent.norm() > 1e-9)) r.failAt("tangent", "expected a non-zero direction");
    a.tangent.normalize();
    m = a;
  } else if (type == "gltf") {
    m = GltfMaterialRef{};
  } else {
    DiffuseSpecularMaterial d;
    d.diffuseAlbedo = r.number("diffuse_albedo", d.diffuseAlbedo, {.min = 0, .max = 1});
    d.specularWeight = r.number("specular_weight", d.specularWeight, {.min = 0, .max = 1});
    d.roughness = r.number("roughness", d.roughness, {.min = 0.001, .max = 1});
    d.f0 = r.number("f0", d.f0, {.min = 0, .max = 1});
    m = d;
  }
  r.finish();
  return m;
}

Scene parseScene(const JsonReader& root) {
  if (!root.isObject()) root.fail("expected a scene object");
  Scene s;
  s.sourceFile = root.file();
  s.camera = parseCamera(root.object("camera"));
  if (auto list = root.optionalArray("projectors")) {
    for (std::size_t i = 0; i < list->size(); ++i) {
      JsonReader p = (*list)[i];
      if (!p.isObject()) p.fail("expected a projector object");
      s.projectors.push_back(parseProjector(p));
    }
  }
  if (auto d = root.optionalObject("dome")) {
    s.dome.radiance = d->number("radiance", 0.0, {.min = 0});
    s.dome.gradient = d->number("gradient", 0.0, {.min = -1, .max = 1});
    d->finish();
  }
  if (auto list = root.optionalArray("lamps")) {
    for (std::size_t i = 0; i < list->size(); ++i) {
      JsonReader l = (*list)[i];
      if (!l.isObject()) l.fail("expected a lamp object");
      s.lamps.push_back(parseLamp(l));
    }
  }
  JsonReader parts = root.array("parts");
  for (std::size_t i = 0; i < parts.size(); ++i) {
    JsonReader p = parts[i];
    if (!p.isObject()) p.fail("expected a part object");
    s.parts.push_back(parsePart(p, i));
  }
  // Delegated to renderer/sensor.h and generator/effects/effects.h, which validate
  // their content (the render command does so right after loading).
  if (auto sensor = root.optionalObject("sensor")) s.sensor = sensor;
  if (auto effects = root.optionalMember("effects")) s.effects = effects;
  root.markUsed("description");
  root.finish();
  return s;
}

Scene loadScene(const std::filesystem::path& file) {
  JsonDocument doc = JsonDocument::load(file);
  Scene s = parseScene(doc.root());
  s.sourceFile = file;
  return s;
}

}  // namespace projmark
