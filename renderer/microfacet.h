// GGX (Trowbridge-Reitz) microfacet distribution with the height-correlated
// Smith masking-shadowing term and Schlick's Fresnel, shared by the rough
// conductor and the diffuse + specular material. Sampling draws visible
// normals (Heitz 2018), whose weight is F G2 / G1(wo).
#pragma once

#include <algorithm>
#include <cmath>

#include "renderer/bsdf.h"

namespace projmark {

class GgxLobe {
 public:
  GgxLobe(double alpha, double f0) : a_(std::max(alpha, 1e-3)), a2_(a_ * a_), f0_(f0) {}

  double D(const Eigen::Vector3d& h) const {
    double c2 = h.z() * h.z();
    double d = c2 * (a2_ - 1.0) + 1.0;
    return a2_ / (kPi * d * d);
  }
  // Smith Lambda for GGX.
  double lambda(const Eigen::Vector3d& w) const {
    double c2 = w.z() * w.z();
    if (c2 <= 0) return 1e30;
    double t2 = std::max(0.0, 1.0 - c2) / c2;
    return 0.5 * (-1.0 + std::sqrt(1.0 + a2_ * t2));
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

  // The products below are the textbook forms rewritten with few divisions
  // (each costs as much as ~10 multiplies in the integrator's hot loop):
  // with A(w) = sqrt(a^2 + (1 - a^2) cos^2) one has 1 + Lambda(w) =
  // (cos + A) / (2 cos), so G1(wo) = 2 co / (co + Ao) and the
  // height-correlated G2 / (4 co ci) = 1 / (2 (ci Ao + co Ai)).
  double A(double c) const { return std::sqrt(a2_ + (1.0 - a2_) * c * c); }
  // The terms of wo the evaluations and the sample below share.
  BsdfView view(const Eigen::Vector3d& wo) const {
    BsdfView v;
    v.wo = wo;
    v.co = wo.z();
    v.ao = A(v.co);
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
  // f(wo, wi) and pdf(wo, wi) at once: they share the half vector, D and
  // A(wo) (next-event estimation needs both for every light sample). With
  // d = (a^2 - 1) m_z^2 + |m|^2 (m = wo + wi, the unnormalised half vector)
  // D / 2 = a^2 |m|^4 / (2 pi d^2), pdf = D / 2 / (co + ao) and
  // f = D / 2 F / (ci ao + co ai); one division gives both, 1 / (d^2 (ci ao + co ai)).
  double evalPdf(const BsdfView& v, const Eigen::Vector3d& wi, double& pdf) const {
    const double co = v.co, ci = wi.z();
    if (co <= 0 || ci <= 0) {
      pdf = 0;
      return 0;
    }
    const Eigen::Vector3d m = v.wo + wi;
    const double m2 = m.squaredNorm();
    const double d = m.z() * m.z() * (a2_ - 1.0) + m2;
    const double ai = A(ci);
    const double den = ci * v.ao + co * ai;
    const double kq = a2_ * m2 * m2 * (0.5 * kInvPi) / (d * d * den);  // D / 2 / den
    pdf = kq * den * v.invCoAo;
    // cos(wi, h) = wi.m / |m| = |m| / 2 for a reflection half vector.
    return kq * F(0.5 * std::sqrt(m2));
  }
  bool sample(const Eigen::Vector3d& wo, double u1, double u2, BsdfSample& out) const {
    return sample(view(wo), u1, u2, out);
  }
  // Samples a visible normal and reflects wo about it.
  bool sample(const BsdfView& v, double u1, double u2, BsdfSample& out) const {
    const Eigen::Vector3d& wo = v.wo;
    Eigen::Vector3d vh(a_ * wo.x(), a_ * wo.y(), wo.z());
    vh *= 1.0 / std::sqrt(vh.squaredNorm());
    double len2 = vh.x() * vh.x() + vh.y() * vh.y();
    Eigen::Vector3d t1(1, 0, 0);
    if (len2 > 0) t1 = Eigen::Vector3d(-vh.y(), vh.x(), 0) * (1.0 / std::sqrt(len2));
    Eigen::Vector3d t2 = vh.cross(t1);
    // A uniform point of the unit disc (concentric map: no sin/cos call).
    const Eigen::Vector2d p = sampleUnitDisc(u1, u2);
    double p1 = p.x(), p2 = p.y();
    double s = 0.5 * (1.0 + vh.z());
    p2 = (1.0 - s) * std::sqrt(std::max(0.0, 1.0 - p1 * p1)) + s * p2;
    Eigen::Vector3d nh = p1 * t1 + p2 * t2 + std::sqrt(std::max(0.0, 1.0 - p1 * p1 - p2 * p2)) * vh;
    Eigen::Vector3d h(a_ * nh.x(), a_ * nh.y(), std::max(1e-9, nh.z()));
    h *= 1.0 / std::sqrt(h.squaredNorm());
    const double woh = wo.dot(h);
    Eigen::Vector3d wi = 2.0 * woh * h - wo;
    if (wi.z() <= 0) return false;
    out.wi = wi;
    const double co = v.co, ci = wi.z(), ao = v.ao, ai = A(ci);
    // pdf = D / 2 / (co + ao) with D / 2 = a^2 / (2 pi d^2), d = (a^2 - 1) h_z^2 + 1;
    // F G2 / G1(wo) = F ci (co + ao) / (ci ao + co ai): one division for both.
    const double d = h.z() * h.z() * (a2_ - 1.0) + 1.0;
    const double den = ci * ao + co * ai;
    const double q = 1.0 / (d * d * den);
    out.pdf = a2_ * (0.5 * kInvPi) * q * den * v.invCoAo;
    out.weight = F(woh) * ci * (co + ao) * d * d * q;
    return true;
  }

 private:
  double a_, a2_, f0_;
};

}  // namespace projmark
