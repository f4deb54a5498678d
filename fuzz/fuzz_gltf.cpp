// glTF parts: bytes -> loadGltfMesh (tinygltf + our accessor checks). Inputs
// starting with the GLB magic are loaded as .glb, others as .gltf text.
#include <cstring>

#include "fuzz/fuzz_support.h"
#include "renderer/mesh.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const bool glb = size >= 4 && std::memcmp(data, "glTF", 4) == 0;
  auto path = projmark::fuzz::scratchFile(glb ? "part.glb" : "part.gltf",
                                          projmark::fuzz::asText(data, size));
  projmark::fuzz::fuzzInput("fuzz_gltf", [&] { projmark::loadGltfMesh(path); });
  return 0;
}
