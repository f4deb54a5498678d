// The projector as a pixelated area light: an LCD panel behind a thin lens.
//
// clang-format off
// | name (scene JSON) | type       | unit | default     | meaning                                      |
// |-------------------|------------|------|-------------|----------------------------------------------|
// | pose              | pose       | m    | identity    | worldFromProjector; looks along +z, panel x  |
// |                   |            |      |             | right, y down                                |
// | panel_px          | [int, int] | px   | [1920,1200] | panel resolution W x H                       |
// | fill_factor       | number     | -    | 0.85        | lit area fraction of a pixel, (0, 1]: a      |
// |                   |            |      |             | centred square of side sqrt(fill_factor) px; |
// |                   |            |      |             | the grid between pixels emits nothing        |
// | contrast_ratio    | number     | -    | 2000        | >= 1; black level b = 1 / contrast_ratio     |
// | aperture_radius_m | number     | m    | 0.005       | lens aperture radius; 0 = pinhole            |
// | focus_distance_m  | number     | m    | 1.0         | distance (along +z) of the sharp plane       |
// | fov_deg           | number     | deg  | 40          | full horizontal field of view of the panel   |
// | lens_shift        | [num, num] | -    | [0, 0]      | principal point offset as a fraction of W    |
// |                   |            |      |             | and H: cx = W (0.5 + sx), cy = H (0.5 + sy); |
// |                   |            |      |             | sy = 0.5 throws the image above the axis     |
// | power_w           | number     | W    | 1.0         | in-band radiant flux leaving the lens for a  |
// |                   |            |      |             | full-white panel                             |
// | color             | string     | -    | "white"     | white or blue (metadata for the camera band; |
// |                   |            |      |             | power_w is already in-band)                  |
// | pattern           | object     | -    | full white  | panel image, markers or grid                 |
// |                   |            |      |             | (docs/scene-format.md)                       |
// clang-format on
//
// Radiometry. Panel pixel (i, j) with value v in [0, 1] transmits
// t = b + (1 - b) v of its share of the flux, P / (W H). Its chief ray
// direction d = ((u - cx) / f, (v - cy) / f, 1) (f = focal length in panel
// px from the field of view) subtends the solid angle dw = cos^3(theta) / f^2
// (theta the angle to +z), of which the lit square is the fraction
// fill_factor. The radiant intensity of the projector through a lit part is
//   I(d) = P t f^2 / (W H fill_factor cos^3(theta))     [W/sr]
// and 0 through the grid between pixels and outside the panel, so that a
// full-white panel emits exactly P. A surface point x at distance r whose
// normal makes the angle theta_x with the direction to the lens receives
// (inverse-square and cosine law) E = I cos(theta_x) / r^2.
//
// With an aperture of radius R > 0, light leaves every lens point a: the
// ray a -> x crosses the focus plane z = focus_distance at p, and p's
// pinhole projection selects the panel pixel (a thin lens focuses every
// panel pixel onto the focus plane). The lens radiance toward x is
//   L(a -> x) = I(d(p)) / (pi R^2 cos(theta_a))
// with theta_a the angle of a -> x to +z, so the aperture-integrated
// irradiance equals the pinhole value for points on the focus plane and
// blurs the panel by a disc of diameter 2 R |z - z_f| / z_f elsewhere.
//
// As a Light (renderer/light.h): next-event estimation samples the lens
// uniformly in area (solid-angle pdf r^2 / (pi R^2 cos_a); a pinhole is a
// point light, weight 1), and rays that meet the lens from the front collect
// L(a -> x) with the power heuristic against that pdf.
//
// Camera hits (depth 0) take the panel's transmission averaged over the
// camera pixel's footprint instead of at one point (emissionOverFootprint,
// renderer/panel_footprint.h says why): the pixel's footprint on the
// surface, carried onto the panel through the Jacobian of x -> panel
// position at the sampled lens point, is a parallelogram over which the box
// grid and the pattern are integrated in closed form. Its centre is the
// pixel's, not the sample's (the sample's offset in the pixel is taken
// back), so that averaging over the jittered samples does not blur the
// pattern by a second pixel: the expectation over the pixel is the
// point-sampled estimator's wherever the rest of the integrand (cosines,
// distance, BSDF, visibility) is constant across the pixel, and close to
// it where it varies smoothly (the test: renderer/projector_test.cpp
// against 10^5 point samples per pixel). Footprints whose bounding box,
// grown by a pixel, spans more than kMaxFootprintCells panel pixels
// (grazing hits) take the point.
//
// The projector's defocus at camera hits (lensPoints > 1). Seen from lens
// point a (projector frame, a_z = 0) the surface point x lands on the panel
// at
//   u(a) = focal x_xy / x_z + c + focal (1 / z_f - 1 / x_z) a_xy,
// so over the uniform aperture the panel positions fill a disc of radius
//   r = focal R |1 / z_f - 1 / x_z|   (panel px; focal: the lens-to-panel
// distance in panel px),
// and the estimator's expectation is the footprint mean convolved with
// that disc. One sampled lens point leaves the disc's variation as noise
// (most of the markers' noise in the datasets: docs/dataset-spec.md). The
// panel lookup therefore takes the mean of the footprint integral over
// K = min(lensPoints, ceil(2 pi r^2)) aperture points (about two per panel
// pixel of the disc): M rings x N sectors, N ~ 2 M, in the disc's
// equal-area coordinates (s, phi) = (|d|^2, angle / 2 pi) of the sampled
// point d: ring i at s = (i + s_d) / M (i + 1 - s_d in odd rings), sector j
// at phi_d + (j + i / M) / N. Each ring is uniform on its stratum and each
// point on its ring, so the mean is unbiased, and the points move
// continuously with d, so the sampler's stratification of d across a
// pixel's samples still pays (a wrapped lattice, s_d + i / M mod 1, lost
// it: 0.48 instead of 0.22 of the noise in the rendered test with points
// everywhere). Black or uniform panel around x takes one point
// (emissionOverFootprint). The sampled point alone still carries the
// radiometry (its cos, distance and shadow ray): the panel term and the
// rest of the integrand vary independently enough over a 5 mm aperture
// that the product's mean stays within the tests' tolerances
// (ProjectorDefocus, ProjectorFootprint). A moment-matched parallelogram
// (the footprint widened by the disc's covariance, one integral) was tried
// and is not used: its sharp edges against the pixel grid put single
// points up to 14 % off a constant panel at r = 0.5 px (fill factor 0.6).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "renderer/bsdf.h"
#include "renderer/light.h"
#include "renderer/panel_footprint.h"
#include "scenes/scene.h"

namespace projmark {

// One camera pixel's footprint at a camera hit x: the displacement of the
// hit on its tangent plane per pixel step in image x and y (world, m), and
// the sample's position relative to the pixel's centre (pixels, each in
// [-1/2, 1/2)).
struct PixelFootprint {
  Eigen::Vector3d dpdx, dpdy;
  Eigen::Vector2d offset;
};

class ProjectorLight {
 public:
  // Footprints covering more panel pixels than this are point-sampled.
  static constexpr int kMaxFootprintCells = 64;
  // The most aperture points one footprint estimate takes (above).
  static constexpr int kMaxLensPoints = 32;

  static constexpr LightKind kKind = LightKind::Projector;

  // lensPoints: the most aperture points per footprint estimate (above;
  // RenderSettings::projectorLensPoints), in [1, kMaxLensPoints]; 1: the
  // sampled point only.
  explicit ProjectorLight(const ProjectorModel& model, int lensPoints = 1);

  const ProjectorModel& model() const { return *model_; }
  double apertureRadius() const { return model_->apertureRadiusM; }
  Eigen::Vector3d position() const { return worldFromProjector_.translation(); }
  Eigen::Vector3d axis() const { return worldFromProjector_.linear().col(2); }

  // World position of the lens point with disc coordinates (dx, dy) in the
  // unit disc.
  Eigen::Vector3d lensPoint(double dx, double dy) const;

  // Radiant intensity per unit projected lens area toward world point `x`
  // from lens point `a` (world): I(d(p)) / cos^3-free form as above; returns
  // the pair (I, cos(theta_a)). I = 0 when x is behind the projector, the ray
  // crosses the grid between pixels or misses the panel.
  struct Emission {
    double intensity = 0;  // W/sr, I(d(p))
    double cosTheta = 0;   // cos of the angle of a -> x to the optical axis
    Eigen::Vector2d panelPx{0, 0};
    // The panel pixel is 0: x gets only the black level (1 / contrast ratio
    // of white), which lights the whole frustum.
    bool blackOnly = false;
  };
  Emission emission(const Eigen::Vector3d& a, const Eigen::Vector3d& x) const;
  // The same with the transmission averaged over the panel image of the
  // camera pixel footprint `fp` at x (see the top of this file). `pointed`
  // (if given) is set when the footprint was too large and the point was
  // used. keepBlack() is called, before the integral, when no panel pixel
  // near the footprint is lit (only the black level can arrive): false
  // skips the sample (intensity 0, blackOnly set), so that a black-level
  // roulette (RenderSettings::blackLevelRayRate) spares the integral too.
  // keepBlack: nullptr without a roulette.
  template <class KeepBlack>
  Emission emissionOverFootprint(const Eigen::Vector3d& a, const Eigen::Vector3d& x,
                                 const PixelFootprint& fp, bool* pointed,
                                 KeepBlack* keepBlack) const;
  Emission emissionOverFootprint(const Eigen::Vector3d& a, const Eigen::Vector3d& x,
                                 const PixelFootprint& fp, bool* pointed = nullptr) const {
    return emissionOverFootprint(a, x, fp, pointed, static_cast<bool (*)()>(nullptr));
  }
  // Whether a panel pixel with a value > 0 may lie under p (false: none
  // does; checked on 8 x 8-pixel blocks around p's bounding box, grown by
  // `grow` panel px on every side).
  bool patternUnder(const PanelParallelogram& p, double grow = 0) const;
  // Whether every panel pixel around p (its bounding box grown by `grow`
  // panel px, in 8 x 8 blocks, inside the panel) has the same value.
  bool uniformUnder(const PanelParallelogram& p, double grow) const;
  // Whether p's bounding box meets the panel.
  bool overlapsPanel(const PanelParallelogram& p) const {
    const double hx = 0.5 * (std::abs(p.e1.x()) + std::abs(p.e2.x()));
    const double hy = 0.5 * (std::abs(p.e1.y()) + std::abs(p.e2.y()));
    return p.centre.x() + hx > 0 && p.centre.y() + hy > 0 &&
           p.centre.x() - hx < model_->panelWidth && p.centre.y() - hy < model_->panelHeight;
  }
  const PanelGrid& panelGrid() const { return grid_; }

  // The panel transmission t / fill_factor at continuous panel coordinates
  // (0 in the grid between pixels and outside the panel).
  double panelTransmission(const Eigen::Vector2d& panelPx) const;
  // The same, and whether the pixel's panel value is 0 (where it is > 0).
  double panelTransmission(const Eigen::Vector2d& panelPx, bool& blackOnly) const;

  // Ray-aperture intersection for paths that hit the lens from the front:
  // true with the distance t along (o, d) (d unit) if the ray meets the disc.
  bool intersectAperture(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double& t) const;

  // The marker id of panel pixel panelPx (inside the panel), -1 without an id map.
  int markerId(const Eigen::Vector2d& panelPx) const {
    return model_->markerIds.empty()
               ? -1
               : model_->markerIds.at<int>(int(panelPx.y()), int(panelPx.x()));
  }
  bool insidePanel(const Eigen::Vector2d& px) const {
    return px.x() >= 0 && px.y() >= 0 && px.x() < model_->panelWidth &&
           px.y() < model_->panelHeight;
  }

  // Light interface (renderer/light.h).
  bool sampledByNextEvent() const { return true; }
  bool reachableByRays() const { return apertureRadius() > 0; }
  LightSample sample(const Eigen::Vector3d& xo, double u1, double u2) const {
    if (apertureRadius() > 0) {
      const Eigen::Vector2d disc = sampleUnitDisc(u1, u2);
      return towardPoint(lensPoint(disc.x(), disc.y()), xo);
    }
    return towardPoint(position(), xo);
  }
  LightPoint arriving(const LightSample& s, const Eigen::Vector3d& x) const {
    return lightPoint(emission(s.a, x), s.dist, s.dist2);
  }
  // arriving() with the transmission averaged over camera pixel footprint
  // fp (keepBlack: emissionOverFootprint).
  template <class KeepBlack>
  LightPoint arrivingOverFootprint(const LightSample& s, const Eigen::Vector3d& x,
                                   const PixelFootprint& fp, bool* pointed,
                                   KeepBlack* keepBlack) const {
    return lightPoint(emissionOverFootprint(s.a, x, fp, pointed, keepBlack), s.dist, s.dist2);
  }
  // I cos f / r^2 times the power heuristic's weight against pdfBsdf with
  // p_l = r^2 / s (s = pi R^2 cos_a): w / r^2 = r^2 / (r^4 + (pdfBsdf s)^2);
  // a pinhole: w = 1. `pick` is 1: every projector gets a sample.
  double estimate(const LightPoint& lp, const LightSample& s, double beta, double cosSurface,
                  double f, double pdfBsdf, double) const {
    const double r = apertureRadius();
    double wOverDist2;
    if (r > 0) {
      const double sArea = kPi * r * r * lp.cosLight;
      const double pbs = pdfBsdf * sArea;
      wOverDist2 = s.dist2 / (s.dist2 * s.dist2 + pbs * pbs);
    } else {
      wOverDist2 = 1.0 / s.dist2;
    }
    return beta * lp.value * cosSurface * f * wOverDist2;
  }
  // The lens, from the front.
  bool intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double tMax,
                 LightPoint& out) const {
    double t;
    if (!intersectAperture(o, d, t) || !(t < tMax)) return false;
    out = lightPoint(emission(o + t * d, o), t, t * t);
    return true;
  }
  double emitted(const LightPoint& lp) const {
    const double r2 = apertureRadius() * apertureRadius();
    return lp.value / (kPi * r2 * lp.cosLight);
  }
  double pdf(const LightPoint& lp, double pick) const {
    const double r2 = apertureRadius() * apertureRadius();
    return pick * lp.dist * lp.dist / (kPi * r2 * lp.cosLight);
  }

 private:
  const ProjectorModel* model_;
  Transform worldFromProjector_, projectorFromWorld_;
  double focal_, cx_, cy_, black_, invFill_, halfSide_, fluxPerPixel_, invFocus_;
  int lensPoints_;
  PanelGrid grid_;
  // Whether each 8 x 8 block of panel pixels holds a value > 0 (empty: the
  // panel is all white).
  static constexpr int kBlock = 8;
  std::vector<std::uint8_t> litBlocks_;
  // Each block's value where all its pixels share it, else kMixedBlock.
  static constexpr float kMixedBlock = -1.0f;
  std::vector<float> blockValues_;
  int blocksX_ = 0;

  static LightPoint lightPoint(const Emission& e, double dist, double dist2) {
    LightPoint lp;
    lp.dist = dist;
    lp.dist2 = dist2;
    lp.cosLight = e.cosTheta;
    lp.value = e.intensity;
    lp.blackLevelOnly = e.blackOnly;
    lp.panelPx = e.panelPx;
    return lp;
  }
  PanelParallelogram parallelogram(const Eigen::Vector3d& a, const Eigen::Vector3d& ax,
                                   const Eigen::Vector2d& panelPx, const PixelFootprint& fp) const;
  // The aperture points of a footprint estimate at x (projector frame) for
  // the sampled lens point a: their count K (1: a alone).
  // r: the disc's radius.
  int lensPointCount(const Eigen::Vector3d& x, double& r) const {
    r = focal_ * model_->apertureRadiusM * std::abs(invFocus_ - 1.0 / x.z());
    const double k = std::ceil(2.0 * kPi * r * r);
    return k >= lensPoints_ ? lensPoints_ : k > 1 ? int(k) : 1;
  }
  // The transmission averaged over the footprints at K > 1 aperture points
  // (above); false: keepBlack() declined (black level only, skipped).
  template <class KeepBlack>
  bool meanOverAperture(const Eigen::Vector3d& a, const Eigen::Vector3d& x,
                        const PixelFootprint& fp, int k, bool* pointed, KeepBlack* keepBlack,
                        double& t, bool& blackOnly) const;
};

// Inline: the integrator calls these per path vertex and per ray.
inline double ProjectorLight::panelTransmission(const Eigen::Vector2d& px) const {
  bool blackOnly;
  return panelTransmission(px, blackOnly);
}

inline double ProjectorLight::panelTransmission(const Eigen::Vector2d& px, bool& blackOnly) const {
  const ProjectorModel& m = *model_;
  if (!(px.x() >= 0 && px.y() >= 0 && px.x() < m.panelWidth && px.y() < m.panelHeight)) return 0;
  int i = static_cast<int>(px.x()), j = static_cast<int>(px.y());
  // The lit square is centred in the pixel.
  if (std::abs(px.x() - i - 0.5) > halfSide_ || std::abs(px.y() - j - 0.5) > halfSide_) return 0;
  double v = m.panel.empty() ? 1.0 : m.panel.at<float>(j, i);
  blackOnly = v == 0;
  return (black_ + (1.0 - black_) * v) * invFill_;
}

inline ProjectorLight::Emission ProjectorLight::emission(const Eigen::Vector3d& aWorld,
                                                         const Eigen::Vector3d& xWorld) const {
  Emission e;
  Eigen::Vector3d a = projectorFromWorld_ * aWorld;
  Eigen::Vector3d x = projectorFromWorld_ * xWorld;
  Eigen::Vector3d ax = x - a;
  if (ax.z() <= 0) return e;
  const double invZ = 1.0 / ax.z();
  e.cosTheta = ax.z() / ax.norm();
  // Where the ray a -> x crosses the focus plane, and that point's chief ray
  // (the pinhole projection p / zf).
  const double toFocus = (1.0 - a.z() * invFocus_) * invZ;
  double dx = a.x() * invFocus_ + ax.x() * toFocus;
  double dy = a.y() * invFocus_ + ax.y() * toFocus;
  e.panelPx = {focal_ * dx + cx_, focal_ * dy + cy_};
  double t = panelTransmission(e.panelPx, e.blackOnly);
  if (t <= 0) return e;
  // 1 / cos^3 of the chief ray = q^(3/2), q = 1 + dx^2 + dy^2.
  const double q = 1.0 + dx * dx + dy * dy;
  e.intensity = fluxPerPixel_ * t * focal_ * focal_ * (q * std::sqrt(q));
  return e;
}

// Out of line: the integrator's vertex() is flattened, and with this body
// inlined into it the plate renders 5 % slower (projmark render
// scenes/plate.json --spp 16 --threads 1, A B twice).
template <class KeepBlack>
[[gnu::noinline]] ProjectorLight::Emission ProjectorLight::emissionOverFootprint(
    const Eigen::Vector3d& aWorld, const Eigen::Vector3d& xWorld, const PixelFootprint& fp,
    bool* pointed, KeepBlack* keepBlack) const {
  Emission e;
  const Eigen::Vector3d a = projectorFromWorld_ * aWorld;
  const Eigen::Vector3d x = projectorFromWorld_ * xWorld;
  const Eigen::Vector3d ax = x - a;
  if (ax.z() <= 0) return e;
  const double invZ = 1.0 / ax.z();
  e.cosTheta = ax.z() / ax.norm();
  const double toFocus = (1.0 - a.z() * invFocus_) * invZ;
  const double dx = a.x() * invFocus_ + ax.x() * toFocus;
  const double dy = a.y() * invFocus_ + ax.y() * toFocus;
  e.panelPx = {focal_ * dx + cx_, focal_ * dy + cy_};
  double r = 0;
  int points = lensPoints_ > 1 && model_->apertureRadiusM > 0 ? lensPointCount(x, r) : 1;
  const PanelParallelogram p = parallelogram(a, ax, e.panelPx, fp);
  if (points > 1) {
    // Where the panel is black around x only the black level (1 / contrast
    // of white) arrives, whose lens noise is not worth the integrals; where
    // it is uniform (flat lit negatives, the inside of a marker) only the
    // pixel grid's moire varies over the disc, which is left sampled. Every
    // aperture point's footprint lies within r (and the Jacobian's change
    // over the aperture, well under a pixel) of the lens centre's; decided
    // on that one, not on the sampled point's, so that the choice does not
    // depend on the sample (unbiased). Grazing footprints (and NaN) take
    // the point below.
    const Eigen::Vector3d c(0, 0, a.z());
    const Eigen::Vector3d cx = x - c;
    const double toC = (1.0 - c.z() * invFocus_) / cx.z();
    const PanelParallelogram p0 =
        parallelogram(c, cx, {focal_ * cx.x() * toC + cx_, focal_ * cx.y() * toC + cy_}, fp);
    if (!(footprintSpan(p0) <= kMaxFootprintCells) || !patternUnder(p0, r + 1.0) ||
        uniformUnder(p0, r + 1.0))
      points = 1;
  }
  double t;
  if (points > 1) {
    if (!meanOverAperture(a, x, fp, points, pointed, keepBlack, t, e.blackOnly)) return e;
    if (t <= 0) return e;
    const double q = 1.0 + dx * dx + dy * dy;
    e.intensity = fluxPerPixel_ * t * focal_ * focal_ * (q * std::sqrt(q));
    return e;
  }
  const double area = p.area();
  if (!(area > 0) || !(footprintSpan(p) <= kMaxFootprintCells)) {  // NaN and inf too
    if (pointed) *pointed = true;
    t = panelTransmission(e.panelPx, e.blackOnly);
  } else {
    if (!overlapsPanel(p)) return e;  // nothing arrives: no roulette
    if (keepBlack && !patternUnder(p) && !(*keepBlack)()) {
      e.blackOnly = true;
      return e;
    }
    const FootprintMean m = meanOverParallelogram(grid_, p);
    t = m.transmission;
    e.blackOnly = m.blackOnly;
  }
  if (t <= 0) return e;
  const double q = 1.0 + dx * dx + dy * dy;
  e.intensity = fluxPerPixel_ * t * focal_ * focal_ * (q * std::sqrt(q));
  return e;
}

template <class KeepBlack>
bool ProjectorLight::meanOverAperture(const Eigen::Vector3d& a, const Eigen::Vector3d& x,
                                      const PixelFootprint& fp, int k, bool* pointed,
                                      KeepBlack* keepBlack, double& t, bool& blackOnly) const {
  // M rings x N sectors (projector.h), M N <= k.
  const int m = std::max(1, int(std::sqrt(0.5 * k) + 0.5));
  const int n = std::max(1, k / m);
  const double radius = model_->apertureRadiusM, inv = 1.0 / radius;
  const double s0 = (a.x() * a.x() + a.y() * a.y()) * inv * inv;
  const double phi0 = std::atan2(a.y(), a.x()) * (0.5 / kPi);
  PanelParallelogram ps[kMaxLensPoints];
  Eigen::Vector2d us[kMaxLensPoints];
  bool whole[kMaxLensPoints];  // the footprint's integral (else the point)
  int count = 0;
  bool pattern = false;
  for (int i = 0; i < m; ++i) {
    // Ring i: the equal-area stratum [i / m, (i + 1) / m] of |d|^2, mirrored
    // in every other ring, so that the points move continuously with d.
    const double s = (i + (i % 2 ? 1.0 - s0 : s0)) / m;
    const double rho = radius * std::sqrt(std::min(1.0, s));
    for (int j = 0; j < n; ++j, ++count) {
      const double phi = 2.0 * kPi * (phi0 + (j + double(i) / m) / n);
      const Eigen::Vector3d ak(rho * std::cos(phi), rho * std::sin(phi), a.z());
      const Eigen::Vector3d axk = x - ak;
      const double toFocus = (1.0 - ak.z() * invFocus_) / axk.z();
      us[count] = {focal_ * (ak.x() * invFocus_ + axk.x() * toFocus) + cx_,
                   focal_ * (ak.y() * invFocus_ + axk.y() * toFocus) + cy_};
      ps[count] = parallelogram(ak, axk, us[count], fp);
      whole[count] =
          ps[count].area() > 0 && footprintSpan(ps[count]) <= kMaxFootprintCells;  // NaN too
      pattern = pattern || !whole[count] || patternUnder(ps[count]);
    }
  }
  if (keepBlack && !pattern && !(*keepBlack)()) {
    blackOnly = true;
    t = 0;
    return false;
  }
  double sum = 0;
  bool black = true, lit = false;
  for (int c = 0; c < count; ++c) {
    double tc;
    bool bc = false;
    if (!whole[c]) {
      if (pointed) *pointed = true;
      tc = panelTransmission(us[c], bc);
    } else {
      if (!overlapsPanel(ps[c])) continue;
      const FootprintMean fm = meanOverParallelogram(grid_, ps[c]);
      tc = fm.transmission;
      bc = fm.blackOnly;
    }
    if (!(tc > 0)) continue;
    sum += tc;
    lit = true;
    black = black && bc;
  }
  t = sum / count;
  blackOnly = lit && black;
  return true;
}

inline Eigen::Vector3d ProjectorLight::lensPoint(double dx, double dy) const {
  double r = model_->apertureRadiusM;
  return worldFromProjector_ * Eigen::Vector3d(r * dx, r * dy, 0.0);
}

inline bool ProjectorLight::intersectAperture(const Eigen::Vector3d& oWorld,
                                              const Eigen::Vector3d& dWorld, double& t) const {
  double r = model_->apertureRadiusM;
  if (r <= 0) return false;
  Eigen::Vector3d o = projectorFromWorld_ * oWorld;
  Eigen::Vector3d d = projectorFromWorld_.linear() * dWorld;
  if (d.z() >= 0 || o.z() <= 0) return false;  // only light leaving the front of the lens
  t = -o.z() / d.z();
  Eigen::Vector3d h = o + t * d;
  return h.x() * h.x() + h.y() * h.y() <= r * r;
}

static_assert(Light<ProjectorLight>);

}  // namespace projmark
