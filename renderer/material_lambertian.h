// Lambertian reflector: f = albedo / pi.
//
// | name   | type   | unit | default | meaning                      |
// |--------|--------|------|---------|------------------------------|
// | albedo | number | -    | 0.5     | hemispherical reflectance, [0, 1] |
#pragma once

#include "renderer/bsdf.h"
#include "scenes/scene.h"

namespace projmark {

class LambertianBsdf {
 public:
  explicit LambertianBsdf(const LambertianMaterial& m) : albedo_(m.albedo) {}
  double eval(const Eigen::Vector3d& wo, const Eigen::Vector3d& wi) const {
    return wi.z() > 0 ? albedo_ * kInvPi : 0.0;
  }
  double pdf(const Eigen::Vector3d& wo, const Eigen::Vector3d& wi) const {
    return wi.z() > 0 ? wi.z() * kInvPi : 0.0;
  }
  double evalPdf(const Eigen::Vector3d& wo, const Eigen::Vector3d& wi, double& pdf) const {
    pdf = wi.z() > 0 ? wi.z() * kInvPi : 0.0;
    return eval(wo, wi);
  }
  bool sample(const Eigen::Vector3d& wo, double u1, double u2, double u3, BsdfSample& out) const {
    out.wi = sampleCosineHemisphere(u1, u2);
    out.pdf = out.wi.z() * kInvPi;
    out.weight = albedo_;
    return out.wi.z() > 0;
  }
  // The same with the vertex's shared terms (renderer/bsdf.h): none needed.
  BsdfView view(const Eigen::Vector3d& wo) const {
    BsdfView v;
    v.wo = wo;
    v.co = wo.z();
    return v;
  }
  double evalPdf(const BsdfView& v, const Eigen::Vector3d& wi, double& pdf) const {
    return evalPdf(v.wo, wi, pdf);
  }
  bool sample(const BsdfView& v, double u1, double u2, double u3, BsdfSample& out) const {
    return sample(v.wo, u1, u2, u3, out);
  }

 private:
  double albedo_;
};

}  // namespace projmark
