#include "core/rng.h"

#include <gtest/gtest.h>

#include <cmath>

namespace projmark {
namespace {

TEST(Rng, SameKeySameStream) {
  Rng a{1, 2, 3}, b{1, 2, 3}, c{1, 2, 4};
  for (int i = 0; i < 100; ++i) {
    std::uint64_t x = a.nextU64();
    EXPECT_EQ(x, b.nextU64());
    EXPECT_NE(x, c.nextU64());
  }
}

TEST(Rng, UniformMomentsMatch) {
  Rng r{42};
  const int n = 200000;
  double s = 0, s2 = 0;
  for (int i = 0; i < n; ++i) {
    double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    s += u;
    s2 += u * u;
  }
  double mean = s / n, var = s2 / n - mean * mean;
  // Standard error of the mean is sqrt(1/12/n) ~ 6.5e-4; 5 sigma.
  EXPECT_NEAR(mean, 0.5, 3.3e-3);
  EXPECT_NEAR(var, 1.0 / 12.0, 1.5e-3);
}

class PoissonMoments : public ::testing::TestWithParam<double> {};

TEST_P(PoissonMoments, MeanAndVarianceEqualTheRate) {
  double lambda = GetParam();
  Rng r{7, static_cast<std::uint64_t>(lambda * 100)};
  const int n = 100000;
  double s = 0, s2 = 0;
  for (int i = 0; i < n; ++i) {
    double k = static_cast<double>(r.poisson(lambda));
    s += k;
    s2 += k * k;
  }
  double mean = s / n, var = s2 / n - mean * mean;
  EXPECT_NEAR(mean, lambda, 5 * std::sqrt(lambda / n));
  // Var of the sample variance ~ (2 lambda^2 + lambda)/n.
  EXPECT_NEAR(var, lambda, 5 * std::sqrt((2 * lambda * lambda + lambda) / n));
}

INSTANTIATE_TEST_SUITE_P(Rates, PoissonMoments, ::testing::Values(0.5, 3.0, 40.0, 500.0, 20000.0));

}  // namespace
}  // namespace projmark
