#include "trainer/background_reader.h"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace projmark::trainer {

cv::Mat resizeLinearExact(const cv::Mat& src, cv::Size size) {
  if (size == src.size()) return src.clone();
  cv::Mat out;
  cv::resize(src, out, size, 0, 0, cv::INTER_LINEAR_EXACT);
  return out;
}

BackgroundWindowReader::BackgroundWindowReader(const std::vector<cv::Mat>& images, cv::Size window,
                                               Order order, cv::RNG* rng)
    : images_(images), win_(window), order_(order), rng_(rng) {
  if (order == Order::Random && !rng)
    throw std::invalid_argument("BackgroundWindowReader: Random order needs an RNG");
}

void BackgroundWindowReader::resizeTo(cv::Size size) {
  level_ = resizeLinearExact(images_[image_], size);
}

bool BackgroundWindowReader::nextImage() {
  const int count = static_cast<int>(images_.size());
  for (int tries = 0; tries < count; ++tries) {
    int idx = 0, round = 0;
    if (order_ == Order::Sequential) {
      idx = last_++;
      // The pass counter advances as the last image of the list is taken.
      round_ = (round_ + last_ / count) % (win_.width * win_.height);
      last_ %= count;
      round = round_;
    } else {
      idx = rng_->uniform(0, RAND_MAX) % count;
      round = 0;  // createsamples' pass counter never advances
    }
    const cv::Mat& img = images_[idx];
    cv::Point off(std::min(round % win_.width, img.cols - win_.width),
                  std::min(round / win_.width, img.rows - win_.height));
    if (img.empty() || off.x < 0 || off.y < 0) continue;
    image_ = idx;
    offset_ = point_ = off;
    scale_ = std::max((static_cast<float>(win_.width) + off.x) / static_cast<float>(img.cols),
                      (static_cast<float>(win_.height) + off.y) / static_cast<float>(img.rows));
    resizeTo(cv::Size(static_cast<int>(scale_ * img.cols + 0.5f),
                      static_cast<int>(scale_ * img.rows + 0.5f)));
    return true;
  }
  return false;
}

std::uint64_t BackgroundWindowReader::windowsInImage(cv::Size size, cv::Size win, cv::Point off) {
  if (size.width < win.width + off.x || size.height < win.height + off.y) return 0;
  float scale =
      std::max((static_cast<float>(win.width) + off.x) / static_cast<float>(size.width),
               (static_cast<float>(win.height) + off.y) / static_cast<float>(size.height));
  cv::Size level(static_cast<int>(scale * size.width + 0.5f),
                 static_cast<int>(scale * size.height + 0.5f));
  const int stepX = std::max(1, static_cast<int>(0.5f * win.width));
  const int stepY = std::max(1, static_cast<int>(0.5f * win.height));
  auto steps = [](int from, int step, int side, int extent) {
    // Positions from, from + step, ... while the previous one passed the
    // (int)(p + 1.5 side) < extent test.
    std::uint64_t n = 1;
    for (int p = from; static_cast<int>(p + 1.5f * side) < extent; p += step) ++n;
    return n;
  };
  std::uint64_t n = 0;
  while (true) {
    if (level.width >= win.width + off.x && level.height >= win.height + off.y)
      n += steps(off.x, stepX, win.width, level.width) *
           steps(off.y, stepY, win.height, level.height);
    scale *= 1.41421356237309504880f;
    if (scale > 1.f) break;
    level = cv::Size(static_cast<int>(scale * size.width), static_cast<int>(scale * size.height));
  }
  return n;
}

bool BackgroundWindowReader::next(cv::Mat& out) {
  cv::Mat level;
  cv::Point at;
  if (!nextAt(level, at)) return false;
  level(cv::Rect(at, win_)).copyTo(out);
  return true;
}

bool BackgroundWindowReader::nextAt(cv::Mat& level, cv::Point& at) {
  if (level_.empty() && !nextImage()) return false;
  // A level that cannot hold the window at the grid's origin (float rounding
  // of the first scale) is passed over.
  while (point_.x + win_.width > level_.cols || point_.y + win_.height > level_.rows) {
    scale_ *= 1.41421356237309504880f;
    const cv::Mat& src = images_[image_];
    if (scale_ <= 1.f) {
      resizeTo(cv::Size(static_cast<int>(scale_ * src.cols), static_cast<int>(scale_ * src.rows)));
    } else if (!nextImage()) {
      return false;
    }
  }
  level = level_;
  at = point_;
  lastImage_ = image_;
  lastLevel_ = level_.size();
  const int stepX = std::max(1, static_cast<int>(0.5f * win_.width));
  const int stepY = std::max(1, static_cast<int>(0.5f * win_.height));
  if (static_cast<int>(point_.x + 1.5f * win_.width) < level_.cols) {
    point_.x += stepX;
  } else {
    point_.x = offset_.x;
    if (static_cast<int>(point_.y + 1.5f * win_.height) < level_.rows) {
      point_.y += stepY;
    } else {
      point_.y = offset_.y;
      scale_ *= 1.41421356237309504880f;
      const cv::Mat& src = images_[image_];
      if (scale_ <= 1.f)
        resizeTo(
            cv::Size(static_cast<int>(scale_ * src.cols), static_cast<int>(scale_ * src.rows)));
      else if (!nextImage())  // now, as OpenCV does: its RNG draw comes before the caller's
        level_ = cv::Mat();
    }
  }
  return true;
}

}  // namespace projmark::trainer
