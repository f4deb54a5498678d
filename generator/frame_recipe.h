// Step 1 of a dataset frame: an item and a seed become a frame recipe, the
// scene, sensor, effect values and marker sites with everything decided and
// nothing rendered (generator/frame_render.h renders it, generator/item.h
// writes it).
//
// Geometry of a frame (all derived from Rng{seed, set, index}, or for
// validation/test from Rng{seed, set, session, pose} so every exposure and
// tilt of a pose sees the same view):
//   - a target point on the part: a ray cast along the part's thinnest
//     bounding-box axis at a random spot of the central 70% of the other two;
//   - the camera at working distance d from the target, looking at it along
//     the surface normal, then tilted by tilt_deg about its own x axis and
//     rolled (the perspective effect);
//   - the projector beside the camera (baseline along camera x), aimed at the
//     target, focused on it (plus a focus error when blur is on);
//   - lamps above the target (uneven illumination), a dome (ambient).
// The effects go into the scene once, on a blank panel; the markers are then
// placed where the camera of that scene sees them and drawn into the panel,
// which gets the panel effects (lens PSF or binarisation) last.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "generator/dataset_spec.h"
#include "generator/distractors.h"
#include "generator/effects/effects.h"
#include "generator/work_plan.h"
#include "renderer/render.h"
#include "renderer/scene_geometry.h"
#include "renderer/sensor.h"
#include "scenes/scene.h"

namespace projmark {

// One loaded part with its acceleration structure, shared by every frame of
// that part.
struct LoadedPart {
  std::string name;
  Scene scene;  // the part alone, at the world origin
  std::unique_ptr<SceneGeometry> geometry;
  Eigen::AlignedBox3d bounds;
};

// Thread-safe: items running side by side share it; the first to ask for a
// part loads it (and builds its BVH) while the others wait for it.
class PartCache {
 public:
  const LoadedPart& get(const std::string& name, const std::filesystem::path& gltf);
  // The triangles of a glTF file, loaded once: the cell's pieces and the
  // parts it puts into a frame's scene (generator/cell.h).
  std::shared_ptr<const TriangleMesh> mesh(const std::filesystem::path& gltf);

 private:
  std::mutex mutex_;
  std::map<std::string, std::unique_ptr<LoadedPart>> parts_;
  std::map<std::string, std::shared_ptr<const TriangleMesh>> meshes_;
};

// A marker on the panel.
struct MarkerSite {
  Eigen::Vector2d panelPx;  // centre, continuous panel coordinates
  double rotationDeg = 0;   // in-plane rotation drawn for it (added to the spec's)
  double halfExtentPx = 0;  // panel half extent at that rotation
};

struct FrameRecipe {
  // The item and the keys of its random streams.
  WorkItem item;
  std::uint64_t seed = 0;
  std::string partName, sensorName;
  const LoadedPart* part = nullptr;  // owned by the PartCache
  // The frame's own geometry when its scene holds more than the part (the
  // cell, generator/cell.h), built from scene.parts; null: the part's.
  std::shared_ptr<const SceneGeometry> sceneGeometry;
  const SceneGeometry& geometry() const { return sceneGeometry ? *sceneGeometry : *part->geometry; }
  double resolutionScale = 0.25;  // of the sensor preset's pixels
  int markersWanted = 0;          // the set's markers per frame
  bool rotated = false;           // the set's rotation range is not [0, 0]

  EffectSwitches effects;  // the set's switches
  EffectValues values;     // the frame's draw (set factors included)
  // Effects applied, markers drawn, panel effects applied. The projector's
  // power is relative (the intensity effect's scale): renderFrame calibrates
  // it to watts with a probe render. The camera is the whole frame's.
  Scene scene;
  SensorParams sensor;  // effects applied, sized to the whole frame, fixed-pattern seed set
  double nominalExposureS = 0.25;  // the sensor preset's, for the power calibration
  Eigen::Vector3d target = Eigen::Vector3d::Zero();  // where the camera looks
  MarkerSpec marker;                                 // spec's, at frame's size; sites add rotation
  std::vector<MarkerSite> sites;                     // index = marker id
  double litLevel = -1;      // negatives lit by a flat panel: its level; else -1
  double surroundLevel = 0;  // positives: the panel's value around the markers
  // Projected distractors (negatives, validation, test), drawn after the
  // markers; LEDs are lamps in the scene.
  std::vector<PanelDistractor> distractors;
  // The nominal marker radiance / L_sat the projector is calibrated to.
  double markerLevel = 0.7;

  // Positives: the frame pixels rendered (around the crops; empty: the whole
  // frame), each crop's rectangle in frame pixels, and the window's sample
  // cap (RenderSettings::sampleCap: the context outside the crops at
  // kWindowContextSpp; empty: every pixel at spp).
  cv::Rect window;
  std::vector<cv::Rect> cropRects;
  cv::Mat windowCap;

  // The render of the frame (camera window applied by renderFrame); threads
  // and observers come from FrameOptions.
  RenderSettings render;
  std::uint64_t probeSeed = 0, sensorSeed = 0;
  // Mixed into the frame's and grid windows' render seeds when != 0
  // (reseedRender): independent Monte Carlo noise, everything else the same.
  std::uint64_t renderSeedSalt = 0;
  // Validation/test: a full-resolution grid window for every marker, also
  // for those whose class the frame's evidence already fixes (measurements).
  bool gridWindowForEveryMarker = false;

  nlohmann::json parameters;  // the frame's sampled parameters, for the record
};

// Samples per pixel of a positive window's context: the pixels outside every
// marker's crop rectangle (the gaps of the grid, its empty cells). They are
// never written; they reach the crops only through veiling glare (a share
// stray_light_fraction <= 0.03 by default, spread by a Gaussian of 8-40 px,
// which averages their Monte Carlo error away) and blooming (charge of
// saturated regions, pooled per region before it spreads). A 4-sample
// scrambled Sobol' net gives them an unbiased radiance at a quarter of the
// 16-spp cost.
inline constexpr int kWindowContextSpp = 4;

// The recipe of a work item's frame (positives, negatives, validation,
// test). No rendering: ray casts for the target and the marker sites only.
FrameRecipe planFrame(const DatasetSpec& spec, const WorkItem& item, std::uint64_t seed,
                      PartCache& parts);

// Redraws the recipe's panel with only marker `id` (the others off; sites,
// window and seeds unchanged): the difference of the two renders is exactly
// the other markers' light. id < 0 draws every marker.
void drawOnlyMarker(FrameRecipe& recipe, int id);

// Gives the frame's and grid windows' renders independent Monte Carlo noise
// (salt != 0) or the generated seeds (salt 0).
void reseedRender(FrameRecipe& recipe, std::uint64_t salt);

// The seeds of validation/test marker `id`'s full-resolution grid window.
std::uint64_t gridRenderSeed(const FrameRecipe& recipe, int id);
std::uint64_t gridSensorSeed(const FrameRecipe& recipe, int id);

// Restricts a camera to the pixel window `w` of its image (same field of
// view per pixel): fewer pixels to render, identical rays.
CameraModel cameraWindow(const CameraModel& full, const cv::Rect& w);

// The fixed-pattern seed of a dataset's sensor preset: one camera per
// sensor name, the same in every frame of the dataset.
std::uint64_t fixedPatternSeed(std::uint64_t seed, const std::string& sensorName);

// Rounded to 4 decimals, as every figure in a record.
double round4(double v);

}  // namespace projmark
