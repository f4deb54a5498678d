// Things that stand on the surfaces the camera sees: clips, plugs, bolts,
// brackets, boxes and labels on the part, on the table and the walls of the
// cell. A real photograph of a part is full of bright and dark objects of
// every size with their own shading and shadows; these are the windows that
// keep a Haar stage's false alarm rate up where rendered metal alone is
// smooth. Each object is a box, a cylinder or a flat label (a box 0.5-1.5 mm
// thick) standing on the surface point a camera ray hits, its axis along the
// surface normal, turned by a random angle about it; painted (diffuse with a
// GGX layer) or bare metal. Drawn per frame from the clutter's own stream
// (validation/test: keyed by the pose, so every exposure and tilt of a pose
// shows the same objects), after the markers are placed: objects keep clear
// of every labelled marker by 3 of its bounding radii plus their own extent,
// in the image and on the projector's panel, so none hides a marker or
// catches its light.
//
// "clutter" in a dataset spec (absent: no clutter, same bytes as without it):
//
// clang-format off
// | name              | type     | unit | default                          | meaning                                   |
// |-------------------|----------|------|----------------------------------|-------------------------------------------|
// | sets              | [string] | -    | ["negatives", "validation",      | sets whose frames get clutter             |
// |                   |          |      | "test"]                          | ("positives" may be added)                |
// | objects           | dist     | -    | 0                                | objects per frame                         |
// | size_mm           | dist     | mm   | range 8-120                      | an object's longest side                  |
// | aspect            | dist     | -    | range 0.15-1                     | each other side / the longest side        |
// | label_fraction    | number   | -    | 0.3                              | share of flat labels                      |
// | cylinder_fraction | number   | -    | 0.3                              | share of cylinders (the rest: boxes)      |
// | albedo            | dist     | -    | range 0.03-0.9                   | painted objects' diffuse albedo           |
// | metal_fraction    | number   | -    | 0.25                             | share of bare metal objects               |
// | print_fraction    | number   | -    | 0.5                              | share of labels with print on them        |
// clang-format on
// Materials: painted: diffuse_specular, albedo from `albedo`, specular weight
// 0-0.3, GGX alpha 0.1-0.5, f0 0.9; bare metal: conductor, alpha 0.05-0.4,
// f0 0.5-0.95. A printed label carries, in an ink that contrasts with it
// (albedo 0.02-0.1 on a label brighter than 0.45, else 0.6-0.9) as a 0.1 mm
// layer: 1-4 marks (rectangles of 10-40 % of its face), a chessboard (a
// calibration target, 3-9 x 3-7 squares), text (2-6 lines of words) or a
// barcode (15-40 bars), each kind a quarter of the prints.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "core/rng.h"
#include "generator/dataset_spec.h"
#include "generator/work_plan.h"
#include "renderer/scene_geometry.h"
#include "scenes/scene.h"

namespace projmark {

// Whether the spec's clutter applies to frames of `set`.
bool clutterAppliesTo(const ClutterSpec& spec, SetKind set);

// A labelled marker the clutter keeps clear of: its centre and bounding
// radius in camera pixels (nothing may hide it from the camera) and on the
// projector's panel (nothing may catch its light before the surface does).
struct ClutterKeepClear {
  Eigen::Vector2d centerPx = Eigen::Vector2d::Zero();
  double radiusPx = 0;
  Eigen::Vector2d panelPx = Eigen::Vector2d::Zero();
  double panelRadiusPx = 0;
};

// Draws the frame's objects from `rng` and adds them to `scene` as parts
// (after the ones it has; `geo` is the geometry of those, for the camera
// rays). Returns the frame's record: one entry per object placed.
nlohmann::json addClutter(const ClutterSpec& spec, const SceneGeometry& geo,
                          const std::vector<ClutterKeepClear>& keepClear, Scene& scene, Rng& rng);

}  // namespace projmark
