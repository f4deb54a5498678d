// Scene files: JSON text -> parseScene, then the two sub-objects the render
// command validates right after loading (sensor, effects).
#include "core/json_reader.h"
#include "fuzz/fuzz_support.h"
#include "generator/effects/effects.h"
#include "renderer/sensor.h"
#include "scenes/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  projmark::fuzz::fuzzInput("fuzz_scene", [&] {
    auto doc = projmark::JsonDocument::parse(projmark::fuzz::asText(data, size), "fuzz.json");
    projmark::Scene scene = projmark::parseScene(doc.root());
    if (scene.sensor) projmark::SensorModel::fromJson(*scene.sensor);
    if (scene.effects) projmark::parseEffects(*scene.effects);
  });
  return 0;
}
