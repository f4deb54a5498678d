// The closed-form mean of the panel's box grid over a parallelogram
// (renderer/panel_footprint.h) against a 1000 x 1000 midpoint quadrature of
// the point transmission the projector samples otherwise
// (ProjectorLight::panelTransmission), and against cases with known means.
#include "renderer/panel_footprint.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/math.h"
#include "core/rng.h"
#include "renderer/projector.h"
#include "renderer/test_scenes.h"

namespace projmark {
namespace {

// The mean of the point transmission over p by the midpoint rule in p's
// own coordinates (s, t): n^2 points, exact up to the cells the grid's
// edges cut (an error of about perimeter / n of the area).
double quadratureMean(const ProjectorLight& light, const PanelParallelogram& p, int n) {
  double sum = 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double s = (i + 0.5) / n - 0.5, t = (j + 0.5) / n - 0.5;
      sum += light.panelTransmission(p.centre + s * p.e1 + t * p.e2);
    }
  return sum / (double(n) * n);
}

ProjectorModel smallPanel(double fill, double contrast, std::uint64_t seed) {
  ProjectorModel m = testing::uniformProjector(Transform::Identity(), 1.0, fill, 0.0);
  m.panelWidth = 24;
  m.panelHeight = 16;
  m.contrastRatio = contrast;
  m.clearPanel();
  Rng rng({seed});
  for (int y = 0; y < m.panelHeight; ++y)
    for (int x = 0; x < m.panelWidth; ++x) {
      // A third black (only the black level), a third white, a third grey.
      const double u = rng.uniform();
      m.panel.at<float>(y, x) = u < 1.0 / 3 ? 0.0f : u < 2.0 / 3 ? 1.0f : float(rng.uniform());
    }
  return m;
}

TEST(PanelFootprint, MatchesQuadratureOfThePointTransmission) {
  // Sheared, rotated, small and large parallelograms, some across the
  // panel's border, at fill factors 0.3 to 1.
  Rng rng({7});
  int checked = 0;
  for (double fill : {0.3, 0.5, 0.85, 1.0}) {
    const ProjectorModel m = smallPanel(fill, 200, std::uint64_t(fill * 100));
    const ProjectorLight light(m);
    for (int k = 0; k < 40; ++k) {
      PanelParallelogram p;
      const double size = 0.2 + 4.0 * rng.uniform();
      const double angle = 2 * kPi * rng.uniform(), shear = 1.5 * (rng.uniform() - 0.5);
      const double aspect = 0.3 + 1.4 * rng.uniform();
      p.e1 = size * Eigen::Vector2d(std::cos(angle), std::sin(angle));
      p.e2 = size * aspect *
             Eigen::Vector2d(-std::sin(angle) + shear * std::cos(angle),
                             std::cos(angle) + shear * std::sin(angle));
      p.centre = {-1.0 + 26.0 * rng.uniform(), -1.0 + 18.0 * rng.uniform()};
      if (k % 2) p.e2 = -p.e2;  // either orientation
      const FootprintMean got = meanOverParallelogram(light.panelGrid(), p);
      const double want = quadratureMean(light, p, 1000);
      // The quadrature's error: cut cells along ~8 grid lines per pixel
      // of perimeter, each off by up to t_max / n of the area.
      const double tol = 1e-3 * (1.0 / fill) * (1.0 + 1.0 / size);
      EXPECT_NEAR(got.transmission, want, tol)
          << "fill " << fill << " case " << k << " centre " << p.centre.transpose() << " e1 "
          << p.e1.transpose() << " e2 " << p.e2.transpose();
      ++checked;
    }
  }
  EXPECT_EQ(checked, 160);
}

TEST(PanelFootprint, KnownMeans) {
  ProjectorModel m = testing::uniformProjector(Transform::Identity(), 1.0, 0.64, 0.0);
  m.panelWidth = 10;
  m.panelHeight = 10;
  m.contrastRatio = 1e12;  // no black level
  m.clearPanel();
  m.panel.setTo(1.0);
  const ProjectorLight light(m);
  const PanelGrid& g = light.panelGrid();
  PanelParallelogram p;
  // Whole pixels inside the panel: the grid only redistributes light, the
  // mean transmission is the value's, 1, whatever the fill factor.
  p.centre = {5.0, 5.0};
  p.e1 = {2, 0};
  p.e2 = {0, 3};
  EXPECT_NEAR(meanOverParallelogram(g, p).transmission, 1.0, 1e-12);
  // A rotated square of whole-pixel area over many pixels is close to it.
  p.e1 = {3, 3};
  p.e2 = {-3, 3};
  EXPECT_NEAR(meanOverParallelogram(g, p).transmission, 1.0, 0.03);
  // Inside one lit square (side 0.8, centred): t = 1 / 0.64.
  p.centre = {3.5, 4.5};
  p.e1 = {0.5, 0.1};
  p.e2 = {-0.1, 0.5};
  EXPECT_NEAR(meanOverParallelogram(g, p).transmission, 1.0 / 0.64, 1e-12);
  // Inside the gap between pixels: 0, and not black-level-only.
  p.centre = {4.0, 4.5};
  p.e1 = {0.1, 0};
  p.e2 = {0, 0.5};
  const FootprintMean gap = meanOverParallelogram(g, p);
  EXPECT_EQ(gap.transmission, 0.0);
  EXPECT_FALSE(gap.blackOnly);
  // Half outside the panel (whole pixels): half the light.
  p.centre = {0.0, 5.0};
  p.e1 = {2, 0};
  p.e2 = {0, 2};
  EXPECT_NEAR(meanOverParallelogram(g, p).transmission, 0.5, 1e-12);
  // Wholly outside: nothing, no cells visited.
  p.centre = {-5.0, 5.0};
  EXPECT_EQ(meanOverParallelogram(g, p).transmission, 0.0);
  EXPECT_EQ(meanOverParallelogram(g, p).cells, 0);
}

TEST(PanelFootprint, BlackOnlyWhenEveryLitSquareIsZero) {
  ProjectorModel m = testing::uniformProjector(Transform::Identity(), 0.0, 0.81, 0.0);
  m.panelWidth = 8;
  m.panelHeight = 8;
  m.contrastRatio = 100;
  m.clearPanel();
  m.panel.setTo(0.0);
  m.panel.at<float>(2, 5) = 1.0f;
  const ProjectorLight light(m);
  PanelParallelogram p;
  p.centre = {2.5, 2.5};
  p.e1 = {1.5, 0};
  p.e2 = {0, 1.5};
  const FootprintMean black = meanOverParallelogram(light.panelGrid(), p);
  EXPECT_TRUE(black.blackOnly);
  // Only the black level b = 0.01 arrives: more than 0, at most b / ff
  // (the footprint wholly on lit squares).
  EXPECT_GT(black.transmission, 0.0);
  EXPECT_LT(black.transmission, 0.01 / 0.81 + 1e-12);
  p.centre = {5.0, 2.5};  // reaches the white pixel
  const FootprintMean lit = meanOverParallelogram(light.panelGrid(), p);
  EXPECT_FALSE(lit.blackOnly);
  EXPECT_GT(lit.transmission, 0.1);
}

}  // namespace
}  // namespace projmark
