// The window stream OpenCV's cascade tools cut from background images: each
// image is visited as a pyramid that starts at the smallest scale holding one
// window (plus the image's offset) and grows by sqrt(2) up to full size; on
// each level windows are taken on a grid of half a window from the offset,
// row by row. Levels are resized with INTER_LINEAR_EXACT.
//
//   order        images visited                 offset of the grid
//   Sequential   in list order, cycling         (r % w, r / w), r = completed
//                (opencv_traincascade's           passes over the list mod w*h
//                NegReader)
//   Random       cv::RNG::uniform(0, RAND_MAX)  (0, 0)
//                % count (opencv_createsamples)
//
//   level 0 scale s0 = max((w + ox) / cols, (h + oy) / rows) (float),
//           size (int)(s0 * cols + 0.5) x (int)(s0 * rows + 0.5)
//   level k s = s0 * sqrt(2)^k while s <= 1, size (int)(s * cols) x (int)(s * rows)
//   grid    x steps by (int)(w / 2) while (int)(x + 1.5 w) < level width; y likewise
// Images smaller than the window plus offset are skipped.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace projmark::trainer {

class BackgroundWindowReader {
 public:
  enum class Order { Sequential, Random };
  // `images` (CV_8UC1) must outlive the reader; `rng` is used by Random only.
  BackgroundWindowReader(const std::vector<cv::Mat>& images, cv::Size window, Order order,
                         cv::RNG* rng = nullptr);

  // The next window (CV_8UC1 of the window size, a copy); false if no image
  // can hold a window.
  bool next(cv::Mat& out);
  // The same window without a copy: `level` shares the level's pixels (it
  // stays valid after the reader moves on), the window is at `at`.
  bool nextAt(cv::Mat& level, cv::Point& at);
  // The image the last window came from and its level size.
  int image() const { return lastImage_; }
  cv::Size levelSize() const { return lastLevel_; }
  // The current image's full size (after next() has returned true).
  const cv::Mat& source() const { return images_[image_]; }
  // Loads the next image without taking a window from it (createsamples'
  // test-sample mode uses whole images); false if none fits.
  bool nextImage();
  // How many windows next() takes from an image of `size` at grid offset
  // `offset` (0 if it cannot hold one).
  static std::uint64_t windowsInImage(cv::Size size, cv::Size window, cv::Point offset);

 private:
  void resizeTo(cv::Size size);
  const std::vector<cv::Mat>& images_;
  cv::Size win_;
  Order order_;
  cv::RNG* rng_;
  int last_ = 0, round_ = 0, image_ = -1, lastImage_ = -1;
  cv::Size lastLevel_;
  cv::Point offset_, point_;
  float scale_ = 1.f;
  cv::Mat level_;
};

// OpenCV's level resize: INTER_LINEAR_EXACT.
cv::Mat resizeLinearExact(const cv::Mat& src, cv::Size size);

}  // namespace projmark::trainer
