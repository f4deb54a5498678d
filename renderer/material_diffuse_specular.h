// A diffuse base with a GGX specular layer (painted or oiled sheet metal):
//   f = (1 - w) albedo / pi + w f_ggx(roughness, f0)
// Sampling picks the specular lobe with probability w and evaluates the
// mixture pdf, so MIS sees one consistent density.
//
// | name            | type   | unit | default | meaning                          |
// |-----------------|--------|------|---------|----------------------------------|
// | diffuse_albedo  | number | -    | 0.4     | reflectance of the diffuse base, [0, 1] |
// | specular_weight | number | -    | 0.3     | w, share of the specular lobe, [0, 1]   |
// | roughness       | number | -    | 0.2     | GGX alpha of the specular lobe, [0.001, 1] |
// | f0              | number | -    | 0.9     | specular reflectance at normal incidence |
#pragma once

#include "renderer/microfacet.h"
#include "scenes/scene.h"

namespace projmark {

class DiffuseSpecularBsdf {
 public:
  explicit DiffuseSpecularBsdf(const DiffuseSpecularMaterial& m)
      : albedo_(m.diffuseAlbedo), w_(m.specularWeight), lobe_(m.roughness, m.f0) {}
  double eval(const Eigen::Vector3d& wo, const Eigen::Vector3d& wi) const {
    if (wi.z() <= 0) return 0;
    return (1.0 - w_) * albedo_ * kInvPi + w_ * lobe_.eval(wo, wi);
  }
  double pdf(const Eigen::Vector3d& wo, const Eigen::Vector3d& wi) const {
    if (wi.z() <= 0) return 0;
    return (1.0 - w_) * wi.z() * kInvPi + w_ * lobe_.pdf(wo, wi);
  }
  double evalPdf(const Eigen::Vector3d& wo, const Eigen::Vector3d& wi, double& pdf) const {
    if (wi.z() <= 0) {
      pdf = 0;
      return 0;
    }
    double specPdf;
    double spec = lobe_.evalPdf(wo, wi, specPdf);
    pdf = (1.0 - w_) * wi.z() * kInvPi + w_ * specPdf;
    return (1.0 - w_) * albedo_ * kInvPi + w_ * spec;
  }
  bool sample(const Eigen::Vector3d& wo, double u1, double u2, double u3, BsdfSample& out) const {
    double f;
    if (u3 < w_) {
      // The lobe's sample already holds its pdf and f cos / pdf: no second
      // evaluation of the lobe for the mixture.
      if (!lobe_.sample(wo, u1, u2, out)) return false;
      const double ci = out.wi.z();
      if (ci <= 0) return false;
      const double specPdf = out.pdf;
      f = (1.0 - w_) * albedo_ * kInvPi + w_ * (out.weight * specPdf / ci);
      out.pdf = (1.0 - w_) * ci * kInvPi + w_ * specPdf;
    } else {
      out.wi = sampleCosineHemisphere(u1, u2);
      if (out.wi.z() <= 0) return false;
      f = evalPdf(wo, out.wi, out.pdf);
    }
    out.weight = out.pdf > 0 ? f * out.wi.z() / out.pdf : 0.0;
    return out.pdf > 0;
  }

 private:
  double albedo_, w_;
  GgxLobe lobe_;
};

}  // namespace projmark
