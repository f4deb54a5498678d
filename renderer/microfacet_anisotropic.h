// Anisotropic GGX (Trowbridge-Reitz) with separate roughness along the
// shading frame's x axis (the tangent: rolling or brushing direction) and
// its y axis, the height-correlated Smith masking-shadowing term and
// Schlick's Fresnel. With alpha_x = alpha_y it is GgxLobe (renderer/microfacet.h)
// term for term; sampling draws visible normals (Heitz 2018) of the
// stretched ellipsoid, whose weight is F G2 / G1(wo).
//
//   D(h)      = 1 / (pi ax ay (hx^2 / ax^2 + hy^2 / ay^2 + hz^2)^2)
//   Lambda(w) = (-1 + sqrt(1 + (ax^2 wx^2 + ay^2 wy^2) / wz^2)) / 2
#pragma once

#include <algorithm>
#include <cmath>

#include "renderer/bsdf.h"

namespace projmark {

class AnisoGgxLobe {
 public:
  AnisoGgxLobe(double alphaX, double alphaY, double f0)
      : ax_(std::max(alphaX, 1e-3)), ay_(std::max(alphaY, 1e-3)), f0_(f0) {
    ax2_ = ax_ * ax_;
    ay2_ = ay_ * ay_;
    invAx2_ = 1.0 / ax2_;
    invAy2_ = 1.0 / ay2_;
    invPiAxAy_ = kInvPi / (ax_ * ay_);
  }
  double alphaX() const { return ax_; }
  double alphaY() const { return ay_; }

  // h need not be unit length: D of its direction.
  double D(const Eigen::Vector3d& h) const {
    const double h2 = h.squaredNorm();
    const double e = h.x() * h.x() * invAx2_ + h.y() * h.y() * invAy2_ + h.z() * h.z();
    return invPiAxAy_ * h2 * h2 / (e * e);
  }
  double lambda(const Eigen::Vector3d& w) const {
    const double c2 = w.z() * w.z();
    if (c2 <= 0) return 1e30;
    const double t = (ax2_ * w.x() * w.x() + ay2_ * w.y() * w.y()) / c2;
    return 0.5 * (-1.0 + std::sqrt(1.0 + t));
  }
  double G1(const Eigen::Vector3d& w) const { return 1.0 / (1.0 + lambda(w)); }
  double G2(const Eigen::Vector3d& wo, const Eigen::Vector3d& wi) const {
    return 1.0 / (1.0 + lambda(wo) + lambda(wi));
  }
  double F(double cosD) const {
    double m = std::clamp(1.0 - cosD, 0.0, 1.0);
    double m2 = m * m;
    return f0_ + (1.0 - f0_) * m2 * m2 * m;
  }

  // As GgxLobe: with A(w) = sqrt(ax^2 wx^2 + ay^2 wy^2 + wz^2) (unit w) one
  // has 1 + Lambda(w) = (wz + A) / (2 wz), so G1(wo) = 2 co / (co + Ao) and
  // G2 / (4 co ci) = 1 / (2 (ci Ao + co Ai)).
  double A(const Eigen::Vector3d& w) const {
    return std::sqrt(ax2_ * w.x() * w.x() + ay2_ * w.y() * w.y() + w.z() * w.z());
  }
  BsdfView view(const Eigen::Vector3d& wo) const {
    BsdfView v;
    v.wo = wo;
    v.co = wo.z();
    v.ao = A(wo);
    v.invCoAo = v.co > 0 ? 1.0 / (v.co + v.ao) : 0.0;
    return v;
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
  // pdf = D / 2 / (co + ao), f = D / 2 F / (ci ao + co ai), with D of the
  // unnormalised half vector m = wo + wi.
  double evalPdf(const BsdfView& v, const Eigen::Vector3d& wi, double& pdf) const {
    const double co = v.co, ci = wi.z();
    if (co <= 0 || ci <= 0) {
      pdf = 0;
      return 0;
    }
    const Eigen::Vector3d m = v.wo + wi;
    const double m2 = m.squaredNorm();
    const double e = m.x() * m.x() * invAx2_ + m.y() * m.y() * invAy2_ + m.z() * m.z();
    const double ai = A(wi);
    const double den = ci * v.ao + co * ai;
    const double kq = invPiAxAy_ * 0.5 * m2 * m2 / (e * e * den);  // D / 2 / den
    pdf = kq * den * v.invCoAo;
    return kq * F(0.5 * std::sqrt(m2));
  }
  bool sample(const Eigen::Vector3d& wo, double u1, double u2, BsdfSample& out) const {
    return sample(view(wo), u1, u2, out);
  }
  // A visible normal of the ellipsoid stretched back to the unit hemisphere
  // (Heitz 2018), wo reflected about it.
  bool sample(const BsdfView& v, double u1, double u2, BsdfSample& out) const {
    const Eigen::Vector3d& wo = v.wo;
    Eigen::Vector3d vh(ax_ * wo.x(), ay_ * wo.y(), wo.z());
    vh *= 1.0 / std::sqrt(vh.squaredNorm());
    const double len2 = vh.x() * vh.x() + vh.y() * vh.y();
    Eigen::Vector3d t1(1, 0, 0);
    if (len2 > 0) t1 = Eigen::Vector3d(-vh.y(), vh.x(), 0) * (1.0 / std::sqrt(len2));
    const Eigen::Vector3d t2 = vh.cross(t1);
    const Eigen::Vector2d p = sampleUnitDisc(u1, u2);
    double p1 = p.x(), p2 = p.y();
    const double s = 0.5 * (1.0 + vh.z());
    p2 = (1.0 - s) * std::sqrt(std::max(0.0, 1.0 - p1 * p1)) + s * p2;
    const Eigen::Vector3d nh =
        p1 * t1 + p2 * t2 + std::sqrt(std::max(0.0, 1.0 - p1 * p1 - p2 * p2)) * vh;
    Eigen::Vector3d h(ax_ * nh.x(), ay_ * nh.y(), std::max(1e-9, nh.z()));
    h *= 1.0 / std::sqrt(h.squaredNorm());
    const double woh = wo.dot(h);
    const Eigen::Vector3d wi = 2.0 * woh * h - wo;
    if (wi.z() <= 0) return false;
    out.wi = wi;
    const double co = v.co, ci = wi.z(), ao = v.ao, ai = A(wi);
    const double den = ci * ao + co * ai;
    out.pdf = 0.5 * D(h) * v.invCoAo;
    out.weight = F(woh) * ci * (co + ao) / den;
    return true;
  }

 private:
  double ax_, ay_, f0_;
  double ax2_, ay2_, invAx2_, invAy2_, invPiAxAy_;
};

}  // namespace projmark
