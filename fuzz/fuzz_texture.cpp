// Texture files: bytes -> the image a glTF material names -> GltfSurface
// (OpenImageIO reads the header, texture_pixels is checked, the pixels are
// read as float and combined into the cached MIP-mapped texture). The file's
// extension follows the bytes' magic number (PNG, TIFF, OpenEXR, JPEG, else
// .png), as a part's textures are named after their format; OpenImageIO
// falls back to the other readers when the named one refuses the bytes.
#include <atomic>
#include <cstring>
#include <filesystem>
#include <string>

#include "fuzz/fuzz_support.h"
#include "renderer/material_gltf.h"

namespace {

const char* extensionOf(const std::uint8_t* data, std::size_t size) {
  auto starts = [&](const char* magic, std::size_t n) {
    return size >= n && std::memcmp(data, magic, n) == 0;
  };
  if (starts("\x89PNG", 4)) return ".png";
  if (starts("II*\0", 4) || starts("MM\0*", 4) || starts("II+\0", 4) || starts("MM\0+", 4))
    return ".tif";
  if (starts("\x76\x2f\x31\x01", 4)) return ".exr";
  if (starts("\xff\xd8\xff", 3)) return ".jpg";
  return ".png";
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool once = [] {
    projmark::fuzz::usePrivateTempDir();
    return true;
  }();
  (void)once;
  // A new name per input: OpenImageIO's shared image cache keys files by name
  // and would hand a later input the previous one's header.
  static std::atomic<unsigned> serial{0};
  const std::string name = "texture" + std::to_string(serial++) + extensionOf(data, size);
  const auto path = projmark::fuzz::scratchFile(name, projmark::fuzz::asText(data, size));
  projmark::fuzz::fuzzInput("fuzz_texture", [&] {
    projmark::GltfPbrParams p;
    p.baseColorTexture = path;
    const projmark::GltfSurface surface(p);
    (void)surface.lookup({0.3, 0.7}, {0.01, 0}, {0, 0.01});
  });
  std::error_code ec;
  std::filesystem::remove(path, ec);
  projmark::fuzz::clearTextureCache();
  return 0;
}
