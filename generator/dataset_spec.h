// A dataset spec: what `projmark generate` renders and how it randomises it.
// Every field, with unit, default and meaning, is listed in
// docs/dataset-spec.md; this header holds the typed records and the one
// factory that reads JSON keys (parseDatasetSpec).
//
// Top level:
//
// clang-format off
// | name                    | type          | unit | default      | meaning                                  |
// |-------------------------|---------------|------|--------------|------------------------------------------|
// | name                    | string        | -    | file stem    | dataset name (COCO info, manifest)       |
// | marker                  | object/string | -    | required     | scenes/marker.h spec or a shape name     |
// | effects                 | string/object | -    | "full"       | generator/effects preset or switches     |
// | sample_size             | [int, int]    | px   | [100, 100]   | positive/negative crop size (w, h)       |
// | primitive_to_background | number        | -    | 2            | crop side / marker box side (2:1)        |
// | vec_size                | [int, int]    | px   | [24, 24]     | .vec sample size (w, h)                  |
// | spp                     | int           | -    | 16           | samples per pixel (the most, adaptive)   |
// | max_depth               | int           | -    | 3            | path vertices after the camera           |
// | black_level_ray_rate    | number        | -    | 0.125        | share of black-level projector rays traced |
// | lamp_sampling           | string        | -    | "every"      | every lamp at each vertex, or            |
// |                         |               |      |              | "one_by_intensity" (renderer/render.h)   |
// | projector_footprint     | bool          | -    | true         | panel averaged over each camera pixel    |
// |                         |               |      |              | (renderer/projector.h); false: sampled   |
// |                         |               |      |              | at points                                |
// | projector_lens_points   | int           | -    | 16           | most projector aperture points per       |
// |                         |               |      |              | footprint estimate, [1, 32]; 1: the      |
// |                         |               |      |              | sampled point only (renderer/projector.h)|
// | adaptive                | object        | -    | see below    | adaptive sampling against sensor noise   |
// | projector               | object        | -    | see below    | projector model and nominal brightness   |
// | variation               | object        | -    | see below    | scene randomisation (all sets)           |
// | positives               | object        | -    | see below    | positive training crops                  |
// | negatives               | object        | -    | see below    | marker-free training crops               |
// | distractors             | object        | -    | none         | marker-like clutter in negatives and     |
// |                         |               |      |              | validation/test (generator/distractors.h)|
// | cell                    | object        | -    | none         | the robot cell around the part           |
// |                         |               |      |              | (generator/cell.h)                       |
// | clutter                 | object        | -    | none         | objects on the surfaces in view          |
// |                         |               |      |              | (generator/clutter.h)                    |
// | validation, test        | [session]     | -    | []           | full frames with several markers         |
// clang-format on
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "core/json_reader.h"
#include "core/rng.h"
#include "generator/effects/effects.h"
#include "renderer/render.h"
#include "scenes/marker.h"

namespace projmark {

// A randomised scalar: a fixed number, {"range": [a, b]} (uniform, a <= b) or
// {"values": [v1, v2, ...]} (uniform choice).
struct Distribution {
  enum class Kind { Fixed, Uniform, Choice };
  Kind kind = Kind::Fixed;
  double a = 0, b = 0;         // Fixed: a; Uniform: [a, b]
  std::vector<double> values;  // Choice
  static Distribution fixed(double v) { return {Kind::Fixed, v, v, {}}; }
  static Distribution uniform(double lo, double hi) { return {Kind::Uniform, lo, hi, {}}; }
  static Distribution choice(std::vector<double> v) { return {Kind::Choice, 0, 0, std::move(v)}; }
  double sample(Rng& rng) const;
  double minValue() const;
  double maxValue() const;
  nlohmann::json toJson() const;
};

// Reads key as an optional [min, max] range (min <= max) within `allowed`.
std::array<double, 2> parseRange(const JsonReader& parent, const std::string& key,
                                 std::array<double, 2> def, NumberRange allowed = {});

// Reads key as a Distribution (absent -> def); every value must lie in `allowed`.
Distribution parseDistribution(const JsonReader& parent, const std::string& key,
                               const Distribution& def, NumberRange allowed = {});

// Scene randomisation shared by all sets (units: L_sat = the sensor's
// saturation radiance at its preset's nominal exposure; docs/dataset-spec.md,
// "Lighting", says why these values).
//
// clang-format off
// | name                  | type   | unit    | default         | meaning                                   |
// |-----------------------|--------|---------|-----------------|-------------------------------------------|
// | distance_mm           | dist   | mm      | range 540-600   | camera working distance to the target     |
// | roll_deg              | dist   | deg     | range -5..5     | camera roll about its optical axis        |
// | projector_baseline_mm | dist   | mm      | range 200-300   | projector offset beside the camera        |
// | lamps                 | dist   | -       | values 0, 1, 2  | ceiling tube lamps (uneven illumination)  |
// | lamp_radiance         | dist   | x L_sat | range 5-50      | radiance of each lamp (x lamp_power_scale)|
// | lamp_length_mm        | dist   | mm      | range 300-1200  | lamp length                               |
// | lamp_width_mm         | dist   | mm      | range 50-250    | lamp width                                |
// | lamp_distance_mm      | dist   | mm      | range 800-2000  | lamp distance from its mirror point       |
// | lamp_view_spread      | number | -       | 1.6             | mirror points drawn in this many fields   |
// |                       |        |         |                 | of view around the target                 |
// | spot_lamps            | dist   | -       | 0               | small ceiling lamps (downlights, strip    |
// |                       |        |         |                 | lights) per negative/validation/test frame|
// | spot_lamp_size_mm     | dist   | mm      | range 10-60     | spot lamp short side                      |
// | spot_lamp_aspect      | dist   | -       | values 1, 1, 5  | long side / short side (1: square         |
// |                       |        |         |                 | downlight, 5: strip light)                |
// | spot_lamp_distance_mm | dist   | mm      | range 1000-2500 | distance from its mirror point            |
// | spot_lamp_radiance    | dist   | x L_sat | range 3-30      | radiance (x lamp_power_scale)             |
// | spot_lamp_view_spread | number | -       | 1               | as lamp_view_spread, for spot lamps       |
// | ambient_radiance      | dist   | x L_sat | range 0.03-0.3  | dome (room light) radiance                |
// | roughness             | dist   | -       | effect range    | GGX alpha of the part                     |
// | f0                    | dist   | -       | range 0.5-0.7   | metal reflectance at normal incidence     |
// clang-format on
struct Variation {
  Distribution distanceMm = Distribution::uniform(540, 600);
  Distribution rollDeg = Distribution::uniform(-5, 5);
  Distribution projectorBaselineMm = Distribution::uniform(200, 300);
  Distribution lamps = Distribution::choice({0, 1, 2});
  Distribution lampRadiance = Distribution::uniform(5, 50);
  Distribution ambientRadiance = Distribution::uniform(0.03, 0.3);
  Distribution lampLengthMm = Distribution::uniform(300, 1200);
  Distribution lampWidthMm = Distribution::uniform(50, 250);
  Distribution lampDistanceMm = Distribution::uniform(800, 2000);
  double lampViewSpread = 1.6;
  Distribution spotLamps = Distribution::fixed(0);
  Distribution spotLampSizeMm = Distribution::uniform(10, 60);
  Distribution spotLampAspect = Distribution::choice({1, 1, 5});
  Distribution spotLampDistanceMm = Distribution::uniform(1000, 2500);
  Distribution spotLampRadiance = Distribution::uniform(3, 30);
  double spotLampViewSpread = 1.0;
  std::optional<Distribution> roughness;  // default: effects.ranges.roughness
  Distribution f0 = Distribution::uniform(0.5, 0.7);
};

// The projector model's fixed parameters and its nominal brightness.
//
// clang-format off
// | name               | type   | unit | default      | meaning                                       |
// |--------------------|--------|------|--------------|-----------------------------------------------|
// | panel              | [w, h] | px   | [1920, 1200] | panel resolution                              |
// | horizontal_fov_deg | number | deg  | 40           | full horizontal field of view                 |
// | contrast_ratio     | number | -    | 2000         | full white / full black                       |
// | aperture_radius_mm | number | mm   | 5            | lens aperture radius (blur on)                |
// | marker_level       | number | -    | 0.7          | nominal marker radiance as a fraction of the  |
// |                    |        |      |              | sensor's saturation radiance at its nominal   |
// |                    |        |      |              | exposure (sets the projector power per frame) |
// clang-format on
struct ProjectorSpec {
  int panelWidth = 1920;
  int panelHeight = 1200;
  double horizontalFovDeg = 40;
  double contrastRatio = 2000;
  double apertureRadiusMm = 5;
  double markerLevel = 0.7;
};

// positives: single-marker crops.
//
// clang-format off
// | name              | type   | unit | default      | meaning                                        |
// |-------------------|--------|------|--------------|------------------------------------------------|
// | count             | int    | -    | 0            | number of positive samples                     |
// | part              | string | -    | "plate"      | part name (assets/parts/NAME.gltf) or path;    |
// |                   |        |      |              | NAME_textured: its glTF material (dataset-spec.md) |
// | sensor            | string | -    | "zeiss"      | renderer/sensor.h preset                       |
// | markers_per_frame | int    | -    | 12           | markers rendered per frame and cropped         |
// | resolution_scale  | number | -    | 0.5          | camera pixels / sensor pixels, same FOV        |
// | tilt_deg          | dist   | deg  | effect range | camera tilt (perspective effect)               |
// | exposure_ms       | dist   | ms   | effect range | exposure time (intensity effect)               |
// | spare_frames      | number | -    | 0.25         | extra frames planned, as a fraction, for       |
// |                   |        |      |              | markers that fall off the part                 |
// clang-format on
struct PositiveSet {
  int count = 0;
  std::string part = "plate";
  std::filesystem::path partPath;
  // parts | [string] | - | none | instead of part: parts (and views,
  //       |          |   |      | NAME_inside) one of which is drawn per frame,
  //       |          |   |      | uniformly, from its own stream
  std::vector<std::string> parts;
  std::vector<std::filesystem::path> partPaths;
  std::string sensor = "zeiss";
  int markersPerFrame = 12;
  double resolutionScale = 0.5;
  std::optional<Distribution> tiltDeg;
  std::optional<Distribution> exposureMs;
  double spareFrames = 0.25;
  // marker_level   | dist | - | projector.marker_level | the frame's nominal marker
  //                |      |   |                        | radiance / L_sat (dim to saturated)
  // surround_level | dist | - | 0                      | panel value around the markers
  //                |      |   |                        | (a lit surround: low contrast)
  std::optional<Distribution> markerLevel;
  Distribution surroundLevel = Distribution::fixed(0);
  // marker_size_px | dist | projector px | marker.size_px | the frame's marker
  //                |      |              |                | size on the panel (the
  //                |      |              |                | markers' sizes in camera px)
  std::optional<Distribution> markerSizePx;
  // grid_spacing | number | marker extents | 2.5 | centre distance of the grid's
  // markers, in units of the longer side of a marker's panel extent (its
  // axis-aligned box at its rotation; docs/dataset-spec.md, positives)
  double gridSpacing = 2.5;
  // rotation_deg | [min, max] | deg | [0, 0] | in-plane marker rotation added
  // to marker.rotation_deg, drawn per marker (uniform, counter-clockwise in
  // the panel image).
  std::array<double, 2> rotationDeg{0, 0};
};

// negatives: marker-free crops (the projector shows a black image).
//
// clang-format off
// | name             | type     | unit | default                         | meaning                                  |
// |------------------|----------|------|---------------------------------|------------------------------------------|
// | count            | int      | -    | 0                               | number of negative crops                 |
// | parts            | [string] | -    | ["door_inside", "door_outside"] | parts, one chosen per frame              |
// | sensor           | string   | -    | "zeiss"                         | sensor preset                            |
// | resolution_scale | number   | -    | 0.25                            | camera pixels / sensor pixels            |
// | exposure_ms      | dist     | ms   | values 250, 350, 550            | exposure time (paper Table 4)            |
// | tilt_deg         | dist     | deg  | range 0-30                      | camera tilt                              |
// | black_level      | number   | -    | 0.02                            | a crop is black (omitted) if its 95th    |
// |                  |          |      |                                 | percentile is <= this x full scale       |
// | spare_frames     | number   | -    | 0.1                             | spare tiles for omitted black crops      |
// clang-format on
struct NegativeSet {
  int count = 0;
  std::vector<std::string> parts = {"door_inside", "door_outside"};
  std::vector<std::filesystem::path> partPaths;
  std::string sensor = "zeiss";
  double resolutionScale = 0.25;
  Distribution exposureMs = Distribution::choice({250, 350, 550});
  Distribution tiltDeg = Distribution::uniform(0, 30);
  double blackLevel = 0.02;
  // spare tiles, as a fraction of count, for omitted black tiles (frames =
  // ceil(count x (1 + spare) / tiles per frame); 0 of 1344 were black in
  // square_full, docs/dataset-spec.md)
  double spareFrames = 0.1;
  // full_frames  | int    | -  | 0         | the first N negative frames are also
  //              |        |    |           | written whole and listed in bg.txt
  // lit_fraction | number | -  | 0         | fraction of negative frames whose
  //              |        |    |           | projector shows a flat image
  // lit_level    | dist   | -  | range 0.2-1 | panel value of that flat image
  int fullFrames = 0;
  // photos | [string] | - | [] | folders of the user's own marker-free
  //        |          |   |    | photographs, added whole to bg.txt
  //        |          |   |    | (generator/user_negatives.h); off by default
  std::vector<std::filesystem::path> photoDirs;
  double litFraction = 0;
  Distribution litLevel = Distribution::uniform(0.2, 1.0);
  // centred_crops    | int            | -  | 0       | per frame, up to N more crops
  //                  |                |    |         | centred on its most marker-like
  //                  |                |    |         | spots, framed as the positives
  //                  |                |    |         | (generator/centred_crops.h)
  // centred_side_px  | [int, int]     | px | [6, 40] | spot sides tried, frame pixels
  // centred_min_score| number         | -  | 0.5     | centre-surround contrast / window
  //                  |                |    |         | std a spot must exceed
  int centredCrops = 0;
  std::array<double, 2> centredSidePx{6, 40};
  double centredMinScore = 0.5;
};

// One acquisition session of a validation or test set (paper Table 4): every
// combination of pose x exposure x tilt is one frame.
//
// clang-format off
// | name              | type     | unit | default   | meaning                                      |
// |-------------------|----------|------|-----------|----------------------------------------------|
// | part              | string   | -    | required  | part name or glTF path                       |
// | sensor            | string   | -    | "zeiss"   | sensor preset                                |
// | poses             | int      | -    | 1         | number of camera poses (drawn from the seed) |
// | exposure_ms       | [number] | ms   | [250]     | exposure times                               |
// | tilt_deg          | [number] | deg  | [0]       | camera tilts                                 |
// | markers_per_frame | int      | -    | 12        | markers placed region-specifically           |
// | resolution_scale  | number   | -    | 0.25      | camera pixels / sensor pixels                |
// clang-format on
struct FrameSession {
  std::string part;
  std::filesystem::path partPath;
  std::string sensor = "zeiss";
  int poses = 1;
  std::vector<double> exposureMs = {250};
  std::vector<double> tiltDeg = {0};
  int markersPerFrame = 12;
  double resolutionScale = 0.25;
  // rotation_deg | [min, max] | deg | [0, 0] | in-plane marker rotation per
  // marker, as for positives (the same for every exposure/tilt of a pose).
  std::array<double, 2> rotationDeg{0, 0};
  int frames() const { return poses * static_cast<int>(exposureMs.size() * tiltDeg.size()); }
};

// Adaptive sampling (renderer/render.h AdaptiveSampling): a pixel stops
// once its Monte Carlo standard error is at most tolerance x the sensor's
// noise at its radiance (generator/sensor_radiance_noise.h), checked every
// min_spp samples, at most spp.
//
// clang-format off
// | name      | type   | unit | default    | meaning                                              |
// |-----------|--------|------|------------|------------------------------------------------------|
// | min_spp   | int    | -    | 0          | samples before the first check; 0 = off              |
// | tolerance | number | -    | 0.5        | standard error / sensor sigma to stop at             |
// | criterion | string | -    | "variance" | "variance": per pixel, s^2 / n; "net_halves": per 4x4 block, the two halves' difference (min_spp even) |
// | marker_tolerance | number | - | tolerance | the same for marker pixels (a 4x4 block holding one, with net_halves) |
// | marker_spp | int  | -    | spp        | the most samples a marker pixel (block) takes, >= spp |
// clang-format on
struct AdaptiveSpec {
  int minSpp = 0;
  double tolerance = 0.5;
  AdaptiveCriterion criterion = AdaptiveCriterion::SampleVariance;
  double markerTolerance = 0;  // 0: tolerance
  int markerSpp = 0;           // 0: spp
};

// "distractors": marker-like clutter (generator/distractors.h has the table).
struct DistractorSpec {
  double fringeFraction = 0;
  Distribution fringePeriodPx = Distribution::uniform(6, 40);
  double fringeBinaryFraction = 0.5;
  Distribution fringeCoverage = Distribution::uniform(0.2, 0.8);
  Distribution fringeLevel = Distribution::uniform(0.3, 1);
  double fringeCheckerFraction = 0;
  Distribution checkerSquare = Distribution::uniform(0.5, 2);
  Distribution shapes = Distribution::fixed(0);
  Distribution shapeSize = Distribution::uniform(0.4, 2.5);
  Distribution partialMarkers = Distribution::fixed(0);
  Distribution partialKeep = Distribution::uniform(0.3, 0.7);
  Distribution patches = Distribution::fixed(0);
  Distribution patchSize = Distribution::uniform(0.5, 4);
  Distribution patchLevel = Distribution::uniform(0.3, 1);
  Distribution lines = Distribution::fixed(0);
  Distribution lineLength = Distribution::uniform(1.5, 6);
  Distribution lineWidth = Distribution::uniform(0.05, 0.4);
  Distribution lineLevel = Distribution::uniform(0.3, 1);
  double linePairFraction = 0.8;
  Distribution leds = Distribution::fixed(0);
  Distribution ledSizeMm = Distribution::uniform(2, 6);
  Distribution ledRadiance = Distribution::uniform(1, 20);
  // Whether any distractor can occur (else nothing is drawn, not even a count).
  bool any() const {
    return fringeFraction > 0 || shapes.maxValue() > 0 || partialMarkers.maxValue() > 0 ||
           patches.maxValue() > 0 || lines.maxValue() > 0 || leds.maxValue() > 0;
  }
};

// "clutter": objects on the surfaces the camera sees (generator/clutter.h
// has the table). Absent: none, same bytes as before it existed.
struct ClutterSpec {
  bool enabled = false;
  // The sets whose frames get clutter.
  bool positives = false, negatives = true, validation = true, test = true;
  Distribution objects = Distribution::fixed(0);
  Distribution sizeMm = Distribution::uniform(8, 120);
  Distribution aspect = Distribution::uniform(0.15, 1);
  double labelFraction = 0.3;
  double cylinderFraction = 0.3;
  Distribution albedo = Distribution::uniform(0.03, 0.9);
  double metalFraction = 0.25;
  double printFraction = 0.5;
};

// "cell": the robot inspection cell around the part (generator/cell.h has
// the table). Absent: no cell, same bytes as before it existed.
struct CellSpec {
  bool enabled = false;
  // The sets whose frames may be shown in the cell.
  bool positives = false, negatives = true, validation = true, test = true;
  double fraction = 1;
  Distribution yawDeg = Distribution::uniform(-20, 20);
  Distribution backdropMm = Distribution::uniform(400, 2000);
  Distribution sideWallMm = Distribution::uniform(800, 2500);
  Distribution fixtureDropMm = Distribution::uniform(50, 250);
  Distribution clamps = Distribution::choice({2, 3, 4});
  Distribution cables = Distribution::choice({0, 1, 2});
  Distribution neighbours = Distribution::choice({0, 1});
  std::vector<std::string> neighbourParts = {"door", "bpillar", "plate"};
  std::vector<std::filesystem::path> neighbourPaths;
  Distribution neighbourGapMm = Distribution::uniform(50, 400);
  double robot = 1;
  Distribution ceilingLights = Distribution::choice({1, 2, 3});
  Distribution ceilingHeightMm = Distribution::uniform(2500, 3500);
  Distribution ceilingLightRadiance = Distribution::uniform(5, 40);
  Distribution windows = Distribution::choice({0, 1});
  Distribution windowRadiance = Distribution::uniform(2, 20);
  Distribution wallAlbedo = Distribution::uniform(0.3, 0.8);
  Distribution floorAlbedo = Distribution::uniform(0.1, 0.4);
  std::filesystem::path assetDir;  // holds NAME.gltf for every piece (assets/cell)
};

struct DatasetSpec {
  std::string name;
  MarkerSpec marker;
  EffectSwitches effects;
  cv::Size sampleSize{100, 100};
  double primitiveToBackground = 2.0;
  cv::Size vecSize{24, 24};
  int spp = 16;
  int maxDepth = 3;
  double blackLevelRayRate = 0.125;                 // RenderSettings::blackLevelRayRate
  bool projectorFootprint = true;                   // RenderSettings::projectorFootprint
  int projectorLensPoints = 16;                     // RenderSettings::projectorLensPoints
  LampSampling lampSampling = LampSampling::Every;  // RenderSettings::lampSampling
  AdaptiveSpec adaptive;
  ProjectorSpec projector;
  Variation variation;
  PositiveSet positives;
  NegativeSet negatives;
  DistractorSpec distractors;
  CellSpec cell;
  ClutterSpec clutter;
  std::vector<FrameSession> validation;
  std::vector<FrameSession> test;
  nlohmann::json source;   // the spec as written (for the manifest)
  std::string sourceName;  // file name the spec was read from
};

// The only code that reads dataset-spec keys. Throws InputError naming the
// file, the JSON path and what was expected; unknown fields are rejected.
DatasetSpec parseDatasetSpec(const JsonReader& root);
DatasetSpec loadDatasetSpec(const std::filesystem::path& file);

// Resolves a part name: an existing path (relative to the spec's folder), or
// a built-in part assets/parts/NAME.gltf (PROJMARK_ASSET_DIR environment
// variable, else the source tree's assets/). Throws InputError at `where`.
std::filesystem::path resolvePartPath(const JsonReader& r, const std::string& key,
                                      const std::string& value);

// The folder holding parts/NAME.gltf.
std::filesystem::path builtinAssetDir();

// A part named NAME_inside is seen from its back (-z of the glTF, e.g. the
// door's inner panel), any other from its front (+z).
bool partSeenFromBack(const std::string& name);

}  // namespace projmark
