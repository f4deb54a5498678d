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

 private:
  double albedo_;
};

}  // namespace projmark
