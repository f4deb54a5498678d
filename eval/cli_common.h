// Options shared by `projmark detect` and `projmark eval` (internal to eval/).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "eval/detector.h"

namespace projmark {

struct DetectorCliOptions {
  double scaleFactor = 1.1;
  int minNeighbors = 3;
  std::vector<int> minSize, maxSize;
};

void addDetectorOptions(CLI::App& app, DetectorCliOptions& o);
// Validates the sizes (InputError naming the option) and builds the options.
DetectorOptions toDetectorOptions(const DetectorCliOptions& o);

}  // namespace projmark
