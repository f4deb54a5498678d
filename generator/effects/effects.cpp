// Switches, presets, JSON, the catalogue and the draw, all read from the
// effects' tables (effect_table.h); what each effect does to a scene is in
// its own file.
#include "generator/effects/effects.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/json_reader.h"
#include "core/rng.h"
#include "generator/effects/effect_table.h"
#include "renderer/scene_geometry.h"
#include "scenes/scene.h"

namespace projmark {
namespace {

constexpr std::uint64_t kOptInStreamTag = 0x4F5054494Eull;  // "OPTIN"

const std::array<const EffectDefinition*, kEffectCount>& definitions() {
  static const std::array<const EffectDefinition*, kEffectCount> defs = {
      &intensityEffect(),   &blurEffect(),           &noiseEffect(),
      &perspectiveEffect(), &overexposureEffect(),   &unevenIlluminationEffect(),
      &pixelationEffect(),  &edgeDistortionEffect(), &cameraDefectsEffect()};
  return defs;
}

bool EffectSwitches::*switchMember(Effect e) {
  switch (e) {
    case Effect::Intensity:
      return &EffectSwitches::intensity;
    case Effect::Blur:
      return &EffectSwitches::blur;
    case Effect::Noise:
      return &EffectSwitches::noise;
    case Effect::Perspective:
      return &EffectSwitches::perspective;
    case Effect::Overexposure:
      return &EffectSwitches::overexposure;
    case Effect::UnevenIllumination:
      return &EffectSwitches::unevenIllumination;
    case Effect::Pixelation:
      return &EffectSwitches::pixelation;
    case Effect::EdgeDistortion:
      return &EffectSwitches::edgeDistortion;
    case Effect::CameraDefects:
      return &EffectSwitches::cameraDefects;
  }
  return &EffectSwitches::intensity;  // unreachable: every enumerator is listed
}

// "0.5-1.5": a default range as the catalogue shows it.
std::string rangeText(const ValueRange& r) {
  std::ostringstream s;
  s << r.min << "-" << r.max;
  return s.str();
}

std::string intervalText(double lo, double hi) {
  std::ostringstream s;
  s << "[" << lo << ", " << hi << "]";
  return s.str();
}

}  // namespace

const EffectDefinition& effectDefinition(Effect e) {
  return *definitions()[static_cast<std::size_t>(e)];
}

const char* effectName(Effect e) {
  return effectDefinition(e).name;
}

Effect effectFromName(const std::string& name) {
  for (Effect e : kAllEffects)
    if (name == effectName(e)) return e;
  throwInputError("", "", "unknown effect \"" + name + "\"");
}

double ValueRange::sample(Rng& rng) const {
  return min == max ? min : rng.uniform(min, max);
}

bool EffectSwitches::enabled(Effect e) const {
  return this->*switchMember(e);
}

void EffectSwitches::set(Effect e, bool on) {
  this->*switchMember(e) = on;
}

std::string EffectSwitches::toJson() const {
  nlohmann::ordered_json j;
  j["preset"] = preset;
  for (Effect e : kAllEffects) j[effectName(e)] = enabled(e);
  nlohmann::ordered_json r;
  for (const EffectDefinition* d : definitions())
    for (const EffectParameter& p : d->parameters)
      r[p.key] = {(ranges.*p.range).min, (ranges.*p.range).max};
  j["ranges"] = r;
  return j.dump();
}

EffectSwitches effectPreset(const std::string& name) {
  // The paper's Fig. 4: each preset adds effects to the one before it.
  const std::vector<std::string>& names = effectPresetNames();
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end())
    throwInputError(
        "", "",
        "unknown effect preset \"" + name + "\" (expected minimal, reduced, extended or full)");
  const int level = static_cast<int>(it - names.begin());
  EffectSwitches e;
  e.preset = name;
  e.intensity = e.blur = e.noise = true;
  e.perspective = level >= 1;
  e.overexposure = level >= 2;
  e.unevenIllumination = e.pixelation = e.edgeDistortion = level >= 3;
  e.cameraDefects = false;  // not one of the paper's effects
  return e;
}

const std::vector<std::string>& effectPresetNames() {
  static const std::vector<std::string> names = {"minimal", "reduced", "extended", "full"};
  return names;
}

EffectSwitches parseEffects(const JsonReader& r) {
  if (r.isString()) {
    const std::string name = r.asString();
    const auto& names = effectPresetNames();
    if (std::find(names.begin(), names.end(), name) == names.end())
      r.fail("expected one of minimal, reduced, extended, full (got \"" + name + "\")");
    return effectPreset(name);
  }
  if (!r.isObject()) r.fail("expected a preset name or an object, got " + jsonTypeName(r.json()));
  EffectSwitches e = effectPreset(r.choice("preset", effectPresetNames(), std::string("full")));
  for (Effect effect : kAllEffects) e.set(effect, r.boolean(effectName(effect), e.enabled(effect)));
  if (auto ranges = r.optionalObject("ranges")) {
    for (const EffectDefinition* d : definitions()) {
      for (const EffectParameter& p : d->parameters) {
        if (!ranges->has(p.key)) continue;
        const std::vector<double> v =
            ranges->numbers(p.key, 2, std::nullopt, {.min = p.lowest, .max = p.highest});
        if (v[0] > v[1]) ranges->failAt(p.key, "expected [min, max] with min <= max");
        e.ranges.*p.range = {v[0], v[1]};
      }
    }
    ranges->finish();
  }
  r.finish();
  return e;
}

const std::vector<EffectInfo>& effectCatalog() {
  static const std::vector<EffectInfo> catalog = [] {
    std::vector<EffectInfo> c;
    const EffectRanges defaults;
    for (const EffectDefinition* d : definitions()) {
      std::string parameters;
      for (const EffectParameter& p : d->parameters)
        parameters += (parameters.empty() ? "" : ", ") + std::string(p.key) + " " +
                      rangeText(defaults.*p.range);
      if (*d->parametersNote)
        parameters += (parameters.empty() ? "" : ", ") + std::string(d->parametersNote);
      c.push_back({d->effect, d->name, parameters, d->offMeans, d->description, d->provedBy});
    }
    return c;
  }();
  return catalog;
}

std::string effectCatalogMarkdown() {
  std::ostringstream md;
  md << "| effect | parameters when on | off means | physics | proved by |\n";
  md << "|---|---|---|---|---|\n";
  for (const EffectInfo& i : effectCatalog())
    md << "| " << i.name << " | " << i.parameters << " | " << i.offMeans << " | " << i.description
       << " | " << i.test << " |\n";
  return md.str();
}

std::string effectParameterMarkdown() {
  std::ostringstream md;
  const EffectRanges defaults;
  md << "| effect | key | unit | default range | allowed | a drawn value |\n";
  md << "|---|---|---|---|---|---|\n";
  for (const EffectDefinition* d : definitions())
    for (const EffectParameter& p : d->parameters) {
      const ValueRange& r = defaults.*p.range;
      md << "| " << d->name << " | " << p.key << " | " << p.unit << " | "
         << intervalText(r.min, r.max) << " | " << intervalText(p.lowest, p.highest) << " | "
         << p.when << (p.randomSign ? " (magnitude drawn, random sign)" : "") << " |\n";
    }
  return md.str();
}

std::string EffectValues::toJson() const {
  nlohmann::ordered_json j;
  for (const EffectDefinition* d : definitions())
    for (const EffectParameter& p : d->parameters) {
      const std::optional<double>& v = this->*p.value;
      if (d->optIn && !v) continue;
      j[p.key] = v ? nlohmann::ordered_json(*v) : nlohmann::ordered_json(nullptr);
    }
  return j.dump();
}

EffectValues sampleEffectValues(const EffectSwitches& e, Rng& rng) {
  EffectValues v;
  // The opt-in effects' stream: keyed by the value rng would draw next, which
  // a copy draws, so rng's own sequence is untouched.
  Rng ahead = rng;
  Rng own{hashKey({ahead.nextU64(), kOptInStreamTag})};
  // Every range is drawn whether or not its effect is on, in table order, so
  // that switching one effect off leaves the draws of the others unchanged
  // (ablations compare like with like).
  for (const EffectDefinition* d : definitions()) {
    const bool on = e.enabled(d->effect);
    Rng& stream = d->optIn ? own : rng;
    for (const EffectParameter& p : d->parameters) {
      double x = (e.ranges.*p.range).sample(stream);
      if (p.randomSign) x *= stream.uniform() < 0.5 ? -1.0 : 1.0;
      if (on) v.*p.value = x;
    }
  }
  return v;
}

void applyEffectValues(const EffectValues& v, Scene& scene, SensorParams& sensor,
                       const SceneGeometry* geometry) {
  for (const EffectDefinition* d : definitions()) d->apply(v, scene, sensor, geometry);
}

void removeSwitchedOffEffects(const EffectSwitches& e, Scene& scene, SensorParams& sensor,
                              const SceneGeometry* geometry) {
  // The camera's f-number sets the exposure, so that a pinhole (blur off)
  // renders as bright as the lens it replaces.
  if (scene.camera.fNumber > 0) sensor.fNumber = scene.camera.fNumber;
  for (const EffectDefinition* d : definitions())
    if (!e.enabled(d->effect)) d->remove(scene, sensor, geometry);
}

void applyEffects(const EffectSwitches& e, const EffectValues& v, Scene& scene,
                  SensorParams& sensor, const SceneGeometry* geometry) {
  applyEffectValues(v, scene, sensor, geometry);
  removeSwitchedOffEffects(e, scene, sensor, geometry);
}

void applyPanelEffects(const EffectSwitches& e, const EffectValues& v, ProjectorModel& projector) {
  if (v.projectorLensBlurPx) blurPanel(projector.panel, *v.projectorLensBlurPx);
  if (!e.edgeDistortion) binarisePanel(projector.panel);
}

int effectMaxDepth(const EffectSwitches& e, int requested) {
  return e.overexposure ? requested : std::min(requested, 1);
}

RadianceAfterEffects applyRadianceEffects(const EffectSwitches& e, const EffectValues& v,
                                          const cv::Mat& radiance, const SensorParams& sensor) {
  CV_Assert(radiance.type() == CV_32FC1);
  RadianceAfterEffects out;
  out.exposureTimeS = sensor.exposureTimeS;
  const double stray = v.strayLightFraction.value_or(0), sigma = v.glareSigmaPx.value_or(0);
  if (e.overexposure && stray > 0 && sigma > 0)
    out.radiance = veilingGlare(radiance, stray, sigma);
  else
    out.radiance = radiance.clone();
  if (!e.overexposure) out.exposureTimeS = exposureBelowFullWell(out.radiance, sensor);
  return out;
}

SensorNoiseSwitches sensorNoiseSwitches(const EffectSwitches& e) {
  return e.noise ? SensorNoiseSwitches{} : SensorNoiseSwitches::none();
}

}  // namespace projmark
