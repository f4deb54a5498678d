// scene_docs: renders the example scenes for docs/scenes/ and measures the
// region-specific projection error of each: for every placed marker, the
// projector-light weighted centroid of its rendered image against the
// camera projection of its 3-D target.
//
//   scene_docs [--out DIR] [--spp N] [--seed S] SCENE.json...
// writes DIR/NAME.png (the sensor image, or a tone-mapped preview without a
// "sensor", with the predicted marker centres ringed, downscaled to --width)
// and DIR/placement.md.
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "renderer/image_output.h"
#include "renderer/placement.h"
#include "renderer/projection.h"
#include "renderer/render.h"
#include "renderer/scene_geometry.h"
#include "renderer/sensor.h"
#include "scenes/coded_marker.h"
#include "scenes/scene.h"

namespace {

// Projector-light weighted centroid over the marker's AOV mask grown by 2 px,
// with the mean of a surrounding ring subtracted; nullopt if not visible.
std::optional<cv::Point2d> markerCentroid(const projmark::RenderResult& r, int id) {
  cv::Mat mask = r.markerId == id;
  if (cv::countNonZero(mask) == 0) return std::nullopt;
  cv::Mat grown, ring;
  cv::dilate(mask, grown, cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5}));
  cv::dilate(grown, ring, cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5}));
  ring &= ~grown;
  double bg = cv::mean(r.projectorLight, ring)[0];
  double sw = 0, sx = 0, sy = 0;
  for (int y = 0; y < mask.rows; ++y)
    for (int x = 0; x < mask.cols; ++x) {
      if (!grown.at<unsigned char>(y, x)) continue;
      double w = std::max(0.0, r.projectorLight.at<float>(y, x) - bg);
      sw += w;
      sx += w * x;
      sy += w * y;
    }
  if (!(sw > 0)) return std::nullopt;
  return cv::Point2d(sx / sw, sy / sw);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Render the example scenes for docs/scenes and measure placement errors"};
  std::filesystem::path out = std::filesystem::path(PROJMARK_SOURCE_DIR) / "docs" / "scenes";
  std::vector<std::filesystem::path> scenes;
  projmark::RenderSettings settings;
  settings.spp = 8;
  settings.maxDepth = 3;
  app.add_option("scenes", scenes, "scene files")->required();
  app.add_option("--out", out, "output directory");
  app.add_option("--spp", settings.spp, "samples per pixel")->check(CLI::Range(1, 4096));
  app.add_option("--seed", settings.seed, "render and sensor seed");
  int width = 816;
  app.add_option("--width", width, "PNG width (area-downscaled; keeps docs small), 0 = full")
      ->check(CLI::Range(0, 16384));
  CLI11_PARSE(app, argc, argv);
  std::ostringstream md;
  md << "# Example scenes: placement errors\n\n"
     << "Written by `scene_docs` (assets/tools/scene_docs.cpp) at " << settings.spp << " spp, seed "
     << settings.seed << ". Error = distance between the projector-light "
     << "weighted centroid of each rendered marker and the camera projection of its 3-D target "
     << "(for asymmetric coded markers: of the point the panel-space light centroid lands on), "
     << "in camera pixels. Coded markers are decoded from the sensor image with "
     << "decodeCodedMarker (scenes/coded_marker.h).\n\n"
     << "| scene | markers placed | visible | mean error (px) | max error (px) | coded IDs decoded "
        "|\n"
     << "|---|---|---|---|---|---|\n";
  try {
    for (const auto& file : scenes) {
      projmark::Scene scene = projmark::loadScene(file);
      projmark::SceneGeometry geometry(scene);
      auto placed = projmark::applyPlacements(scene, geometry);
      projmark::RenderResult r = projmark::render(scene, geometry, settings);
      cv::Mat grey;
      if (scene.sensor) {
        grey = projmark::SensorModel::fromJson(*scene.sensor)
                   .exposeToOutput(r.radiance, settings.seed, {},
                                   projmark::sensorImageGeometry(scene.camera));
        if (grey.depth() == CV_16U) grey.convertTo(grey, CV_8U, 1.0 / 257.0);
      } else {
        grey = projmark::previewImage(r.radiance);
      }
      cv::Mat bgr;
      if (grey.channels() == 1)
        cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
      else
        bgr = grey;
      double sum = 0, worst = 0;
      int n = 0, total = 0, coded = 0, decoded = 0;
      for (std::size_t pi = 0; pi < placed.size(); ++pi)
        for (const auto& m : placed[pi]) {
          ++total;
          const projmark::ProjectorModel& proj = scene.projectors[pi];
          projmark::MarkerSpec spec = proj.placement->marker;
          if (m.codeId >= 0) spec.codeId = m.codeId;
          // The light centroid of an asymmetric pattern (a coded ring) is not
          // its centre: predict it by sending the panel-space coverage
          // centroid through the projector-part-camera geometry.
          cv::Mat cov = projmark::rasterizeMarker(spec);
          cv::Moments mo = cv::moments(cov);
          Eigen::Vector2d offset(mo.m10 / mo.m00 + 0.5 - 0.5 * cov.cols,
                                 mo.m01 / mo.m00 + 0.5 - 0.5 * cov.rows);
          Eigen::Vector2d predicted = m.imagePx;
          if (auto hit = geometry.intersect(projmark::panelRay(proj, m.panelPx + offset)))
            if (auto px = projmark::projectToImage(scene.camera, hit->position)) predicted = *px;
          if (spec.shape == projmark::MarkerShape::Coded) {
            ++coded;
            // Radius guess: the image distance to the panel point one marker
            // radius to the right of the centre.
            double radius = 0.5 * spec.sizePx;
            Eigen::Vector2d edge = m.panelPx + Eigen::Vector2d(radius, 0);
            double rImg = 10;
            if (auto hit = geometry.intersect(projmark::panelRay(proj, edge)))
              if (auto px = projmark::projectToImage(scene.camera, hit->position))
                rImg = (*px - m.imagePx).norm();
            auto id = projmark::decodeCodedMarker(grey, {m.imagePx.x(), m.imagePx.y()}, rImg);
            if (id && *id == m.codeId) ++decoded;
          }
          auto c = markerCentroid(r, m.id);
          cv::Point2d p(predicted.x(), predicted.y());
          cv::circle(bgr, p, std::max(10, bgr.cols / 60), cv::Scalar(0, 200, 0), 1, cv::LINE_AA);
          if (!c) continue;
          double e = cv::norm(*c - p);
          sum += e;
          worst = std::max(worst, e);
          ++n;
        }
      std::string name = file.stem().string();
      if (width > 0 && width < bgr.cols)
        cv::resize(bgr, bgr, cv::Size(width, bgr.rows * width / bgr.cols), 0, 0, cv::INTER_AREA);
      std::vector<unsigned char> png;
      cv::imencode(".png", bgr, png);
      projmark::writeFileAtomic(
          out / (name + ".png"),
          std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
      md << "| " << name << " | " << total << " | " << n << " | " << (n ? sum / n : 0.0) << " | "
         << worst << " | "
         << (coded ? std::to_string(decoded) + " / " + std::to_string(coded) : "-") << " |\n";
      std::cout << name << ": " << total << " placed, " << n << " visible, mean "
                << (n ? sum / n : 0.0) << " px, max " << worst << " px\n";
    }
  } catch (const projmark::InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  projmark::writeFileAtomic(out / "placement.md", md.str());
  return 0;
}
