// What one effect file defines (generator/effects/<name>.cpp): its
// parameters' table, its catalogue entry and the two operations on a
// scene. effects.cpp reads nothing else about an effect: JSON keys, draw
// order, the catalogue and docs/effects.md come from these tables.
#pragma once

#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "generator/effects/effects.h"

namespace projmark {

struct EffectParameter {
  const char* key;   // JSON key in "ranges" and in a record's effect values
  const char* unit;  // for docs
  ValueRange EffectRanges::*range;
  std::optional<double> EffectValues::*value;
  double lowest;  // physically allowed interval of the range's ends
  double highest;
  // The draw is a magnitude from the range times a random sign (focus
  // errors: in front of or behind the focus plane).
  bool randomSign;
  const char* when;  // what a drawn value does to the scene
};

struct EffectDefinition {
  Effect effect;
  const char* name;
  std::vector<EffectParameter> parameters;  // in draw order
  // The catalogue's "parameters when on": the parameters' default ranges,
  // then this (e.g. "panel anti-aliasing"); alone when there are none.
  const char* parametersNote;
  const char* offMeans;
  const char* description;
  const char* provedBy;
  // Puts the set fields of a draw into a scene and sensor.
  void (*apply)(const EffectValues&, Scene&, SensorParams&, const SceneGeometry*);
  // Removes the effect (it is switched off).
  void (*remove)(Scene&, SensorParams&, const SceneGeometry*);
  // In no preset (not one of the paper's effects): drawn from its own
  // stream, its keys in a record only when set.
  bool optIn = false;
};

// One per file, in kAllEffects order.
const EffectDefinition& intensityEffect();
const EffectDefinition& blurEffect();
const EffectDefinition& noiseEffect();
const EffectDefinition& perspectiveEffect();
const EffectDefinition& overexposureEffect();
const EffectDefinition& unevenIlluminationEffect();
const EffectDefinition& pixelationEffect();
const EffectDefinition& edgeDistortionEffect();
const EffectDefinition& cameraDefectsEffect();

const EffectDefinition& effectDefinition(Effect e);

// Overexposure's radiance effect (overexposure.cpp): veiling glare, and the
// exposure cap when it is off.
cv::Mat veilingGlare(const cv::Mat& radiance, double fraction, double sigmaPx);
double exposureBelowFullWell(const cv::Mat& radiance, const SensorParams& sensor);

// Edge distortion's panel operations (edge_distortion.cpp).
void binarisePanel(cv::Mat& panel);

}  // namespace projmark
