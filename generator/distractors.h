// Marker-like things that are not markers, for the frames that stand in for
// photographs (negatives, validation, test; never the positives): what a
// Haar stage must learn to reject to keep its false-alarm rate near its
// target on a real shop floor.
//
// Projected by the projector (drawn into its panel, no marker id, so they
// are background to the labels):
//   - fringe fields: the structured-light sensor's own sinusoidal fringes or
//     binary stripes over a rectangle of the view, or the checkerboard a
//     projector-camera calibration projects;
//   - shapes: other marker shapes than the dataset's (square, circle, cross,
//     coded ring), of other sizes and rotations;
//   - partial markers: the dataset's marker cut by a straight line (a
//     detection on part of a marker is a false positive, paper Sect. 3.4);
//   - patches: lit rectangles whose edges and corners are marker-sized;
//   - lines: one or two lit bars meeting in a crossing, a T or an L (seams,
//     panel edges, grid and cable lines: what a cross is made of, with
//     arms that are not a cross's).
// In the scene:
//   - LEDs: small emitting rectangles (indicator lights) on the part.
//
// "distractors" in a dataset spec (every count 0 by default: no draw, same
// bytes as without the object):
//
// clang-format off
// | name                   | type   | unit          | default        | meaning                                     |
// |------------------------|--------|---------------|----------------|---------------------------------------------|
// | fringe_fraction        | number | -             | 0              | share of frames with one fringe field       |
// | fringe_period_px       | dist   | panel px      | range 6-40     | fringe period                               |
// | fringe_binary_fraction | number | -             | 0.5            | share of fields that are binary stripes     |
// | fringe_coverage        | dist   | -             | range 0.2-0.8  | field side / view side on the panel         |
// | fringe_level           | dist   | -             | range 0.3-1    | panel value of the fringes' crests          |
// | fringe_checker_fraction | number | -            | 0              | share of fields that are checkerboards      |
// | checker_square         | dist   | x marker size | range 0.5-2    | a checkerboard's square side                |
// | shapes                 | dist   | -             | 0              | other shapes per frame                      |
// | shape_size             | dist   | x marker size | range 0.4-2.5  | their size (side or diameter)               |
// | partial_markers        | dist   | -             | 0              | cut markers per frame                       |
// | partial_keep           | dist   | -             | range 0.3-0.7  | share of the marker's extent kept           |
// | patches                | dist   | -             | 0              | lit rectangles per frame                    |
// | patch_size             | dist   | x marker size | range 0.5-4    | their sides                                 |
// | patch_level            | dist   | -             | range 0.3-1    | their panel value                           |
// | lines                  | dist   | -             | 0              | line figures per frame                      |
// | line_length            | dist   | x marker size | range 1.5-6    | each line's length                          |
// | line_width             | dist   | x marker size | range 0.05-0.4 | the lines' width                            |
// | line_level             | dist   | -             | range 0.3-1    | their panel value                           |
// | line_pair_fraction     | number | -             | 0.8            | share of figures that are two lines meeting |
// | leds                   | dist   | -             | 0              | indicator LEDs on the part per frame        |
// | led_size_mm            | dist   | mm            | range 2-6      | LED side                                    |
// | led_radiance           | dist   | x L_sat       | range 1-20     | LED radiance (L_sat: docs/dataset-spec.md)  |
// clang-format on
// Projected distractors keep 3 marker bounding radii of clearance (beyond
// their own extent) from every labelled marker, LEDs 4, so no label's ring
// sees them. Their draws come from their
// own stream (validation/test: keyed by the pose, so every exposure and tilt
// of a pose shows the same ones).
#pragma once

#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "generator/dataset_spec.h"
#include "scenes/marker.h"

namespace projmark {

// One projected distractor, fully decided (a frame recipe holds them).
struct PanelDistractor {
  enum class Kind { Fringe, Shape, PartialMarker, Patch, Lines };
  Kind kind = Kind::Shape;
  Eigen::Vector2d centerPx = Eigen::Vector2d::Zero();  // panel px
  double level = 1;                                    // panel value (crest for fringes)
  double angleDeg = 0;  // fringe direction, patch rotation, partial cut direction
  // Fringe, Patch: half sides of the (rotated) rectangle, panel px.
  double halfWidthPx = 0, halfHeightPx = 0;
  double periodPx = 0, phase = 0;  // Fringe
  bool binary = false;             // Fringe: stripes instead of a sinusoid
  bool checker = false;            // Fringe: a checkerboard of side periodPx / 2
  MarkerSpec shape;                // Shape, PartialMarker
  double keep = 1;                 // PartialMarker: share of the extent kept
  // Lines: `lineCount` (1 or 2) bars of width lineWidthPx through centerPx,
  // line k along lineAngleDeg[k], lineLengthPx[k] long, with the share
  // lineAt[k] of its length before centerPx (0 or 1: the line ends there).
  int lineCount = 0;
  double lineWidthPx = 0;
  double lineAngleDeg[2] = {0, 0}, lineLengthPx[2] = {0, 0}, lineAt[2] = {0.5, 0.5};
  nlohmann::json toJson() const;
};

const char* panelDistractorKindName(PanelDistractor::Kind k);

// Draws a distractor into a panel (CV_32FC1, combined with max; pixels
// outside the panel are skipped). The id map is not touched.
void drawPanelDistractor(const PanelDistractor& d, cv::Mat& panel);

// Where distractors may go on the panel: the camera's view around the
// target, and the labelled markers to keep clear of.
struct DistractorRegion {
  Eigen::Vector2d centerPx = Eigen::Vector2d::Zero();  // the target on the panel
  double halfWidthPx = 0, halfHeightPx = 0;            // the view's half extents there
  int panelWidth = 0, panelHeight = 0;
  std::vector<Eigen::Vector2d> keepClear;  // marker centres
  double keepClearRadiusPx = 0;            // the markers' bounding radius
};

// One frame's projected distractors, drawn from `rng`.
std::vector<PanelDistractor> samplePanelDistractors(const DistractorSpec& spec,
                                                    const MarkerSpec& marker,
                                                    const DistractorRegion& region, Rng& rng);

}  // namespace projmark
