// Overlay images for looking at a result: green = true positive proposal
// (with its marker thinly green), yellow = false positive proposal, red =
// missed marker (FN), grey = excluded marker or ignored proposal.
#pragma once

#include <opencv2/core.hpp>

#include "eval/metrics.h"

namespace projmark {

// `image` is grey or BGR, 8-bit; returns a BGR copy with the boxes drawn.
cv::Mat drawEvaluationOverlay(const cv::Mat& image, const ImageEvaluation& ev);
// Detections only (for `projmark detect`): every proposal in green.
cv::Mat drawDetectionsOverlay(const cv::Mat& image, const std::vector<Detection>& detections);

// A file name for the overlay of `fileName`: directories flattened with '_',
// extension replaced by .png.
std::string overlayFileName(const std::string& fileName);

}  // namespace projmark
