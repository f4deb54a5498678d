// make_assets: regenerates the committed assets (assets/parts/*.gltf + .bin,
// assets/cell/*.gltf + .bin, assets/markers/*.png) from the part, cell and
// marker definitions in code.
//
//   make_assets [--out DIR] [--roughness R] [--metallic M]
//   make_assets --textured DIR [--seed S] [--spangle-mm MM]
// The second form writes every part with procedural sheet-metal textures
// (assets/tools/sheet_textures.h) as DIR/NAME_textured.gltf + .bin + images
// (committed in assets/parts: make_assets --textured assets/parts).
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>

#include "assets/tools/cell_pieces.h"
#include "assets/tools/gltf_writer.h"
#include "assets/tools/parts.h"
#include "assets/tools/sheet_textures.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "scenes/coded_marker.h"
#include "scenes/marker.h"

namespace {

void writeMarkerPng(const projmark::MarkerSpec& m, const std::filesystem::path& file) {
  cv::Mat coverage = projmark::rasterizeMarker(m);
  cv::Mat bytes8;
  coverage.convertTo(bytes8, CV_8UC1, 255.0);
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", bytes8, png))
    throw std::runtime_error("cannot encode " + file.string());
  projmark::writeFileAtomic(
      file, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
  std::cout << "wrote " << file.string() << "\n";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Regenerates projmark's committed parts (glTF) and marker PNGs"};
  std::filesystem::path out = std::filesystem::path(PROJMARK_SOURCE_DIR) / "assets";
  projmark::assets::SheetMaterial material;
  double markerSizePx = 252;
  app.add_option("--out", out, "assets directory (parts/ and markers/ are written below it)");
  app.add_option("--roughness", material.roughness, "glTF roughnessFactor of the sheet metal")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--metallic", material.metallic, "glTF metallicFactor of the sheet metal")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--marker-size", markerSizePx, "marker PNG size (px)")
      ->check(CLI::Range(8.0, 2048.0));
  std::filesystem::path textured;
  projmark::assets::SheetTextureSpec tex;
  app.add_option("--textured", textured, "write the textured parts into DIR instead");
  app.add_option("--seed", tex.seed, "seed of the procedural textures");
  app.add_option("--size-px", tex.sizePx, "texture side (texels)")->check(CLI::Range(64, 4096));
  app.add_option("--texel-mm", tex.texelMm, "texel size on the part (mm)")
      ->check(CLI::PositiveNumber);
  app.add_option("--spangle-mm", tex.spangleMm, "galvanised spangle cell size (mm, 0: none)")
      ->check(CLI::NonNegativeNumber);
  CLI11_PARSE(app, argc, argv);
  try {
    if (!textured.empty()) {
      // Each part its own textures: seeds seed, seed + 1, seed + 2.
      std::uint64_t seed = tex.seed;
      for (auto part : projmark::assets::makeAllParts(material)) {
        part.name += "_textured";
        projmark::assets::SheetTextureSpec t = tex;
        t.seed = seed++;
        const auto file = projmark::assets::writeTexturedPartGltf(
            part, projmark::assets::makeSheetTextures(t), t, textured);
        std::cout << "wrote " << file.string() << "\n";
      }
      return 0;
    }
    for (const auto& part : projmark::assets::makeAllParts(material)) {
      auto file = projmark::assets::writePartGltf(part, out / "parts");
      std::size_t tris = 0;
      for (const auto& m : part.meshes) tris += m.mesh.indices.size() / 3;
      std::cout << "wrote " << file.string() << " (" << tris << " triangles)\n";
    }
    std::filesystem::create_directories(out / "cell");
    for (const auto& piece : projmark::assets::makeCellPieces()) {
      auto file = projmark::assets::writeCellGltf(piece, out / "cell");
      std::cout << "wrote " << file.string() << " (" << piece.mesh.indices.size() / 3
                << " triangles)\n";
    }
    projmark::MarkerSpec m;
    m.sizePx = markerSizePx;
    for (auto shape : {projmark::MarkerShape::Square, projmark::MarkerShape::Circle,
                       projmark::MarkerShape::Cross}) {
      m.shape = shape;
      writeMarkerPng(m, out / "markers" / (projmark::markerShapeName(shape) + ".png"));
    }
    m.shape = projmark::MarkerShape::Coded;
    for (int id : {0, 1, 2, 3, 4}) {
      m.codeId = id;
      writeMarkerPng(m, out / "markers" / ("coded_" + std::to_string(id) + ".png"));
    }
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
