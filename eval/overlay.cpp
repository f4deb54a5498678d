#include "eval/overlay.h"

#include <cmath>
#include <filesystem>

#include <opencv2/imgproc.hpp>

namespace projmark {

namespace {

const cv::Scalar kGreen(0, 200, 0), kYellow(0, 230, 255), kRed(0, 0, 255), kGrey(150, 150, 150);

cv::Mat toBgr(const cv::Mat& image) {
  cv::Mat bgr;
  if (image.channels() == 1)
    cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
  else
    bgr = image.clone();
  return bgr;
}

// Lines scale with the image so they stay visible on 4K frames.
int thickness(const cv::Mat& img) {
  return std::max(1, (img.cols + img.rows) / 1000);
}

cv::Rect toRect(const Box& b) {
  return cv::Rect(static_cast<int>(std::floor(b.x)), static_cast<int>(std::floor(b.y)),
                  std::max(1, static_cast<int>(std::lround(b.w))),
                  std::max(1, static_cast<int>(std::lround(b.h))));
}

}  // namespace

cv::Mat drawEvaluationOverlay(const cv::Mat& image, const ImageEvaluation& ev) {
  cv::Mat out = toBgr(image);
  int t = thickness(out);
  for (std::size_t m = 0; m < ev.truth.size(); ++m) {
    const TruthMarker& tm = ev.truth[m];
    if (tm.excluded())
      cv::rectangle(out, toRect(tm.box), kGrey, t);
    else if (ev.match.markerMatchedBy[m] < 0)
      cv::rectangle(out, toRect(tm.box), kRed, 2 * t);
    else
      cv::rectangle(out, toRect(tm.box), kGreen, 1);
  }
  for (std::size_t i = 0; i < ev.proposals.size(); ++i) {
    ProposalOutcome o = ev.match.proposals[i].outcome;
    cv::Scalar c = o == ProposalOutcome::TruePositive ? kGreen
                   : o == ProposalOutcome::Ignored    ? kGrey
                                                      : kYellow;
    cv::Rect r = toRect(ev.proposals[i].bbox);
    cv::rectangle(out, r, c, t);
    if (isFalsePositive(o))
      cv::putText(out, std::string(outcomeName(o)), {r.x, std::max(10, r.y - 3)},
                  cv::FONT_HERSHEY_SIMPLEX, 0.4 * t, c, 1, cv::LINE_AA);
  }
  return out;
}

cv::Mat drawDetectionsOverlay(const cv::Mat& image, const std::vector<Detection>& detections) {
  cv::Mat out = toBgr(image);
  int t = thickness(out);
  for (const Detection& d : detections) cv::rectangle(out, toRect(d.bbox), kGreen, t);
  return out;
}

std::string overlayFileName(const std::string& fileName) {
  std::string stem = std::filesystem::path(fileName).replace_extension("").string();
  for (char& c : stem)
    if (c == '/' || c == '\\' || c == ':') c = '_';
  while (!stem.empty() && (stem[0] == '.' || stem[0] == '_')) stem.erase(0, 1);
  return (stem.empty() ? std::string("image") : stem) + ".png";
}

}  // namespace projmark
