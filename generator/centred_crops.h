// Negative crops framed as the positives are: centred on the most
// marker-like spots of a negative frame, side = primitive_to_background x
// the spot's side (negatives.centred_crops, docs/dataset-spec.md).
//
// Why: the tiles of a negative frame are cut on a fixed grid, so almost none
// of them has a bright compact thing in its middle at the positives'
// framing, and a cascade's first stumps ("the middle brighter than its
// sides") reject nearly every tile window while the frame's lit hole rims,
// glints, labels and distractors, the windows that a detector on a real
// photograph must reject, are a small share of the mined windows. Crops
// centred on such spots put them where a positive has its marker.
//
// A spot of side d centred at (x, y) scores
//   (mean of the d x d centre - mean of the rest of the 2d x 2d window)
//     / standard deviation of the 2d x 2d window,
// the centre-surround contrast a Haar feature measures after OpenCV's
// variance normalisation. Windows whose standard deviation is at most 10
// grey levels (8-bit; 2570 on 16-bit images) are never scored: OpenCV's Haar
// detector skips them before its first stage.
//
//   name       type    unit      default  meaning
//   count      int     -         0        crops per frame at most
//   minSide    int     frame px  6        smallest spot side tried
//   maxSide    int     frame px  40       largest spot side tried (sides
//                                         grow by a factor 1.19, positions
//                                         in steps of side / 6)
//   minScore   double  -         0.5      spots scoring at or below are not
//                                         taken
//   ratio      double  -         2        crop side / spot side (the spec's
//                                         primitive_to_background)
//
// Spots are taken best score first (ties: smaller side, then row, then
// column); a spot whose centre lies within the larger of the two sides of
// a taken spot's centre (in x and in y) is skipped, and so is one whose crop
// leaves the frame. Pure and deterministic.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

namespace projmark {

struct CentredCropParams {
  int count = 0;
  int minSide = 6;
  int maxSide = 40;
  double minScore = 0.5;
  double ratio = 2;
};

struct CentredCrop {
  cv::Rect crop;  // in the frame, square, side ratio x spot side (rounded)
  cv::Point centre;
  int side = 0;  // the spot's side
  double score = 0;
};

// `frame`: CV_8UC1 or CV_16UC1. Best first, at most params.count.
std::vector<CentredCrop> findCentredCrops(const cv::Mat& frame, const CentredCropParams& params);

}  // namespace projmark
