// Rolled or brushed sheet metal: a conductor whose GGX roughness differs
// along the tangent (the rolling or brushing direction) and across it
// (renderer/microfacet_anisotropic.h). The integrator builds the vertex's
// shading frame with its x axis along the part's tangent projected onto the
// tangent plane (ShadingFrame(n, tangent), renderer/bsdf.h).
//
// | name        | type      | unit | default   | meaning                                    |
// |-------------|-----------|------|-----------|--------------------------------------------|
// | roughness_x | number    | -    | 0.1       | GGX alpha along the tangent, [0.001, 1]    |
// | roughness_y | number    | -    | 0.3       | GGX alpha across the tangent, [0.001, 1]   |
// | f0          | number    | -    | 0.6       | reflectance at normal incidence, [0, 1]    |
// | tangent     | number[3] | -    | [1, 0, 0] | rolling/brushing direction, part coordinates,
// non-zero |
//
// Brushed or rolled metal scatters across its grooves: roughness_y >
// roughness_x when the tangent runs along them (the highlight is a streak
// across the brushing direction).
#pragma once

#include "renderer/microfacet_anisotropic.h"
#include "scenes/scene.h"

namespace projmark {

class AnisotropicConductorBsdf {
 public:
  explicit AnisotropicConductorBsdf(const AnisotropicConductorMaterial& m)
      : lobe_(m.roughnessX, m.roughnessY, m.f0) {}
  double eval(const Eigen::Vector3d& wo, const Eigen::Vector3d& wi) const {
    return lobe_.eval(wo, wi);
  }
  double pdf(const Eigen::Vector3d& wo, const Eigen::Vector3d& wi) const {
    return lobe_.pdf(wo, wi);
  }
  double evalPdf(const Eigen::Vector3d& wo, const Eigen::Vector3d& wi, double& pdf) const {
    return lobe_.evalPdf(wo, wi, pdf);
  }
  bool sample(const Eigen::Vector3d& wo, double u1, double u2, double u3, BsdfSample& out) const {
    return lobe_.sample(wo, u1, u2, out);
  }
  BsdfView view(const Eigen::Vector3d& wo) const { return lobe_.view(wo); }
  double evalPdf(const BsdfView& v, const Eigen::Vector3d& wi, double& pdf) const {
    return lobe_.evalPdf(v, wi, pdf);
  }
  bool sample(const BsdfView& v, double u1, double u2, double u3, BsdfSample& out) const {
    return lobe_.sample(v, u1, u2, out);
  }

 private:
  AnisoGgxLobe lobe_;
};

}  // namespace projmark
