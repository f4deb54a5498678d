// Triangle meshes loaded from glTF 2.0 (tinygltf): every triangle primitive of
// every mesh reachable from the default scene's nodes, with node transforms
// applied, in the glTF's metres.
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace projmark {

struct TriangleMesh {
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3f>
      normals;  // per vertex, unit; computed (area-weighted) if the file has none
  std::vector<std::uint32_t> indices;  // 3 per triangle
  // TEXCOORD_0 per vertex (glTF convention: (0, 0) the image's top left);
  // empty when no primitive has one.
  std::vector<Eigen::Vector2f> uvs;
  // Per vertex when uvs is not empty: xyz unit along +u, w = +-1 the
  // handedness (bitangent = w normal x tangent, glTF TANGENT); from the file
  // or computed from the UVs (area-weighted).
  std::vector<Eigen::Vector4f> tangents;
  std::size_t triangleCount() const { return indices.size() / 3; }
  Eigen::AlignedBox3f bounds() const;
};

// Throws InputError naming the file for unreadable or unsupported files.
TriangleMesh loadGltfMesh(const std::filesystem::path& file);

// Simple shapes built in code (tests, calibration scenes), part coordinates:
// a w x h rectangle in the XY plane centred at the origin, normal +z, UVs
// (0, 0) at its top left (-x, +y) to (1, 1); a UV
// sphere centred at the origin with outward normals.
TriangleMesh makeRectangleMesh(double width, double height);
TriangleMesh makeSphereMesh(double radius, int rings = 64, int segments = 128);
// A closed box of sides sx, sy, sz centred at the origin, and a closed
// cylinder of `radius` along z from -height/2 to +height/2: flat faces with
// their own vertices (sharp edges), outward normals.
TriangleMesh makeBoxMesh(double sx, double sy, double sz);
TriangleMesh makeCylinderMesh(double radius, double height, int segments = 24);

// Applies scale then pose to positions, normals and tangents.
void transformMesh(TriangleMesh& mesh, const Eigen::Isometry3d& transform, double scale = 1.0);

}  // namespace projmark
