// Checks the committed cell pieces: they load with a plain glTF loader, have
// their documented size, material and outward faces, stay small, and equal
// what make_assets writes; and the primitives they are made of.
#include <cmath>
#include <cstring>
#include <filesystem>

#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include "assets/tools/cell_pieces.h"
#include "core/atomic_file.h"
#include "core/math.h"

namespace projmark::assets {
namespace {

const std::filesystem::path kCell = std::filesystem::path(PROJMARK_SOURCE_DIR) / "assets" / "cell";

// Signed volume of a closed mesh (> 0 when its faces point outwards).
double signedVolume(const SheetMesh& m) {
  double v = 0;
  for (std::size_t t = 0; t < m.indices.size(); t += 3) {
    const Eigen::Vector3d a = m.positions[m.indices[t]].cast<double>();
    const Eigen::Vector3d b = m.positions[m.indices[t + 1]].cast<double>();
    const Eigen::Vector3d c = m.positions[m.indices[t + 2]].cast<double>();
    v += a.dot(b.cross(c)) / 6.0;
  }
  return v;
}

SheetMesh loadPiece(const std::filesystem::path& file, tinygltf::Model& model) {
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  EXPECT_TRUE(loader.LoadASCIIFromFile(&model, &err, &warn, file.string())) << file << ": " << err;
  EXPECT_TRUE(warn.empty()) << warn;
  SheetMesh m;
  for (const auto& mesh : model.meshes)
    for (const auto& prim : mesh.primitives) {
      auto read = [&](int index, std::size_t bytes) {
        const auto& acc = model.accessors.at(index);
        const auto& view = model.bufferViews.at(acc.bufferView);
        const auto& buf = model.buffers.at(view.buffer);
        std::vector<unsigned char> out(acc.count * bytes);
        std::memcpy(out.data(), buf.data.data() + view.byteOffset + acc.byteOffset, out.size());
        return std::make_pair(out, acc.count);
      };
      auto [pos, np] = read(prim.attributes.at("POSITION"), 12);
      auto [nrm, nn] = read(prim.attributes.at("NORMAL"), 12);
      auto [idx, ni] = read(prim.indices, 4);
      EXPECT_EQ(np, nn);
      m.positions.resize(np);
      m.normals.resize(nn);
      m.indices.resize(ni);
      std::memcpy(static_cast<void*>(m.positions.data()), pos.data(), pos.size());
      std::memcpy(static_cast<void*>(m.normals.data()), nrm.data(), nrm.size());
      std::memcpy(m.indices.data(), idx.data(), idx.size());
    }
  return m;
}

TEST(CellPieces, CommittedFilesLoadWithTheirSizeAndMaterial) {
  std::size_t bytes = 0;
  for (const CellPiece& p : makeCellPieces()) {
    const std::filesystem::path gltf = kCell / (p.name + ".gltf");
    ASSERT_TRUE(std::filesystem::exists(gltf)) << gltf << ": rerun make_assets";
    bytes +=
        std::filesystem::file_size(gltf) + std::filesystem::file_size(kCell / (p.name + ".bin"));
    tinygltf::Model model;
    const SheetMesh m = loadPiece(gltf, model);
    ASSERT_EQ(model.materials.size(), 1u) << p.name;
    EXPECT_EQ(model.materials[0].name, p.material.name);
    EXPECT_DOUBLE_EQ(model.materials[0].pbrMetallicRoughness.roughnessFactor, p.material.roughness);
    EXPECT_DOUBLE_EQ(model.materials[0].pbrMetallicRoughness.metallicFactor, p.material.metallic);
    ASSERT_EQ(m.indices.size(), p.mesh.indices.size()) << p.name;
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e9f), hi = -lo;
    for (const auto& v : m.positions) {
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
    for (const auto& n : m.normals) ASSERT_NEAR(n.norm(), 1.0f, 1e-5f) << p.name;
    for (std::uint32_t i : m.indices) ASSERT_LT(i, m.positions.size()) << p.name;
    // Tubes end in caps across a slanted tangent: their box is within a radius.
    const double tol = p.name.rfind("cable", 0) == 0 ? 0.013 : 1e-5;
    for (int a = 0; a < 3; ++a)
      EXPECT_NEAR(hi[a] - lo[a], p.nominalSize[a], tol) << p.name << " axis " << a;
    EXPECT_GT(signedVolume(m), 0.0) << p.name << ": faces must point outwards";
  }
  EXPECT_LT(bytes, 300'000u) << "the cell's committed files should stay small";
}

TEST(CellPieces, CommittedFilesEqualTheGeneratorOutput) {
  const std::filesystem::path out = std::filesystem::path(PROJMARK_TEST_OUTPUT_DIR) / "cell";
  std::filesystem::create_directories(out);
  for (const CellPiece& p : makeCellPieces()) {
    writeCellGltf(p, out);
    for (const char* ext : {".gltf", ".bin"}) {
      const std::string name = p.name + ext;
      EXPECT_TRUE(readFile(out / name) == readFile(kCell / name))
          << name << " differs from make_assets' output: rerun make_assets and commit";
    }
  }
}

TEST(CellPieces, BoxVolumeIsTheProductOfItsSides) {
  SheetMesh m;
  addBox(m, {0.1, -0.2, 0.3}, {0.5, 0.2, 0.1});
  EXPECT_EQ(m.indices.size(), 36u);
  EXPECT_NEAR(signedVolume(m), 0.5 * 0.2 * 0.1, 1e-9);
}

TEST(CellPieces, CylinderVolumeIsItsPrismVolume) {
  // A prism over the inscribed n-gon: (n / 2) r^2 sin(2 pi / n) L.
  SheetMesh m;
  const int n = 24;
  addCylinder(m, {0, 0, 0}, {0.3, 0.4, 0}, 0.05, n);
  const double expected = 0.5 * n * 0.05 * 0.05 * std::sin(2 * kPi / n) * 0.5;
  EXPECT_NEAR(signedVolume(m), expected, 1e-9);
}

TEST(CellPieces, TubeAlongABendIsClosedAndOutward) {
  // A quarter circle of radius R swept by a tube of radius r: Pappus gives
  // about (pi r^2) (pi R / 2); the polygonal tube is a little smaller.
  std::vector<Eigen::Vector3d> path;
  const double R = 0.5, r = 0.01;
  for (int i = 0; i <= 64; ++i) {
    const double a = 0.5 * kPi * i / 64;
    path.push_back({R * std::cos(a), R * std::sin(a), 0});
  }
  SheetMesh m;
  addTube(m, path, r, 16);
  const double pappus = kPi * r * r * 0.5 * kPi * R;
  EXPECT_GT(signedVolume(m), 0.95 * pappus);
  EXPECT_LT(signedVolume(m), 1.0 * pappus);
}

}  // namespace
}  // namespace projmark::assets
