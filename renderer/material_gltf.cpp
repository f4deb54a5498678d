#include "renderer/material_gltf.h"

#include <atomic>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <memory>
#include <mutex>
#include <sstream>
#include <vector>

#include <unistd.h>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/texture.h>

#include "core/error.h"
#include "core/limits.h"
#include "core/png_chunks.h"

// tinygltf's implementation is compiled once, in assets/tools/tinygltf_impl.cpp.
#include <tiny_gltf.h>

namespace projmark {

namespace {

bool ignoreImage(tinygltf::Image*, const int, std::string*, std::string*, int, int,
                 const unsigned char*, int, void*) {
  return true;
}

// Every thread its own texture system and tile cache: one shared by the
// render's threads made the textured plate 8.9x the untextured render's
// time on two threads (OIIO's tile-cache locks and reference counts),
// against 4.6x on one. Each thread caches its own tiles.
//
// They are never destroyed: OpenImageIO 2.4's TextureSystem::destroy frees
// the object with the wrong size (AddressSanitizer: new-delete-type-mismatch
// inside libOpenImageIO). A thread that ends hands its texture system to the
// next thread that starts (the pool below, never freed, so the few left at
// exit stay reachable), so their number is the most threads alive at once.
std::mutex& poolMutex() {
  static std::mutex m;
  return m;
}
std::vector<OIIO::TextureSystem*>& pool() {
  static auto* p = new std::vector<OIIO::TextureSystem*>;  // never freed: see above
  return *p;
}

struct ThreadTextures {
  OIIO::TextureSystem* ts = nullptr;
  OIIO::TextureSystem::Perthread* info = nullptr;
  // The handle of each surface's combined texture (GltfSurface::id_) this
  // thread has looked up.
  std::vector<std::pair<std::uint64_t, OIIO::TextureSystem::TextureHandle*>> handles;
  ThreadTextures() {
    {
      std::lock_guard<std::mutex> lock(poolMutex());
      if (!pool().empty()) {
        ts = pool().back();
        pool().pop_back();
      }
    }
    if (!ts) {
      ts = OIIO::TextureSystem::create(false);
      ts->attribute("max_memory_MB", 256.0f);
      // All 11 channels in one tile: above OIIO's default of 6 each lookup's
      // channels came from tiles of their own and 97% of lookups missed the
      // per-thread micro-cache (7.8% now; the render took half the time).
      ts->attribute("max_tile_channels", GltfSurface::kChannels);
    }
    info = ts->get_perthread_info();
  }
  ~ThreadTextures() {
    std::lock_guard<std::mutex> lock(poolMutex());
    pool().push_back(ts);
  }
};

ThreadTextures& threadTextures() {
  thread_local ThreadTextures t;
  return t;
}

std::atomic<std::uint64_t> nextSurfaceId{1};

}  // namespace

GltfPbrParams loadGltfPbr(const std::filesystem::path& file) {
  std::optional<GltfPbrParams> p = findGltfPbr(file);
  if (!p)
    throwInputError(file.string(), "/materials",
                    "material \"gltf\": the file's primitives have no material");
  return *p;
}

std::optional<GltfPbrParams> findGltfPbr(const std::filesystem::path& file) try {
  const std::string name = file.string();
  if (!std::filesystem::exists(file)) throwInputError(name, "", "glTF file does not exist");
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(&ignoreImage, nullptr);
  tinygltf::Model model;
  std::string err, warn;
  const bool ok = file.extension() == ".glb" ? loader.LoadBinaryFromFile(&model, &err, &warn, name)
                                             : loader.LoadASCIIFromFile(&model, &err, &warn, name);
  if (!ok) throwInputError(name, "", "cannot load glTF: " + err);
  int index = -1;
  for (const auto& mesh : model.meshes) {
    for (const auto& prim : mesh.primitives)
      if (prim.material >= 0) {
        index = prim.material;
        break;
      }
    if (index >= 0) break;
  }
  if (index < 0 || index >= int(model.materials.size())) return std::nullopt;
  const tinygltf::Material& m = model.materials[std::size_t(index)];
  const std::string where = "/materials/" + std::to_string(index);
  const std::filesystem::path dir = file.parent_path();
  auto texturePath = [&](int texture, int texCoord, const std::string& field) {
    std::filesystem::path none;
    if (texture < 0) return none;
    if (texture >= int(model.textures.size()))
      throwInputError(name, where + "/" + field, "texture index out of range");
    if (texCoord != 0)
      throwInputError(name, where + "/" + field, "expected texCoord 0 (TEXCOORD_0)");
    const int source = model.textures[std::size_t(texture)].source;
    if (source < 0 || source >= int(model.images.size()))
      throwInputError(name, where + "/" + field, "texture without an image");
    const tinygltf::Image& img = model.images[std::size_t(source)];
    if (img.bufferView >= 0 || img.uri.empty() || img.uri.rfind("data:", 0) == 0)
      throwInputError(name, where + "/" + field,
                      "expected an image file (a uri), not embedded data");
    return dir / img.uri;
  };
  GltfPbrParams p;
  p.name = m.name;
  const auto& pbr = m.pbrMetallicRoughness;
  for (int c = 0; c < 3 && c < int(pbr.baseColorFactor.size()); ++c)
    p.baseColorFactor[std::size_t(c)] = pbr.baseColorFactor[std::size_t(c)];
  p.metallicFactor = pbr.metallicFactor;
  p.roughnessFactor = pbr.roughnessFactor;
  p.baseColorTexture = texturePath(pbr.baseColorTexture.index, pbr.baseColorTexture.texCoord,
                                   "pbrMetallicRoughness/baseColorTexture");
  p.metallicRoughnessTexture =
      texturePath(pbr.metallicRoughnessTexture.index, pbr.metallicRoughnessTexture.texCoord,
                  "pbrMetallicRoughness/metallicRoughnessTexture");
  p.normalTexture = texturePath(m.normalTexture.index, m.normalTexture.texCoord, "normalTexture");
  p.normalScale = m.normalTexture.scale;
  if (auto ext = m.extensions.find("KHR_materials_anisotropy"); ext != m.extensions.end()) {
    const tinygltf::Value& a = ext->second;
    if (a.Has("anisotropyStrength"))
      p.anisotropyStrength = a.Get("anisotropyStrength").GetNumberAsDouble();
    if (a.Has("anisotropyRotation"))
      p.anisotropyRotation = a.Get("anisotropyRotation").GetNumberAsDouble();
    if (a.Has("anisotropyTexture")) {
      const tinygltf::Value& t = a.Get("anisotropyTexture");
      const int texCoord = t.Has("texCoord") ? t.Get("texCoord").GetNumberAsInt() : 0;
      p.anisotropyTexture = texturePath(t.Get("index").GetNumberAsInt(), texCoord,
                                        "extensions/KHR_materials_anisotropy/anisotropyTexture");
    }
  }
  auto unitRange = [&](double v, const std::string& field) {
    if (!(v >= 0 && v <= 1))
      throwInputError(name, where + "/" + field, "expected a value in [0, 1]");
  };
  for (int c = 0; c < 3; ++c)
    unitRange(p.baseColorFactor[std::size_t(c)], "pbrMetallicRoughness/baseColorFactor");
  unitRange(p.metallicFactor, "pbrMetallicRoughness/metallicFactor");
  unitRange(p.roughnessFactor, "pbrMetallicRoughness/roughnessFactor");
  unitRange(p.anisotropyStrength, "extensions/KHR_materials_anisotropy/anisotropyStrength");
  return p;
} catch (const std::out_of_range& e) {
  throwInputError(file.string(), "", std::string("index out of range: ") + e.what());
}

namespace {

// Channels of the combined texture: base colour (linear RGB), roughness,
// metallic, normal (RGB as stored), anisotropy (RGB as stored).
enum Channel {
  kBaseR,
  kBaseG,
  kBaseB,
  kRough,
  kMetal,
  kNormX,
  kNormY,
  kNormZ,
  kAnisoX,
  kAnisoY,
  kAnisoS
};
// Where a material has no texture: the value that leaves its factor as it is.
constexpr float kNeutral[GltfSurface::kChannels] = {1, 1, 1, 1, 1, 0.5f, 0.5f, 1, 1, 0.5f, 1};

// OpenEXR 3.1 sizes header buffers by what the file claims before reading
// them: a 600-byte file claiming a 1.7 GB string attribute allocated that
// much (found by fuzz_texture). An OpenEXR file's headers are walked here
// first (name, type, int32 size, value; an empty name ends a header, an
// empty header ends a multi-part file's list): every value must fit in the
// file; a value OpenEXR reads by its type rather than by the size (fixed-size
// types, chlist, preview, stringvector) must have the size its content takes,
// or OpenEXR would read on from another offset than this walk; dataWindow's
// pixels are held to texture_pixels.
void checkExrHeaders(const std::filesystem::path& f) {
  std::ifstream in(f, std::ios::binary);
  unsigned char magic[8];
  if (!in.read(reinterpret_cast<char*>(magic), 8)) return;
  if (magic[0] != 0x76 || magic[1] != 0x2f || magic[2] != 0x31 || magic[3] != 0x01) return;
  const bool multipart = magic[5] & 0x10;  // version flags, bit 12
  const std::uintmax_t fileSize = std::filesystem::file_size(f);
  auto fail = [&](const std::string& why) {
    throwInputError(f.string(), "", "OpenEXR header: " + why);
  };
  auto u32 = [](const unsigned char* b) {
    return std::uint32_t(b[0]) | std::uint32_t(b[1]) << 8 | std::uint32_t(b[2]) << 16 |
           std::uint32_t(b[3]) << 24;
  };
  // Names as OpenEXR reads them: 31 bytes at most, 255 with the long-names
  // flag (version bit 10); a longer one would put its reader off this walk.
  const std::size_t maxName = magic[5] & 0x04 ? 255 : 31;
  const std::string maxNameText = std::to_string(maxName) + " bytes";
  auto readString = [&](std::string& out) {
    out.clear();
    for (char c; in.get(c);) {
      if (c == 0) return true;
      if (out.size() == maxName) fail("a name longer than " + maxNameText);
      out += c;
    }
    return false;
  };
  // The bytes OpenEXR 3.1 reads for a value of a fixed-size type.
  static const std::pair<const char*, std::uint32_t> kFixed[] = {{"box2i", 16},
                                                                 {"box2f", 16},
                                                                 {"chromaticities", 32},
                                                                 {"compression", 1},
                                                                 {"deepImageState", 1},
                                                                 {"double", 8},
                                                                 {"envmap", 1},
                                                                 {"float", 4},
                                                                 {"int", 4},
                                                                 {"keycode", 28},
                                                                 {"lineOrder", 1},
                                                                 {"m33f", 36},
                                                                 {"m33d", 72},
                                                                 {"m44f", 64},
                                                                 {"m44d", 128},
                                                                 {"rational", 8},
                                                                 {"tiledesc", 9},
                                                                 {"timecode", 8},
                                                                 {"v2i", 8},
                                                                 {"v2f", 8},
                                                                 {"v2d", 16},
                                                                 {"v3i", 12},
                                                                 {"v3f", 12},
                                                                 {"v3d", 24}};
  std::string name, type;
  std::vector<unsigned char> value;
  for (;;) {
    if (!readString(name)) fail("truncated");
    if (name.empty()) return;  // the empty header ending a multi-part list (or no attribute)
    do {
      if (!readString(type)) fail("truncated");
      unsigned char sz[4];
      if (!in.read(reinterpret_cast<char*>(sz), 4)) fail("truncated");
      const std::uint32_t size = u32(sz);
      const std::uintmax_t pos = std::uintmax_t(in.tellg());
      const std::string what = "attribute '" + name + "' (" + type + ")";
      if (size > fileSize - pos)
        fail(what + " claims " + std::to_string(size) + " bytes, more than the " +
             std::to_string(fileSize) + "-byte file holds");
      value.resize(size);
      if (!in.read(reinterpret_cast<char*>(value.data()), std::streamsize(size))) fail("truncated");
      std::uintmax_t expected = size;
      for (const auto& [t, n] : kFixed)
        if (type == t) expected = n;
      if (type == "chlist") {  // entries: name, 16 bytes; an empty name ends the list
        std::size_t k = 0;
        for (;;) {
          if (k >= size) fail(what + ": unterminated channel list");
          if (value[k] == 0) break;
          const std::size_t begin = k;
          while (k < size && value[k] != 0) ++k;
          if (k - begin > maxName) fail(what + ": a channel name longer than " + maxNameText);
          // pixel type (int32), pLinear, 3 reserved bytes, x and y sampling
          // (int32): OpenImageIO 2.4 aborts on a pixel type it does not know.
          if (k + 17 <= size) {
            const std::uint32_t pixelType = u32(&value[k + 1]);
            const std::string channel(value.begin() + std::ptrdiff_t(begin),
                                      value.begin() + std::ptrdiff_t(k));
            if (pixelType > 2)
              fail(what + ": channel '" + channel + "' has pixel type " +
                   std::to_string(pixelType) + ", expected 0 (uint), 1 (half) or 2 (float)");
            const auto xs = std::int32_t(u32(&value[k + 9])),
                       ys = std::int32_t(u32(&value[k + 13]));
            if (xs < 1 || ys < 1)
              fail(what + ": channel '" + channel + "' has sampling " + std::to_string(xs) + " x " +
                   std::to_string(ys) + ", expected >= 1");
          }
          k += 1 + 16;
        }
        expected = k + 1;
      } else if (type == "preview") {  // width, height, 4 bytes a pixel
        if (size < 8) fail(what + ": truncated preview");
        expected = 8 + 4 * std::uintmax_t(u32(&value[0])) * u32(&value[4]);
      } else if (type == "stringvector") {  // (int32 length, bytes)...
        std::uintmax_t k = 0;
        while (k + 4 <= size) k += 4 + std::uintmax_t(u32(&value[k]));
        if (k != size) fail(what + ": a string longer than the attribute");
      } else if (type == "idmanifest") {
        fail(what + ": ID manifests are not read in textures");
      }
      if (expected != size)
        fail(what + " has " + std::to_string(size) + " bytes, its content " +
             std::to_string(expected));
      if (name == "dataWindow" && type == "box2i") {
        const double w = double(std::int32_t(u32(&value[8]))) - std::int32_t(u32(&value[0])) + 1;
        const double h = double(std::int32_t(u32(&value[12]))) - std::int32_t(u32(&value[4])) + 1;
        checkLimit(Limit::TexturePixels, w * h, f.string(), "dataWindow", "texture width x height");
      }
      if (!readString(name)) fail("truncated");
    } while (!name.empty());
    if (!multipart) return;
  }
}

// OpenImageIO 2.4's JPEG reader parses the metadata segments it saves
// without holding them to their lengths: strcmp on unterminated bytes,
// `length - 6` (Exif) and `length - 14` (ICC) underflows, an IPTC size read
// from the bytes (a heap over-read past a saved segment, found by
// fuzz_texture). A texture needs none of that metadata, so the reader gets a
// copy without the segments it would parse (APP1 Exif/XMP, APP2 ICC, APP13
// IPTC, COM) through a memory proxy; JFIF, Adobe's APP14 (which selects the
// colour transform), the tables and the frame are kept. The walk stops at
// the first scan: libjpeg hands the reader only the markers before it. A
// segment that claims more bytes than the file holds, or bytes where a
// marker belongs, is refused here rather than left to the decoder's
// resynchronisation.
std::vector<unsigned char> jpegWithoutMetadata(const std::filesystem::path& f,
                                               const std::vector<unsigned char>& in) {
  auto fail = [&](std::size_t at, const std::string& why) {
    throwInputError(f.string(), "", "JPEG at byte " + std::to_string(at) + ": " + why);
  };
  std::vector<unsigned char> out(in.begin(), in.begin() + 2);  // SOI
  std::size_t i = 2;
  for (;;) {
    if (i >= in.size()) fail(i, "the file ends before the image data (no SOS segment)");
    if (in[i] != 0xff) fail(i, "expected a marker (0xFF), got " + std::to_string(in[i]));
    const std::size_t start = i;
    while (i < in.size() && in[i] == 0xff) ++i;  // fill bytes
    if (i >= in.size()) fail(start, "the file ends inside a marker");
    const unsigned m = in[i++];
    if (m == 0x01 || (m >= 0xd0 && m <= 0xd8)) {  // TEM, RSTn, SOI: no length
      out.insert(out.end(), {0xff, static_cast<unsigned char>(m)});
      continue;
    }
    if (m == 0xd9) fail(start, "end of image before the image data");
    if (i + 2 > in.size()) fail(start, "the file ends inside a segment's length");
    const std::size_t length = std::size_t(in[i]) << 8 | in[i + 1];
    if (length < 2) fail(start, "segment length " + std::to_string(length) + ", expected >= 2");
    if (i + length > in.size())
      fail(start, "a segment claims " + std::to_string(length) + " bytes, the " +
                      std::to_string(in.size()) + "-byte file ends " +
                      std::to_string(in.size() - i) + " bytes after it starts");
    if (m == 0xda) {  // the first scan: the rest is the decoder's
      out.insert(out.end(), in.begin() + std::ptrdiff_t(start), in.end());
      return out;
    }
    if (m != 0xe1 && m != 0xe2 && m != 0xed && m != 0xfe)
      out.insert(out.end(), in.begin() + std::ptrdiff_t(start),
                 in.begin() + std::ptrdiff_t(i + length));
    i += length;
  }
}

OIIO::ImageBuf readImage(const std::filesystem::path& f) {
  if (!std::filesystem::exists(f)) throwInputError(f.string(), "", "texture file does not exist");
  checkExrHeaders(f);
  // libpng allocates what a chunk declares before reading it (core/png_chunks.h).
  if (const std::string problem = pngFileChunkProblem(f); !problem.empty())
    throwInputError(f.string(), "", problem);
  // A JPEG by its content, whatever its name: OpenImageIO tries the other
  // readers when the one its extension names refuses the bytes.
  std::vector<unsigned char> jpeg;
  {
    std::ifstream in(f, std::ios::binary);
    unsigned char magic[3] = {0, 0, 0};
    if (in.read(reinterpret_cast<char*>(magic), 3) && magic[0] == 0xff && magic[1] == 0xd8 &&
        magic[2] == 0xff) {
      in.seekg(0);
      const std::vector<unsigned char> bytes{std::istreambuf_iterator<char>(in),
                                             std::istreambuf_iterator<char>()};
      jpeg = jpegWithoutMetadata(f, bytes);
    }
  }
  // An ImageInput, not an ImageBuf: an ImageBuf reads through the shared
  // ImageCache, which kept every source's tiles after they were copied into
  // the combined texture (up to its 1 GiB; the texture fuzzer ran out of
  // memory on them).
  OIIO::Filesystem::IOMemReader proxy(jpeg.data(), jpeg.size());
  // With the proxy the name only picks the reader.
  std::unique_ptr<OIIO::ImageInput> in =
      jpeg.empty() ? OIIO::ImageInput::open(f.string())
                   : OIIO::ImageInput::open(f.string() + ".jpg", nullptr, &proxy);
  if (!in) throwInputError(f.string(), "", "cannot read the texture: " + OIIO::geterror());
  // The header first: a file claiming 10^5 x 10^5 pixels is refused before
  // its pixels (and the combined texture's 11 floats per pixel) are allocated.
  const OIIO::ImageSpec& header = in->spec();
  if (header.width <= 0 || header.height <= 0)
    throwInputError(f.string(), "",
                    "cannot read the texture: " + std::to_string(header.width) + " x " +
                        std::to_string(header.height) + " px");
  if (header.depth > 1 || header.deep)
    throwInputError(f.string(), "",
                    "expected a 2D texture image, got " +
                        (header.deep ? std::string("a deep image")
                                     : "a volume of depth " + std::to_string(header.depth)));
  checkLimit(Limit::TexturePixels, double(header.width) * header.height, f.string(), "",
             "texture width x height");
  // At most the first four channels (the material reads three): a TIFF may
  // claim up to OIIO's 1,024, which at the limit's 4096^2 px would be 64 GiB
  // of floats.
  const int channels = std::min(header.nchannels, 4);
  if (channels <= 0) throwInputError(f.string(), "", "cannot read the texture: no channels");
  // The texture is the data window's pixels, from (0, 0).
  OIIO::ImageBuf b(OIIO::ImageSpec(header.width, header.height, channels, OIIO::TypeDesc::FLOAT));
  if (!in->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, b.localpixels()))
    throwInputError(f.string(), "", "cannot read the texture: " + in->geterror());
  return b;
}

// The combined texture's file in the cache directory: named by a hash of
// the sources' paths, sizes and modification times.
std::filesystem::path combinedPath(const GltfPbrParams& p) {
  std::ostringstream key;
  key << "projmark-gltf-texture-v1";
  for (const std::filesystem::path* f :
       {&p.baseColorTexture, &p.metallicRoughnessTexture, &p.normalTexture, &p.anisotropyTexture}) {
    key << '|' << f->string();
    if (!f->empty() && std::filesystem::exists(*f))
      key << ':' << std::filesystem::file_size(*f) << ':'
          << std::filesystem::last_write_time(*f).time_since_epoch().count();
  }
  char name[32];
  std::snprintf(name, sizeof name, "%016zx.tif", std::hash<std::string>{}(key.str()));
  return std::filesystem::temp_directory_path() / "projmark-textures" / name;
}

// Builds the combined texture (see material_gltf.h) unless the cache has it.
void buildCombined(const GltfPbrParams& p, const std::filesystem::path& out) {
  if (std::filesystem::exists(out)) return;
  const std::filesystem::path* files[4] = {&p.baseColorTexture, &p.metallicRoughnessTexture,
                                           &p.normalTexture, &p.anisotropyTexture};
  OIIO::ImageBuf img[4];
  int w = 0, h = 0;
  for (int k = 0; k < 4; ++k) {
    if (files[k]->empty()) continue;
    img[k] = readImage(*files[k]);
    w = std::max(w, img[k].spec().width);
    h = std::max(h, img[k].spec().height);
  }
  std::vector<float> data(std::size_t(w) * h * GltfSurface::kChannels);
  std::vector<float> px;
  for (int k = 0; k < 4; ++k) {
    const int first = k == 0 ? kBaseR : k == 1 ? kRough : k == 2 ? kNormX : kAnisoX;
    const int count = k == 1 ? 2 : 3;
    if (files[k]->empty()) {
      for (std::size_t i = 0; i < std::size_t(w) * h; ++i)
        for (int c = 0; c < count; ++c)
          data[i * GltfSurface::kChannels + first + c] = kNeutral[first + c];
      continue;
    }
    OIIO::ImageBuf src = img[k];
    if (src.spec().width != w || src.spec().height != h) {
      src = OIIO::ImageBufAlgo::resize(img[k], "", 0.0f,
                                       OIIO::ROI(0, w, 0, h, 0, 1, 0, img[k].nchannels()));
      if (src.has_error())
        throwInputError(files[k]->string(), "", "cannot resize: " + src.geterror());
    }
    const int nch = src.nchannels();
    px.resize(std::size_t(w) * h * nch);
    src.get_pixels(OIIO::ROI(0, w, 0, h, 0, 1, 0, nch), OIIO::TypeDesc::FLOAT, px.data());
    for (std::size_t i = 0; i < std::size_t(w) * h; ++i) {
      const float* in = &px[i * nch];
      float* o = &data[i * GltfSurface::kChannels];
      if (k == 0) {
        for (int c = 0; c < 3; ++c)
          o[kBaseR + c] =
              float(srgbToLinear(std::clamp(double(in[std::min(c, nch - 1)]), 0.0, 1.0)));
      } else if (k == 1) {  // glTF: G roughness, B metallic
        o[kRough] = in[std::min(1, nch - 1)];
        o[kMetal] = in[std::min(2, nch - 1)];
      } else {
        for (int c = 0; c < 3; ++c) o[first + c] = in[std::min(c, nch - 1)];
      }
    }
  }
  OIIO::ImageSpec spec(w, h, GltfSurface::kChannels, OIIO::TypeDesc::FLOAT);
  OIIO::ImageBuf combined(spec, data.data());
  OIIO::ImageSpec config;
  config.tile_width = config.tile_height = 64;
  config.tile_depth = 1;
  config.set_format(OIIO::TypeDesc::UINT16);
  config.attribute("maketx:filtername", "box");
  config.attribute("maketx:fileformatname", "tiff");
  config.attribute("maketx:constant_color_detect", 0);
  config.attribute("maketx:monochrome_detect", 0);
  config.attribute("maketx:opaque_detect", 0);
  std::filesystem::create_directories(out.parent_path());
  // Written beside, then renamed: another process may build the same file.
  static std::atomic<int> serial{0};
  const std::filesystem::path tmp =
      out.string() + "." + std::to_string(getpid()) + "." + std::to_string(serial++) + ".tif";
  std::ostringstream log;
  if (!OIIO::ImageBufAlgo::make_texture(OIIO::ImageBufAlgo::MakeTxTexture, combined, tmp.string(),
                                        config, &log)) {
    std::filesystem::remove(tmp);
    throwInputError(out.string(), "",
                    "cannot write the combined texture: " + log.str() + OIIO::geterror());
  }
  std::filesystem::rename(tmp, out);
}

}  // namespace

GltfSurface::GltfSurface(const GltfPbrParams& params) : p_(params), id_(nextSurfaceId++) {
  if (!p_.hasTextures()) return;
  combined_ = combinedPath(p_);
  buildCombined(p_, combined_);
  ThreadTextures& t = threadTextures();
  OIIO::TextureSystem::TextureHandle* h =
      t.ts->get_texture_handle(OIIO::ustring(combined_.string()));
  if (!h || !t.ts->imagespec(h, t.info))
    throwInputError(combined_.string(), "",
                    "cannot read the combined texture: " + t.ts->geterror());
}

GltfSurface::~GltfSurface() = default;

std::array<float, GltfSurface::kChannels> GltfSurface::filteredChannels(
    const Eigen::Vector2d& uv, const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
  std::array<float, kChannels> out;
  std::copy(std::begin(kNeutral), std::end(kNeutral), out.begin());
  if (combined_.empty()) return out;
  ThreadTextures& t = threadTextures();
  OIIO::TextureSystem::TextureHandle* h = nullptr;
  for (const auto& [key, handle] : t.handles)
    if (key == id_) h = handle;
  if (!h) {
    h = t.ts->get_texture_handle(OIIO::ustring(combined_.string()));
    t.handles.emplace_back(id_, h);
  }
  OIIO::TextureOpt opt;
  opt.swrap = opt.twrap = OIIO::TextureOpt::WrapPeriodic;
  // Trilinear, not anisotropic: aniso's extra probes made the textured
  // plate's render 24% slower (measured with the four images as separate
  // textures); the level follows the footprint's longer axis, so grazing
  // views blur across it.
  opt.mipmode = OIIO::TextureOpt::MipModeTrilinear;
  // Bilinear: OIIO's bicubic is a smoothing B-spline even when magnifying.
  opt.interpmode = OIIO::TextureOpt::InterpBilinear;
  // OIIO's t runs down the image like glTF's v.
  if (!t.ts->texture(h, t.info, opt, float(uv.x()), float(uv.y()), float(a.x()), float(a.y()),
                     float(b.x()), float(b.y()), kChannels, out.data()))
    std::copy(std::begin(kNeutral), std::end(kNeutral), out.begin());
  return out;
}

GltfTexel GltfSurface::lookup(const Eigen::Vector2d& uv, const Eigen::Vector2d& duvA,
                              const Eigen::Vector2d& duvB) const {
  const std::array<float, kChannels> v = filteredChannels(uv, duvA, duvB);
  GltfTexel t;
  const auto& f = p_.baseColorFactor;
  t.base = 0.2126 * f[0] * v[kBaseR] + 0.7152 * f[1] * v[kBaseG] + 0.0722 * f[2] * v[kBaseB];
  t.metallic = p_.metallicFactor * std::clamp(double(v[kMetal]), 0.0, 1.0);
  t.roughness = p_.roughnessFactor * std::clamp(double(v[kRough]), 0.0, 1.0);
  if (!p_.normalTexture.empty()) {
    Eigen::Vector3d n((2.0 * v[kNormX] - 1.0) * p_.normalScale,
                      (2.0 * v[kNormY] - 1.0) * p_.normalScale, 2.0 * v[kNormZ] - 1.0);
    const double len2 = n.squaredNorm();
    if (n.z() > 0 && len2 > 0) t.normal = n / std::sqrt(len2);
  }
  Eigen::Vector2d dir(1, 0);
  t.anisotropy = p_.anisotropyStrength;
  if (!p_.anisotropyTexture.empty()) {
    const Eigen::Vector2d d(2.0 * v[kAnisoX] - 1.0, 2.0 * v[kAnisoY] - 1.0);
    if (d.squaredNorm() > 0) dir = d.normalized();
    t.anisotropy *= std::clamp(double(v[kAnisoS]), 0.0, 1.0);
  }
  const double c = std::cos(p_.anisotropyRotation), s = std::sin(p_.anisotropyRotation);
  t.anisotropyDir = {c * dir.x() - s * dir.y(), s * dir.x() + c * dir.y()};
  return t;
}

}  // namespace projmark
