#include "trainer/samples.h"

#include <algorithm>
#include <stdexcept>

namespace projmark::trainer {

void SampleSet::add(const cv::Mat& image, int label) {
  if (image.type() != CV_8UC1 || image.size() != window_)
    throw std::invalid_argument("SampleSet::add: expected a CV_8UC1 window of the training size");
  IntegralImages ii = computeIntegrals(image);
  sum_.insert(sum_.end(), ii.sum.begin<int>(), ii.sum.end<int>());
  tilted_.insert(tilted_.end(), ii.tilted.begin<int>(), ii.tilted.end<int>());
  // Equal to `factor` for every window that passes the variance check.
  norm_.push_back(windowNorm(ii, window_).sampleFactor);
  labels_.push_back(static_cast<signed char>(label > 0 ? 1 : -1));
}

int SampleSet::countLabel(int label) const {
  return static_cast<int>(std::count(labels_.begin(), labels_.end(), label > 0 ? 1 : -1));
}

}  // namespace projmark::trainer
