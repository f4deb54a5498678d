#include "renderer/material_gltf.h"

#include <atomic>
#include <vector>

#include <OpenImageIO/texture.h>

#include "core/error.h"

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
// against 4.6x on one. Untiled PNGs are MIP-mapped when first read; each
// thread holds its own copy (a 512 x 512 RGB tile set is ~1 MB).
struct ThreadTextures {
  OIIO::TextureSystem* ts = nullptr;
  OIIO::TextureSystem::Perthread* info = nullptr;
  // The handles of the surfaces (GltfSurface::id()) this thread has looked up.
  std::vector<std::pair<std::uint64_t, std::array<OIIO::TextureSystem::TextureHandle*, 4>>> handles;
  ThreadTextures() {
    ts = OIIO::TextureSystem::create(false);
    ts->attribute("automip", 1);
    ts->attribute("max_memory_MB", 256.0f);
    info = ts->get_perthread_info();
  }
  ~ThreadTextures() { OIIO::TextureSystem::destroy(ts); }
};

ThreadTextures& threadTextures() {
  thread_local ThreadTextures t;
  return t;
}

std::atomic<std::uint64_t> nextSurfaceId{1};

}  // namespace

GltfPbrParams loadGltfPbr(const std::filesystem::path& file) try {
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
  if (index < 0 || index >= int(model.materials.size()))
    throwInputError(name, "/materials",
                    "material \"gltf\": the file's primitives have no material");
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

// This thread's handles of textures 0-3 (base colour, metallic-roughness,
// normal, anisotropy) of a surface; null for a texture it has not.
// `check`: InputError naming the file when one cannot be read.
const std::array<OIIO::TextureSystem::TextureHandle*, 4>& handlesOf(std::uint64_t id,
                                                                    const GltfPbrParams& p,
                                                                    bool check) {
  ThreadTextures& t = threadTextures();
  for (const auto& [key, h] : t.handles)
    if (key == id) return h;
  std::array<OIIO::TextureSystem::TextureHandle*, 4> h{};
  const std::filesystem::path* files[4] = {&p.baseColorTexture, &p.metallicRoughnessTexture,
                                           &p.normalTexture, &p.anisotropyTexture};
  for (int k = 0; k < 4; ++k) {
    const std::filesystem::path& f = *files[k];
    if (f.empty()) continue;
    if (check && !std::filesystem::exists(f))
      throwInputError(f.string(), "", "texture file does not exist");
    h[std::size_t(k)] = t.ts->get_texture_handle(OIIO::ustring(f.string()));
    const OIIO::ImageSpec* spec =
        h[std::size_t(k)] ? t.ts->imagespec(h[std::size_t(k)], t.info) : nullptr;
    if (check && !spec)
      throwInputError(f.string(), "", "cannot read the texture: " + t.ts->geterror());
  }
  t.handles.emplace_back(id, h);
  return t.handles.back().second;
}

}  // namespace

GltfSurface::GltfSurface(const GltfPbrParams& params) : p_(params), id_(nextSurfaceId++) {
  handlesOf(id_, p_, true);  // every file readable, or an InputError now
}

GltfSurface::~GltfSurface() = default;

namespace {

void lookupRaw(OIIO::TextureSystem::TextureHandle* h, const Eigen::Vector2d& uv,
               const Eigen::Vector2d& a, const Eigen::Vector2d& b, int channels, float* out) {
  ThreadTextures& t = threadTextures();
  OIIO::TextureSystem& ts = *t.ts;
  OIIO::TextureOpt opt;
  opt.swrap = opt.twrap = OIIO::TextureOpt::WrapPeriodic;
  // Trilinear, not anisotropic: on the textured plate (four textures per
  // hit) aniso's extra probes made the render 5.7x the untextured one's time
  // on one thread against trilinear's 4.6x; the level follows the
  // footprint's longer axis, so grazing views blur across it.
  opt.mipmode = OIIO::TextureOpt::MipModeTrilinear;
  // Bilinear: OIIO's bicubic is a smoothing B-spline even when magnifying.
  opt.interpmode = OIIO::TextureOpt::InterpBilinear;
  opt.fill = 0.0f;
  // OIIO's t runs down the image like glTF's v.
  if (!ts.texture(h, t.info, opt, float(uv.x()), float(uv.y()), float(a.x()), float(a.y()),
                  float(b.x()), float(b.y()), channels, out))
    for (int c = 0; c < channels; ++c) out[c] = 0;
}

}  // namespace

std::array<float, 4> GltfSurface::filtered(const std::filesystem::path& file,
                                           const Eigen::Vector2d& uv, const Eigen::Vector2d& duvA,
                                           const Eigen::Vector2d& duvB, int channels) const {
  std::array<float, 4> out{0, 0, 0, 0};
  const auto& hs = handlesOf(id_, p_, false);
  OIIO::TextureSystem::TextureHandle* h = file == p_.baseColorTexture           ? hs[0]
                                          : file == p_.metallicRoughnessTexture ? hs[1]
                                          : file == p_.normalTexture            ? hs[2]
                                          : file == p_.anisotropyTexture        ? hs[3]
                                                                                : nullptr;
  if (h) lookupRaw(h, uv, duvA, duvB, std::min(channels, 4), out.data());
  return out;
}

GltfTexel GltfSurface::lookup(const Eigen::Vector2d& uv, const Eigen::Vector2d& duvA,
                              const Eigen::Vector2d& duvB) const {
  GltfTexel t;
  float v[3];
  const auto& h = handlesOf(id_, p_, false);
  std::array<double, 3> rgb = p_.baseColorFactor;
  if (h[0]) {
    lookupRaw(h[0], uv, duvA, duvB, 3, v);
    for (int c = 0; c < 3; ++c)
      rgb[std::size_t(c)] *= srgbToLinear(std::clamp(double(v[c]), 0.0, 1.0));
  }
  t.base = 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2];
  t.metallic = p_.metallicFactor;
  t.roughness = p_.roughnessFactor;
  if (h[1]) {
    lookupRaw(h[1], uv, duvA, duvB, 3, v);
    t.roughness *= std::clamp(double(v[1]), 0.0, 1.0);
    t.metallic *= std::clamp(double(v[2]), 0.0, 1.0);
  }
  if (h[2]) {
    lookupRaw(h[2], uv, duvA, duvB, 3, v);
    Eigen::Vector3d n((2.0 * v[0] - 1.0) * p_.normalScale, (2.0 * v[1] - 1.0) * p_.normalScale,
                      2.0 * v[2] - 1.0);
    const double len2 = n.squaredNorm();
    if (n.z() > 0 && len2 > 0) t.normal = n / std::sqrt(len2);
  }
  Eigen::Vector2d dir(1, 0);
  t.anisotropy = p_.anisotropyStrength;
  if (h[3]) {
    lookupRaw(h[3], uv, duvA, duvB, 3, v);
    const Eigen::Vector2d d(2.0 * v[0] - 1.0, 2.0 * v[1] - 1.0);
    if (d.squaredNorm() > 0) dir = d.normalized();
    t.anisotropy *= std::clamp(double(v[2]), 0.0, 1.0);
  }
  const double c = std::cos(p_.anisotropyRotation), s = std::sin(p_.anisotropyRotation);
  t.anisotropyDir = {c * dir.x() - s * dir.y(), s * dir.x() + c * dir.y()};
  return t;
}

}  // namespace projmark
