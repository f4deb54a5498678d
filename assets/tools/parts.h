// The sheet-metal parts of the paper's experiments, built in code.
//
// Part frames: metres, +Y up (glTF), +Z is the part's front (the outer skin of
// the door, the crown of the B-pillar's hat profile, the plate's lit face).
//
// | part     | meshes             | size (x * y, m)      | features                         |
// |----------|--------------------|----------------------|----------------------------------|
// | plate    | plate              | 0.60 x 0.45, 1 mm    | flat                             |
// | door     | outer, inner       | 1.10 x 1.00          | crown, character line, flanges,  |
// |          |                    |                      | window frame, handle hole, inner |
// |          |                    |                      | pan with beads and access holes  |
// | bpillar  | bpillar            | ~0.30 x 1.30         | curved hat profile, flanges,     |
// |          |                    |                      | tapered, holes                   |
#pragma once

#include <string>
#include <vector>

#include "assets/tools/sheet_mesh.h"

namespace projmark::assets {

// glTF PBR metallicRoughness stand-in for untreated sheet metal (a rough
// conductor with a diffuse part; the renderer takes its own material from the
// scene file).
struct SheetMaterial {
  double roughness = 0.35;                   // glTF roughnessFactor in [0, 1]
  double metallic = 0.85;                    // glTF metallicFactor: < 1 keeps a diffuse part
  double baseColor[3] = {0.62, 0.63, 0.65};  // linear
  // Textured (assets/tools/sheet_textures.h): the images' file names beside
  // the .gltf (empty: none; the factors then multiply them, glTF rules), the
  // period (m) of the planar UV map u = x / tile, v = -y / tile in part
  // coordinates (0: no TEXCOORD_0) and KHR_materials_anisotropy's strength
  // (0 with no anisotropy image: extension not written).
  std::string baseColorImage, metallicRoughnessImage, normalImage, anisotropyImage;
  double uvTileM = 0;
  double anisotropyStrength = 0;
};

struct NamedMesh {
  std::string name;
  SheetMesh mesh;
};

struct PartAsset {
  std::string name;  // file stem
  std::vector<NamedMesh> meshes;
  SheetMaterial material;
  // Nominal dimensions the tests check (bounding box of all meshes, m).
  Eigen::Vector3d nominalSize;
};

constexpr double kSheetThicknessM = 0.001;

PartAsset makePlate(const SheetMaterial& material = {});
PartAsset makeDoor(const SheetMaterial& material = {});
PartAsset makeBPillar(const SheetMaterial& material = {});
std::vector<PartAsset> makeAllParts(const SheetMaterial& material = {});

}  // namespace projmark::assets
