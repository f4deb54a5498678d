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
    return evalPdf(view(wo), wi, pdf);
  }
  bool sample(const Eigen::Vector3d& wo, double u1, double u2, double u3, BsdfSample& out) const {
    return sample(view(wo), u1, u2, u3, out);
  }
  // The same with the vertex's shared terms (renderer/bsdf.h).
  BsdfView view(const Eigen::Vector3d& wo) const { return lobe_.view(wo); }
  double evalPdf(const BsdfView& v, const Eigen::Vector3d& wi, double& pdf) const {
    if (wi.z() <= 0) {
      pdf = 0;
      return 0;
    }
    double specPdf;
    double spec = lobe_.evalPdf(v, wi, specPdf);
    pdf = (1.0 - w_) * wi.z() * kInvPi + w_ * specPdf;
    return (1.0 - w_) * albedo_ * kInvPi + w_ * spec;
  }
  bool sample(const BsdfView& v, double u1, double u2, double u3, BsdfSample& out) const {
    double fCos;  // f(wo, wi) cos(theta_i)
    if (u3 < w_) {
      // The lobe's sample already holds its pdf and f cos / pdf: no second
      // evaluation of the lobe for the mixture.
      if (!lobe_.sample(v, u1, u2, out)) return false;
      const double ci = out.wi.z();
      if (ci <= 0) return false;
      const double specPdf = out.pdf;
      fCos = (1.0 - w_) * albedo_ * kInvPi * ci + w_ * (out.weight * specPdf);
      out.pdf = (1.0 - w_) * ci * kInvPi + w_ * specPdf;
    } else {
      out.wi = sampleCosineHemisphere(u1, u2);
      if (out.wi.z() <= 0) return false;
      fCos = evalPdf(v, out.wi, out.pdf) * out.wi.z();
    }
    out.weight = out.pdf > 0 ? fCos / out.pdf : 0.0;
    return out.pdf > 0;
  }

 private:
  double albedo_, w_;
  GgxLobe lobe_;
};

}  // namespace projmark
