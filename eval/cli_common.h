// Options shared by `projmark detect` and `projmark eval` (internal to eval/).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "core/coco.h"
#include "eval/detector.h"

namespace projmark {

struct DetectorCliOptions {
  double scaleFactor = 1.1;
  int minNeighbors = 3;
  std::vector<int> minSize, maxSize;
  double stretch = 0;
  int stages = 0;
};

void addDetectorOptions(CLI::App& app, DetectorCliOptions& o);
// Validates the sizes (InputError naming the option) and builds the options.
DetectorOptions toDetectorOptions(const DetectorCliOptions& o);

// readCoco, then one warning line on stderr listing the fields it ignored
// (COCO files from other tools carry their own; none is an error).
CocoDataset readCocoForCommand(const std::string& file, const std::string& imageRoot);

}  // namespace projmark
