// Marker primitives drawn into the projector panel image.
//
// Parameters of a marker (JSON object, e.g. {"shape": "square", "size_px": 26}):
//
// | name               | type   | unit             | default  | meaning |
// |--------------------|--------|------------------|----------|-------------------------------------------|
// | shape              | string | -                | "square" | square, circle, cross, coded,
// template    | | size_px            | number | projector pixels | 26       | side (square, cross,
// template: longer     | |                    |        |                  |          | side) or
// outer diameter (circle, coded)   | | rotation_deg       | number | degrees          | 0        |
// in-panel rotation, counter-clockwise in   | |                    |        |                  | |
// the panel image (x right, y down)         | | cross_bar_fraction | number | -                |
// 0.3      | cross bar width / size_px, in (0, 1]      | | code_id            | int    | - | 0 |
// coded: ID in [0, codedMarkerIdCount())    | | template           | path   | -                |
// required | template: grey PNG (white = lit), relative| |                    |        | | for it
// | to the JSON file                          |
//
// Panel coordinates are continuous: pixel (i, j) covers [i, i+1) x [j, j+1),
// so its centre is (i + 0.5, j + 0.5). Coverage is the fraction of a pixel's
// area inside the shape: exact for squares and crosses (polygon clipping),
// a fixed jittered 16x16 grid for circles, coded markers and templates
// (deterministic).
#pragma once

#include <filesystem>
#include <string>

#include <opencv2/core.hpp>

#include "core/enum_names.h"
#include "core/json_reader.h"

namespace projmark {

enum class MarkerShape { Square, Circle, Cross, Coded, Template };

inline constexpr EnumNames<MarkerShape, 5> kMarkerShapeNames{
    "marker shape",
    {{{MarkerShape::Square, "square"},
      {MarkerShape::Circle, "circle"},
      {MarkerShape::Cross, "cross"},
      {MarkerShape::Coded, "coded"},
      {MarkerShape::Template, "template"}}}};

struct MarkerSpec {
  MarkerShape shape = MarkerShape::Square;
  // Side (square, cross, template's longer side) or outer diameter (circle,
  // coded), in projector pixels.
  double sizePx = 26;
  int codeId = 0;                      // coded markers only
  std::filesystem::path templatePath;  // template markers only
  // Template markers: the grey image (CV_32FC1 in [0, 1]); loaded by
  // parseMarkerSpec or loadMarkerTemplate. Empty for other shapes.
  cv::Mat templateImage;
  double rotationDeg = 0;         // counter-clockwise in the panel image
  double crossBarFraction = 0.3;  // cross bar width relative to sizePx
};

// "square" | "circle" | "cross" | "coded" | "template"; throws InputError
// naming `file` and `path` and listing the valid names.
inline MarkerShape parseMarkerShape(std::string_view name, std::string_view file = {},
                                    std::string_view path = {}) {
  return kMarkerShapeNames.parse(name, file, path);
}
inline std::string markerShapeName(MarkerShape shape) {
  return kMarkerShapeNames.name(shape);
}

// Reads {"shape": ..., "size_px": ..., ...} (fields in the table above) and
// calls finish() on the object: a caller that keeps its own keys in the same
// object (e.g. "center_px") reads them first. Shape-specific keys on another
// shape (code_id on a square) are unknown fields. Template images are loaded here, so a missing
// or unreadable file is an InputError naming the JSON path.
MarkerSpec parseMarkerSpec(const JsonReader& r);

// Loads a PNG template (any bit depth, converted to grey, scaled to [0, 1]).
// Throws InputError naming the file if it cannot be read.
cv::Mat loadMarkerTemplate(const std::filesystem::path& file);

// Checks sizes, fractions and IDs; throws InputError describing the problem.
void validateMarkerSpec(const MarkerSpec& m);

// Radius (projector pixels) of the smallest circle around the marker centre
// that holds the whole marker at any rotation.
double markerBoundingRadius(const MarkerSpec& m);

// Half extents (projector pixels) of the marker at its rotation along the
// panel's x and y axes: the marker covers centre +- these. For unrotated
// squares and circles both are sizePx / 2; at most markerBoundingRadius.
cv::Point2d markerPanelHalfExtents(const MarkerSpec& m);

// Coverage of the marker in [0, 1] at marker-local point (x, y), in projector
// pixels relative to the marker centre, before rotation (x right, y down).
// Binary except for templates (bilinear grey value).
double markerInside(const MarkerSpec& m, double x, double y);

// CV_32FC1 coverage in [0, 1] (area-sampled, anti-aliased). The image is
// N x N with N = ceil(2 * markerBoundingRadius(m)) + 2 (= ceil(sizePx) + 2 for
// unrotated squares and circles); the marker centre sits at the continuous
// point (N/2 + subpixelShiftX, N/2 + subpixelShiftY).
cv::Mat rasterizeMarker(const MarkerSpec& m, double subpixelShiftX = 0, double subpixelShiftY = 0);

// Draws marker `id` centred at continuous panel point `centerPx` into the
// projector panel image (CV_32FC1, combined with max) and the id map
// (CV_32SC1: `id` where coverage >= 0.5). Throws InputError if any part of the
// marker would fall outside the panel.
void drawMarker(const MarkerSpec& m, cv::Point2d centerPx, int id, cv::Mat& panel, cv::Mat& idMap);

}  // namespace projmark
