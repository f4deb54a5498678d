#include "eval/cli_common.h"

#include <iostream>

#include "core/error.h"

namespace projmark {

namespace {
cv::Size toSize(const std::vector<int>& v, const char* option) {
  if (v.empty()) return {};
  for (int x : v)
    if (x < 0) throwInputError("", option, "expected sizes >= 0 pixels");
  return v.size() == 1 ? cv::Size(v[0], v[0]) : cv::Size(v[0], v[1]);
}
}  // namespace

void addDetectorOptions(CLI::App& app, DetectorCliOptions& o) {
  app.add_option("--scale-factor", o.scaleFactor, "Image pyramid step of detectMultiScale (> 1)")
      ->capture_default_str();
  app.add_option("--min-neighbors", o.minNeighbors,
                 "Raw windows a detection must group (detectMultiScale minNeighbors)")
      ->capture_default_str();
  app.add_option("--min-size", o.minSize, "Smallest window: W H, or one number for a square (px)")
      ->expected(1, 2);
  app.add_option("--max-size", o.maxSize, "Largest window: W H, or one number for a square (px)")
      ->expected(1, 2);
  app.add_option("--stretch", o.stretch,
                 "Percentile P: scale each image's grey levels so that its P-th percentile "
                 "becomes 255 (gain 1-16, never darker) before detection; 0 = off (the paper's "
                 "protocol)")
      ->capture_default_str();
  app.add_option("--stages", o.stages,
                 "Run the cascade's first N stages only (0 = all): the cascade as training "
                 "left it after N stages")
      ->capture_default_str();
}

DetectorOptions toDetectorOptions(const DetectorCliOptions& o) {
  DetectorOptions d;
  d.scaleFactor = o.scaleFactor;
  d.minNeighbors = o.minNeighbors;
  d.minSize = toSize(o.minSize, "--min-size");
  d.maxSize = toSize(o.maxSize, "--max-size");
  d.stretchPercentile = o.stretch;
  d.stages = o.stages;
  if (!(d.scaleFactor > 1.0)) throwInputError("", "--scale-factor", "expected a number > 1");
  if (d.minNeighbors < 0) throwInputError("", "--min-neighbors", "expected an integer >= 0");
  if (d.stages < 0) throwInputError("", "--stages", "expected a number of stages >= 0");
  return d;
}

CocoDataset readCocoForCommand(const std::string& file, const std::string& imageRoot) {
  CocoDataset d = readCoco(
      file, imageRoot.empty() ? std::nullopt : std::optional<std::filesystem::path>(imageRoot));
  if (!d.ignoredFields.empty()) {
    std::string list;
    for (const std::string& f : d.ignoredFields) list += (list.empty() ? "" : ", ") + f;
    std::cerr << "warning: " << file << ": ignored fields projmark does not read: " << list << "\n";
  }
  return d;
}

}  // namespace projmark
