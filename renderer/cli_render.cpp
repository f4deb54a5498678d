// `projmark render SCENE.json -o OUT.exr`: renders a scene file to a
// multi-layer EXR, a PNG beside it (the sensor image if the scene has a
// "sensor", else a tone-mapped preview) and a JSON sidecar with the settings.
#include <filesystem>
#include <iostream>

#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/cli.h"
#include "core/error.h"
#include "core/progress.h"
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
  app.add_flag("-q,--quiet", quiet, "no progress output");
  if (auto code = parseCommandLine(app, argc, argv)) return *code;

  std::filesystem::path out(outPath);
  if (out.extension() != ".exr")
    throw InputError("--output: expected a file name ending in .exr, got " + outPath);
  Scene scene = loadScene(scenePath);
  std::optional<SensorModel> sensor;
  if (scene.sensor) sensor = SensorModel::fromJson(*scene.sensor);

  ProgressBar bar(quiet);
  settings.progress = bar.callback();
  SceneGeometry geometry(scene);
  // Region-specific projection (a pattern's "placement") needs the loaded
  // parts, so it is resolved here, before rendering (renderer/placement.h).
  auto placed = applyPlacements(scene, geometry);
  RenderResult r = render(scene, geometry, settings);
  bar.finish();

  writeRenderExr(out, r);
  std::filesystem::path png = std::filesystem::path(out).replace_extension(".png");
  if (sensor) {
    writeSensorPng(png, sensor->exposeToOutput(r.radiance, settings.seed));
  } else {
    writePng(png, previewImage(r.radiance));
  }
  nlohmann::json side;
  side["scene"] = scenePath;
  side["spp"] = settings.spp;
  side["seed"] = settings.seed;
  side["image_index"] = settings.imageIndex;
  side["max_depth"] = settings.maxDepth;
  side["resolution"] = {scene.camera.width, scene.camera.height};
  side["png"] = sensor ? "sensor digital numbers" : "tone-mapped radiance preview (sRGB)";
  if (sensor) {
    const SensorParams& p = sensor->params();
    side["sensor"] = {{"exposure_s", p.exposureTimeS}, {"f_number", p.fNumber},
                      {"gain_e_per_dn", p.gainEPerDn}, {"adc_bits", p.adcBits},
                      {"output_bits", p.outputBits},   {"full_well_e", p.fullWellE}};
  }
  if (scene.effects) side["effects"] = scene.effects->json();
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
  side["stats"] = {{"intersect_rays", r.stats.intersectRays},
                   {"shadow_rays", r.stats.shadowRays},
                   {"seconds", r.stats.seconds}};
  writeFileAtomic(std::filesystem::path(out).replace_extension(".json"), side.dump(2) + "\n");
  if (!quiet)
    std::cerr << "wrote " << out.string() << ", " << png.string() << " ("
              << (r.stats.intersectRays + r.stats.shadowRays) / std::max(1e-9, r.stats.seconds) *
                     1e-6
              << " Mrays/s)\n";
  return kExitOk;
}

}  // namespace projmark
