// The robot inspection cell around the part: a frame's part is held by
// fixture posts and toggle clamps on a table, stands before a back wall
// (with or without a daylight window) and a side wall on a floor, beside a
// neighbouring part, under ceiling light fittings, and the robot arm that
// carries the sensor stands behind the camera (seen in the metal's
// reflections). The pieces are the glTF assets of assets/cell/ (made by
// make_assets, assets/tools/cell_pieces.h); each becomes one scene part with
// the renderer material below, the lights become area lamps. Everything is
// drawn per frame from the cell's own stream keyed by the pose (every
// exposure and tilt of a validation/test pose shows the same cell), after
// the effects, so the camera and projector are those of the frame without
// the cell; markers stay on the part itself (part index 0).
//
// "cell" in a dataset spec (absent: no cell, same bytes as without it):
//
// clang-format off
// | name                   | type     | unit    | default                       | meaning                                        |
// |------------------------|----------|---------|-------------------------------|------------------------------------------------|
// | sets                   | [string] | -       | ["negatives", "validation",   | sets whose frames are shown in the cell        |
// |                        |          |         | "test"]                       | ("positives" may be added)                     |
// | fraction               | number   | -       | 1                             | share of those frames in the cell              |
// | yaw_deg                | dist     | deg     | range -20..20                 | room (walls, floor, ceiling) about the part    |
// | backdrop_mm            | dist     | mm      | range 400-2000                | back wall behind the part's far face           |
// | side_wall_mm           | dist     | mm      | range 800-2500                | side wall beside the part's side edge          |
// | fixture_drop_mm        | dist     | mm      | range 50-250                  | table top below the part's lowest point        |
// | clamps                 | dist     | -       | values 2, 3, 4                | toggle clamps on the side and top edges        |
// | cables                 | dist     | -       | values 0, 1, 2                | cables on the table or hanging off its edge    |
// | neighbours             | dist     | -       | values 0, 1                   | neighbouring parts beside the part (0-2)       |
// | neighbour_parts        | [string] | -       | ["door", "bpillar", "plate"]  | the parts a neighbour is drawn from            |
// | neighbour_gap_mm       | dist     | mm      | range 50-400                  | gap between the part and a neighbour           |
// | robot                  | number   | -       | 1                             | share of cell frames with the robot arm        |
// | ceiling_lights         | dist     | -       | values 1, 2, 3                | ceiling light fittings (1.2 x 0.2 m lamps)     |
// | ceiling_height_mm      | dist     | mm      | range 2500-3500               | their height above the floor                   |
// | ceiling_light_radiance | dist     | x L_sat | range 5-40                    | their lamps' radiance                          |
// | windows                | dist     | -       | values 0, 1                   | a window in the back wall (0 or 1)             |
// | window_radiance        | dist     | x L_sat | range 2-20                    | the daylight behind it (1.5 x 0.9 m lamp)      |
// | wall_albedo            | dist     | -       | range 0.3-0.8                 | walls' Lambertian albedo                       |
// | floor_albedo           | dist     | -       | range 0.1-0.4                 | floor's Lambertian albedo                      |
// clang-format on
// L_sat: the sensor's saturation radiance at its preset's nominal exposure
// (docs/dataset-spec.md, "Lighting"), as for the variation's lamps.
//
// Renderer materials of the pieces (GGX alpha = glTF roughness squared):
//
// clang-format off
// | piece                      | material                                                     |
// |----------------------------|--------------------------------------------------------------|
// | floor, wall, wall_window   | lambertian, albedo floor_albedo / wall_albedo                |
// | window_frame               | conductor, roughness 0.12, f0 0.9                            |
// | table                      | diffuse_specular, albedo 0.3, weight 0.15, roughness 0.25    |
// | fixture_post               | conductor, roughness 0.2, f0 0.9                             |
// | clamp                      | diffuse_specular, albedo 0.2, weight 0.3, roughness 0.16     |
// | robot_base/_upper_arm/     | diffuse_specular, albedo 0.45, weight 0.3, roughness 0.12    |
// | _forearm                   |                                                              |
// | robot_flange               | conductor, roughness 0.09, f0 0.7                            |
// | cable_loop, cable_floor    | diffuse_specular, albedo 0.05, weight 0.2, roughness 0.36    |
// | ceiling_light              | lambertian, albedo 0.75                                      |
// | neighbouring part          | the frame's part material                                    |
// clang-format on
// (diffuse_specular layers have f0 0.9.)
#pragma once

#include <nlohmann/json.hpp>

#include "core/rng.h"
#include "generator/dataset_spec.h"
#include "generator/frame_recipe.h"
#include "generator/work_plan.h"
#include "scenes/scene.h"

namespace projmark {

// Whether the spec's cell can show frames of `set`.
bool cellAppliesTo(const CellSpec& spec, SetKind set);

// Draws the cell from `rng` and adds it to `scene` (whose parts[0] is
// `part` at the world origin, camera and projector placed): its pieces
// become parts 1..n, its lights lamps; parts[0] gets the part's cached mesh
// so one SceneGeometry of the scene holds everything. lSat: radiance unit of
// the light levels. Returns the frame's record of the cell, or null when the
// draw of `fraction` leaves this frame without it (the scene unchanged).
nlohmann::json addCell(const CellSpec& spec, const LoadedPart& part, double lSat, Scene& scene,
                       PartCache& cache, Rng& rng);

}  // namespace projmark
