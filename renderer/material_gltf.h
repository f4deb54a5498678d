// The material a part's glTF file carries (scene material {"type": "gltf"}):
// glTF 2.0 metallic-roughness with its textures and KHR_materials_anisotropy,
// evaluated per hit from the mesh's TEXCOORD_0 and TANGENT. The renderer is
// monochrome: colours enter as their luminance Y = 0.2126 R + 0.7152 G +
// 0.0722 B (linear). Textures are read and filtered by OpenImageIO's
// TextureSystem (one combined MIP-mapped texture, below; trilinear filtering over the footprint
// the integrator passes: a ray cone, path length x camera pixel angle, / cos
// along the view direction).
//
// | glTF field                                    | unit | default | use                     |
// |-----------------------------------------------|------|---------|-------------------------|
// | pbrMetallicRoughness.baseColorFactor          | -    | 1,1,1,1 | x texture (sRGB decoded after
// filtering) | | pbrMetallicRoughness.baseColorTexture         | -    | none    | RGB, sRGB | |
// pbrMetallicRoughness.metallicFactor           | -    | 1       | x texture B             | |
// pbrMetallicRoughness.roughnessFactor          | -    | 1       | x texture G; alpha = roughness^2
// | | pbrMetallicRoughness.metallicRoughnessTexture | -    | none    | G roughness, B metallic | |
// normalTexture (.scale)                        | -    | none, 1 | tangent-space normal, +Y up the
// image | | KHR_materials_anisotropy.anisotropyStrength   | -    | 0       | [0, 1] x texture B |
// | KHR_materials_anisotropy.anisotropyRotation   | rad  | 0       | of the direction, from +u
// toward the bitangent | | KHR_materials_anisotropy.anisotropyTexture    | -    | none    | RG
// direction (2c - 1), B strength |
//
// BSDF at a texel (as the glTF spec's model, single lobe sampling mixture):
//   f = (1 - metallic) (1 - 0.04) base / pi + f_ggx(alpha_t, alpha_b, F0),
//   F0 = 0.04 (1 - metallic) + base metallic,
//   alpha_t = alpha + (1 - alpha) strength^2 along the anisotropy direction, alpha_b = alpha.
// One material per part: that of the part's first primitive that has one.
// Texture coordinates other than TEXCOORD_0, texture transforms and samplers
// other than repeat are not read.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "renderer/microfacet_anisotropic.h"

namespace projmark {

struct GltfPbrParams {
  std::string name;
  std::array<double, 3> baseColorFactor{1, 1, 1};  // linear RGB
  double metallicFactor = 1, roughnessFactor = 1;
  double normalScale = 1;
  double anisotropyStrength = 0, anisotropyRotation = 0;  // -, rad
  // Absolute paths; empty: none.
  std::filesystem::path baseColorTexture, metallicRoughnessTexture, normalTexture,
      anisotropyTexture;
  bool hasTextures() const {
    return !baseColorTexture.empty() || !metallicRoughnessTexture.empty() ||
           !normalTexture.empty() || !anisotropyTexture.empty();
  }
};

// The material of the file's first primitive that has one; InputError
// naming the file when it has none, uses an embedded (data: or bufferView)
// image or a texture coordinate set other than 0.
GltfPbrParams loadGltfPbr(const std::filesystem::path& file);
// The same, nullopt when no primitive has a material.
std::optional<GltfPbrParams> findGltfPbr(const std::filesystem::path& file);

// The material's values at one surface point.
struct GltfTexel {
  double base = 1;  // linear luminance of the base colour
  double metallic = 1, roughness = 1;
  double anisotropy = 0;                // strength, [0, 1]
  Eigen::Vector2d anisotropyDir{1, 0};  // unit, tangent space (+u, bitangent)
  Eigen::Vector3d normal{0, 0, 1};      // unit, tangent space
};

// sRGB transfer function (IEC 61966-2-1) to linear.
inline double srgbToLinear(double c) {
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}

// A part's material with its textures. The four images are combined into
// one tiled, MIP-mapped (box filter) 16-bit texture of 11 channels: base
// colour as linear RGB (decoded from sRGB per texel, so filtering averages
// light, not code values), roughness, metallic, normal RGB and anisotropy
// RGB as stored; images of different sizes are resized to the largest.
// Why one: a hit then costs one lookup instead of four, and OIIO's
// per-thread micro-cache keeps its tiles between a pixel's samples (four
// files alternating missed it on almost every lookup). On scenes/plate.json
// against plate_textured.json (bench_render --against) the textured render
// took 12x the untextured one's time with four shared-cache textures, 3.8x
// now. The combined file is written once to
// TMPDIR/projmark-textures/HASH.tif (hash of the sources' paths, sizes and
// modification times) and reused. Lookups are thread-safe (each thread
// has a texture system of its own).
class GltfSurface {
 public:
  static constexpr int kChannels = 11;
  // InputError naming the texture file when one cannot be read.
  explicit GltfSurface(const GltfPbrParams& params);
  ~GltfSurface();
  const GltfPbrParams& params() const { return p_; }
  bool textured() const { return p_.hasTextures(); }
  // The filtered values over the footprint whose axes are duvA and duvB in
  // texture coordinates (glTF UVs: repeat wrap).
  GltfTexel lookup(const Eigen::Vector2d& uv, const Eigen::Vector2d& duvA,
                   const Eigen::Vector2d& duvB) const;
  // The combined texture's filtered channels (base R, G, B linear,
  // roughness, metallic, normal R, G, B, anisotropy R, G, B; neutral values
  // where the material has no texture), factors not applied.
  std::array<float, kChannels> filteredChannels(const Eigen::Vector2d& uv,
                                                const Eigen::Vector2d& duvA,
                                                const Eigen::Vector2d& duvB) const;

 private:
  GltfPbrParams p_;
  std::uint64_t id_;                // unique per surface: the key of each thread's texture handle
  std::filesystem::path combined_;  // empty without textures
};

// The tangent-space normal n (unit) in the frame (normal, tangent,
// bitangent): exactly `normal` for n = (0, 0, 1).
inline Eigen::Vector3d perturbNormal(const Eigen::Vector3d& normal, const Eigen::Vector3d& tangent,
                                     const Eigen::Vector3d& bitangent, const Eigen::Vector3d& n) {
  if (n.x() == 0 && n.y() == 0) return normal;
  const Eigen::Vector3d m = n.x() * tangent + n.y() * bitangent + n.z() * normal;
  const double len2 = m.squaredNorm();
  return len2 > 0 ? Eigen::Vector3d(m / std::sqrt(len2)) : normal;
}

class GltfBsdf {
 public:
  explicit GltfBsdf(const GltfTexel& t)
      : kd_((1.0 - t.metallic) * (1.0 - 0.04) * t.base * kInvPi),
        lobe_(alphaT(t), t.roughness * t.roughness,
              0.04 * (1.0 - t.metallic) + t.base * t.metallic) {
    // The specular lobe's share of the samples: its normal-incidence
    // reflectance against the diffuse albedo.
    const double f0 = 0.04 * (1.0 - t.metallic) + t.base * t.metallic, kd = kd_ * kPi;
    ps_ = f0 + kd > 0 ? std::clamp(f0 / (f0 + kd), 0.1, 1.0) : 1.0;
    if (kd_ <= 0) ps_ = 1.0;
  }
  static double alphaT(const GltfTexel& t) {
    const double a = t.roughness * t.roughness, s2 = t.anisotropy * t.anisotropy;
    return a + (1.0 - a) * s2;
  }
  double eval(const Eigen::Vector3d& wo, const Eigen::Vector3d& wi) const {
    double pdf;
    return evalPdf(view(wo), wi, pdf);
  }
  double pdf(const Eigen::Vector3d& wo, const Eigen::Vector3d& wi) const {
    double pdf;
    evalPdf(view(wo), wi, pdf);
    return pdf;
  }
  double evalPdf(const Eigen::Vector3d& wo, const Eigen::Vector3d& wi, double& pdf) const {
    return evalPdf(view(wo), wi, pdf);
  }
  bool sample(const Eigen::Vector3d& wo, double u1, double u2, double u3, BsdfSample& out) const {
    return sample(view(wo), u1, u2, u3, out);
  }
  BsdfView view(const Eigen::Vector3d& wo) const { return lobe_.view(wo); }
  double evalPdf(const BsdfView& v, const Eigen::Vector3d& wi, double& pdf) const {
    if (wi.z() <= 0) {
      pdf = 0;
      return 0;
    }
    double specPdf;
    const double spec = lobe_.evalPdf(v, wi, specPdf);
    pdf = (1.0 - ps_) * wi.z() * kInvPi + ps_ * specPdf;
    return kd_ + spec;
  }
  bool sample(const BsdfView& v, double u1, double u2, double u3, BsdfSample& out) const {
    if (u3 < ps_) {
      if (!lobe_.sample(v, u1, u2, out)) return false;
    } else {
      out.wi = sampleCosineHemisphere(u1, u2);
      if (out.wi.z() <= 0) return false;
    }
    const double f = evalPdf(v, out.wi, out.pdf);
    out.weight = out.pdf > 0 ? f * out.wi.z() / out.pdf : 0.0;
    return out.pdf > 0;
  }

 private:
  double kd_, ps_ = 1.0;
  AnisoGgxLobe lobe_;
};

}  // namespace projmark
