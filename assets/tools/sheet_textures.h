// Procedural sheet-metal textures (never photographs): from a seed and the
// parameters below, the four images of a glTF 2.0 metallic-roughness
// material with KHR_materials_anisotropy, tileable (every feature wraps
// around the edges, the glTF sampler repeats). Texel values follow glTF:
// base colour sRGB; metallicRoughness G = roughness, B = metallic (linear);
// normal tangent-space with +Y up the image; anisotropy RG = direction
// (2c - 1) in which roughness rises: +Y, across the rolling/brushing marks,
// which run along +u; B = strength.
//
// | name                | unit    | default | meaning                                           |
// |---------------------|---------|---------|---------------------------------------------------|
// | seed                | -       | 1       | every random choice                                |
// | size_px             | texel   | 512     | square image side, [64, 4096]                      |
// | texel_mm            | mm      | 0.25    | texel size on the part (tile = size_px x texel_mm) |
// | base_albedo         | -       | 0.55    | linear luminance of bare steel, [0, 1]             |
// | roughness           | -       | 0.35    | glTF roughness of bare steel, [0, 1]               |
// | brush_strength      | -       | 0.6     | anisotropy strength of the rolling marks, [0, 1]   |
// | brush_streaks       | -       | 0.15    | roughness variation between streaks (+-), [0, 1]   |
// | orange_peel_slope   | rad     | 0.02    | rms normal tilt of the orange peel                 |
// | orange_peel_mm      | mm      | 1.5     | correlation length of the orange peel              |
// | spangle_mm          | mm      | 0       | galvanised spangle cell size (0: none)             |
// | spangle_contrast    | -       | 0.15    | roughness / albedo spread between cells, [0, 1]    |
// | scratches           | count   | 12      | straight scratches per tile                        |
// | dust_spots          | count   | 40      | dust specks per tile (0.1-0.4 mm, diffuse, rough)  |
// | oil_spots           | count   | 3       | oil films per tile (3-10 mm, smoother, darker)     |
// | fingerprints        | count   | 1       | fingerprints per tile (ridges 0.45 mm apart)       |
// | spot_welds          | count   | 2       | spot welds per tile (5 mm nugget, heat-tint ring)  |
#pragma once

#include <cstdint>
#include <filesystem>

#include <opencv2/core.hpp>

#include "assets/tools/parts.h"

namespace projmark::assets {

struct SheetTextureSpec {
  std::uint64_t seed = 1;
  int sizePx = 512;
  double texelMm = 0.25;
  double baseAlbedo = 0.55;
  double roughness = 0.35;
  double brushStrength = 0.6;
  double brushStreaks = 0.15;
  double orangePeelSlope = 0.02;
  double orangePeelMm = 1.5;
  double spangleMm = 0;
  double spangleContrast = 0.15;
  int scratches = 12;
  int dustSpots = 40;
  int oilSpots = 3;
  int fingerprints = 1;
  int spotWelds = 2;
  double tileM() const { return sizePx * texelMm * 1e-3; }
};

// 8-bit, 3 channels (RGB order), sizePx x sizePx each.
struct SheetTextures {
  cv::Mat baseColor, metallicRoughness, normal, anisotropy;
};

SheetTextures makeSheetTextures(const SheetTextureSpec& spec);

// Writes the textures as DIR/NAME_basecolor.png, _metalrough.png,
// _normal.png, _anisotropy.png and the part as DIR/NAME.gltf + .bin with
// those images, a UV tile of spec.tileM() and anisotropy strength 1 (the
// image's B carries it); factors 1. Returns the .gltf path.
std::filesystem::path writeTexturedPartGltf(PartAsset part, const SheetTextures& textures,
                                            const SheetTextureSpec& spec,
                                            const std::filesystem::path& dir);

}  // namespace projmark::assets
