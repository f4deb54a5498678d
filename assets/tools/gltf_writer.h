// Writes a PartAsset as glTF 2.0 (NAME.gltf + NAME.bin) with tinygltf: one
// node and mesh per sheet, POSITION + NORMAL (float32; + TEXCOORD_0 when the
// material has a UV tile), uint32 indices, one PBR metallicRoughness material
// (with its textures and KHR_materials_anisotropy when given; the images are
// not written here). Both files are written atomically.
#pragma once

#include <filesystem>

#include "assets/tools/parts.h"

namespace projmark::assets {

// Writes DIR/NAME.gltf and DIR/NAME.bin; returns the .gltf path.
std::filesystem::path writePartGltf(const PartAsset& part, const std::filesystem::path& dir);

}  // namespace projmark::assets
