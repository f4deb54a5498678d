// Builds the scene of one dataset frame from the spec and the item's random
// stream, renders it, exposes the sensor and labels the markers.
//
// Geometry of a frame (all derived from Rng{seed, set, index}, or for
// validation/test from Rng{seed, set, session, pose} so every exposure and
// tilt of a pose sees the same view):
//   - a target point on the part: a ray cast along the part's thinnest
//     bounding-box axis at a random spot of the central 70% of the other two;
//   - the camera at working distance d from the target, looking at it along
//     the surface normal, then tilted by tilt_deg about its own y axis (the
//     short side of the field of view, paper Sect. 3.1.2) and rolled;
//   - the projector beside the camera (baseline along camera x), aimed at the
//     target, focused on it (plus a focus error when blur is on);
//   - lamps above the target (uneven illumination), a dome (ambient).
// The projector power is calibrated per frame with a small probe render so
// that a marker at the target reaches marker_level x the saturation radiance
// at the sensor preset's nominal exposure; exposure time and the intensity
// effect's power scale then move it from there (paper: 100/250/400 ms).
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "generator/dataset_spec.h"
#include "generator/labels.h"
#include "generator/sensor_radiance_noise.h"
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

 private:
  std::mutex mutex_;
  std::map<std::string, std::unique_ptr<LoadedPart>> parts_;
};

// Everything a rendered frame gives the item writers.
struct RenderedFrame {
  // A frame without markers (negatives) is rendered without AOVs (unless
  // FrameOptions::allAovs): its markerId ... normal hold the "no hit" values.
  RenderResult aov;
  cv::Mat dn;      // CV_16UC1 raw DN
  cv::Mat output;  // CV_8UC1 / CV_16UC1 as written to PNG
  std::vector<MarkerLabel> labels;
  std::vector<double> markerRotationDeg;  // per marker id: in-plane rotation drawn
  bool rotated = false;                   // the spec's rotation_deg range is not [0, 0]
  nlohmann::json parameters;              // the sampled frame parameters (for the record)
  nlohmann::json attributes;              // COCO image attributes
  double cameraRays = 0;                  // camera samples traced (frame, not class windows)
  double fixedSppCameraRays = 0;  // what a fixed spp would have traced (width x height x spp)
  // The sensor's noise in radiance units at the exposure the frame was
  // rendered for (before any exposure cap): what adaptive sampling stops
  // against, and what measurements compare Monte Carlo noise with.
  SensorRadianceNoise sensorNoise;
  // Where the time went (wall seconds, for the benchmark; not in any output).
  double embreeRays = 0;     // every ray the integrator traced (intersect + shadow)
  double setupSeconds = 0;   // scene, effects, marker placement, power probe
  double renderSeconds = 0;  // the path tracer and the radiance effects
  double sensorSeconds = 0;  // sensor exposure and labels
};

// Wall seconds of one item, by stage.
struct ItemTiming {
  double setup = 0, render = 0, sensor = 0, write = 0;  // write: crop, resize, encode, write
  double embreeRays = 0;                                // rays the integrator traced
  double cameraSamples = 0;                             // camera samples of the frame renders
  double fixedSppSamples = 0;  // what they would be at a fixed spp (no adaptive sampling)
  void add(const ItemTiming& o);
};

struct FrameOptions {
  int threads = 0;
  LabelThresholds thresholds;
  // Measurement only (tests, experiments): >= 0 draws just this marker of a
  // frame into the panel; sites, window, effects and seeds stay as in the
  // full frame, so the difference of the two renders is exactly the light of
  // the other markers. -1 (default): every marker.
  int onlyMarker = -1;
  // Measurement only: != 0 is mixed into the render seeds (frame and class
  // windows), so a second render of a frame has independent Monte Carlo
  // noise and everything else (scene, sensor seed) the same. 0: as generated.
  std::uint64_t renderSeedSalt = 0;
  // Measurement only: true renders a positive window's context (the pixels
  // outside every crop rectangle) at spp too, as before session 8; false
  // (default) at kWindowContextSpp (generator/frame_builder.cpp).
  bool fullWindow = false;
  // Measurement only: true renders the AOVs of every frame, also of those
  // without markers (negatives), whose AOVs no label reads, as before
  // session 11; the bytes written are the same either way.
  bool allAovs = false;
  // Measurement only: true renders the full-resolution grid window of every
  // validation/test marker, as before session 12; false (default) skips the
  // markers the frame's evidence already makes excluded or overexposed,
  // whose class the grid cannot change. The classes are the same either way.
  bool zoomEveryMarker = false;
  // Benchmarks only: every render of the frame (power probe, frame, class
  // windows) reports to this observer (renderer/ray_observer.h) and takes
  // these settings where set; applyTo() puts them on a render's settings.
  RayObserver* rayObserver = nullptr;
  std::optional<bool> russianRoulette;
  std::optional<Sampler> sampler;
  void applyTo(RenderSettings& rs) const {
    rs.observer = rayObserver;
    if (russianRoulette) rs.russianRoulette = *russianRoulette;
    if (sampler) rs.sampler = *sampler;
  }
};

// Renders the frame of a work item (positives, negatives, validation, test).
RenderedFrame renderItemFrame(const DatasetSpec& spec, const WorkItem& item, std::uint64_t seed,
                              PartCache& parts, const FrameOptions& options);

// A frame image (CV_32FC1, at resolution scale `scale` of the sensor)
// resampled bilinearly to the pixels of `sensorWindow`, a window of the
// full-resolution sensor image (the exposure-class window of a
// validation/test marker gets the frame's veiling glare this way).
cv::Mat resampleToSensorWindow(const cv::Mat& frameImage, const cv::Rect& sensorWindow,
                               double scale);

// The crops of a positive frame that make positives: the marker is not
// excluded, stands out of its ring, its crop (positiveCropRect) lies inside
// the frame and holds no other marker's pixel. `label` indexes fr.labels.
struct PositiveCrop {
  std::size_t label = 0;
  cv::Rect crop;
};
std::vector<PositiveCrop> positiveCrops(const DatasetSpec& spec, const RenderedFrame& fr,
                                        const LabelThresholds& thresholds);

// Runs an item: renders it, writes its images and returns its record (the
// caller writes the record last). `dir` is the dataset directory.
nlohmann::json runItem(const DatasetSpec& spec, const WorkItem& item, std::uint64_t seed,
                       PartCache& parts, const FrameOptions& options,
                       const std::filesystem::path& dir, ItemTiming* timing = nullptr);

}  // namespace projmark
