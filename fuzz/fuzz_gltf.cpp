// glTF parts: bytes -> loadGltfMesh (tinygltf + our accessor checks), then
// the part's material (findGltfPbr: pbrMetallicRoughness, normalTexture,
// KHR_materials_anisotropy) and, for a material with textures, the
// GltfSurface that reads them and builds the combined MIP-mapped texture.
// Inputs starting with the GLB magic are loaded as .glb, others as .gltf
// text. The images a fuzzed file may name are written once beside it
// (kTextures): small, so a textured input costs milliseconds; the bytes of
// texture files themselves are fuzzed by fuzz_texture.cpp.
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <OpenImageIO/imagebuf.h>

#include "fuzz/fuzz_support.h"
#include "renderer/material_gltf.h"
#include "renderer/mesh.h"

namespace {

struct TextureFile {
  const char* name;
  int width, height, channels;
};
// 8 x 8 RGB like the textured parts' own images, one smaller (resized to the
// largest), one grey and one RGBA (channel counts other than 3).
constexpr TextureFile kTextures[] = {{"base.png", 8, 8, 3},   {"metalrough.png", 8, 8, 3},
                                     {"normal.png", 4, 4, 3}, {"aniso.tif", 8, 8, 3},
                                     {"grey.png", 8, 8, 1},   {"rgba.exr", 2, 2, 4}};

void writeTextures() {
  for (const TextureFile& t : kTextures) {
    OIIO::ImageBuf b(OIIO::ImageSpec(t.width, t.height, t.channels, OIIO::TypeDesc::UINT8));
    float px[4];
    for (int y = 0; y < t.height; ++y)
      for (int x = 0; x < t.width; ++x) {
        for (int c = 0; c < t.channels; ++c) px[c] = float((x * 7 + y * 3 + c * 5) % 8) / 7.0f;
        b.setpixel(x, y, px, t.channels);
      }
    const auto path = projmark::fuzz::scratchFile(t.name, "");
    if (!b.write(path.string())) {
      std::fprintf(stderr, "fuzz_gltf: cannot write %s: %s\n", path.c_str(), b.geterror().c_str());
      std::abort();
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool once = [] {
    projmark::fuzz::usePrivateTempDir();
    writeTextures();
    return true;
  }();
  (void)once;
  const bool glb = size >= 4 && std::memcmp(data, "glTF", 4) == 0;
  auto path = projmark::fuzz::scratchFile(glb ? "part.glb" : "part.gltf",
                                          projmark::fuzz::asText(data, size));
  projmark::fuzz::fuzzInput("fuzz_gltf", [&] { projmark::loadGltfMesh(path); });
  projmark::fuzz::fuzzInput("fuzz_gltf", [&] {
    const auto material = projmark::findGltfPbr(path);
    if (!material) return;
    const projmark::GltfSurface surface(*material);
    (void)surface.lookup({0.3, 0.7}, {0.01, 0}, {0, 0.01});
  });
  projmark::fuzz::clearTextureCache();
  return 0;
}
