// `projmark render SCENE.json -o OUT.exr`: renders a scene file to a
// multi-layer EXR, a PNG beside it (the sensor image if the scene has a
// "sensor", else a tone-mapped preview) and a JSON sidecar with the settings.
#include <filesystem>
#include <iostream>

#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/cli.h"
#include "core/error.h"
#include "core/limits.h"
#include "core/progress.h"
#include "core/rng.h"
#include "generator/effects/effects.h"
#include "renderer/image_output.h"
#include "renderer/placement.h"
#include "renderer/render.h"
#include "renderer/scene_geometry.h"
#include "renderer/sensor.h"
#include "scenes/scene.h"

namespace projmark {

int renderCommand(int argc, char** argv) {
  CLI::App app("Render a scene file to OpenEXR (radiance + AOV layers) and PNG.");
  std::string scenePath, outPath;
  RenderSettings settings;
  bool quiet = false;
  app.add_option("scene", scenePath, "scene JSON file (docs/scene-format.md)")->required();
  app.add_option("-o,--output", outPath, "output .exr; OUT.png and OUT.json are written beside it")
      ->required();
  app.add_option("--spp", settings.spp, "samples per pixel")
      ->capture_default_str()
      ->check(CLI::Range(1, 1 << 20));
  app.add_option("--seed", settings.seed, "random seed")->capture_default_str();
  app.add_option("--image-index", settings.imageIndex, "second RNG key (frame number)")
      ->capture_default_str();
  app.add_option("--threads", settings.threads, "worker threads, 0 = all")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--max-depth", settings.maxDepth, "surface interactions per path")
      ->capture_default_str()
      ->check(CLI::Range(0, 64));
  bool pointPanel = false;
  app.add_flag("--point-sampled-panel", pointPanel,
               "sample the projector panel at points instead of averaging it over each camera "
               "pixel (RenderSettings::projectorFootprint off; the unbiased reference, noisier)");
  app.add_option("--projector-lens-points", settings.projectorLensPoints,
                 "most projector aperture points per footprint estimate at a camera hit "
                 "(RenderSettings::projectorLensPoints; 1: the sampled point only)")
      ->capture_default_str()
      ->check(CLI::Range(1, 32));
  app.add_flag("-q,--quiet", quiet, "no progress output");
  if (auto code = parseCommandLine(app, argc, argv)) return *code;
  settings.projectorFootprint = !pointPanel;
  checkLimit(Limit::SamplesPerPixel, settings.spp, "", "--spp");  // before loading anything

  std::filesystem::path out(outPath);
  if (out.extension() != ".exr")
    throw InputError("--output: expected a file name ending in .exr, got " + outPath);
  Scene scene = loadScene(scenePath);
  // Sensor and effects are validated before any work (errors name their JSON
  // paths). Without a "sensor" the PNG is a preview and the sensor parameters
  // only serve the effects' exposure rules.
  SensorParams sensorParams;
  if (scene.sensor) sensorParams = SensorModel::paramsFromJson(*scene.sensor);
  std::optional<EffectSwitches> effects;
  if (scene.effects) effects = parseEffects(*scene.effects);

  ProgressBar bar(quiet);
  settings.progress = bar.callback();
  SceneGeometry geometry(scene);
  // Region-specific projection (a pattern's "placement") needs the loaded
  // parts, so it is resolved here, before rendering (renderer/placement.h).
  auto placed = applyPlacements(scene, geometry);
  // Effects (generator/effects/effects.h): one draw of their parameters,
  // keyed like the render's random streams; they change camera, lights,
  // materials, panels and sensor, not the parts' geometry.
  std::optional<EffectValues> values;
  if (effects) {
    Rng rng{settings.seed, settings.imageIndex, 0x656666656374ull};
    values = sampleEffectValues(*effects, rng);
    applyEffects(*effects, *values, scene, sensorParams, &geometry);
    settings.maxDepth = effectMaxDepth(*effects, settings.maxDepth);
  }
  RenderResult r = render(scene, geometry, settings);
  bar.finish();
  if (effects) {
    RadianceAfterEffects after = applyRadianceEffects(*effects, *values, r.radiance, sensorParams);
    r.radiance = after.radiance;
    sensorParams.exposureTimeS = after.exposureTimeS;
  }
  std::optional<SensorModel> sensor;
  if (scene.sensor) sensor.emplace(sensorParams);

  writeRenderExr(out, r);
  std::filesystem::path png = std::filesystem::path(out).replace_extension(".png");
  if (sensor) {
    SensorNoiseSwitches noise = effects ? sensorNoiseSwitches(*effects) : SensorNoiseSwitches{};
    writeSensorPng(png, sensor->exposeToOutput(r.radiance, settings.seed, noise,
                                               sensorImageGeometry(scene.camera)));
  } else {
    writePng(png, previewImage(r.radiance));
  }
  nlohmann::json side;
  side["scene"] = scenePath;
  side["spp"] = settings.spp;
  side["seed"] = settings.seed;
  side["image_index"] = settings.imageIndex;
  side["max_depth"] = settings.maxDepth;
  side["projector_footprint"] = settings.projectorFootprint;
  side["projector_lens_points"] = settings.projectorLensPoints;
  side["resolution"] = {scene.camera.width, scene.camera.height};
  side["png"] = sensor ? "sensor digital numbers" : "tone-mapped radiance preview (sRGB)";
  if (sensor) {
    const SensorParams& p = sensor->params();
    side["sensor"] = {{"exposure_s", p.exposureTimeS}, {"f_number", p.fNumber},
                      {"gain_e_per_dn", p.gainEPerDn}, {"adc_bits", p.adcBits},
                      {"output_bits", p.outputBits},   {"full_well_e", p.fullWellE}};
  }
  if (effects) {
    side["effects"] = nlohmann::json::parse(effects->toJson());
    side["effect_values"] = nlohmann::json::parse(values->toJson());
  }
  for (std::size_t i = 0; i < placed.size(); ++i)
    for (const PlacedMarker& m : placed[i])
      side["placed_markers"].push_back({{"projector", i},
                                        {"id", m.id},
                                        {"part", scene.parts[m.part].name},
                                        {"world_m", {m.world.x(), m.world.y(), m.world.z()}},
                                        {"panel_px", {m.panelPx.x(), m.panelPx.y()}},
                                        {"image_px", {m.imagePx.x(), m.imagePx.y()}},
                                        {"incidence_deg", m.incidenceDeg},
                                        {"view_deg", m.viewDeg}});
  // No wall time here: the sidecar, like the EXR and PNG, is the same bytes
  // for the same scene, settings and seed (the rate goes to stderr).
  side["stats"] = {{"intersect_rays", r.stats.intersectRays}, {"shadow_rays", r.stats.shadowRays}};
  writeFileAtomic(std::filesystem::path(out).replace_extension(".json"), side.dump(2) + "\n");
  if (!quiet)
    std::cerr << "wrote " << out.string() << ", " << png.string() << " ("
              << (r.stats.intersectRays + r.stats.shadowRays) / std::max(1e-9, r.stats.seconds) *
                     1e-6
              << " Mrays/s)\n";
  return kExitOk;
}

}  // namespace projmark
