// The request for region-specific projection (paper Sect. 1 and 5.1): the
// "placement" block of a projector pattern. scenes/ only parses it; the
// geometry work (finding flat regions, projecting targets into the panel)
// is renderer/placement.h, run once the parts are loaded.
//
// | name                  | type     | unit | default      | meaning |
// |-----------------------|----------|------|--------------|----------------------------------------------------|
// | marker                | object   | -    | square 26 px | the marker (scenes/marker.h fields) |
// | count                 | int      | -    | 8            | markers to place automatically (no
// "targets")     | | targets               | array    | -    | none         | explicit places
// instead of "count": objects        | |                       |          |      |              |
// {"position_m": [x,y,z], "part": NAME (optional:    | |                       |          |      |
// | coordinates in that part's frame, else world)}     | | min_spacing_m         | number   | m |
// 0.05         | minimum distance between marker centres on a part  | | planarity_tolerance_m |
// number   | m    | 0.0003       | max distance of footprint points from their plane  | |
// normal_tolerance_deg  | number   | deg  | 4            | max angle of footprint shading normals
// to the plane| | footprint_scale       | number   | -    | 1.5          | checked radius / marker
// bounding radius            | | max_incidence_deg     | number   | deg  | 60           | max angle
// plane normal <-> direction to projector  | | max_view_deg          | number   | deg  | 70 | max
// angle plane normal <-> direction to camera     | | image_margin_px       | number   | px   | 8 |
// footprint kept this far inside the camera image    | | candidate_step_px     | number   | px   |
// 8            | panel grid step of the candidate search            | | parts                 |
// string[] | -    | all parts    | only place on these parts (names)                  | | seed |
// int      | -    | 0            | candidate jitter and selection order               | |
// allow_fewer           | bool     | -    | false        | place what fits instead of failing |
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/json_reader.h"
#include "scenes/marker.h"

namespace projmark {

struct MarkerTarget {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // m
  std::string part;                                    // empty: world frame
};

struct MarkerPlacementSpec {
  MarkerSpec marker;
  int count = 8;
  std::vector<MarkerTarget> targets;  // non-empty: explicit targets, count unused
  double minSpacingM = 0.05;
  double planarityToleranceM = 0.0003;
  double normalToleranceDeg = 4.0;
  double footprintScale = 1.5;
  double maxIncidenceDeg = 60.0;
  double maxViewDeg = 70.0;
  double imageMarginPx = 8.0;
  double candidateStepPx = 8.0;
  std::vector<std::string> parts;  // empty: all
  std::uint64_t seed = 0;
  bool allowFewer = false;
};

// Reads the block (fields above) and calls finish() on it.
MarkerPlacementSpec parseMarkerPlacement(const JsonReader& r);

}  // namespace projmark
