// Step 3 of a dataset item: a rendered frame (generator/frame_render.h)
// becomes the item's image files and its record; runItem runs the three
// steps (recipe, render, record) of one work item.
#pragma once

#include <cstdint>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "generator/frame_recipe.h"
#include "generator/frame_render.h"

namespace projmark {

// Wall seconds of one item, by stage.
struct ItemTiming {
  double setup = 0;            // the recipe: scene, effects, marker placement
  double render = 0;           // power probe, path tracer, radiance effects
  double sensor = 0;           // sensor exposure and labels
  double write = 0;            // crop, resize, encode, write
  double embreeRays = 0;       // rays the integrator traced
  double cameraSamples = 0;    // camera samples of the frame renders
  double fixedSppSamples = 0;  // what they would be at a fixed spp (no adaptive sampling)
  void add(const ItemTiming& o);
};

// Writes a rendered frame's images under the dataset directory `dir` and
// returns the item's record (the caller writes the record last).
nlohmann::json writeItem(const DatasetSpec& spec, const WorkItem& item, const RenderedFrame& fr,
                         const LabelThresholds& thresholds, const std::filesystem::path& dir);

// planFrame, renderFrame, writeItem.
nlohmann::json runItem(const DatasetSpec& spec, const WorkItem& item, std::uint64_t seed,
                       PartCache& parts, const FrameOptions& options,
                       const std::filesystem::path& dir, ItemTiming* timing = nullptr);

}  // namespace projmark
