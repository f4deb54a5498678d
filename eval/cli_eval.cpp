// `projmark eval`: score a cascade (run here) or a COCO results file against a
// COCO ground truth; write metrics tables, plots, overlays and, with
// --feature-extraction, the local-versus-global feature extraction table.
#include <cstdio>
#include <iostream>
#include <map>

#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/cli.h"
#include "core/coco.h"
#include "core/error.h"
#include "eval/cli_common.h"
#include "eval/detector.h"
#include "eval/feature_extraction.h"
#include "eval/metrics.h"
#include "eval/overlay.h"
#include "eval/plots.h"
#include "eval/tables.h"
#include "eval/window_contrast.h"

namespace projmark {

int runEval(int argc, char** argv) {
  CLI::App app(
      "Score detections against a COCO set (paper Sect. 3.4 matching by default): "
      "recall, precision, F1 overall, per exposure class and per image attribute",
      argv[0]);
  std::string cascade, detectionsFile, coco, images, out, match = "contain", overlays = "errors";
  double iouThreshold = 0.5;
  ContainmentRule containment;
  DetectorCliOptions det;
  bool featureExtraction = false, noPlots = false, depthCurve = false;
  double windowContext = 2;
  std::int64_t category = 0;
  auto* cascadeOpt = app.add_option("--cascade", cascade, "OpenCV cascade XML to run");
  auto* detOpt = app.add_option("--detections", detectionsFile,
                                "COCO results JSON to score instead of running a cascade");
  cascadeOpt->excludes(detOpt);
  app.add_option("--coco", coco, "COCO ground-truth annotations JSON")->required();
  app.add_option("--images", images, "Directory file_name is relative to (default: the JSON's)");
  app.add_option("-o,--output", out, "Output directory")->required();
  app.add_option("--match", match, "Matching rule: contain (paper) or iou")
      ->check(CLI::IsMember({"contain", "iou"}))
      ->capture_default_str();
  app.add_option("--iou", iouThreshold, "IoU threshold for --match iou")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  app.add_option("--tolerance-px", containment.tolerancePx,
                 "Containment slack per side, pixels (slack = max(px, fraction x marker side))")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--tolerance-fraction", containment.toleranceFraction,
                 "Containment slack per side as a fraction of the marker's shorter side")
      ->check(CLI::Range(0.0, 0.5))
      ->capture_default_str();
  app.add_option("--overlays", overlays, "Overlay PNGs: errors (images with a FP or FN), all, none")
      ->check(CLI::IsMember({"errors", "all", "none"}))
      ->capture_default_str();
  app.add_option("--category", category,
                 "category_id given to cascade detections (default: the first COCO category)");
  app.add_flag("--feature-extraction", featureExtraction,
               "Also measure Otsu/Canny feature extraction, local in each TP region vs global");
  app.add_flag("--no-plots", noPlots, "Do not write the PNG/CSV recall plots");
  app.add_flag("--depth-curve", depthCurve,
               "Also score the cascade cut to each depth 1..N (its first K stages): "
               "depth_curve.{csv,png,md}, recall and precision by stages (one detection pass per "
               "depth)");
  app.add_option("--context", windowContext,
                 "Window side / marker box side the cascade was trained with (the dataset "
                 "spec's primitive_to_background), for the recall by window contrast")
      ->check(CLI::Range(1.0, 16.0))
      ->capture_default_str();
  addDetectorOptions(app, det);
  if (auto rc = parseCommandLine(app, argc, argv)) return *rc;
  if (cascade.empty() == detectionsFile.empty())
    throwInputError("", "", "give exactly one of --cascade X.xml or --detections RESULTS.json");
  if (depthCurve && cascade.empty())
    throwInputError("", "--depth-curve", "needs --cascade (it runs the cascade at each depth)");

  CocoDataset dataset = readCocoForCommand(coco, images);
  if (category == 0) category = dataset.categories.empty() ? 1 : dataset.categories.front().id;
  std::filesystem::path dir(out);
  std::filesystem::create_directories(dir);

  ProgressBar bar;
  std::vector<Detection> detections;
  // Annotation -> its detector window's grey-level std (Haar cascades).
  std::map<const CocoAnnotation*, double> windowStd;
  int depth = 0;
  if (!cascade.empty()) {
    CascadeDetector detector(cascade, toDetectorOptions(det));
    depth = detector.stages();
    if (depthCurve && depth == 0)
      throwInputError(cascade, "--depth-curve",
                      "a cascade is cut to its first stages only in OpenCV's current format "
                      "(stageType, stages); this file is in the old one");
    DetectedImageCallback measure;
    if (detector.isHaar())
      measure = [&](const CocoImage& image, const cv::Mat& grey) {
        for (const CocoAnnotation* a : dataset.annotationsOf(image.id))
          windowStd[a] = markerWindowStd(grey, a->bbox, windowContext, detector.windowSize());
      };
    detections = detectDataset(detector, dataset, category, bar.callback(), measure);
    bar.finish();
    writeFileAtomic(dir / "detections.json", detectionsToJson(detections));
  } else {
    detections = readDetections(detectionsFile, &dataset);
  }

  MatchRule rule = containment;
  if (match == "iou") rule = IouRule{iouThreshold};
  std::vector<ImageEvaluation> evals = matchDataset(dataset, detections, rule);
  for (ImageEvaluation& ev : evals)
    for (std::size_t k = 0; k < ev.truth.size(); ++k)
      if (auto it = windowStd.find(ev.annotations[k]); it != windowStd.end())
        ev.truth[k].windowStd = it->second;
  Metrics metrics = accumulate(evals);

  nlohmann::ordered_json context;
  context["coco"] = coco;
  context[cascade.empty() ? "detections" : "cascade"] = cascade.empty() ? detectionsFile : cascade;
  if (!cascade.empty()) {
    context["scale_factor"] = det.scaleFactor;
    context["min_neighbors"] = det.minNeighbors;
    if (det.stretch > 0) context["stretch_percentile"] = det.stretch;
    if (!windowStd.empty()) context["window_context"] = windowContext;
  }
  if (!cascade.empty() && det.stages > 0) context["stages"] = depth;
  writeMetricsTables(dir, metrics, rule, context);
  if (!noPlots) writeStandardPlots(dir, metrics);
  if (depthCurve) {
    std::vector<DepthPoint> curve = scoreShallowerDepths(
        cascade, toDetectorOptions(det), depth, dataset, category, rule,
        [&](const DepthPoint&) { bar.finish(); }, bar.callback());
    curve.push_back({depth, metrics.overall});
    writeDepthCurve(dir / "depth_curve", curve, dataset);
    std::printf("depth curve: %s\n", (dir / "depth_curve.md").string().c_str());
  }

  bool needImages = overlays != "none" || featureExtraction;
  FeatureTable features;
  if (needImages) {
    std::uint64_t done = 0;
    for (const ImageEvaluation& ev : evals) {
      bool wanted = overlays == "all" || (overlays == "errors" && (ev.match.fp || ev.match.fn));
      if (wanted || featureExtraction) {
        cv::Mat grey = loadGrey8(dataset.imagePath(*ev.image));
        if (wanted)
          writePngImage(dir / "overlays" / overlayFileName(ev.image->fileName),
                        drawEvaluationOverlay(grey, ev));
        if (featureExtraction) addFeatureExtraction(features, grey, ev);
      }
      bar.update({"overlays", ++done, evals.size(), "images"});
    }
    bar.finish();
  }
  if (featureExtraction) writeFeatureTables(dir, features);

  const Counts& o = metrics.overall;
  std::printf("%lld images: TP %lld  FP %lld  FN %lld  recall %s  precision %s  F1 %s\n",
              static_cast<long long>(metrics.images), static_cast<long long>(o.tp),
              static_cast<long long>(o.fp), static_cast<long long>(o.fn),
              percentCell(o.recall()).c_str(), percentCell(o.precision()).c_str(),
              percentCell(o.f1()).c_str());
  for (ExposureClass c : kScoredExposureClasses) {
    const Counts& k = metrics.byExposure.at(c);
    std::printf("  %-13s recall %s (%lld/%lld)\n", std::string(exposureClassName(c)).c_str(),
                percentCell(k.recall()).c_str(), static_cast<long long>(k.tp),
                static_cast<long long>(k.tp + k.fn));
  }
  if (!metrics.byWindowContrast.empty()) {
    Counts gated, seen;
    for (const ContrastRow& r : metrics.byWindowContrast) (r.gated() ? gated : seen) += r.counts;
    std::printf(
        "  window contrast: %lld of %lld markers at or below the Haar detector's variance gate "
        "(std <= %g grey levels); recall of the rest %s\n",
        static_cast<long long>(gated.tp + gated.fn),
        static_cast<long long>(gated.tp + gated.fn + seen.tp + seen.fn), kHaarVarianceGate,
        percentCell(seen.recall()).c_str());
  }
  std::printf("tables: %s\n", (dir / "metrics.md").string().c_str());
  return kExitOk;
}

}  // namespace projmark
