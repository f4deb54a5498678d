// Checks the committed assets: they load with a plain glTF loader, every
// sheet is a closed, consistently oriented (outward) solid, dimensions match
// the design, files stay small, and the files equal what make_assets writes.
#include <cmath>
#include <filesystem>
#include <map>
#include <tuple>

#include <gtest/gtest.h>
#include <tiny_gltf.h>
#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>

#include "assets/tools/gltf_writer.h"
#include "assets/tools/parts.h"
#include "assets/tools/sheet_mesh.h"
#include "assets/tools/sheet_textures.h"
#include "core/atomic_file.h"
#include "core/math.h"
#include "scenes/marker.h"

namespace projmark::assets {
namespace {

const std::filesystem::path kAssets = std::filesystem::path(PROJMARK_SOURCE_DIR) / "assets";

struct LoadedMesh {
  std::string name;
  std::vector<Eigen::Vector3f> positions, normals;
  std::vector<std::uint32_t> indices;
};

template <typename T>
std::vector<T> readAccessor(const tinygltf::Model& model, int index, int components) {
  const auto& acc = model.accessors.at(index);
  const auto& view = model.bufferViews.at(acc.bufferView);
  const auto& buf = model.buffers.at(view.buffer);
  std::size_t stride = view.byteStride ? view.byteStride : sizeof(T) * components;
  std::vector<T> out(acc.count * components);
  for (std::size_t i = 0; i < acc.count; ++i)
    std::memcpy(&out[i * components],
                buf.data.data() + view.byteOffset + acc.byteOffset + i * stride,
                sizeof(T) * components);
  return out;
}

std::vector<LoadedMesh> loadMeshes(const std::filesystem::path& file, tinygltf::Model& model) {
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  bool ok = loader.LoadASCIIFromFile(&model, &err, &warn, file.string());
  EXPECT_TRUE(ok) << file << ": " << err;
  EXPECT_TRUE(warn.empty()) << warn;
  std::vector<LoadedMesh> out;
  for (const auto& mesh : model.meshes)
    for (const auto& prim : mesh.primitives) {
      LoadedMesh m;
      m.name = mesh.name;
      EXPECT_EQ(prim.mode, TINYGLTF_MODE_TRIANGLES);
      auto pos = readAccessor<float>(model, prim.attributes.at("POSITION"), 3);
      auto nrm = readAccessor<float>(model, prim.attributes.at("NORMAL"), 3);
      for (std::size_t i = 0; i < pos.size(); i += 3) {
        m.positions.emplace_back(pos[i], pos[i + 1], pos[i + 2]);
        m.normals.emplace_back(nrm[i], nrm[i + 1], nrm[i + 2]);
      }
      EXPECT_EQ(model.accessors[prim.indices].componentType, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT);
      m.indices = readAccessor<std::uint32_t>(model, prim.indices, 1);
      out.push_back(std::move(m));
    }
  return out;
}

// Welds vertices by exact position (so the check does not rely on shared
// indices) and returns, per directed edge, how often it occurs.
struct ClosedCheck {
  std::size_t badEdges = 0;    // directed edges not used exactly once with a matching reverse
  std::size_t degenerate = 0;  // zero-area triangles
  double signedVolume = 0;     // > 0 for outward orientation
};

ClosedCheck checkClosed(const std::vector<Eigen::Vector3f>& pos,
                        const std::vector<std::uint32_t>& idx) {
  std::map<std::tuple<float, float, float>, std::uint32_t> weld;
  std::vector<std::uint32_t> id(pos.size());
  for (std::size_t i = 0; i < pos.size(); ++i)
    id[i] = weld.emplace(std::make_tuple(pos[i].x(), pos[i].y(), pos[i].z()),
                         static_cast<std::uint32_t>(weld.size()))
                .first->second;
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> edges;
  ClosedCheck c;
  for (std::size_t t = 0; t + 2 < idx.size(); t += 3) {
    std::uint32_t a = id[idx[t]], b = id[idx[t + 1]], d = id[idx[t + 2]];
    edges[{a, b}]++;
    edges[{b, d}]++;
    edges[{d, a}]++;
    Eigen::Vector3d p0 = pos[idx[t]].cast<double>(), p1 = pos[idx[t + 1]].cast<double>(),
                    p2 = pos[idx[t + 2]].cast<double>();
    if ((p1 - p0).cross(p2 - p0).norm() < 1e-14) c.degenerate++;
    c.signedVolume += p0.dot(p1.cross(p2)) / 6.0;
  }
  for (const auto& [e, n] : edges) {
    auto rev = edges.find({e.second, e.first});
    if (n != 1 || rev == edges.end() || rev->second != 1) c.badEdges++;
  }
  return c;
}

struct Expected {
  std::string name;
  std::vector<std::string> meshes;
  Eigen::Vector3d size;
  Eigen::Vector3d tolerance;  // absolute, m
};

class CommittedPart : public ::testing::TestWithParam<Expected> {};

TEST_P(CommittedPart, LoadsIsClosedAndHasItsDimensions) {
  const Expected& e = GetParam();
  std::filesystem::path gltf = kAssets / "parts" / (e.name + ".gltf");
  std::filesystem::path bin = kAssets / "parts" / (e.name + ".bin");
  ASSERT_TRUE(std::filesystem::exists(gltf)) << gltf;
  ASSERT_TRUE(std::filesystem::exists(bin)) << bin;
  EXPECT_LT(std::filesystem::file_size(gltf) + std::filesystem::file_size(bin), 2'000'000u);
  tinygltf::Model model;
  auto meshes = loadMeshes(gltf, model);
  ASSERT_EQ(meshes.size(), e.meshes.size());
  ASSERT_EQ(model.materials.size(), 1u);
  const auto& pbr = model.materials[0].pbrMetallicRoughness;
  EXPECT_GT(pbr.roughnessFactor, 0.0);
  EXPECT_LT(pbr.metallicFactor, 1.0);     // a diffuse part remains
  for (const auto& node : model.nodes) {  // no node transforms: meshes are in part coordinates
    EXPECT_TRUE(node.matrix.empty() && node.translation.empty() && node.rotation.empty());
  }
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e9f), hi = -lo;
  for (std::size_t k = 0; k < meshes.size(); ++k) {
    const auto& m = meshes[k];
    EXPECT_EQ(m.name, e.meshes[k]);
    ClosedCheck c = checkClosed(m.positions, m.indices);
    EXPECT_EQ(c.badEdges, 0u) << m.name << ": open or inconsistently oriented edges";
    EXPECT_EQ(c.degenerate, 0u) << m.name;
    EXPECT_GT(c.signedVolume, 0.0) << m.name << ": faces must point outwards";
    for (const auto& n : m.normals) ASSERT_NEAR(n.norm(), 1.0f, 1e-4f) << m.name;
    for (const auto& p : m.positions) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  }
  Eigen::Vector3d size = (hi - lo).cast<double>();
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(size[i], e.size[i], e.tolerance[i]) << e.name << " axis " << i;
}

INSTANTIATE_TEST_SUITE_P(
    Assets, CommittedPart,
    ::testing::Values(
        Expected{"plate", {"plate"}, {0.60, 0.45, 0.001}, {1e-5, 1e-5, 1e-5}},
        Expected{"door", {"door_outer", "door_inner"}, {1.10, 1.00, 0.16}, {0.005, 0.005, 0.025}},
        Expected{"bpillar", {"bpillar"}, {0.30, 1.30, 0.091}, {0.015, 0.005, 0.003}}),
    [](const auto& info) { return info.param.name; });

TEST(SheetMesh, FlatPlateVolumeIsAreaTimesThickness) {
  PartAsset plate = makePlate();
  ClosedCheck c = checkClosed(plate.meshes[0].mesh.positions, plate.meshes[0].mesh.indices);
  EXPECT_EQ(c.badEdges, 0u);
  EXPECT_NEAR(c.signedVolume, 0.60 * 0.45 * 0.001, 1e-9);
}

TEST(SheetMesh, HoleFollowsTheOutlineCurve) {
  // A 200 mm square sheet with a 60 mm hole on a 10 mm grid: the snapped
  // boundary makes the volume match the analytic area within 1%, where a
  // staircase hole would be off by several percent.
  SheetSpec s;
  s.domainMin = {-0.1, -0.1};
  s.domainMax = {0.1, 0.1};
  s.cellM = 0.01;
  s.thicknessM = 0.002;
  s.outline = [](const Eigen::Vector2d& p) {
    return sdSubtract(std::max(std::abs(p.x()) - 0.1, std::abs(p.y()) - 0.1),
                      sdCircle(p, {0.003, -0.002}, 0.03));
  };
  s.height = [](const Eigen::Vector2d&) { return 0.0; };
  SheetMesh m = buildSheet(s);
  ClosedCheck c = checkClosed(m.positions, m.indices);
  EXPECT_EQ(c.badEdges, 0u);
  double area = 0.04 - kPi * 0.03 * 0.03;
  EXPECT_NEAR(c.signedVolume, area * 0.002, 0.01 * area * 0.002);
}

TEST(SheetMesh, CurvedSheetIsClosedAndThick) {
  // A cylinder-like bent sheet: closed, volume ~ area of the curved surface x t.
  SheetSpec s;
  s.domainMin = {-0.2, -0.1};
  s.domainMax = {0.2, 0.1};
  s.cellM = 0.01;
  s.thicknessM = 0.001;
  s.outline = [](const Eigen::Vector2d& p) {
    return std::max(std::abs(p.x()) - 0.2, std::abs(p.y()) - 0.1);
  };
  s.height = [](const Eigen::Vector2d& p) { return 0.3 * p.x() * p.x(); };
  SheetMesh m = buildSheet(s);
  ClosedCheck c = checkClosed(m.positions, m.indices);
  EXPECT_EQ(c.badEdges, 0u);
  // Arc length of z = 0.3 x^2 over [-0.2, 0.2].
  double len = 0;
  for (int i = 0; i < 4000; ++i) {
    double x = -0.2 + (i + 0.5) * 0.4 / 4000;
    len += std::sqrt(1 + std::pow(0.6 * x, 2)) * 0.4 / 4000;
  }
  EXPECT_NEAR(c.signedVolume, len * 0.2 * 0.001, 0.002 * len * 0.2 * 0.001);
}

TEST(Assets, CommittedFilesEqualTheGeneratorOutput) {
  std::filesystem::path out = std::filesystem::path(PROJMARK_TEST_OUTPUT_DIR) / "assets";
  for (const auto& part : makeAllParts()) {
    writePartGltf(part, out);
    for (const char* ext : {".gltf", ".bin"}) {
      std::string name = part.name + ext;
      EXPECT_TRUE(readFile(out / name) == readFile(kAssets / "parts" / name))
          << name << " differs from make_assets' output: rerun make_assets and commit";
    }
  }
}

// The committed textured parts are make_assets --textured's output: the
// glTF and buffer byte for byte, the images texel for texel (PNG bytes
// depend on the zlib build); seeds 1, 2, 3 in makeAllParts' order.
TEST(Assets, CommittedTexturedPartsEqualTheGeneratorOutput) {
  const std::filesystem::path out =
      std::filesystem::path(PROJMARK_TEST_OUTPUT_DIR) / "assets_textured";
  std::uint64_t seed = 1;
  std::uintmax_t bytes = 0;
  for (PartAsset part : makeAllParts()) {
    part.name += "_textured";
    SheetTextureSpec spec;
    spec.seed = seed++;
    writeTexturedPartGltf(part, makeSheetTextures(spec), spec, out);
    for (const char* ext : {".gltf", ".bin"}) {
      const std::string name = part.name + ext;
      EXPECT_TRUE(readFile(out / name) == readFile(kAssets / "parts" / name))
          << name << " differs from make_assets --textured's output: rerun it and commit";
      bytes += std::filesystem::file_size(kAssets / "parts" / name);
    }
    for (const char* map : {"basecolor", "metalrough", "normal", "anisotropy"}) {
      const std::string name = part.name + "_" + map + ".png";
      const cv::Mat a = cv::imread((out / name).string(), cv::IMREAD_UNCHANGED);
      const cv::Mat b = cv::imread((kAssets / "parts" / name).string(), cv::IMREAD_UNCHANGED);
      ASSERT_FALSE(b.empty()) << name;
      EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0) << name << ": rerun make_assets --textured";
      bytes += std::filesystem::file_size(kAssets / "parts" / name);
    }
  }
  EXPECT_LT(bytes, 4u << 20) << "the textured parts in all";
}

SheetTextureSpec bareSpec() {
  SheetTextureSpec s;
  s.sizePx = 256;
  s.scratches = s.dustSpots = s.oilSpots = s.fingerprints = s.spotWelds = 0;
  return s;
}

// Channel c of an 8-bit RGB image as doubles in [0, 1].
cv::Mat channel(const cv::Mat& rgb, int c) {
  cv::Mat out;
  cv::extractChannel(rgb, out, c);
  out.convertTo(out, CV_64F, 1.0 / 255);
  return out;
}

TEST(SheetTextures, SeededAndTileable) {
  const SheetTextureSpec spec;
  const SheetTextures a = makeSheetTextures(spec), b = makeSheetTextures(spec);
  EXPECT_EQ(cv::norm(a.normal, b.normal, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a.metallicRoughness, b.metallicRoughness, cv::NORM_INF), 0.0);
  SheetTextureSpec other = spec;
  other.seed = 2;
  EXPECT_GT(cv::norm(a.normal, makeSheetTextures(other).normal, cv::NORM_L1), 0.0);
  // Across the wrap the orange peel's normals are as continuous as between
  // neighbours: the mean step from the last column to the first is that of
  // two adjacent columns (within 50%), likewise rows. (The streaks are
  // nearly constant along a row: one wrap step is one random number, no
  // statistic.)
  const int n = spec.sizePx;
  for (int c : {0, 1}) {
    const cv::Mat m = channel(a.normal, c);
    double inner = 0, innerRows = 0;
    const double wrapCols = cv::norm(m.col(n - 1), m.col(0), cv::NORM_L1);
    const double wrapRows = cv::norm(m.row(n - 1), m.row(0), cv::NORM_L1);
    for (int k = 0; k + 1 < n; ++k) {
      inner += cv::norm(m.col(k), m.col(k + 1), cv::NORM_L1) / (n - 1);
      innerRows += cv::norm(m.row(k), m.row(k + 1), cv::NORM_L1) / (n - 1);
    }
    EXPECT_LT(wrapCols, 1.5 * inner + 1.0) << c;
    EXPECT_LT(wrapRows, 1.5 * innerRows + 1.0) << c;
  }
}

// Orange peel alone: the rms tilt of the normal map is orange_peel_slope.
TEST(SheetTextures, OrangePeelHasItsRmsSlope) {
  for (double slope : {0.01, 0.03}) {
    SheetTextureSpec s = bareSpec();
    s.orangePeelSlope = slope;
    const SheetTextures t = makeSheetTextures(s);
    const cv::Mat nx = channel(t.normal, 0) * 2 - 1, ny = channel(t.normal, 1) * 2 - 1;
    const double rms = std::sqrt(cv::mean(nx.mul(nx) + ny.mul(ny))[0]);
    // sin(tilt) ~ tilt; 8-bit steps of 2/255 add quantisation noise.
    EXPECT_NEAR(rms, slope, 0.15 * slope + 0.003) << slope;
  }
}

// Each feature shows where it should: brushing streaks vary across the
// rolling direction (rows), not along it; dust is dielectric; welds are
// dark; spangle cells are flat patches of their own roughness.
TEST(SheetTextures, FeaturesAppearWhenOnAndNotWhenOff) {
  const SheetTextures bare = makeSheetTextures(bareSpec());
  cv::Mat rough = channel(bare.metallicRoughness, 1);
  cv::Mat colMean, rowMean;
  cv::reduce(rough, rowMean, 1, cv::REDUCE_AVG);  // one value per row
  cv::reduce(rough, colMean, 0, cv::REDUCE_AVG);  // one value per column
  cv::Scalar m, sdRows, sdCols;
  cv::meanStdDev(rowMean, m, sdRows);
  cv::meanStdDev(colMean, m, sdCols);
  EXPECT_GT(sdRows[0], 5 * sdCols[0]) << "streaks run along u";
  double lo, hi;
  cv::minMaxLoc(channel(bare.metallicRoughness, 2), &lo, &hi);
  EXPECT_EQ(lo, 1.0) << "no dust: metal everywhere";

  SheetTextureSpec dust = bareSpec();
  dust.dustSpots = 30;
  cv::minMaxLoc(channel(makeSheetTextures(dust).metallicRoughness, 2), &lo, &hi);
  EXPECT_EQ(lo, 0.0) << "dust specks are dielectric";

  SheetTextureSpec weld = bareSpec();
  weld.spotWelds = 1;
  cv::minMaxLoc(channel(bare.baseColor, 0), &lo, &hi);
  double weldLo;
  cv::minMaxLoc(channel(makeSheetTextures(weld).baseColor, 0), &weldLo, &hi);
  EXPECT_LT(weldLo, lo - 0.1) << "a weld nugget is darker than bare steel";

  SheetTextureSpec spangle = bareSpec();
  spangle.spangleMm = 10;
  spangle.brushStreaks = 0;
  const cv::Mat r = channel(makeSheetTextures(spangle).metallicRoughness, 1);
  cv::Scalar mean, sd;
  cv::meanStdDev(r, mean, sd);
  EXPECT_GT(sd[0], 0.03) << "cells differ";
  // Within a cell (most neighbouring texels) the roughness is the same.
  int same = 0;
  for (int y = 0; y < r.rows; ++y)
    for (int x = 0; x + 1 < r.cols; ++x) same += r.at<double>(y, x) == r.at<double>(y, x + 1);
  EXPECT_GT(same, 0.8 * r.rows * (r.cols - 1));
}

TEST(Assets, MarkerPngsMatchTheRasterizer) {
  struct Case {
    std::string file;
    MarkerShape shape;
    int code;
  };
  for (const Case& c :
       {Case{"square", MarkerShape::Square, 0}, Case{"circle", MarkerShape::Circle, 0},
        Case{"cross", MarkerShape::Cross, 0}, Case{"coded_0", MarkerShape::Coded, 0},
        Case{"coded_4", MarkerShape::Coded, 4}}) {
    cv::Mat png =
        cv::imread((kAssets / "markers" / (c.file + ".png")).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(png.empty()) << c.file;
    MarkerSpec m;
    m.shape = c.shape;
    m.codeId = c.code;
    m.sizePx = 252;
    cv::Mat expected;
    rasterizeMarker(m).convertTo(expected, CV_8UC1, 255.0);
    ASSERT_EQ(png.size(), expected.size()) << c.file;
    EXPECT_EQ(cv::norm(png, expected, cv::NORM_INF), 0.0) << c.file;
  }
}

}  // namespace
}  // namespace projmark::assets
