// The scene: plain typed records (no JSON here except the two delegated
// sub-objects), built by parseScene/loadScene from a scene file and by tests
// directly. Units: metres, degrees, seconds, watts; radiance in W/(m^2 sr)
// inside the camera's spectral band. The full list of scene-file fields with
// units and defaults is docs/scene-format.md.
//
// Frames (all right-handed):
// - world: glTF convention, +Y up.
// - camera and projector: OpenCV convention, +x right, +y down, +z forward
//   (the viewing direction).
// Transforms are named destination-from-source: worldFromCamera maps a point
// in camera coordinates to world coordinates.
//
// Pixel coordinates:
// - camera image: OpenCV convention, the centre of pixel (i, j) is the point
//   (i, j); pixel (i, j) covers [i - 0.5, i + 0.5) x [j - 0.5, j + 0.5). A
//   world point projected with cameraIntrinsics() and cv::projectPoints lands
//   on the pixel whose index is the rounded projection.
// - projector panel: pixel (i, j) covers [i, i + 1) x [j, j + 1) (as in
//   scenes/marker.h), its centre is (i + 0.5, j + 0.5).
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "core/json_reader.h"
#include "scenes/marker_placement.h"

namespace projmark {

struct TriangleMesh;  // renderer/mesh.h

// Rigid transform (rotation + translation) named destination-from-source.
using Transform = Eigen::Isometry3d;

// Brown–Conrady coefficients as cv::projectPoints applies them
// (distCoeffs = k1, k2, p1, p2, k3). Mirrors renderer/distortion.h's
// BrownConrady, which the renderer converts this to (scenes/ does not depend
// on renderer/).
struct LensDistortion {
  double k1 = 0, k2 = 0, k3 = 0, p1 = 0, p2 = 0;
  bool isIdentity() const { return k1 == 0 && k2 == 0 && k3 == 0 && p1 == 0 && p2 == 0; }
};

// A thin-lens camera. Intrinsics: fx = focal / sensorWidth * width,
// fy = focal / sensorHeight * height (px), cx = (width - 1) / 2 + principal
// offset x, cy = (height - 1) / 2 + principal offset y.
struct CameraModel {
  Transform worldFromCamera = Transform::Identity();
  int width = 1632;                             // px
  int height = 1088;                            // px
  double sensorWidthMm = 36.0;                  // mm
  double sensorHeightMm = 24.0;                 // mm
  double focalLengthMm = 35.0;                  // mm
  double fNumber = 8.0;                         // focal length / aperture diameter; 0 = pinhole
  double focusDistanceM = 0.57;                 // m, along the optical axis
  Eigen::Vector2d principalOffsetPx{0.0, 0.0};  // px, from the image centre
  LensDistortion distortion;

  double fxPx() const { return focalLengthMm / sensorWidthMm * width; }
  double fyPx() const { return focalLengthMm / sensorHeightMm * height; }
  double cxPx() const { return 0.5 * (width - 1) + principalOffsetPx.x(); }
  double cyPx() const { return 0.5 * (height - 1) + principalOffsetPx.y(); }
  // Radius of the entrance pupil, m (0 for a pinhole).
  double apertureRadiusM() const {
    return fNumber > 0 ? 0.5 * focalLengthMm * 1e-3 / fNumber : 0.0;
  }
};

enum class ProjectorColor { White, Blue };

// An LCD projector: a pixelated panel behind a thin lens. The radiometry (how
// panel value, power, fill factor and contrast become emitted radiance) is
// documented in renderer/projector.h.
struct ProjectorModel {
  Transform worldFromProjector = Transform::Identity();
  int panelWidth = 1920;           // px
  int panelHeight = 1200;          // px
  double fillFactor = 0.85;        // (0, 1]: lit area fraction of a panel pixel (square aperture)
  double contrastRatio = 2000.0;   // >= 1: full-white / full-black output
  double apertureRadiusM = 0.005;  // m, lens aperture radius; 0 = pinhole
  double focusDistanceM = 1.0;     // m, along the optical axis
  double horizontalFovDeg = 40.0;  // deg, full horizontal field of view of the panel
  Eigen::Vector2d lensShift{0.0, 0.0};  // fraction of panel width/height the principal point moves
  double powerW = 1.0;  // W, in-band radiant flux through the lens for a full-white panel
  ProjectorColor color = ProjectorColor::White;
  cv::Mat panel;      // CV_32FC1 panelHeight x panelWidth in [0, 1]
  cv::Mat markerIds;  // CV_32SC1 panelHeight x panelWidth, -1 = no marker
  // Region-specific projection request (the pattern's "placement" block):
  // renderer/placement.h applyPlacements() draws its markers once the parts
  // are loaded (it needs the geometry); empty when the pattern has none.
  std::optional<MarkerPlacementSpec> placement;

  // Panel intrinsics (panel pixel convention: centre of pixel i at i + 0.5).
  double focalPx() const;  // from the horizontal field of view
  double cxPx() const { return 0.5 * panelWidth + lensShift.x() * panelWidth; }
  double cyPx() const { return 0.5 * panelHeight + lensShift.y() * panelHeight; }
  // Allocates a black panel and an empty id map of the configured size.
  void clearPanel();
};

// ---- materials (one file each in renderer/: material_*.h) ----
struct LambertianMaterial {
  double albedo = 0.5;  // [0, 1]
};
// Untreated sheet metal: GGX microfacet conductor with Smith masking and
// Schlick Fresnel.
struct ConductorMaterial {
  double roughness = 0.3;  // GGX alpha in (0, 1]
  double f0 = 0.6;         // specular reflectance at normal incidence, [0, 1]
};
// Diffuse base with a GGX specular layer on top: f = (1 - w) albedo / pi + w f_ggx.
struct DiffuseSpecularMaterial {
  double diffuseAlbedo = 0.4;   // [0, 1]
  double specularWeight = 0.3;  // w in [0, 1]
  double roughness = 0.2;       // GGX alpha in (0, 1]
  double f0 = 0.9;              // of the specular layer, [0, 1]
};
// Rolled or brushed sheet metal: anisotropic GGX conductor whose roughness
// differs along the tangent (rolling/brushing direction) and across it.
struct AnisotropicConductorMaterial {
  double roughnessX = 0.1;  // GGX alpha along the tangent, (0, 1]
  double roughnessY = 0.3;  // GGX alpha across it, (0, 1]
  double f0 = 0.6;          // specular reflectance at normal incidence, [0, 1]
  // Part coordinates; projected onto the tangent plane at each hit. Where it
  // is parallel to the normal the frame's own tangent is used.
  Eigen::Vector3d tangent = Eigen::Vector3d::UnitX();
};
// The material the part's glTF file carries (glTF 2.0 metallic-roughness
// with its textures and KHR_materials_anisotropy: renderer/material_gltf.h).
struct GltfMaterialRef {};
using Material = std::variant<LambertianMaterial, ConductorMaterial, DiffuseSpecularMaterial,
                              AnisotropicConductorMaterial, GltfMaterialRef>;

struct Part {
  std::string name;
  std::filesystem::path gltf;
  Transform worldFromPart = Transform::Identity();
  double scale = 1.0;  // uniform scale applied to the glTF before the pose
  Material material = ConductorMaterial{};
  // Optional in-memory geometry (part coordinates, metres) used instead of
  // loading `gltf`: tests and generators that build meshes in code. The type
  // is defined in renderer/mesh.h.
  std::shared_ptr<const TriangleMesh> mesh;
};

// Ambient light from every direction: L(d) = radiance * max(0, 1 + gradient * d.y)
// (d is the world direction the light comes from, +Y up).
struct DomeLight {
  double radiance = 0.0;  // W/(m^2 sr)
  double gradient = 0.0;  // [-1, 1]: +1 doubles the zenith, darkens the nadir
};

// A one-sided rectangular lamp emitting from its +z side, centred at the
// origin of its frame, sides along x (width) and y (height).
struct AreaLamp {
  Transform worldFromLamp = Transform::Identity();
  double widthM = 0.5;
  double heightM = 0.5;
  double radiance = 0.0;  // W/(m^2 sr); a file may give power_w instead: L = P / (pi A)
};

struct Scene {
  CameraModel camera;
  std::vector<ProjectorModel> projectors;
  DomeLight dome;
  std::vector<AreaLamp> lamps;
  std::vector<Part> parts;
  std::filesystem::path sourceFile;  // empty for scenes built in code
  // Delegated sub-objects, validated by their owners (renderer/sensor.h
  // SensorModel::fromJson, generator/effects/effects.h): kept as readers so their
  // errors still name the file and JSON path.
  std::optional<JsonReader> sensor;
  std::optional<JsonReader> effects;
};

// Parses and validates a scene file; errors (InputError) name the file and
// the JSON path; unknown fields are rejected.
Scene loadScene(const std::filesystem::path& file);
// For specs that embed a scene object.
Scene parseScene(const JsonReader& root);

// Pieces of the parser other specs reuse.
Transform parseTransform(
    const JsonReader& r);  // {"position": [..], "look_at"|"rotation_deg", "up"}
Material parseMaterial(const JsonReader& r);

}  // namespace projmark
