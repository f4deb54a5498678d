// The robot inspection cell around the part, built in code: the pieces the
// generator (generator/cell.h) poses around a part per frame. One glTF file
// per piece and one material per piece (the renderer gives a part one
// material), so the glTF material states what the generator renders it with.
//
// Piece frames: metres, +Y up. Where each piece's origin is (what the
// generator puts where):
//
// clang-format off
// | piece           | size (x * y * z, m)  | origin                         | glTF material (base, metallic, roughness) |
// |-----------------|----------------------|--------------------------------|--------------------------------------------|
// | floor           | 8.0 x 0.02 x 8.0     | centre of the top face         | painted_concrete (0.25, 0, 0.9)           |
// | wall            | 6.0 x 3.0 x 0.1      | bottom centre of the +z face   | painted_wall (0.6, 0, 0.95)               |
// | wall_window     | 6.0 x 3.0 x 0.1      | as wall; opening 1.6 x 1.0 at  | painted_wall (0.6, 0, 0.95)               |
// |                 |                      | x 0, y 1.2-2.2                 |                                            |
// | window_frame    | 1.6 x 1.0 x 0.06     | centre of the opening          | anodised_aluminium (0.8, 1, 0.35)         |
// | table           | 1.8 x 0.85 x 1.2     | centre of the top face         | painted_steel (0.3, 0, 0.5)               |
// | fixture_post    | 0.08 x 1.03 x 0.06   | top centre of the V-block      | aluminium_profile (0.85, 1, 0.45)         |
// | clamp           | 0.175 x 0.10 x 0.09  | pad contact point; pad presses | painted_clamp (0.2, 0, 0.4)               |
// |                 |                      | along -z, body at -x           |                                            |
// | robot_base      | 0.40 x 0.55 x 0.40   | centre of the floor face       | robot_paint (0.45, 0, 0.35)               |
// | robot_upper_arm | 0.16 x 0.70 x 0.16   | shoulder joint, link along +y  | robot_paint (0.45, 0, 0.35)               |
// | robot_forearm   | 0.14 x 0.60 x 0.14   | elbow joint, link along +y     | robot_paint (0.45, 0, 0.35)               |
// | robot_flange    | 0.14 x 0.12 x 0.14   | wrist joint, tool along +y     | machined_steel (0.7, 1, 0.3)              |
// | cable_loop      | 0.8 x 0.3 x 0.012    | one end; hangs 0.3 m (-y)      | cable_rubber (0.05, 0, 0.6)               |
// | cable_floor     | 1.0 x 0.012 x 0.4    | one end, lying on y = 0        | cable_rubber (0.05, 0, 0.6)               |
// | ceiling_light   | 1.3 x 0.08 x 0.25    | centre of the open bottom;     | white_paint (0.75, 0, 0.5)                |
// |                 |                      | emits along -y (a lamp there)  |                                            |
// clang-format on
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "assets/tools/sheet_mesh.h"

namespace projmark::assets {

// glTF 2.0 metallic-roughness factors (grey base colour, linear).
struct CellMaterial {
  std::string name;
  double baseColor = 0.5;
  double metallic = 0;
  double roughness = 0.5;
};

struct CellPiece {
  std::string name;  // file stem
  SheetMesh mesh;
  CellMaterial material;
  Eigen::Vector3d nominalSize;  // bounding box (m), checked by the tests
};

// ---- primitives (append to a mesh; outward normals, counter-clockwise) ----
// Box of `size` centred at `centre`, flat faces.
void addBox(SheetMesh& m, const Eigen::Vector3d& centre, const Eigen::Vector3d& size);
// Closed cylinder of radius r from a to b (smooth sides, flat caps).
void addCylinder(SheetMesh& m, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r,
                 int segments = 24);
// Closed tube of radius r along a polyline (parallel-transported rings).
void addTube(SheetMesh& m, const std::vector<Eigen::Vector3d>& path, double r, int sides = 10);

std::vector<CellPiece> makeCellPieces();

// Writes DIR/NAME.gltf and DIR/NAME.bin (POSITION, NORMAL, uint32 indices,
// the piece's material); returns the .gltf path. Atomic like writePartGltf.
std::filesystem::path writeCellGltf(const CellPiece& piece, const std::filesystem::path& dir);

}  // namespace projmark::assets
