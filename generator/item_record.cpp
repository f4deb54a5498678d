#include "generator/item_record.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include <opencv2/imgproc.hpp>

#include "generator/centred_crops.h"
#include "generator/dataset_writer.h"

namespace projmark {

namespace fs = std::filesystem;

namespace {

double secondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

nlohmann::json evidenceJson(const ExposureEvidence& e) {
  return {{"pixels", e.pixels},
          {"touches_border", e.touchesBorder},
          {"reflection_ratio", round4(e.reflectionRatio)},
          {"ring_projector_ratio", round4(e.ringProjectorRatio)},
          {"saturated_marker", round4(e.saturatedMarker)},
          {"saturated_ring", round4(e.saturatedRing)},
          {"grid_contrast", round4(e.gridContrast)},
          {"grid_z", round4(std::min(e.gridZ, 1e6))},
          {"signal_fraction", round4(e.signalFraction)},
          {"grid_at_sensor_resolution", e.gridMeasuredAtSensorResolution}};
}

cv::Mat resizeTo(const cv::Mat& crop, cv::Size size) {
  if (crop.size() == size) return crop.clone();
  cv::Mat out;
  bool shrink = crop.cols >= size.width && crop.rows >= size.height;
  cv::resize(crop, out, size, 0, 0, shrink ? cv::INTER_AREA : cv::INTER_LINEAR);
  return out;
}

// 95th percentile of an 8- or 16-bit tile as a fraction of full scale.
// Full-scale grey value of an output image (8- or 16-bit PNG).
double fullScale(const cv::Mat& tile) {
  return tile.depth() == CV_16U ? 65535.0 : 255.0;
}

double percentile95(const cv::Mat& tile) {
  std::vector<double> v;
  v.reserve(tile.total());
  for (int y = 0; y < tile.rows; ++y)
    for (int x = 0; x < tile.cols; ++x)
      v.push_back(tile.depth() == CV_16U ? tile.at<std::uint16_t>(y, x)
                                         : tile.at<std::uint8_t>(y, x));
  std::size_t k = static_cast<std::size_t>(0.95 * (v.size() - 1));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k] / fullScale(tile);
}

}  // namespace

void ItemTiming::add(const ItemTiming& o) {
  setup += o.setup;
  render += o.render;
  sensor += o.sensor;
  write += o.write;
  embreeRays += o.embreeRays;
  cameraSamples += o.cameraSamples;
  fixedSppSamples += o.fixedSppSamples;
}

nlohmann::json writeItem(const DatasetSpec& spec, const WorkItem& item, const RenderedFrame& fr,
                         const LabelThresholds& thresholds, const fs::path& dir) {
  nlohmann::json rec = {{"set", setName(item.set)},
                        {"index", item.index},
                        {"parameters", fr.parameters},
                        {"files", nlohmann::json::object()}};
  const std::string stem = frameStem(item);
  auto write = [&](const std::string& rel, const cv::Mat& img) {
    rec["files"][rel] = writePngAtomic(dir / rel, img);
  };
  switch (item.set) {
    case SetKind::Positives: {
      nlohmann::json list = nlohmann::json::array();
      for (const PositiveCrop& pc : positiveCrops(spec, fr, thresholds)) {
        const MarkerLabel& l = fr.labels[pc.label];
        const cv::Rect& crop = pc.crop;
        char name[48];
        std::snprintf(name, sizeof name, "train/pos/p%s_%02d.png", stem.c_str(), l.region.id);
        cv::Mat sample = resizeTo(fr.output(crop), spec.sampleSize);
        write(name, sample);
        double sx = double(spec.sampleSize.width) / crop.width;
        double sy = double(spec.sampleSize.height) / crop.height;
        const cv::Rect& b = l.region.box;
        nlohmann::json attrs = fr.attributes;
        list.push_back({{"file", name},
                        {"bbox",
                         {round4((b.x - crop.x) * sx), round4((b.y - crop.y) * sy),
                          round4(b.width * sx), round4(b.height * sy)}},
                        {"frame_bbox", {b.x, b.y, b.width, b.height}},
                        {"crop", {crop.x, crop.y, crop.width, crop.height}},
                        {"exposure", exposureClassName(l.exposure)},
                        {"marker_id", l.region.id},
                        {"attributes", attrs},
                        {"evidence", evidenceJson(l.evidence)}});
        if (fr.rotated) list.back()["rotation_deg"] = round4(fr.markerRotationDeg.at(l.region.id));
      }
      rec["positives"] = list;
      break;
    }
    case SetKind::Negatives: {
      nlohmann::json list = nlohmann::json::array();
      const int tw = spec.sampleSize.width, th = spec.sampleSize.height;
      int tile = 0, black = 0;
      for (int y = 0; y + th <= fr.output.rows; y += th)
        for (int x = 0; x + tw <= fr.output.cols; x += tw, ++tile) {
          cv::Mat t = fr.output(cv::Rect(x, y, tw, th));
          // Black crops (nothing lit) teach the cascade nothing: omitted.
          const double p95 = percentile95(t);
          if (p95 <= spec.negatives.blackLevel) {
            ++black;
            continue;
          }
          char name[48];
          std::snprintf(name, sizeof name, "train/neg/n%s_%03d.png", stem.c_str(), tile);
          write(name, t);
          list.push_back({{"file", name},
                          {"tile", {x, y, tw, th}},
                          {"mean", round4(cv::mean(t)[0] / fullScale(t))},
                          {"p95", round4(p95)}});
        }
      rec["negatives"] = list;
      // Crops centred on the frame's most marker-like spots, framed as the
      // positives (generator/centred_crops.h); after the count's tiles in bg.txt.
      if (spec.negatives.centredCrops > 0) {
        CentredCropParams cp;
        cp.count = spec.negatives.centredCrops;
        cp.minSide = static_cast<int>(std::lround(spec.negatives.centredSidePx[0]));
        cp.maxSide = static_cast<int>(std::lround(spec.negatives.centredSidePx[1]));
        cp.minScore = spec.negatives.centredMinScore;
        cp.ratio = spec.primitiveToBackground;
        nlohmann::json centred = nlohmann::json::array();
        int k = 0;
        for (const CentredCrop& c : findCentredCrops(fr.output, cp)) {
          char name[48];
          std::snprintf(name, sizeof name, "train/neg/c%s_%02d.png", stem.c_str(), k++);
          write(name, resizeTo(fr.output(c.crop), spec.sampleSize));
          centred.push_back({{"file", name},
                             {"crop", {c.crop.x, c.crop.y, c.crop.width, c.crop.height}},
                             {"spot_side", c.side},
                             {"score", round4(c.score)}});
        }
        rec["centred"] = centred;
      }
      // Grey-level evidence of the set (docs/dataset-spec.md, Lighting).
      rec["black_tiles_omitted"] = black;
      // The whole frame as a background for the trainer's sliding-window
      // mining (all positions and scales, not just the tiles).
      if (item.index < spec.negatives.fullFrames) {
        const std::string name = "train/neg/f" + stem + ".png";
        write(name, fr.output);
        rec["background"] = {{"file", name}, {"width", fr.output.cols}, {"height", fr.output.rows}};
      }
      break;
    }
    case SetKind::Validation:
    case SetKind::Test: {
      std::string folder = item.set == SetKind::Validation ? "val" : "test";
      std::string rel = "images/" + stem + ".png";
      write(folder + "/" + rel, fr.output);
      nlohmann::json anns = nlohmann::json::array();
      for (const MarkerLabel& l : fr.labels) {
        const cv::Rect& b = l.region.box;
        // The true mask (the pixels the marker lights directly), so feature
        // extraction is scored against the marker's shape, not its box.
        anns.push_back({{"bbox", {b.x, b.y, b.width, b.height}},
                        {"exposure", exposureClassName(l.exposure)},
                        {"marker_id", l.region.id},
                        {"pixels", l.region.pixels},
                        {"segmentation",
                         {{"counts", markerRleCounts(fr.aov.markerId, l.region.id)},
                          {"size", {fr.output.rows, fr.output.cols}}}},
                        {"evidence", evidenceJson(l.evidence)}});
        if (fr.rotated) anns.back()["rotation_deg"] = round4(fr.markerRotationDeg.at(l.region.id));
      }
      rec["frame"] = {{"file_name", rel},
                      {"width", fr.output.cols},
                      {"height", fr.output.rows},
                      {"attributes", fr.attributes},
                      {"annotations", anns}};
      break;
    }
  }
  return rec;
}

nlohmann::json runItem(const DatasetSpec& spec, const WorkItem& item, std::uint64_t seed,
                       PartCache& parts, const FrameOptions& options, const fs::path& dir,
                       ItemTiming* timing) {
  const auto tStart = std::chrono::steady_clock::now();
  const FrameRecipe recipe = planFrame(spec, item, seed, parts);
  const double setup = secondsSince(tStart);
  const RenderedFrame fr = renderFrame(spec, recipe, options);
  const auto tWrite = std::chrono::steady_clock::now();
  nlohmann::json rec = writeItem(spec, item, fr, options.thresholds, dir);
  if (timing) {
    timing->setup += setup;
    timing->render += fr.renderSeconds;
    timing->sensor += fr.sensorSeconds;
    timing->write += secondsSince(tWrite);
    timing->embreeRays += fr.embreeRays;
    timing->cameraSamples += fr.cameraRays;
    timing->fixedSppSamples += fr.fixedSppCameraRays;
  }
  return rec;
}

}  // namespace projmark
