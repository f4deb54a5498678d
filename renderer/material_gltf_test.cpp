// glTF materials: the asset writer's textured parts round-trip through
// tinygltf and the renderer's loader, OpenImageIO's filtered lookups
// conserve the texel mean, and a flat normal map leaves the render as it is.
#include "renderer/material_gltf.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>

#include <OpenImageIO/imagebuf.h>
#include <tiny_gltf.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "assets/tools/parts.h"
#include "assets/tools/sheet_textures.h"
#include "core/error.h"
#include "core/limits.h"
#include "core/rng.h"
#include "renderer/mesh.h"
#include "renderer/render.h"
#include "renderer/test_scenes.h"

namespace projmark {
namespace {

namespace fs = std::filesystem;

fs::path outDir(const std::string& name) {
  const fs::path d = fs::path(PROJMARK_TEST_OUTPUT_DIR) / "gltf_material" / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A GltfSurface of `p` must be refused with an InputError naming `file`
// and containing `message`.
void expectRefused(const GltfPbrParams& p, const fs::path& file, const std::string& message) {
  try {
    GltfSurface s(p);
    ADD_FAILURE() << "no error for " << file;
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(file.string()), std::string::npos) << m;
    EXPECT_NE(m.find(message), std::string::npos) << m;
  }
}

assets::SheetTextureSpec smallSpec() {
  assets::SheetTextureSpec s;
  s.sizePx = 128;
  s.texelMm = 1.0;
  s.spangleMm = 8;
  return s;
}

TEST(GltfMaterial, TexturedPartRoundTripsThroughTheWriterAndLoaders) {
  const fs::path dir = outDir("roundtrip");
  const assets::SheetTextureSpec spec = smallSpec();
  const assets::SheetTextures tex = assets::makeSheetTextures(spec);
  assets::PartAsset plate = assets::makePlate();
  plate.name = "plate_tex";
  const fs::path file = assets::writeTexturedPartGltf(plate, tex, spec, dir);

  // A plain tinygltf load: no errors or warnings, the extension declared.
  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string err, warn;
  ASSERT_TRUE(loader.LoadASCIIFromFile(&model, &err, &warn, file.string())) << err;
  EXPECT_TRUE(warn.empty()) << warn;
  ASSERT_EQ(model.extensionsUsed.size(), 1u);
  EXPECT_EQ(model.extensionsUsed[0], "KHR_materials_anisotropy");
  EXPECT_EQ(model.images.size(), 4u);

  const GltfPbrParams p = loadGltfPbr(file);
  EXPECT_EQ(p.baseColorTexture, dir / "plate_tex_basecolor.png");
  EXPECT_EQ(p.metallicRoughnessTexture, dir / "plate_tex_metalrough.png");
  EXPECT_EQ(p.normalTexture, dir / "plate_tex_normal.png");
  EXPECT_EQ(p.anisotropyTexture, dir / "plate_tex_anisotropy.png");
  EXPECT_EQ(p.metallicFactor, 1.0);
  EXPECT_EQ(p.roughnessFactor, 1.0);
  EXPECT_EQ(p.anisotropyStrength, 1.0);
  // The images are the generator's, texel for texel.
  cv::Mat back = cv::imread(p.normalTexture.string(), cv::IMREAD_COLOR);
  cv::cvtColor(back, back, cv::COLOR_BGR2RGB);
  EXPECT_EQ(cv::norm(back, tex.normal, cv::NORM_INF), 0.0);

  // UVs: the planar map u = x / tile, v = -y / tile; tangents along +u (+x),
  // the bitangent up the image (+y) on the front face.
  const TriangleMesh m = loadGltfMesh(file);
  ASSERT_EQ(m.uvs.size(), m.positions.size());
  ASSERT_EQ(m.tangents.size(), m.positions.size());
  int front = 0;
  for (std::size_t i = 0; i < m.positions.size(); ++i) {
    EXPECT_NEAR(m.uvs[i].x(), m.positions[i].x() / spec.tileM(), 1e-5);
    EXPECT_NEAR(m.uvs[i].y(), -m.positions[i].y() / spec.tileM(), 1e-5);
    if (m.normals[i].z() > 0.99f) {
      ++front;
      EXPECT_NEAR(m.tangents[i].x(), 1.0f, 1e-4) << i;
      const Eigen::Vector3f b = m.tangents[i].w() * m.normals[i].cross(m.tangents[i].head<3>());
      EXPECT_NEAR(b.y(), 1.0f, 1e-4) << i;
    }
  }
  EXPECT_GT(front, 100);
}

TEST(GltfMaterial, MissingTextureIsAnInputErrorNamingTheFile) {
  GltfPbrParams p;
  p.normalTexture = "/nonexistent/normal.png";
  try {
    GltfSurface s(p);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/normal.png"), std::string::npos) << e.what();
  }
}

TEST(GltfMaterial, TextureOverThePixelLimitIsRefusedBeforeItsPixelsAreRead) {
  const fs::path dir = outDir("limit");
  const fs::path file = dir / "wide.png";
  ASSERT_TRUE(cv::imwrite(file.string(), cv::Mat(32, 64, CV_8UC3, cv::Scalar(10, 20, 30))));
  GltfPbrParams p;
  p.baseColorTexture = file;
  setLimitOverride(Limit::TexturePixels, 2047);  // 64 x 32 = 2048 px
  try {
    GltfSurface s(p);
    ADD_FAILURE() << "no error";
  } catch (const LimitError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(file.string()), std::string::npos) << m;
    EXPECT_NE(m.find("2048 px exceeds the texture_pixels limit of 2047 px"), std::string::npos)
        << m;
    EXPECT_NE(m.find("PROJMARK_MAX_TEXTURE_PIXELS"), std::string::npos) << m;
  }
  setLimitOverride(Limit::TexturePixels, 2048);
  EXPECT_NO_THROW(GltfSurface{p});
  setLimitOverride(Limit::TexturePixels, -1);
}

// A TIFF may claim up to OIIO's 1,024 channels: only the first four are
// read (the material uses three), so a texture costs at most four floats a
// pixel; a deep image has no one value per texel and is refused.
TEST(GltfMaterial, TextureChannelsPastFourAreNotReadAndDeepImagesAreRefused) {
  const fs::path dir = outDir("channels");
  const fs::path wide = dir / "six.tif";
  OIIO::ImageBuf six(OIIO::ImageSpec(4, 4, 6, OIIO::TypeDesc::FLOAT));
  const float px[6] = {0.2f, 0.4f, 0.6f, 0.9f, 0.9f, 0.9f};
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) six.setpixel(x, y, px, 6);
  ASSERT_TRUE(six.write(wide.string())) << six.geterror();
  GltfPbrParams p;
  p.baseColorTexture = wide;
  const GltfSurface s(p);
  const auto v = s.filteredChannels({0.5, 0.5}, {1, 0}, {0, 1});
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(v[std::size_t(c)], srgbToLinear(px[c]), 1e-4) << c;

  const fs::path deepFile = dir / "deep.exr";
  OIIO::ImageSpec spec(2, 2, 2, OIIO::TypeDesc::FLOAT);
  spec.channelnames = {"R", "Z"};
  spec.z_channel = 1;
  spec.deep = true;
  OIIO::ImageBuf deep(spec);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 2; ++x) {
      deep.set_deep_samples(x, y, 0, 1);
      deep.set_deep_value(x, y, 0, 0, 0, 0.5f);
      deep.set_deep_value(x, y, 0, 1, 0, 1.0f);
    }
  ASSERT_TRUE(deep.write(deepFile.string())) << deep.geterror();
  p.baseColorTexture = deepFile;
  try {
    GltfSurface d(p);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(deepFile.string()), std::string::npos) << m;
    EXPECT_NE(m.find("expected a 2D texture image, got a deep image"), std::string::npos) << m;
  }
}

// OpenEXR 3.1 allocates what a header attribute claims before reading it:
// the header is walked first, a value larger than the file is refused, and
// dataWindow is held to texture_pixels before OpenImageIO opens the file.
TEST(GltfMaterial, ExrHeaderClaimsAreCheckedBeforeOpenExrReadsThem) {
  const fs::path dir = outDir("exr");
  const fs::path good = dir / "good.exr";
  OIIO::ImageBuf img(OIIO::ImageSpec(2, 2, 3, OIIO::TypeDesc::HALF));
  ASSERT_TRUE(img.write(good.string())) << img.geterror();
  GltfPbrParams p;
  p.baseColorTexture = good;
  // The limit first: once built, the combined texture is taken from the cache.
  setLimitOverride(Limit::TexturePixels, 3);
  EXPECT_THROW(GltfSurface{p}, LimitError);
  setLimitOverride(Limit::TexturePixels, -1);
  EXPECT_NO_THROW(GltfSurface{p});

  std::ifstream in(good, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string attr("dataWindow\0box2i\0", 17);
  const std::size_t at = bytes.find(attr);
  ASSERT_NE(at, std::string::npos);
  bytes.replace(at + attr.size(), 4, "\xff\xff\xff\x7f");  // claims 2^31 - 1 bytes
  const fs::path bad = dir / "bad.exr";
  std::ofstream(bad, std::ios::binary) << bytes;
  p.baseColorTexture = bad;
  expectRefused(p, bad, "attribute 'dataWindow' (box2i) claims 2147483647 bytes");

  // A channel of pixel type 3 (OpenImageIO 2.4 aborts on it).
  std::string typed((std::istreambuf_iterator<char>(std::ifstream(good, std::ios::binary).rdbuf())),
                    std::istreambuf_iterator<char>());
  const std::string channels("channels\0chlist\0", 16);
  const std::size_t list = typed.find(channels);
  ASSERT_NE(list, std::string::npos);
  const std::size_t first = list + channels.size() + 4;  // the first entry's name
  const std::size_t type = typed.find('\0', first) + 1;
  typed[type] = 3;
  const fs::path badType = dir / "bad_type.exr";
  std::ofstream(badType, std::ios::binary) << typed;
  p.baseColorTexture = badType;
  expectRefused(p, badType, "has pixel type 3, expected 0 (uint), 1 (half) or 2 (float)");
}

// OpenImageIO 2.4 parses a JPEG's Exif, XMP, ICC, IPTC and comment segments
// without holding them to their lengths (an IPTC record claiming 64 KiB read
// past its segment: fuzz/regressions/texture): the renderer reads a JPEG
// texture without them. The pixels are those of the same JPEG without the
// segments, whatever the file's extension, and a segment that claims more
// bytes than the file holds is refused with the file and the byte.
TEST(GltfMaterial, JpegTexturesAreReadWithoutTheirMetadataSegments) {
  const fs::path dir = outDir("jpeg");
  cv::Mat img(16, 16, CV_8UC3);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) img.at<cv::Vec3b>(y, x) = cv::Vec3b(16 * x, 16 * y, 128);
  std::vector<unsigned char> plain;
  ASSERT_TRUE(cv::imencode(".jpg", img, plain));
  auto segment = [](unsigned char marker, const std::string& data) {
    std::string s = {'\xff', char(marker), char((data.size() + 2) >> 8), char(data.size() + 2)};
    return s + data;
  };
  const std::string iptc = std::string(
                               "Photoshop 3.0\0"
                               "8BIM\x04\x04\0\0\0\0\xff\xff",
                               26) +
                           std::string(
                               "\x1c\x02\x05\xff\xff"
                               "ab",
                               7);  // a record past the segment
  const std::string meta = segment(0xe1, std::string("Exif\0\0", 6)) +
                           segment(0xe1, std::string("http://ns.adobe.com/xap/1.0/\0<x/>", 33)) +
                           segment(0xe2, std::string("ICC_PROFILE\0\x01", 13)) +
                           segment(0xed, iptc) + segment(0xfe, "a comment");
  const std::string head(plain.begin(), plain.begin() + 2), rest(plain.begin() + 2, plain.end());
  const fs::path reference = dir / "plain.jpg", tagged = dir / "tagged.jpg",
                 named = dir / "named.png";
  std::ofstream(reference, std::ios::binary) << head << rest;
  std::ofstream(tagged, std::ios::binary) << head << meta << rest;
  std::ofstream(named, std::ios::binary) << head << meta << rest;
  auto channels = [](const fs::path& f) {
    GltfPbrParams p;
    p.baseColorTexture = f;
    return GltfSurface(p).filteredChannels({0.3, 0.6}, {0.01, 0}, {0, 0.01});
  };
  const auto want = channels(reference);
  for (const fs::path& f : {tagged, named}) {
    const auto got = channels(f);
    for (int c = 0; c < 3; ++c) EXPECT_EQ(got[std::size_t(c)], want[std::size_t(c)]) << f << c;
  }

  const fs::path cut = dir / "cut.jpg";  // the COM segment claims 0x4000 bytes
  std::ofstream(cut, std::ios::binary)
      << head << segment(0xfe, "x").substr(0, 2) << "\x40" << '\0' << "x";
  GltfPbrParams p;
  p.baseColorTexture = cut;
  expectRefused(p, cut, "JPEG at byte 2: a segment claims 16384 bytes");
}

// libpng allocates what a chunk claims before reading it (a 351-byte PNG's
// tEXt chunk claimed 1.68 GB): the chunks are walked first, and one longer
// than the file is refused with the file, the chunk and the byte.
TEST(GltfMaterial, PngChunksLongerThanTheFileAreRefusedBeforeLibpngReadsThem) {
  const fs::path dir = outDir("png");
  std::vector<unsigned char> png;
  ASSERT_TRUE(cv::imencode(".png", cv::Mat(8, 8, CV_8UC1, cv::Scalar(90)), png));
  const fs::path good = dir / "good.png", bad = dir / "bad.png";
  std::ofstream(good, std::ios::binary)
      .write(reinterpret_cast<const char*>(png.data()), std::streamsize(png.size()));
  GltfPbrParams p;
  p.baseColorTexture = good;
  EXPECT_NO_THROW(GltfSurface{p});
  const std::size_t afterHeader = 8 + 12 + 13;  // signature, IHDR
  std::string bytes(png.begin(), png.end());
  bytes.insert(afterHeader, std::string("\x5e\x74\x45\x58tEXtab\0\0\0\0", 14));
  std::ofstream(bad, std::ios::binary) << bytes;
  p.baseColorTexture = bad;
  expectRefused(p, bad, "PNG chunk 'tEXt' at byte 33 declares 1584678232 bytes of data, but only");
}

// Filtering conserves the mean: a lookup whose footprint covers the whole
// tile returns the texel mean; lookups of a quarter-tile footprint at
// random points average to it; a point lookup at a texel centre returns
// the texel. Base colour is decoded from sRGB per texel before the MIP
// levels are built (box filter), so the means are of linear values; the
// combined texture holds 16 bits (steps of 1.5e-5, each of its 8 levels
// rounds once).
TEST(GltfMaterial, TextureFilteringConservesTheMean) {
  const fs::path dir = outDir("filter");
  const int n = 256;
  for (const bool deep : {true, false}) {
    cv::Mat img(n, n, CV_16UC3);
    Rng rng({42});
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const auto v = std::uint16_t(rng.below(65536));
        // Structure at every scale: noise plus a coarse gradient.
        img.at<cv::Vec3w>(y, x) = {v, std::uint16_t((x * 65535) / (n - 1)),
                                   std::uint16_t(v / 2 + 16384)};
      }
    if (!deep) img.convertTo(img, CV_8UC3, 1.0 / 257);
    const double full = deep ? 65535.0 : 255.0;
    const fs::path file = dir / (deep ? "t16.png" : "t8.png");
    ASSERT_TRUE(cv::imwrite(file.string(), img));  // written B, G, R: read back R, G, B
    cv::Mat rgb, lin;
    cv::cvtColor(img, rgb, cv::COLOR_BGR2RGB);
    rgb.convertTo(rgb, CV_64FC3, 1.0 / full);
    lin = rgb.clone();
    lin.forEach<cv::Vec3d>([](cv::Vec3d& p, const int*) {
      for (int c = 0; c < 3; ++c) p[c] = srgbToLinear(p[c]);
    });
    // The image as base colour (linear channels 0-2) and as metallic-
    // roughness (raw G, B in channels 3, 4).
    GltfPbrParams p;
    p.baseColorTexture = file;
    p.metallicRoughnessTexture = file;
    const GltfSurface s(p);
    const cv::Scalar meanLin = cv::mean(lin), meanRaw = cv::mean(rgb);
    auto expectMeans = [&](const std::array<float, GltfSurface::kChannels>& v, double tol) {
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(v[std::size_t(c)], meanLin[c], tol) << c << deep;
      EXPECT_NEAR(v[3], meanRaw[1], tol) << deep;
      EXPECT_NEAR(v[4], meanRaw[2], tol) << deep;
      // No normal map: the neutral 0.5 in 16 bits (never decoded).
      EXPECT_NEAR(v[5], 0.5, 1e-4);
    };
    expectMeans(s.filteredChannels({0.3, 0.7}, {1, 0}, {0, 1}), 1e-4);
    // Quarter-tile footprints on a regular 64 x 64 grid of points: the
    // filter's weights at every phase sum to one, so their mean is the mean.
    std::array<double, GltfSurface::kChannels> sum{};
    const int g = 64;
    for (int i = 0; i < g * g; ++i) {
      const auto v =
          s.filteredChannels({(i % g + 0.5) / g, (i / g + 0.5) / g}, {0.25, 0}, {0, 0.25});
      for (int c = 0; c < GltfSurface::kChannels; ++c)
        sum[std::size_t(c)] += v[std::size_t(c)] / (g * g);
    }
    std::array<float, GltfSurface::kChannels> avg;
    for (int c = 0; c < GltfSurface::kChannels; ++c)
      avg[std::size_t(c)] = float(sum[std::size_t(c)]);
    expectMeans(avg, 2e-4);
    for (int i = 0; i < 50; ++i) {
      const int x = int(rng.below(n)), y = int(rng.below(n));
      const auto v = s.filteredChannels({(x + 0.5) / n, (y + 0.5) / n}, {1e-6, 0}, {0, 1e-6});
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(v[std::size_t(c)], lin.at<cv::Vec3d>(y, x)[c], 1e-4) << x << " " << y;
      EXPECT_NEAR(v[3], rgb.at<cv::Vec3d>(y, x)[1], 1e-4) << x << " " << y;
    }
  }
}

// A 0.2 x 0.2 m textured square under a projector and a lamp.
Scene litSquare(const fs::path& gltf) {
  Scene s;
  Part part;
  part.name = "square";
  part.gltf = gltf;
  part.material = GltfMaterialRef{};
  s.parts.push_back(part);
  s.camera = testing::pinholeCamera({0.05, 0.03, 0.5}, {0, 0, 0}, 96, 96, 24);
  s.projectors.push_back(
      testing::uniformProjector(testing::lookAtTransform({0, 0, 0.8}, {0, 0, 0}), 1.0, 1.0, 0.0));
  s.dome.radiance = 0.05;
  return s;
}

// Writes a 0.2 m square sheet with the given normal map (RGB, one colour) and
// a rough metal base; returns the .gltf.
fs::path squareWithNormal(const fs::path& dir, const cv::Vec3w& normal, bool withNormalMap) {
  assets::PartAsset part = assets::makePlate();
  part.name = "square";
  assets::SheetTextures t;
  const int n = 64;
  t.baseColor = cv::Mat(n, n, CV_8UC3, cv::Scalar(200, 200, 200));
  t.metallicRoughness = cv::Mat(n, n, CV_8UC3, cv::Scalar(0, 100, 255));
  t.normal = cv::Mat(n, n, CV_16UC3, cv::Scalar(normal[0], normal[1], normal[2]));
  t.anisotropy = cv::Mat(n, n, CV_8UC3, cv::Scalar(128, 255, 0));
  assets::SheetTextureSpec spec;
  spec.sizePx = n;
  spec.texelMm = 2;
  const fs::path file = assets::writeTexturedPartGltf(part, t, spec, dir);
  if (!withNormalMap) {
    // The same material without its normalTexture.
    tinygltf::TinyGLTF io;
    tinygltf::Model model;
    std::string err, warn;
    EXPECT_TRUE(io.LoadASCIIFromFile(&model, &err, &warn, file.string())) << err;
    model.materials[0].normalTexture = tinygltf::NormalTextureInfo();
    EXPECT_TRUE(io.WriteGltfSceneToFile(&model, file.string(), false, false, true, false));
  }
  return file;
}

TEST(GltfMaterial, FlatNormalMapLeavesTheRenderUnchanged) {
  RenderSettings rs;
  rs.spp = 16;
  rs.threads = 2;
  const RenderResult none = render(litSquare(squareWithNormal(outDir("none"), {}, false)), rs);
  const RenderResult flat =
      render(litSquare(squareWithNormal(outDir("flat"), {32768, 32768, 65535}, true)), rs);
  // 10 degrees about the bitangent: the glTF encoding of (sin 10, 0, cos 10).
  const RenderResult tilted =
      render(litSquare(squareWithNormal(outDir("tilted"), {38457, 32768, 65037}, true)), rs);
  ASSERT_GT(cv::mean(none.radiance)[0], 0);
  // Compared in 8 x 8 pixel blocks: a changed normal changes the paths'
  // directions, so per pixel the Monte Carlo noise differs.
  auto blockDiff = [&](const cv::Mat& a) {
    cv::Mat ba, bn;
    cv::resize(a, ba, {12, 12}, 0, 0, cv::INTER_AREA);
    cv::resize(none.radiance, bn, {12, 12}, 0, 0, cv::INTER_AREA);
    return cv::norm(ba, bn, cv::NORM_L1) / cv::norm(bn, cv::NORM_L1);
  };
  const double dFlat = blockDiff(flat.radiance), dTilted = blockDiff(tilted.radiance);
  std::cout << "block difference: flat " << dFlat << ", tilted " << dTilted << "\n";
  // A 16-bit PNG (glTF allows it): 32768 is 0.5 + 1 / 131070, a tilt of
  // 0.002 deg (8-bit 128 would tilt it by 0.3 deg).
  EXPECT_LT(dFlat, 2e-3);
  EXPECT_GT(dTilted, 0.2);
}

}  // namespace
}  // namespace projmark
