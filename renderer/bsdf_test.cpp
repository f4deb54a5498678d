// The materials' evaluation and sampling against each other and against the
// textbook GGX forms: the integrator's products are rewritten with few
// divisions (renderer/microfacet.h), so each rewrite is checked here against
// an independent formula.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <functional>
#include <variant>

#include "core/rng.h"
#include "renderer/material_anisotropic_conductor.h"
#include "renderer/material_conductor.h"
#include "renderer/material_diffuse_specular.h"
#include "renderer/material_gltf.h"
#include "renderer/material_lambertian.h"
#include "renderer/microfacet.h"
#include "renderer/microfacet_anisotropic.h"

namespace projmark {
namespace {

using AnyBsdf = std::variant<LambertianBsdf, ConductorBsdf, DiffuseSpecularBsdf,
                             AnisotropicConductorBsdf, GltfBsdf>;

GltfTexel texel(double base, double metallic, double roughness, double anisotropy) {
  GltfTexel t;
  t.base = base;
  t.metallic = metallic;
  t.roughness = roughness;
  t.anisotropy = anisotropy;
  return t;
}

double unit(std::uint64_t& state) {
  return double(mix64(state++) >> 11) * 0x1.0p-53;
}

// A direction of the upper hemisphere (z > 0.02: a grazing but not degenerate view).
Eigen::Vector3d upper(std::uint64_t& state) {
  const double z = 0.02 + 0.98 * unit(state), phi = 2 * kPi * unit(state);
  const double r = std::sqrt(1 - z * z);
  return {r * std::cos(phi), r * std::sin(phi), z};
}

::testing::AssertionResult near(double a, double b, double rel) {
  if (std::abs(a - b) <= rel * std::max(std::abs(a), std::abs(b)) + 1e-300)
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << a << " vs " << b << " (relative " << (a - b) / b << ")";
}

// f and pdf of GGX by the textbook: f = D G2 F / (4 co ci), the visible
// normal pdf of the reflected direction D G1(wo) / (4 co).
TEST(Bsdf, GgxEvalPdfMatchesTheTextbookForms) {
  std::uint64_t state = 1;
  for (double alpha : {0.02, 0.25, 0.6, 1.0})
    for (double f0 : {0.04, 0.6, 1.0}) {
      const GgxLobe lobe(alpha, f0);
      for (int n = 0; n < 2000; ++n) {
        const Eigen::Vector3d wo = upper(state), wi = upper(state);
        const Eigen::Vector3d h = (wo + wi).normalized();
        const double co = wo.z(), ci = wi.z();
        const double f = lobe.D(h) * lobe.G2(wo, wi) * lobe.F(wi.dot(h)) / (4 * co * ci);
        const double pdf = lobe.D(h) * lobe.G1(wo) / (4 * co);
        double p;
        const double e = lobe.evalPdf(lobe.view(wo), wi, p);
        ASSERT_TRUE(near(e, f, 1e-9)) << "alpha " << alpha << " f0 " << f0;
        ASSERT_TRUE(near(p, pdf, 1e-9)) << "alpha " << alpha << " f0 " << f0;
      }
    }
}

// A sample's pdf and weight are the evaluated pdf and f cos / pdf of its
// direction, for every material (both lobes of the mixture), through the
// per-vertex view and without it.
TEST(Bsdf, SamplesCarryTheEvaluatedPdfAndWeight) {
  const AnyBsdf bsdfs[] = {LambertianBsdf(LambertianMaterial{0.5}),
                           ConductorBsdf(ConductorMaterial{0.3, 0.6}),
                           ConductorBsdf(ConductorMaterial{0.05, 0.9}),
                           DiffuseSpecularBsdf(DiffuseSpecularMaterial{0.35, 0.4, 0.25, 0.6}),
                           DiffuseSpecularBsdf(DiffuseSpecularMaterial{0.8, 0.1, 0.6, 0.04}),
                           AnisotropicConductorBsdf({0.05, 0.4, 0.6, {1, 0, 0}}),
                           AnisotropicConductorBsdf({0.6, 0.02, 0.9, {1, 0, 0}}),
                           GltfBsdf(texel(0.6, 1.0, 0.4, 0.7)),
                           GltfBsdf(texel(0.3, 0.2, 0.5, 0.0)),
                           GltfBsdf(texel(0.8, 0.0, 0.9, 0.3))};
  std::uint64_t state = 2;
  for (const AnyBsdf& any : bsdfs)
    std::visit(
        [&](const auto& b) {
          int accepted = 0;
          for (int n = 0; n < 20000; ++n) {
            const Eigen::Vector3d wo = upper(state);
            const double u1 = unit(state), u2 = unit(state), u3 = unit(state);
            const BsdfView v = b.view(wo);
            BsdfSample s, t;
            const bool ok = b.sample(v, u1, u2, u3, s);
            ASSERT_EQ(ok, b.sample(wo, u1, u2, u3, t));
            if (!ok) continue;
            ++accepted;
            ASSERT_EQ(s.wi, t.wi);
            ASSERT_EQ(s.pdf, t.pdf);
            ASSERT_EQ(s.weight, t.weight);
            double p;
            const double f = b.evalPdf(v, s.wi, p);
            ASSERT_TRUE(near(s.pdf, p, 1e-9))
                << "wo " << wo.transpose() << " wi " << s.wi.transpose();
            ASSERT_TRUE(near(s.weight, f * s.wi.z() / p, 1e-9))
                << "wo " << wo.transpose() << " wi " << s.wi.transpose();
            double q;
            ASSERT_EQ(b.evalPdf(wo, s.wi, q), f);
            ASSERT_EQ(q, p);
          }
          EXPECT_GT(accepted, 15000);
        },
        any);
}

// Anisotropic GGX by the textbook (Heitz 2014, eqs. 79-80 and 86), in
// spherical angles: D(h) = 1 / (pi ax ay cos^4 th (1 + tan^2 th (cos^2 ph /
// ax^2 + sin^2 ph / ay^2))^2), Lambda(w) = (-1 + sqrt(1 + a0^2 tan^2 th)) / 2
// with a0^2 = cos^2 ph ax^2 + sin^2 ph ay^2.
double textbookD(const Eigen::Vector3d& h, double ax, double ay) {
  const double th = std::acos(h.z()), ph = std::atan2(h.y(), h.x());
  const double c = std::cos(th), t = std::tan(th), cp = std::cos(ph), sp = std::sin(ph);
  const double e = 1 + t * t * (cp * cp / (ax * ax) + sp * sp / (ay * ay));
  return 1.0 / (kPi * ax * ay * c * c * c * c * e * e);
}
double textbookLambda(const Eigen::Vector3d& w, double ax, double ay) {
  const double th = std::acos(w.z()), ph = std::atan2(w.y(), w.x());
  const double t = std::tan(th), cp = std::cos(ph), sp = std::sin(ph);
  const double a02 = cp * cp * ax * ax + sp * sp * ay * ay;
  return 0.5 * (-1 + std::sqrt(1 + a02 * t * t));
}

constexpr std::array<std::array<double, 2>, 5> kAlphas{
    {{0.02, 0.3}, {0.3, 0.02}, {0.1, 0.1}, {0.25, 0.6}, {1.0, 0.4}}};

TEST(Bsdf, AnisotropicGgxDAndSmithMatchTheTextbook) {
  std::uint64_t state = 3;
  for (const auto& [ax, ay] : kAlphas) {
    const AnisoGgxLobe lobe(ax, ay, 0.6);
    for (int n = 0; n < 2000; ++n) {
      const Eigen::Vector3d wo = upper(state), wi = upper(state), h = (wo + wi).normalized();
      ASSERT_TRUE(near(lobe.D(h), textbookD(h, ax, ay), 1e-9)) << ax << " " << ay;
      // D takes an unnormalised half vector too.
      ASSERT_TRUE(near(lobe.D(wo + wi), textbookD(h, ax, ay), 1e-9)) << ax << " " << ay;
      const double lo = textbookLambda(wo, ax, ay), li = textbookLambda(wi, ax, ay);
      ASSERT_TRUE(near(lobe.lambda(wo), lo, 1e-9)) << ax << " " << ay;
      ASSERT_TRUE(near(lobe.G1(wo), 1 / (1 + lo), 1e-9)) << ax << " " << ay;
      ASSERT_TRUE(near(lobe.G2(wo, wi), 1 / (1 + lo + li), 1e-9)) << ax << " " << ay;
      // f = D G2 F / (4 co ci); the visible normal pdf D G1(wo) / (4 co).
      const double f =
          textbookD(h, ax, ay) / (1 + lo + li) * lobe.F(wi.dot(h)) / (4 * wo.z() * wi.z());
      const double pdf = textbookD(h, ax, ay) / (1 + lo) / (4 * wo.z());
      double p;
      ASSERT_TRUE(near(lobe.evalPdf(lobe.view(wo), wi, p), f, 1e-9)) << ax << " " << ay;
      ASSERT_TRUE(near(p, pdf, 1e-9)) << ax << " " << ay;
    }
  }
}

// Midpoint quadrature over the hemisphere in (theta, phi) of g(w) dw.
template <class G>
double hemisphere(G g, int nt = 1500, int np = 400) {
  double sum = 0;
  for (int i = 0; i < nt; ++i) {
    const double th = (i + 0.5) / nt * 0.5 * kPi, st = std::sin(th), ct = std::cos(th);
    for (int j = 0; j < np; ++j) {
      const double ph = (j + 0.5) / np * 2 * kPi;
      sum += g(Eigen::Vector3d(st * std::cos(ph), st * std::sin(ph), ct)) * st;
    }
  }
  return sum * (0.5 * kPi / nt) * (2 * kPi / np);
}

// The microfacet normals' projected area is the surface's: int D(h) h.z dh = 1.
TEST(Bsdf, AnisotropicGgxDistributionIsNormalised) {
  for (const auto& [ax, ay] : {std::array<double, 2>{0.3, 0.1}, {0.5, 0.8}, {0.2, 0.2}}) {
    const AnisoGgxLobe lobe(ax, ay, 1.0);
    EXPECT_NEAR(hemisphere([&](const Eigen::Vector3d& h) { return lobe.D(h) * h.z(); }), 1.0, 2e-3)
        << ax << " " << ay;
  }
}

// With alpha_x = alpha_y the anisotropic lobe is the isotropic one.
TEST(Bsdf, AnisotropicGgxWithEqualAlphasIsTheIsotropicLobe) {
  std::uint64_t state = 4;
  for (double a : {0.02, 0.3, 0.9}) {
    const AnisoGgxLobe an(a, a, 0.5);
    const GgxLobe iso(a, 0.5);
    for (int n = 0; n < 2000; ++n) {
      const Eigen::Vector3d wo = upper(state), wi = upper(state);
      double p, q;
      ASSERT_TRUE(near(an.evalPdf(an.view(wo), wi, p), iso.evalPdf(iso.view(wo), wi, q), 1e-12));
      ASSERT_TRUE(near(p, q, 1e-12));
      const double u1 = unit(state), u2 = unit(state);
      BsdfSample s, t;
      ASSERT_EQ(an.sample(wo, u1, u2, s), iso.sample(wo, u1, u2, t));
      ASSERT_LT((s.wi - t.wi).norm(), 1e-12);
      ASSERT_TRUE(near(s.weight, t.weight, 1e-12));
    }
  }
}

// Sampling against evaluation: the mean of weight x g(wi) over samples (0
// where a sample fails) estimates int f cos g dw, for g = 1, x, y, x^2 and
// xy: the density's shape and orientation, not only its normalisation.
TEST(Bsdf, AnisotropicSamplesFollowTheEvaluatedDistribution) {
  std::uint64_t state = 5;
  const Eigen::Vector3d wos[] = {Eigen::Vector3d(0, 0, 1),
                                 Eigen::Vector3d(0.6, 0.2, 0.7746).normalized(),
                                 Eigen::Vector3d(-0.3, 0.9, 0.3162).normalized()};
  for (const auto& [ax, ay] : {std::array<double, 2>{0.1, 0.4}, {0.5, 0.15}})
    for (const Eigen::Vector3d& wo : wos) {
      const AnisotropicConductorBsdf b({ax, ay, 0.7, {1, 0, 0}});
      std::function<double(const Eigen::Vector3d&)> gs[] = {
          [](const Eigen::Vector3d&) { return 1.0; },
          [](const Eigen::Vector3d& w) { return w.x(); },
          [](const Eigen::Vector3d& w) { return w.y(); },
          [](const Eigen::Vector3d& w) { return w.x() * w.x(); },
          [](const Eigen::Vector3d& w) { return w.x() * w.y(); }};
      const int n = 400000;
      for (const auto& g : gs) {
        double sum = 0, sum2 = 0;
        for (int i = 0; i < n; ++i) {
          BsdfSample s;
          double v = 0;
          if (b.sample(wo, unit(state), unit(state), unit(state), s)) v = s.weight * g(s.wi);
          sum += v;
          sum2 += v * v;
        }
        const double mean = sum / n, sd = std::sqrt(std::max(0.0, sum2 / n - mean * mean) / n);
        const double ref =
            hemisphere([&](const Eigen::Vector3d& w) { return b.eval(wo, w) * w.z() * g(w); });
        EXPECT_NEAR(mean, ref, 4 * sd + 2e-3 * std::abs(ref))
            << "alpha " << ax << " " << ay << " wo " << wo.transpose();
      }
    }
}

// Oriented-roughness white furnace: with F0 = 1 the directional albedo
// int f cos dw is at most 1 for every view and orientation; swapping the
// alphas is a 90 degree turn of the tangent; equal alphas give the
// isotropic lobe's figure.
TEST(Bsdf, AnisotropicFurnaceKeepsEnergyAndMatchesIsotropic) {
  std::uint64_t state = 6;
  for (const auto& [ax, ay] : kAlphas) {
    const AnisoGgxLobe lobe(ax, ay, 1.0), turned(ay, ax, 1.0);
    for (int k = 0; k < 6; ++k) {
      const Eigen::Vector3d wo = upper(state);
      const Eigen::Vector3d woTurned(wo.y(), -wo.x(), wo.z());  // the frame turned by 90 deg
      const double albedo =
          hemisphere([&](const Eigen::Vector3d& w) { return lobe.eval(wo, w) * w.z(); });
      const double turnedAlbedo = hemisphere([&](const Eigen::Vector3d& w) {
        return turned.eval(woTurned, Eigen::Vector3d(w.y(), -w.x(), w.z())) * w.z();
      });
      EXPECT_LE(albedo, 1.0 + 1e-3) << ax << " " << ay << " wo " << wo.transpose();
      EXPECT_GT(albedo, 0.3) << ax << " " << ay << " wo " << wo.transpose();
      EXPECT_NEAR(albedo, turnedAlbedo, 1e-9) << ax << " " << ay;
      if (ax == ay) {
        const GgxLobe iso(ax, 1.0);
        EXPECT_NEAR(albedo,
                    hemisphere([&](const Eigen::Vector3d& w) { return iso.eval(wo, w) * w.z(); }),
                    1e-9);
      }
    }
  }
}

// glTF's anisotropy: alpha along the direction rises to 1 with strength^2,
// across it stays roughness^2.
TEST(Bsdf, GltfAnisotropyWidensTheLobeAlongItsDirection) {
  EXPECT_DOUBLE_EQ(GltfBsdf::alphaT(texel(1, 1, 0.5, 0)), 0.25);
  EXPECT_DOUBLE_EQ(GltfBsdf::alphaT(texel(1, 1, 0.5, 1)), 1.0);
  EXPECT_DOUBLE_EQ(GltfBsdf::alphaT(texel(1, 1, 0.5, 0.5)), 0.25 + 0.75 * 0.25);
  // A metal texel is the conductor with F0 = base colour.
  const GltfBsdf g(texel(0.7, 1.0, 0.4, 0.6));
  const AnisoGgxLobe lobe(GltfBsdf::alphaT(texel(0.7, 1.0, 0.4, 0.6)), 0.16, 0.7);
  std::uint64_t state = 7;
  for (int n = 0; n < 1000; ++n) {
    const Eigen::Vector3d wo = upper(state), wi = upper(state);
    ASSERT_TRUE(near(g.eval(wo, wi), lobe.eval(wo, wi), 1e-12));
  }
}

// A flat tangent-space normal leaves the shading normal as it is, bit for bit.
TEST(Bsdf, FlatNormalMapTexelKeepsTheNormal) {
  std::uint64_t state = 8;
  for (int n = 0; n < 100; ++n) {
    const Eigen::Vector3d nrm = upper(state);
    const ShadingFrame f(nrm);
    EXPECT_EQ(perturbNormal(nrm, f.s, f.t, {0, 0, 1}), nrm);
    const Eigen::Vector3d tilted =
        perturbNormal(nrm, f.s, f.t, Eigen::Vector3d(0.1, 0, 1).normalized());
    EXPECT_NEAR(tilted.dot(f.s), 0.1 / std::sqrt(1.01), 1e-12);
  }
}

// The tangent frame: x along the tangent's projection, right-handed.
TEST(Bsdf, TangentFrameFollowsTheTangent) {
  const Eigen::Vector3d n = Eigen::Vector3d(0.2, -0.3, 0.9).normalized();
  const ShadingFrame f(n, Eigen::Vector3d(1, 1, 0));
  EXPECT_NEAR(f.s.dot(n), 0, 1e-12);
  EXPECT_NEAR(f.s.norm(), 1, 1e-12);
  EXPECT_GT(f.s.dot(Eigen::Vector3d(1, 1, 0)), 0);
  EXPECT_LT((f.s.cross(f.t) - n).norm(), 1e-12);
  // Parallel to the normal: the normal's own frame.
  const ShadingFrame g(n, n);
  EXPECT_EQ(g.s, ShadingFrame(n).s);
}

}  // namespace
}  // namespace projmark
