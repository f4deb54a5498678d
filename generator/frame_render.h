// Step 2 of a dataset frame: a recipe (generator/frame_recipe.h) becomes a
// rendered, exposed and labelled frame.
//
// The projector power is calibrated first with a small probe render, so that
// a marker at the target reaches marker_level x the saturation radiance at
// the sensor preset's nominal exposure; exposure time and the intensity
// effect's power scale then move it from there (paper: 100/250/400 ms).
#pragma once

#include <optional>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "generator/frame_recipe.h"
#include "generator/labels.h"
#include "generator/sensor_radiance_noise.h"

namespace projmark {

// Everything a rendered frame gives the item writers.
struct RenderedFrame {
  // A frame without markers (negatives) is rendered without AOVs (unless its
  // recipe asks for them): its markerId ... normal hold the "no hit" values.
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
  double renderSeconds = 0;  // the power probe, the path tracer and the radiance effects
  double sensorSeconds = 0;  // sensor exposure and labels
};

struct FrameOptions {
  int threads = 0;
  LabelThresholds thresholds;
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

// Renders, exposes and labels a recipe's frame.
RenderedFrame renderFrame(const DatasetSpec& spec, const FrameRecipe& recipe,
                          const FrameOptions& options);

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

}  // namespace projmark
