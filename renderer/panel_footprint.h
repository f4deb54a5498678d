// The projector panel's transmission averaged over a parallelogram of the
// panel: the image, on the panel, of one camera pixel's footprint on the
// surface (renderer/projector.h ProjectorLight::emissionOverFootprint).
//
// Why: a camera pixel of a dataset frame spans one to two projector pixels,
// and the panel's transmission is a box grid (the lit square of side
// sqrt(fill_factor) in each pixel, nothing between them). Point samples land
// either on a lit square or in the gap, so a 16-sample mean is 10-20 % off
// on every marker pixel, while a camera integrates the pattern over its
// pixel without that noise. Averaging the grid over the pixel's footprint in
// closed form removes that variance; the estimator's expectation is the
// point-sampled one's (the mean of t over the parallelogram is the
// expectation of t at a uniform point of it).
//
// The integral. Panel pixel (i, j) with value v_ij in [0, 1] transmits
// t = (b + (1 - b) v_ij) / fill_factor on its lit square
// [i + 1/2 - h, i + 1/2 + h] x [j + 1/2 - h, j + 1/2 + h], h = sqrt(ff) / 2,
// and 0 elsewhere and outside the panel (b: the black level). Over a convex
// parallelogram P the mean is
//   T = sum_ij t_ij area(P ∩ square_ij) / area(P),
// each area exact: row by row, the band of the lit squares cuts P into at
// most three slices whose sides are straight, and a slice's area between
// two abscissae is a closed-form integral of ramps (panel_footprint.cpp).
#pragma once

#include <cmath>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace projmark {

// P = { centre + s e1 + t e2 : s, t in [-1/2, 1/2] }, panel pixel units.
struct PanelParallelogram {
  Eigen::Vector2d centre{0, 0}, e1{1, 0}, e2{0, 1};
  double area() const { return std::abs(e1.x() * e2.y() - e1.y() * e2.x()); }
};

struct PanelGrid {
  int width = 0, height = 0;        // panel pixels
  const cv::Mat* values = nullptr;  // CV_32FC1 height x width in [0, 1]; nullptr: all 1
  double blackLevel = 0;            // b = 1 / contrast ratio
  double halfSide = 0.5;            // h = sqrt(fill_factor) / 2
  double invFill = 1;               // 1 / fill_factor
};

struct FootprintMean {
  double transmission = 0;  // T above
  // Every lit square the parallelogram overlaps has value 0 (only the black
  // level arrives), and it overlaps at least one.
  bool blackOnly = false;
  // Panel pixels whose column and row the parallelogram's bounding box
  // touches: the work done (the caller caps it).
  int cells = 0;
};

// The area of P's bounding box grown by a pixel: a bound on the panel
// pixels meanOverParallelogram visits, which callers cap. Inline and
// cheap: it runs for every camera sample.
inline double footprintSpan(const PanelParallelogram& p) {
  return (std::abs(p.e1.x()) + std::abs(p.e2.x()) + 1.0) *
         (std::abs(p.e1.y()) + std::abs(p.e2.y()) + 1.0);
}

// T over P; P must have a positive area.
FootprintMean meanOverParallelogram(const PanelGrid& grid, const PanelParallelogram& p);

}  // namespace projmark
