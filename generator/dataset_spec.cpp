#include "generator/dataset_spec.h"

#include <cmath>
#include <cstdlib>

#include "core/error.h"
#include "core/limits.h"
#include "renderer/sensor.h"

#ifndef PROJMARK_SOURCE_ASSET_DIR
#define PROJMARK_SOURCE_ASSET_DIR ""
#endif

namespace projmark {

namespace fs = std::filesystem;

double Distribution::sample(Rng& rng) const {
  switch (kind) {
    case Kind::Fixed:
      return a;
    case Kind::Uniform:
      return rng.uniform(a, b);
    case Kind::Choice:
      return values[rng.below(values.size())];
  }
  return a;
}

double Distribution::minValue() const {
  if (kind != Kind::Choice) return a;
  double m = values.front();
  for (double v : values) m = std::min(m, v);
  return m;
}

double Distribution::maxValue() const {
  if (kind == Kind::Fixed) return a;
  if (kind == Kind::Uniform) return b;
  double m = values.front();
  for (double v : values) m = std::max(m, v);
  return m;
}

nlohmann::json Distribution::toJson() const {
  switch (kind) {
    case Kind::Fixed:
      return a;
    case Kind::Uniform:
      return {{"range", {a, b}}};
    case Kind::Choice:
      return {{"values", values}};
  }
  return nullptr;
}

Distribution parseDistribution(const JsonReader& parent, const std::string& key,
                               const Distribution& def, NumberRange allowed) {
  auto m = parent.optionalMember(key);
  if (!m) return def;
  if (m->isNumber()) return Distribution::fixed(parent.number(key, allowed));
  if (!m->isObject())
    parent.failAt(key, "expected a number, {\"range\": [min, max]} or {\"values\": [...]}, got " +
                           jsonTypeName(m->json()));
  Distribution d;
  if (m->has("range") == m->has("values"))
    m->fail("expected exactly one of \"range\": [min, max] or \"values\": [...]");
  if (m->has("range")) {
    auto r = m->numbers("range", 2, std::nullopt, allowed);
    if (r[0] > r[1])
      m->failAt("range",
                "inverted range: min " + std::to_string(r[0]) + " > max " + std::to_string(r[1]));
    d = Distribution::uniform(r[0], r[1]);
  } else {
    JsonReader arr = m->array("values");
    if (arr.size() == 0) arr.fail("expected a non-empty array of numbers");
    std::vector<double> v;
    for (std::size_t i = 0; i < arr.size(); ++i) v.push_back(arr[i].asNumber(allowed));
    d = Distribution::choice(std::move(v));
  }
  m->finish();
  return d;
}

std::array<double, 2> parseRange(const JsonReader& parent, const std::string& key,
                                 std::array<double, 2> def, NumberRange allowed) {
  if (!parent.has(key)) return def;
  auto r = parent.numbers(key, 2, std::nullopt, allowed);
  if (r[0] > r[1])
    parent.failAt(key, "inverted range: min " + std::to_string(r[0]) + " > max " +
                           std::to_string(r[1]) + " (expected [min, max])");
  return {r[0], r[1]};
}

std::filesystem::path builtinAssetDir() {
  if (const char* env = std::getenv("PROJMARK_ASSET_DIR"); env && *env) return env;
  return PROJMARK_SOURCE_ASSET_DIR;
}

namespace {

// "sets": the set names an object applies to (absent: the struct's defaults).
template <class Spec>
void parseSetNames(const JsonReader& obj, Spec& s) {
  auto sets = obj.optionalArray("sets");
  if (!sets) return;
  if (sets->size() == 0) sets->fail("expected a non-empty array of set names");
  s.positives = s.negatives = s.validation = s.test = false;
  for (std::size_t i = 0; i < sets->size(); ++i) {
    const std::string n = (*sets)[i].asString();
    bool* flag = n == "positives"    ? &s.positives
                 : n == "negatives"  ? &s.negatives
                 : n == "validation" ? &s.validation
                 : n == "test"       ? &s.test
                                     : nullptr;
    if (!flag)
      sets->failAt(std::to_string(i),
                   "expected one of \"positives\", \"negatives\", "
                   "\"validation\", \"test\", got \"" +
                       n + "\"");
    *flag = true;
  }
}

}  // namespace

std::filesystem::path resolvePartPath(const JsonReader& r, const std::string& key,
                                      const std::string& value) {
  if (value.empty()) r.failAt(key, "expected a part name or glTF path, got an empty string");
  // The error_code overloads: a name the file system rejects (too long, say)
  // is an unknown part, not a filesystem_error (fuzz_dataset_spec found one).
  auto isFile = [](const std::filesystem::path& p) {
    std::error_code ec;
    return std::filesystem::is_regular_file(p, ec);
  };
  std::filesystem::path asPath(value);
  std::filesystem::path rel =
      asPath.is_absolute() ? asPath : std::filesystem::path(r.file()).parent_path() / asPath;
  if (value.find('/') != std::string::npos || asPath.has_extension()) {
    if (!isFile(rel)) r.failAt(key, "part file \"" + rel.string() + "\" does not exist");
    return rel;
  }
  std::filesystem::path builtin = builtinAssetDir() / "parts" / (value + ".gltf");
  if (isFile(builtin)) return builtin;
  // NAME_inside / NAME_outside: the part NAME seen from its back or front.
  for (const std::string suffix : {"_inside", "_outside"})
    if (value.size() > suffix.size() &&
        value.compare(value.size() - suffix.size(), suffix.size(), suffix) == 0) {
      std::filesystem::path base =
          builtinAssetDir() / "parts" / (value.substr(0, value.size() - suffix.size()) + ".gltf");
      if (isFile(base)) return base;
    }
  std::string known;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(builtinAssetDir() / "parts", ec))
    if (e.path().extension() == ".gltf")
      known += (known.empty() ? "" : ", ") + ("\"" + e.path().stem().string() + "\"");
  if (!known.empty()) known += " (NAME_inside / NAME_outside: seen from the back / front)";
  r.failAt(key, "unknown part \"" + value + "\" (expected a glTF path or one of: " +
                    (known.empty() ? std::string("none found in ") + builtinAssetDir().string()
                                   : known) +
                    ")");
}

bool partSeenFromBack(const std::string& name) {
  const std::string suffix = "_inside";
  return name.size() > suffix.size() &&
         name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
}

namespace {

constexpr NumberRange kPositive{.min = 0, .exclusiveMin = true};
constexpr NumberRange kNonNegative{.min = 0};

cv::Size parseSize(const JsonReader& r, const std::string& key, cv::Size def, int maxSide) {
  auto v = r.numbers(key, 2, std::vector<double>{double(def.width), double(def.height)},
                     {.min = 1, .max = double(maxSide)});
  if (v[0] != std::floor(v[0]) || v[1] != std::floor(v[1]))
    r.failAt(key, "expected two whole numbers of pixels");
  return {int(v[0]), int(v[1])};
}

std::string parseSensorName(const JsonReader& r, const std::string& key) {
  return r.choice(key, sensorPresetNames(), std::string("zeiss"));
}

std::vector<double> parseNumberList(const JsonReader& r, const std::string& key,
                                    std::vector<double> def, NumberRange range) {
  auto arr = r.optionalArray(key);
  if (!arr) return def;
  if (arr->size() == 0) arr->fail("expected a non-empty array of numbers");
  std::vector<double> out;
  for (std::size_t i = 0; i < arr->size(); ++i) out.push_back((*arr)[i].asNumber(range));
  return out;
}

FrameSession parseSession(const JsonReader& s) {
  FrameSession f;
  f.part = s.string("part");
  f.partPath = resolvePartPath(s, "part", f.part);
  f.sensor = parseSensorName(s, "sensor");
  f.poses = static_cast<int>(s.integer("poses", 1, {.min = 1, .max = 10000}));
  f.exposureMs =
      parseNumberList(s, "exposure_ms", {250}, {.min = 0, .max = 60000, .exclusiveMin = true});
  f.tiltDeg = parseNumberList(s, "tilt_deg", {0}, {.min = 0, .max = 60});
  f.markersPerFrame = static_cast<int>(s.integer("markers_per_frame", 12, {.min = 1, .max = 200}));
  f.resolutionScale = s.number("resolution_scale", 0.25, {.min = 0.01, .max = 1});
  f.rotationDeg = parseRange(s, "rotation_deg", f.rotationDeg, {.min = -360, .max = 360});
  s.finish();
  return f;
}

std::vector<FrameSession> parseSessions(const JsonReader& root, const std::string& key) {
  std::vector<FrameSession> out;
  auto arr = root.optionalArray(key);
  if (!arr) return out;
  for (std::size_t i = 0; i < arr->size(); ++i) {
    JsonReader s = (*arr)[i];
    if (!s.isObject()) s.fail("expected a session object {\"part\": ..., \"poses\": ...}");
    out.push_back(parseSession(s));
  }
  return out;
}

}  // namespace

DatasetSpec parseDatasetSpec(const JsonReader& root) {
  if (!root.isObject()) root.fail("expected a dataset spec object");
  DatasetSpec d;
  d.source = root.json();
  d.sourceName = root.file();
  d.name = root.string("name", std::filesystem::path(root.file()).stem().string());

  // The marker: a shape name or a full scenes/marker.h object.
  JsonReader m = root.member("marker");
  if (m.isString()) {
    d.marker.shape = parseMarkerShape(m.asString(), m.file(), m.path());
    if (d.marker.shape == MarkerShape::Template)
      m.fail("a template marker needs an object with \"template\": PATH");
  } else if (m.isObject()) {
    d.marker = parseMarkerSpec(m);
  } else {
    m.fail("expected a marker shape name or a marker object, got " + jsonTypeName(m.json()));
  }

  if (auto e = root.optionalMember("effects"))
    d.effects = parseEffects(*e);
  else
    d.effects = effectPreset("full");

  d.sampleSize = parseSize(root, "sample_size", d.sampleSize, 1024);
  d.primitiveToBackground = root.number("primitive_to_background", 2.0, {.min = 1.0, .max = 20.0});
  d.vecSize = parseSize(root, "vec_size", d.vecSize, 256);
  d.spp = static_cast<int>(root.integer("spp", 16, {.min = 1, .max = 4096}));
  d.maxDepth = static_cast<int>(root.integer("max_depth", 3, {.min = 1, .max = 16}));
  d.blackLevelRayRate = root.number("black_level_ray_rate", d.blackLevelRayRate,
                                    {.min = 0, .max = 1, .exclusiveMin = true});
  d.projectorFootprint = root.boolean("projector_footprint", d.projectorFootprint);
  d.projectorLensPoints = static_cast<int>(
      root.integer("projector_lens_points", d.projectorLensPoints, {.min = 1, .max = 32}));
  d.lampSampling =
      kLampSamplingNames.parse(root.choice("lamp_sampling", kLampSamplingNames.names(), "every"));
  if (auto a = root.optionalObject("adaptive")) {
    d.adaptive.minSpp =
        static_cast<int>(a->integer("min_spp", d.adaptive.minSpp, {.min = 0, .max = 4096}));
    if (d.adaptive.minSpp > d.spp)
      a->failAt("min_spp", "expected 0 (off) or at most spp (" + std::to_string(d.spp) + ")");
    d.adaptive.tolerance = a->number("tolerance", d.adaptive.tolerance,
                                     {.min = 0.0, .max = 10.0, .exclusiveMin = true});
    if (a->choice("criterion", {"variance", "net_halves"}, "variance") == "net_halves") {
      d.adaptive.criterion = AdaptiveCriterion::NetHalves;
      if (d.adaptive.minSpp % 2 != 0)
        a->failAt("min_spp", "expected an even number with criterion \"net_halves\"");
    }
    if (a->has("marker_tolerance"))
      d.adaptive.markerTolerance =
          a->number("marker_tolerance", 0, {.min = 0.0, .max = 10.0, .exclusiveMin = true});
    if (a->has("marker_spp")) {
      d.adaptive.markerSpp =
          static_cast<int>(a->integer("marker_spp", d.spp, {.min = 1, .max = 65536}));
      if (d.adaptive.markerSpp < d.spp)
        a->failAt("marker_spp", "expected at least spp (" + std::to_string(d.spp) + ")");
    }
    a->finish();
  }

  if (auto p = root.optionalObject("projector")) {
    cv::Size panel =
        parseSize(*p, "panel", {d.projector.panelWidth, d.projector.panelHeight}, 16384);
    d.projector.panelWidth = panel.width;
    d.projector.panelHeight = panel.height;
    d.projector.horizontalFovDeg = p->number("horizontal_fov_deg", 40, {.min = 1, .max = 170});
    d.projector.contrastRatio = p->number("contrast_ratio", 2000, {.min = 1});
    d.projector.apertureRadiusMm = p->number("aperture_radius_mm", 5, kNonNegative);
    d.projector.markerLevel = p->number("marker_level", 0.7, {.min = 0.001, .max = 100});
    p->finish();
  }

  if (auto v = root.optionalObject("variation")) {
    Variation& x = d.variation;
    x.distanceMm = parseDistribution(*v, "distance_mm", x.distanceMm, {.min = 50, .max = 10000});
    x.rollDeg = parseDistribution(*v, "roll_deg", x.rollDeg, {.min = -180, .max = 180});
    x.projectorBaselineMm = parseDistribution(*v, "projector_baseline_mm", x.projectorBaselineMm,
                                              {.min = 0, .max = 5000});
    x.lamps = parseDistribution(*v, "lamps", x.lamps, {.min = 0, .max = 8});
    x.lampRadiance = parseDistribution(*v, "lamp_radiance", x.lampRadiance, kNonNegative);
    x.ambientRadiance = parseDistribution(*v, "ambient_radiance", x.ambientRadiance, kNonNegative);
    x.lampLengthMm =
        parseDistribution(*v, "lamp_length_mm", x.lampLengthMm, {.min = 1, .max = 10000});
    x.lampWidthMm = parseDistribution(*v, "lamp_width_mm", x.lampWidthMm, {.min = 1, .max = 10000});
    x.lampDistanceMm =
        parseDistribution(*v, "lamp_distance_mm", x.lampDistanceMm, {.min = 100, .max = 20000});
    x.lampViewSpread = v->number("lamp_view_spread", x.lampViewSpread, {.min = 0, .max = 100});
    x.spotLamps = parseDistribution(*v, "spot_lamps", x.spotLamps, {.min = 0, .max = 16});
    x.spotLampSizeMm =
        parseDistribution(*v, "spot_lamp_size_mm", x.spotLampSizeMm, {.min = 1, .max = 2000});
    x.spotLampAspect =
        parseDistribution(*v, "spot_lamp_aspect", x.spotLampAspect, {.min = 1, .max = 100});
    x.spotLampDistanceMm = parseDistribution(*v, "spot_lamp_distance_mm", x.spotLampDistanceMm,
                                             {.min = 50, .max = 20000});
    x.spotLampRadiance =
        parseDistribution(*v, "spot_lamp_radiance", x.spotLampRadiance, kNonNegative);
    x.spotLampViewSpread =
        v->number("spot_lamp_view_spread", x.spotLampViewSpread, {.min = 0, .max = 100});
    if (v->has("roughness"))
      x.roughness =
          parseDistribution(*v, "roughness", Distribution::fixed(0.3), {.min = 0.001, .max = 1});
    x.f0 = parseDistribution(*v, "f0", x.f0, {.min = 0, .max = 1});
    v->finish();
  }

  if (auto p = root.optionalObject("positives")) {
    PositiveSet& s = d.positives;
    const std::int64_t count = p->integer("count", 0, {.min = 0});
    checkLimit(Limit::DatasetItems, static_cast<double>(count), p->file(), p->path() + "/count");
    s.count = static_cast<int>(count);
    s.part = p->string("part", "plate");
    if (auto parts = p->optionalArray("parts")) {
      if (p->has("part")) p->failAt("parts", "expected either part or parts, not both");
      if (parts->size() == 0) parts->fail("expected a non-empty array of part names");
      for (std::size_t i = 0; i < parts->size(); ++i) {
        s.parts.push_back((*parts)[i].asString());
        if (s.count > 0)
          s.partPaths.push_back(resolvePartPath(*parts, std::to_string(i), s.parts.back()));
      }
      s.part = s.parts.front();
      if (s.count > 0) s.partPath = s.partPaths.front();
    } else if (s.count > 0) {
      s.partPath = resolvePartPath(*p, "part", s.part);
    }
    s.sensor = parseSensorName(*p, "sensor");
    s.markersPerFrame =
        static_cast<int>(p->integer("markers_per_frame", 12, {.min = 1, .max = 400}));
    s.resolutionScale = p->number("resolution_scale", 0.5, {.min = 0.01, .max = 1});
    if (p->has("tilt_deg"))
      s.tiltDeg = parseDistribution(*p, "tilt_deg", Distribution::fixed(0), {.min = 0, .max = 60});
    if (p->has("exposure_ms"))
      s.exposureMs = parseDistribution(*p, "exposure_ms", Distribution::fixed(250),
                                       {.min = 0, .max = 60000, .exclusiveMin = true});
    s.spareFrames = p->number("spare_frames", 0.25, {.min = 0, .max = 10});
    s.gridSpacing = p->number("grid_spacing", s.gridSpacing, {.min = 1, .max = 20});
    s.rotationDeg = parseRange(*p, "rotation_deg", s.rotationDeg, {.min = -360, .max = 360});
    if (p->has("marker_level"))
      s.markerLevel = parseDistribution(*p, "marker_level", Distribution::fixed(0.7),
                                        {.min = 0.001, .max = 100});
    s.surroundLevel =
        parseDistribution(*p, "surround_level", s.surroundLevel, {.min = 0, .max = 1});
    if (p->has("marker_size_px"))
      s.markerSizePx = parseDistribution(*p, "marker_size_px", Distribution::fixed(26),
                                         {.min = 0.5, .max = 4096});
    p->finish();
  }

  if (auto n = root.optionalObject("negatives")) {
    NegativeSet& s = d.negatives;
    const std::int64_t count = n->integer("count", 0, {.min = 0});
    checkLimit(Limit::DatasetItems, static_cast<double>(count), n->file(), n->path() + "/count");
    s.count = static_cast<int>(count);
    if (auto parts = n->optionalArray("parts")) {
      s.parts.clear();
      if (parts->size() == 0) parts->fail("expected a non-empty array of part names");
      for (std::size_t i = 0; i < parts->size(); ++i) {
        s.parts.push_back((*parts)[i].asString());
        if (s.count > 0)
          s.partPaths.push_back(resolvePartPath(*parts, std::to_string(i), s.parts.back()));
      }
    } else if (s.count > 0) {
      for (const auto& p : s.parts) s.partPaths.push_back(resolvePartPath(*n, "parts", p));
    }
    s.sensor = parseSensorName(*n, "sensor");
    s.resolutionScale = n->number("resolution_scale", 0.25, {.min = 0.01, .max = 1});
    s.exposureMs = parseDistribution(*n, "exposure_ms", s.exposureMs,
                                     {.min = 0, .max = 60000, .exclusiveMin = true});
    s.tiltDeg = parseDistribution(*n, "tilt_deg", s.tiltDeg, {.min = 0, .max = 60});
    s.blackLevel = n->number("black_level", 0.02, {.min = 0, .max = 1});
    s.spareFrames = n->number("spare_frames", s.spareFrames, {.min = 0, .max = 10});
    s.fullFrames = static_cast<int>(n->integer("full_frames", 0, {.min = 0, .max = 100000}));
    if (auto photos = n->optionalArray("photos")) {
      const fs::path base = fs::path(n->file()).parent_path();
      for (std::size_t i = 0; i < photos->size(); ++i) {
        const fs::path d = (*photos)[i].asString();
        s.photoDirs.push_back(d.is_absolute() ? d : base / d);
      }
    }
    s.litFraction = n->number("lit_fraction", 0, {.min = 0, .max = 1});
    s.litLevel = parseDistribution(*n, "lit_level", s.litLevel, {.min = 0, .max = 1});
    s.centredCrops = static_cast<int>(n->integer("centred_crops", 0, {.min = 0, .max = 1000}));
    s.centredSidePx = parseRange(*n, "centred_side_px", s.centredSidePx, {.min = 2, .max = 1000});
    s.centredMinScore = n->number("centred_min_score", 0.5, {.min = 0, .max = 100});
    n->finish();
    if (s.fullFrames > 0 && s.count == 0)
      n->failAt("full_frames", "needs negatives.count > 0 (full frames come with the crops)");
  }

  if (auto x = root.optionalObject("distractors")) {
    DistractorSpec& s = d.distractors;
    s.fringeFraction = x->number("fringe_fraction", 0, {.min = 0, .max = 1});
    s.fringePeriodPx =
        parseDistribution(*x, "fringe_period_px", s.fringePeriodPx, {.min = 2, .max = 1000});
    s.fringeBinaryFraction = x->number("fringe_binary_fraction", 0.5, {.min = 0, .max = 1});
    s.fringeCoverage =
        parseDistribution(*x, "fringe_coverage", s.fringeCoverage, {.min = 0.01, .max = 2});
    s.fringeLevel = parseDistribution(*x, "fringe_level", s.fringeLevel, {.min = 0, .max = 1});
    s.fringeCheckerFraction = x->number("fringe_checker_fraction", 0, {.min = 0, .max = 1});
    s.checkerSquare =
        parseDistribution(*x, "checker_square", s.checkerSquare, {.min = 0.1, .max = 20});
    s.shapes = parseDistribution(*x, "shapes", s.shapes, {.min = 0, .max = 64});
    s.shapeSize = parseDistribution(*x, "shape_size", s.shapeSize, {.min = 0.1, .max = 20});
    s.partialMarkers =
        parseDistribution(*x, "partial_markers", s.partialMarkers, {.min = 0, .max = 64});
    s.partialKeep =
        parseDistribution(*x, "partial_keep", s.partialKeep, {.min = 0.05, .max = 0.95});
    s.patches = parseDistribution(*x, "patches", s.patches, {.min = 0, .max = 64});
    s.patchSize = parseDistribution(*x, "patch_size", s.patchSize, {.min = 0.1, .max = 50});
    s.patchLevel = parseDistribution(*x, "patch_level", s.patchLevel, {.min = 0, .max = 1});
    s.lines = parseDistribution(*x, "lines", s.lines, {.min = 0, .max = 64});
    s.lineLength = parseDistribution(*x, "line_length", s.lineLength, {.min = 0.1, .max = 50});
    s.lineWidth = parseDistribution(*x, "line_width", s.lineWidth, {.min = 0.01, .max = 5});
    s.lineLevel = parseDistribution(*x, "line_level", s.lineLevel, {.min = 0, .max = 1});
    s.linePairFraction = x->number("line_pair_fraction", 0.8, {.min = 0, .max = 1});
    s.leds = parseDistribution(*x, "leds", s.leds, {.min = 0, .max = 64});
    s.ledSizeMm = parseDistribution(*x, "led_size_mm", s.ledSizeMm, {.min = 0.1, .max = 100});
    s.ledRadiance = parseDistribution(*x, "led_radiance", s.ledRadiance, kNonNegative);
    x->finish();
  }

  if (auto c = root.optionalObject("cell")) {
    CellSpec& s = d.cell;
    s.enabled = true;
    parseSetNames(*c, s);
    s.fraction = c->number("fraction", 1, {.min = 0, .max = 1});
    s.yawDeg = parseDistribution(*c, "yaw_deg", s.yawDeg, {.min = -180, .max = 180});
    s.backdropMm = parseDistribution(*c, "backdrop_mm", s.backdropMm, {.min = 50, .max = 20000});
    s.sideWallMm = parseDistribution(*c, "side_wall_mm", s.sideWallMm, {.min = 50, .max = 20000});
    s.fixtureDropMm =
        parseDistribution(*c, "fixture_drop_mm", s.fixtureDropMm, {.min = 10, .max = 900});
    s.clamps = parseDistribution(*c, "clamps", s.clamps, {.min = 0, .max = 16});
    s.cables = parseDistribution(*c, "cables", s.cables, {.min = 0, .max = 16});
    s.neighbours = parseDistribution(*c, "neighbours", s.neighbours, {.min = 0, .max = 2});
    if (auto parts = c->optionalArray("neighbour_parts")) {
      if (parts->size() == 0) parts->fail("expected a non-empty array of part names");
      s.neighbourParts.clear();
      for (std::size_t i = 0; i < parts->size(); ++i) {
        s.neighbourParts.push_back((*parts)[i].asString());
        s.neighbourPaths.push_back(
            resolvePartPath(*parts, std::to_string(i), s.neighbourParts.back()));
      }
    } else {
      for (const auto& p : s.neighbourParts)
        s.neighbourPaths.push_back(resolvePartPath(*c, "neighbour_parts", p));
    }
    s.neighbourGapMm =
        parseDistribution(*c, "neighbour_gap_mm", s.neighbourGapMm, {.min = 0, .max = 5000});
    s.robot = c->number("robot", 1, {.min = 0, .max = 1});
    s.ceilingLights =
        parseDistribution(*c, "ceiling_lights", s.ceilingLights, {.min = 0, .max = 8});
    s.ceilingHeightMm =
        parseDistribution(*c, "ceiling_height_mm", s.ceilingHeightMm, {.min = 1500, .max = 10000});
    s.ceilingLightRadiance =
        parseDistribution(*c, "ceiling_light_radiance", s.ceilingLightRadiance, kNonNegative);
    s.windows = parseDistribution(*c, "windows", s.windows, {.min = 0, .max = 1});
    s.windowRadiance = parseDistribution(*c, "window_radiance", s.windowRadiance, kNonNegative);
    s.wallAlbedo = parseDistribution(*c, "wall_albedo", s.wallAlbedo, {.min = 0, .max = 1});
    s.floorAlbedo = parseDistribution(*c, "floor_albedo", s.floorAlbedo, {.min = 0, .max = 1});
    c->finish();
    s.assetDir = builtinAssetDir() / "cell";
    std::error_code ec;
    if (!fs::is_regular_file(s.assetDir / "floor.gltf", ec))
      c->fail("the cell's pieces are missing: expected " + (s.assetDir / "floor.gltf").string() +
              " (make_assets writes them; PROJMARK_ASSET_DIR moves the asset folder)");
  }

  if (auto c = root.optionalObject("clutter")) {
    ClutterSpec& s = d.clutter;
    s.enabled = true;
    parseSetNames(*c, s);
    s.objects = parseDistribution(*c, "objects", s.objects, {.min = 0, .max = 200});
    s.sizeMm = parseDistribution(*c, "size_mm", s.sizeMm, {.min = 1, .max = 2000});
    s.aspect = parseDistribution(*c, "aspect", s.aspect, {.min = 0.01, .max = 1});
    s.labelFraction = c->number("label_fraction", s.labelFraction, {.min = 0, .max = 1});
    s.cylinderFraction = c->number("cylinder_fraction", s.cylinderFraction, {.min = 0, .max = 1});
    if (s.labelFraction + s.cylinderFraction > 1)
      c->failAt("cylinder_fraction", "expected label_fraction + cylinder_fraction <= 1, got " +
                                         std::to_string(s.labelFraction + s.cylinderFraction));
    s.albedo = parseDistribution(*c, "albedo", s.albedo, {.min = 0, .max = 1});
    s.metalFraction = c->number("metal_fraction", s.metalFraction, {.min = 0, .max = 1});
    s.printFraction = c->number("print_fraction", s.printFraction, {.min = 0, .max = 1});
    c->finish();
  }

  d.validation = parseSessions(root, "validation");
  d.test = parseSessions(root, "test");
  root.finish();

  if (d.positives.count + d.negatives.count == 0 && d.validation.empty() && d.test.empty())
    throwInputError(root.file(), "/",
                    "the spec asks for nothing: set positives.count, "
                    "negatives.count, validation or test");
  return d;
}

DatasetSpec loadDatasetSpec(const std::filesystem::path& file) {
  JsonDocument doc = JsonDocument::load(file);
  return parseDatasetSpec(doc.root());
}

}  // namespace projmark
