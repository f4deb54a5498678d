// Rough conductor for untreated sheet metal: GGX microfacets, height-correlated
// Smith masking-shadowing, Schlick Fresnel (renderer/microfacet.h).
//
// | name      | type   | unit | default | meaning                                   |
// |-----------|--------|------|---------|-------------------------------------------|
// | roughness | number | -    | 0.3     | GGX alpha, [0.001, 1]; 0.05 polished, 0.4 matte |
// | f0        | number | -    | 0.6     | reflectance at normal incidence, [0, 1] (steel ~0.55-0.6)
// |
#pragma once

#include "renderer/microfacet.h"
#include "scenes/scene.h"

namespace projmark {

class ConductorBsdf {
 public:
  explicit ConductorBsdf(const ConductorMaterial& m) : lobe_(m.roughness, m.f0) {}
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
  // The same with the vertex's shared terms (renderer/bsdf.h).
  BsdfView view(const Eigen::Vector3d& wo) const { return lobe_.view(wo); }
  double evalPdf(const BsdfView& v, const Eigen::Vector3d& wi, double& pdf) const {
    return lobe_.evalPdf(v, wi, pdf);
  }
  bool sample(const BsdfView& v, double u1, double u2, double u3, BsdfSample& out) const {
    return lobe_.sample(v, u1, u2, out);
  }

 private:
  GgxLobe lobe_;
};

}  // namespace projmark
