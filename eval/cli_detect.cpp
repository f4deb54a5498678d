// `projmark detect`: run a cascade on a COCO set or on image files; write
// DIR/detections.json (COCO results) and overlay PNGs in DIR/overlays/.
#include <iostream>

#include "core/atomic_file.h"
#include "core/cli.h"
#include "core/coco.h"
#include "core/error.h"
#include "eval/cli_common.h"
#include "eval/detector.h"
#include "eval/overlay.h"
#include "eval/plots.h"

namespace projmark {

int runDetect(int argc, char** argv) {
  CLI::App app(
      "Run a cascade classifier (cv::CascadeClassifier::detectMultiScale) on images and "
      "write COCO results (score = neighbour count) and overlays",
      argv[0]);
  std::string cascade, coco, images, out;
  std::vector<std::string> files;
  DetectorCliOptions det;
  bool noOverlays = false;
  std::int64_t category = 0;
  app.add_option("--cascade", cascade, "OpenCV cascade XML")->required();
  auto* cocoOpt = app.add_option("--coco", coco, "COCO annotations JSON whose images to run on");
  app.add_option("--images", images, "Directory file_name is relative to (default: the JSON's)")
      ->needs(cocoOpt);
  app.add_option("files", files, "Image files (instead of --coco)")->excludes(cocoOpt);
  app.add_option("-o,--output", out, "Output directory")->required();
  app.add_option("--category", category,
                 "category_id of the detections (default: the first COCO category, or 1)");
  app.add_flag("--no-overlays", noOverlays, "Do not write overlay PNGs");
  addDetectorOptions(app, det);
  if (auto rc = parseCommandLine(app, argc, argv)) return *rc;
  if (coco.empty() && files.empty())
    throwInputError("", "", "give --coco ANNOTATIONS.json or one or more image files");

  CascadeDetector detector(cascade, toDetectorOptions(det));
  CocoDataset dataset;
  if (!coco.empty()) {
    dataset = readCocoForCommand(coco, images);
  } else {
    // Plain files: a minimal COCO set (ids in command-line order), written to
    // DIR/images.json so the results can be scored or read back later.
    dataset.imageRoot = std::filesystem::current_path();
    std::int64_t id = 1;
    for (const std::string& f : files) {
      CocoImage im;
      im.id = id++;
      im.fileName = std::filesystem::absolute(f).string();
      dataset.images.push_back(im);
    }
    dataset.reindex();
  }
  if (category == 0) category = dataset.categories.empty() ? 1 : dataset.categories.front().id;

  std::filesystem::path dir(out);
  std::filesystem::create_directories(dir);
  ProgressBar bar;
  std::vector<Detection> all;
  std::uint64_t done = 0;
  CocoDataset written;  // DIR/images.json for plain files
  written.categories = {{category, "marker"}};
  for (CocoImage& image : dataset.images) {
    cv::Mat grey = loadGrey8(dataset.imagePath(image));
    std::vector<Detection> d = detector.detect(grey, image.id, category);
    if (!noOverlays)
      writePngImage(dir / "overlays" / overlayFileName(image.fileName),
                    drawDetectionsOverlay(grey, d));
    all.insert(all.end(), d.begin(), d.end());
    written.images.push_back({image.id, image.fileName, grey.cols, grey.rows, {}});
    bar.update({"detect", ++done, dataset.images.size(), "images"});
  }
  bar.finish();
  writeFileAtomic(dir / "detections.json", detectionsToJson(all));
  if (coco.empty()) writeCoco(dir / "images.json", written, CocoGeometry::Integers);
  std::cout << all.size() << " detections in " << dataset.images.size() << " images -> "
            << (dir / "detections.json").string() << "\n";
  return kExitOk;
}

}  // namespace projmark
