// A training set of windows in the layout the boosting code reads: per sample
// its integral tables (sum, tilted) and the detector's variance normalisation
// factor, so a feature value is one compiled-feature evaluation and a multiply.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "trainer/haar_features.h"

namespace projmark::trainer {

class SampleSet {
 public:
  explicit SampleSet(cv::Size window) : window_(window) {}

  // `image` is a CV_8UC1 window of exactly the window size; label +1 or -1.
  void add(const cv::Mat& image, int label);

  int size() const { return static_cast<int>(labels_.size()); }
  cv::Size window() const { return window_; }
  int stride() const { return window_.width + 1; }  // integral row stride
  int label(int i) const { return labels_[i]; }
  float norm(int i) const { return norm_[i]; }
  const int* sum(int i) const { return &sum_[static_cast<std::size_t>(i) * cells()]; }
  const int* tilted(int i) const { return &tilted_[static_cast<std::size_t>(i) * cells()]; }
  float value(const CompiledFeature& f, int i) const {
    return f.eval(sum(i), tilted(i)) * norm_[i];
  }
  int countLabel(int label) const;

 private:
  std::size_t cells() const {
    return static_cast<std::size_t>(window_.width + 1) * (window_.height + 1);
  }
  cv::Size window_;
  std::vector<int> sum_, tilted_;
  std::vector<float> norm_;
  std::vector<signed char> labels_;
};

}  // namespace projmark::trainer
