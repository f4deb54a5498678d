// Region-specific projection (paper Sect. 1 and 5.1): find the flat regions of
// the parts as seen from a projector, choose marker places there (or take
// explicit targets), and compute the panel positions that put each marker at
// its place, so that a marker lands where it was asked to land.
//
// A panel position p is a candidate when the marker's footprint - the panel
// disc of radius footprintScale x markerBoundingRadius around p, sampled by
// 33 rays (centre + 3 rings) - passes every test:
// - every ray hits the same part (no edge, hole or other part inside);
// - the hit points lie within planarityToleranceM of their least-squares
//   plane, and every shading normal is within normalToleranceDeg of that
//   plane's normal (no bead, crease or curvature beyond the tolerance);
// - the angle between the plane normal and the direction to the projector is
//   at most maxIncidenceDeg, and to the camera at most maxViewDeg, with the
//   camera on the lit side;
// - every footprint point is visible from the camera (unoccluded, in front,
//   inside the image by imageMarginPx).
// Automatic placement jitters a candidate grid (candidateStepPx) with the
// seed, visits candidates in a seeded random order and accepts those at least
// minSpacingM (on the part) and two footprint radii (on the panel) from the
// ones accepted before. The 3-D place of a marker is the hit of the panel ray
// through its centre; explicit targets are projected into the panel and must
// be the first surface the projector lights there.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "core/progress.h"
#include "renderer/scene_geometry.h"
#include "scenes/marker_placement.h"
#include "scenes/scene.h"

namespace projmark {

struct PlacedMarker {
  int id = -1;
  int part = -1;  // index into Scene::parts
  // Coded markers: the ring ID drawn for this marker (the spec's code_id + the
  // marker's index, modulo codedMarkerIdCount(), so placed markers differ).
  int codeId = -1;
  Eigen::Vector3d world = Eigen::Vector3d::Zero();    // target point on the part, m
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // fitted plane normal, towards the projector
  Eigen::Vector2d panelPx = Eigen::Vector2d::Zero();  // marker centre, continuous panel coords
  Eigen::Vector2d imagePx = Eigen::Vector2d::Zero();  // projectToImage(world), camera pixels
  double planarityM = 0;                              // max distance from the plane
  double normalDeviationDeg = 0;
  double incidenceDeg = 0;  // plane normal <-> direction to the projector
  double viewDeg = 0;       // plane normal <-> direction to the camera
};

// The footprint test for one panel position, with its measurements; `ok`
// says whether every criterion passed and `reason` names the first failure.
struct FootprintCheck {
  bool ok = false;
  const char* reason = "";
  PlacedMarker marker;  // filled as far as measured
};
FootprintCheck checkFootprint(const Scene& scene, const SceneGeometry& geometry, int projectorIndex,
                              const MarkerPlacementSpec& spec, const Eigen::Vector2d& panelPx);

// Chooses the places. Throws InputError if fewer than spec.count markers fit
// (unless spec.allowFewer), if a named part does not exist, or if an explicit
// target is not lit by the projector or fails the footprint test.
std::vector<PlacedMarker> placeMarkers(const Scene& scene, const SceneGeometry& geometry,
                                       int projectorIndex, const MarkerPlacementSpec& spec,
                                       const ProgressCallback& progress = {});

// Draws the placed markers into the projector's panel and id map.
void drawPlacedMarkers(ProjectorModel& projector, const MarkerSpec& marker,
                       const std::vector<PlacedMarker>& placed);

// For every projector with a placement request (ProjectorModel::placement):
// places and draws its markers. Returns the placed markers per projector.
std::vector<std::vector<PlacedMarker>> applyPlacements(Scene& scene, const SceneGeometry& geometry);

}  // namespace projmark
