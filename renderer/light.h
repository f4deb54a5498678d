// What a light is to the integrator (renderer/render.cpp): a source it can
// sample toward a shading point (next-event estimation) and that rays can
// meet (camera and BSDF-sampled rays), with the pdf that weighs the two
// strategies against each other (multiple importance sampling, power
// heuristic). Three kinds, one file each:
//   ProjectorLight   renderer/projector.h   pixelated panel behind a thin lens
//   AreaLampEmitter  renderer/area_lamp.h   one-sided rectangle, uniform radiance
//   DomeEmitter      renderer/dome_light.h  radiance from every direction at infinity
// The set is closed, so the integrator dispatches statically (one loop per
// kind, in the order projectors, lamps, dome) and the concept below is the
// interface each kind satisfies: no virtual call per ray.
#pragma once

#include <cmath>
#include <concepts>

#include <Eigen/Core>

namespace projmark {

enum class LightKind { Projector, Lamp, Dome };

// A point sampled on a light and the unit direction to it from the shading
// point xo (the ray's origin: the surface point lifted off the surface).
// Left uninitialised by construction (the integrator keeps arrays of them
// per vertex); sample() fills every member.
struct LightSample {
  Eigen::Vector3d a;   // on the light, world (the dome: xo + wi)
  Eigen::Vector3d wi;  // unit, xo -> a
  double dist2, dist;  // |a - xo|^2 and |a - xo| (the dome: +inf)
};

// What a light sends along one line between it and a point: toward a
// shading point from a sampled point (arriving()), or back along a ray that
// met it (intersect()).
struct LightPoint {
  double dist = 0, dist2 = 0;  // distance from the point or ray origin, and its square
  // cos of the angle at the light between the line and its emitting axis
  // (lamp normal, projector optical axis); 1 for the dome.
  double cosLight = 0;
  // > 0 when light travels along the line: the projector's radiant intensity
  // I (W/sr), a lamp's or the dome's radiance (W/(m^2 sr)).
  double value = 0;
  // Projector: the panel pixel is 0, only the black level arrives
  // (RenderSettings::blackLevelRayRate may skip such samples).
  bool blackLevelOnly = false;
  Eigen::Vector2d panelPx{0, 0};  // projector: continuous panel coordinates (AOVs)
};

// `pick` below: the probability that next-event estimation samples this
// light at the vertex (1 when every light gets a sample, a lamp's selection
// probability with one-sample selection); the light's pdf is pick x its
// solid-angle pdf.
template <class L>
concept Light = requires(const L& light, const Eigen::Vector3d& p, const Eigen::Vector3d& d,
                         double u, const LightSample& s, const LightPoint& lp, LightPoint& out) {
  { L::kKind } -> std::convertible_to<LightKind>;
  // Whether next-event estimation samples it (the dome: no, BSDF sampling of
  // a smooth surround has low variance) and whether a ray can meet it
  // (a pinhole projector: no).
  { light.sampledByNextEvent() } -> std::same_as<bool>;
  { light.reachableByRays() } -> std::same_as<bool>;
  // A point toward shading point p from two uniforms in [0, 1).
  { light.sample(p, u, u) } -> std::same_as<LightSample>;
  // What arrives at surface point p (un-lifted) from sample s; value 0: nothing.
  { light.arriving(s, p) } -> std::same_as<LightPoint>;
  // The MIS-weighted next-event estimate for sample s:
  //   beta f cosSurface Le / p_l x p_l^2 / (p_l^2 + pdfBsdf^2)
  // arguments (lp, s, beta, cosSurface, f, pdfBsdf, pick); each kind folds it
  // into one division.
  { light.estimate(lp, s, u, u, u, u, u) } -> std::same_as<double>;
  // Whether ray (p, d), d unit, meets the light before distance u; fills out.
  { light.intersect(p, d, u, out) } -> std::same_as<bool>;
  // Radiance toward the ray's origin (W/(m^2 sr)) and pick x the solid-angle
  // pdf of sample() choosing that direction.
  { light.emitted(lp) } -> std::same_as<double>;
  { light.pdf(lp, u) } -> std::same_as<double>;
};

// The sample toward point a from xo.
inline LightSample towardPoint(const Eigen::Vector3d& a, const Eigen::Vector3d& xo) {
  LightSample s;
  s.a = a;
  s.wi = a - xo;
  s.dist2 = s.wi.squaredNorm();
  s.dist = std::sqrt(s.dist2);
  s.wi *= 1.0 / s.dist;
  return s;
}

// The power heuristic's weight of a strategy with pdf a against one with pdf b.
inline double powerHeuristic(double a, double b) {
  double a2 = a * a, b2 = b * b;
  return a2 + b2 > 0 ? a2 / (a2 + b2) : 0.0;
}

}  // namespace projmark
