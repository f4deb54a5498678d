#include "eval/feature_extraction.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"

namespace projmark {

namespace {

double otsuLevel(const cv::Mat& grey) {
  cv::Mat scratch;
  return cv::threshold(grey, scratch, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
}

cv::Mat cannyWithOtsu(const cv::Mat& grey, double level) {
  cv::Mat edges;
  double hi = std::max(1.0, level);
  cv::Canny(grey, edges, hi / 2.0, hi, 3, true);
  return edges;
}

// The largest outer contour of a binary map, filled (ROI-sized).
cv::Mat largestFilledContour(const cv::Mat& binary) {
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(binary.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  cv::Mat region = cv::Mat::zeros(binary.size(), CV_8U);
  int best = -1;
  double bestArea = -1;
  for (std::size_t i = 0; i < contours.size(); ++i) {
    // Pixel count of the filled contour (contourArea is 0 for 1-px lines).
    double a = cv::contourArea(contours[i]) + cv::arcLength(contours[i], true) / 2.0;
    if (a > bestArea) bestArea = a, best = static_cast<int>(i);
  }
  if (best >= 0) cv::drawContours(region, contours, best, cv::Scalar(255), cv::FILLED);
  return region;
}

cv::Mat closeEdges(const cv::Mat& edges) {
  cv::Mat closed;
  cv::morphologyEx(edges, closed, cv::MORPH_CLOSE,
                   cv::getStructuringElement(cv::MORPH_RECT, {3, 3}));
  return closed;
}

}  // namespace

GlobalFeatureMaps computeGlobalFeatureMaps(const cv::Mat& grey) {
  CV_Assert(grey.type() == CV_8UC1);
  GlobalFeatureMaps g;
  double level = cv::threshold(grey, g.otsuBinary, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
  g.cannyEdges = cannyWithOtsu(grey, level);
  return g;
}

cv::Mat extractRegion(const cv::Mat& grey, const GlobalFeatureMaps& global, const cv::Rect& roi,
                      FeatureMethod method) {
  cv::Mat local = grey(roi);
  switch (method) {
    case FeatureMethod::OtsuLocal: {
      cv::Mat bin;
      cv::threshold(local, bin, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
      return largestFilledContour(bin);
    }
    case FeatureMethod::OtsuGlobal:
      return largestFilledContour(global.otsuBinary(roi));
    case FeatureMethod::CannyLocal:
      return largestFilledContour(closeEdges(cannyWithOtsu(local, otsuLevel(local))));
    case FeatureMethod::CannyGlobal:
      return largestFilledContour(closeEdges(global.cannyEdges(roi)));
  }
  return {};
}

std::array<double, 4> extractFeatures(const cv::Mat& grey, const GlobalFeatureMaps& global,
                                      const cv::Rect& roi, const cv::Mat& trueMask) {
  std::array<double, 4> out{};
  double trueArea = cv::countNonZero(trueMask);
  cv::Mat trueInRoi = trueMask(roi) != 0;
  for (std::size_t k = 0; k < kFeatureMethods.size(); ++k) {
    cv::Mat region = extractRegion(grey, global, roi, kFeatureMethods[k]);
    double inter = cv::countNonZero(region & trueInRoi);
    double uni = cv::countNonZero(region) + trueArea - inter;
    out[k] = uni > 0 ? inter / uni : 0.0;
  }
  return out;
}

cv::Mat markerMask(const CocoAnnotation& a, cv::Size imageSize) {
  cv::Mat mask = cv::Mat::zeros(imageSize, CV_8U);
  if (!a.rleCounts.empty()) {
    // Column-major runs of 0 and 1 (COCO RLE), over an rleSize image; pixels
    // outside `imageSize` (a mismatched size) are dropped.
    const int h = a.rleSize[0];
    std::uint64_t i = 0;
    for (std::size_t r = 0; r < a.rleCounts.size(); ++r) {
      const std::uint64_t end = i + a.rleCounts[r];
      if (r % 2 == 1)
        for (std::uint64_t k = i; k < end; ++k) {
          const int y = static_cast<int>(k % h), x = static_cast<int>(k / h);
          if (x < imageSize.width && y < imageSize.height) mask.at<std::uint8_t>(y, x) = 255;
        }
      i = end;
    }
    return mask;
  }
  if (!a.polygons.empty()) {
    std::vector<std::vector<cv::Point>> polys;
    for (const auto& p : a.polygons) {
      std::vector<cv::Point> pts;
      // Vertices are in pixel-corner coordinates; fillPoly addresses pixel
      // centres, so shift by half a pixel (with 8 bits of sub-pixel precision).
      for (std::size_t i = 0; i + 1 < p.size(); i += 2)
        pts.emplace_back(static_cast<int>(std::lround((p[i] - 0.5) * 256)),
                         static_cast<int>(std::lround((p[i + 1] - 0.5) * 256)));
      polys.push_back(std::move(pts));
    }
    cv::fillPoly(mask, polys, cv::Scalar(255), cv::LINE_8, 8);
    return mask;
  }
  int x0 = std::clamp(static_cast<int>(std::lround(a.bbox.x)), 0, imageSize.width);
  int y0 = std::clamp(static_cast<int>(std::lround(a.bbox.y)), 0, imageSize.height);
  int x1 = std::clamp(static_cast<int>(std::lround(a.bbox.right())), 0, imageSize.width);
  int y1 = std::clamp(static_cast<int>(std::lround(a.bbox.bottom())), 0, imageSize.height);
  if (x1 > x0 && y1 > y0) mask(cv::Rect(x0, y0, x1 - x0, y1 - y0)).setTo(255);
  return mask;
}

double FeatureRow::meanIou(FeatureMethod m) const {
  return regions ? iouSum[static_cast<std::size_t>(m)] / static_cast<double>(regions) : 0.0;
}

void addFeatureExtraction(FeatureTable& table, const cv::Mat& grey, const ImageEvaluation& ev) {
  for (ExposureClass c : kScoredExposureClasses) table.byExposure[c];
  GlobalFeatureMaps global;
  bool haveGlobal = false;
  cv::Rect imageRect(0, 0, grey.cols, grey.rows);
  for (std::size_t i = 0; i < ev.proposals.size(); ++i) {
    const ProposalResult& pr = ev.match.proposals[i];
    if (pr.outcome != ProposalOutcome::TruePositive) continue;
    const Box& b = ev.proposals[i].bbox;
    cv::Rect roi = cv::Rect(static_cast<int>(std::floor(b.x)), static_cast<int>(std::floor(b.y)),
                            static_cast<int>(std::ceil(b.w)), static_cast<int>(std::ceil(b.h))) &
                   imageRect;
    if (roi.width < 2 || roi.height < 2) continue;
    if (!haveGlobal) global = computeGlobalFeatureMaps(grey), haveGlobal = true;
    const CocoAnnotation& a = *ev.annotations[pr.marker];
    std::array<double, 4> iou = extractFeatures(grey, global, roi, markerMask(a, grey.size()));
    for (FeatureRow* row : {&table.byExposure[a.exposure], &table.overall}) {
      ++row->regions;
      for (std::size_t k = 0; k < 4; ++k) row->iouSum[k] += iou[k];
    }
  }
}

std::string featureTableToCsv(const FeatureTable& t) {
  std::ostringstream s;
  s << "exposure,regions";
  for (FeatureMethod m : kFeatureMethods) s << ",iou_" << featureMethodName(m);
  s << "\n";
  auto row = [&](std::string_view name, const FeatureRow& r) {
    s << name << ',' << r.regions;
    for (FeatureMethod m : kFeatureMethods)
      s << ',' << (r.regions ? formatNumber(r.meanIou(m)) : std::string());
    s << "\n";
  };
  for (const auto& [c, r] : t.byExposure) row(exposureClassName(c), r);
  row("all", t.overall);
  return s.str();
}

std::string featureTableToMarkdown(const FeatureTable& t) {
  std::ostringstream s;
  s << "# Feature extraction after predetection\n\n"
       "Mean IoU of the extracted marker region (largest filled contour) with the true marker, "
       "over the true-positive proposals. Local = parameters from the proposed region, global = "
       "from the whole image.\n\n"
       "| Exposure | Regions | Otsu local | Otsu global | Canny local | Canny global |\n"
       "|---|---:|---:|---:|---:|---:|\n";
  auto row = [&](std::string_view name, const FeatureRow& r) {
    s << "| " << name << " | " << r.regions;
    for (FeatureMethod m : kFeatureMethods) {
      char buf[32];
      if (r.regions)
        std::snprintf(buf, sizeof buf, "%.3f", r.meanIou(m));
      else
        std::snprintf(buf, sizeof buf, "–");
      s << " | " << buf;
    }
    s << " |\n";
  };
  for (const auto& [c, r] : t.byExposure) row(exposureClassName(c), r);
  row("**all**", t.overall);
  return s.str();
}

void writeFeatureTables(const std::filesystem::path& dir, const FeatureTable& t) {
  nlohmann::ordered_json j;
  auto rowJson = [](const FeatureRow& r) {
    nlohmann::ordered_json o;
    o["regions"] = r.regions;
    for (FeatureMethod m : kFeatureMethods)
      o[std::string("iou_") + std::string(featureMethodName(m))] =
          r.regions ? nlohmann::ordered_json(r.meanIou(m)) : nlohmann::ordered_json(nullptr);
    return o;
  };
  for (const auto& [c, r] : t.byExposure)
    j["by_exposure"][std::string(exposureClassName(c))] = rowJson(r);
  j["overall"] = rowJson(t.overall);
  writeFileAtomic(dir / "feature_extraction.json", j.dump(2) + "\n");
  writeFileAtomic(dir / "feature_extraction.csv", featureTableToCsv(t));
  writeFileAtomic(dir / "feature_extraction.md", featureTableToMarkdown(t));
}

}  // namespace projmark
