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

  double eval(const Eigen::Vector3d& wo, const Eigen::Vector3d& wi) const {
    if (wo.z() <= 0 || wi.z() <= 0) return 0;
    Eigen::Vector3d h = (wo + wi).normalized();
    return D(h) * G2(wo, wi) * F(wi.dot(h)) / (4.0 * wo.z() * wi.z());
  }
  double pdf(const Eigen::Vector3d& wo, const Eigen::Vector3d& wi) const {
    if (wo.z() <= 0 || wi.z() <= 0) return 0;
    Eigen::Vector3d h = (wo + wi).normalized();
    return G1(wo) * D(h) / (4.0 * wo.z());
  }
  // f(wo, wi) and pdf(wo, wi) at once: they share the half vector, D and
  // Lambda(wo) (next-event estimation needs both for every light sample).
  double evalPdf(const Eigen::Vector3d& wo, const Eigen::Vector3d& wi, double& pdf) const {
    if (wo.z() <= 0 || wi.z() <= 0) {
      pdf = 0;
      return 0;
    }
    Eigen::Vector3d h = (wo + wi).normalized();
    double d = D(h), lo = lambda(wo), li = lambda(wi);
    double inv4o = 1.0 / (4.0 * wo.z());
    pdf = d * inv4o / (1.0 + lo);
    return d * F(wi.dot(h)) * inv4o / ((1.0 + lo + li) * wi.z());
  }
  // Samples a visible normal and reflects wo about it.
  bool sample(const Eigen::Vector3d& wo, double u1, double u2, BsdfSample& out) const {
    Eigen::Vector3d vh = Eigen::Vector3d(a_ * wo.x(), a_ * wo.y(), wo.z()).normalized();
    double len2 = vh.x() * vh.x() + vh.y() * vh.y();
    Eigen::Vector3d t1 =
        len2 > 0 ? Eigen::Vector3d(-vh.y(), vh.x(), 0) / std::sqrt(len2) : Eigen::Vector3d(1, 0, 0);
    Eigen::Vector3d t2 = vh.cross(t1);
    double r = std::sqrt(u1), sinPhi, cosPhi;
    sinCos(2.0 * kPi * u2, sinPhi, cosPhi);
    double p1 = r * cosPhi, p2 = r * sinPhi;
    double s = 0.5 * (1.0 + vh.z());
    p2 = (1.0 - s) * std::sqrt(std::max(0.0, 1.0 - p1 * p1)) + s * p2;
    Eigen::Vector3d nh = p1 * t1 + p2 * t2 + std::sqrt(std::max(0.0, 1.0 - p1 * p1 - p2 * p2)) * vh;
    Eigen::Vector3d h =
        Eigen::Vector3d(a_ * nh.x(), a_ * nh.y(), std::max(1e-9, nh.z())).normalized();
    Eigen::Vector3d wi = 2.0 * wo.dot(h) * h - wo;
    if (wi.z() <= 0) return false;
    out.wi = wi;
    double lo = lambda(wo);
    out.pdf = D(h) / ((1.0 + lo) * 4.0 * wo.z());
    out.weight = F(wi.dot(h)) * (1.0 + lo) / (1.0 + lo + lambda(wi));
    return true;
  }

 private:
  double a_, a2_, f0_;
};

}  // namespace projmark
