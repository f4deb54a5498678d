// The materials' evaluation and sampling against each other and against the
// textbook GGX forms: the integrator's products are rewritten with few
// divisions (renderer/microfacet.h), so each rewrite is checked here against
// an independent formula.
#include <gtest/gtest.h>

#include <cmath>
#include <variant>

#include "core/rng.h"
#include "renderer/material_conductor.h"
#include "renderer/material_diffuse_specular.h"
#include "renderer/material_lambertian.h"
#include "renderer/microfacet.h"

namespace projmark {
namespace {

using AnyBsdf = std::variant<LambertianBsdf, ConductorBsdf, DiffuseSpecularBsdf>;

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
                           DiffuseSpecularBsdf(DiffuseSpecularMaterial{0.8, 0.1, 0.6, 0.04})};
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

}  // namespace
}  // namespace projmark
