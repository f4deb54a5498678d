#include "trainer/mining.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <queue>
#include <stdexcept>
#include <tuple>

#include <opencv2/imgproc.hpp>

#include "core/rng.h"
#include "trainer/cascade.h"

namespace projmark::trainer {

namespace {

struct Candidate {
  std::uint64_t key;
  int image, level, transform, x, y;
  bool operator<(const Candidate& o) const {
    return std::tie(key, image, level, transform, y, x) <
           std::tie(o.key, o.image, o.level, o.transform, o.y, o.x);
  }
};

struct Level {
  int image, level, transform;
  cv::Size size;  // before the transform
};

// The level resized from its background, then transformed (dihedralTransform).
cv::Mat levelImage(const cv::Mat& img, cv::Size size, int transform) {
  cv::Mat out = img;
  if (size != img.size()) cv::resize(img, out, size, 0, 0, cv::INTER_LINEAR);
  return dihedralTransform(out, transform);
}

// One pyramid level as the Haar detector sees it: the variance check skips
// flat windows (-1), then the cascade rejects (0) or accepts (1). With
// skipFlat false every window is evaluated, normalised as traincascade
// normalises a sample (its reader has no variance check).
class HaarLevel {
 public:
  HaarLevel(const cv::Mat& img, const std::vector<Stage>& stages,
            const std::vector<HaarFeature>& features, cv::Size window, bool skipFlat = true)
      : window_(window), skipFlat_(skipFlat) {
    cv::integral(img, sum_, sq_, tilted_, CV_32S, CV_64F);
    stride_ = static_cast<int>(sum_.step1());
    eval_.emplace(stages, features, stride_);
  }
  int operator()(int x, int y) const {
    const int* s = sum_.ptr<int>(y) + x;
    WindowNorm nf = windowNormAt(s, sq_.ptr<double>(y) + x, stride_, window_);
    if (!skipFlat_) return eval_->accepts(s, tilted_.ptr<int>(y) + x, nf.sampleFactor) ? 1 : 0;
    if (!nf.passes) return -1;
    return eval_->accepts(s, tilted_.ptr<int>(y) + x, nf.factor) ? 1 : 0;
  }

 private:
  cv::Size window_;
  bool skipFlat_;
  cv::Mat sum_, sq_, tilted_;
  int stride_ = 0;
  std::optional<CascadeEvaluator> eval_;
};

// The LBP detector skips no window.
class LbpLevel {
 public:
  LbpLevel(const cv::Mat& img, const std::vector<Stage>& stages,
           const std::vector<LbpFeature>& features) {
    cv::integral(img, sum_, CV_32S);
    eval_.emplace(stages, features, static_cast<int>(sum_.step1()));
  }
  int operator()(int x, int y) const { return eval_->accepts(sum_.ptr<int>(y) + x) ? 1 : 0; }

 private:
  cv::Mat sum_;
  std::optional<LbpCascadeEvaluator> eval_;
};

template <class MakeLevel>
MinedNegatives mineDense(const std::vector<cv::Mat>& backgrounds, cv::Size window, int count,
                         double scaleFactor, int stride, std::uint64_t seed, int stageIndex,
                         int transforms, const MakeLevel& makeLevel) {
  if (!isNegTransformCount(transforms))
    throw std::invalid_argument("mineNegatives: transforms must be 1, 2, 4 or 8");
  std::vector<Level> levels;
  for (int i = 0; i < static_cast<int>(backgrounds.size()); ++i) {
    const cv::Mat& b = backgrounds[i];
    for (int t = 0; t < transforms; ++t) {
      // A quarter turn swaps the level's sides: it holds the window if the
      // level's sides hold the window's swapped.
      const bool swaps = t >= 4;
      for (int l = 0;; ++l) {
        const double s = std::pow(scaleFactor, l);
        cv::Size sz(static_cast<int>(std::lround(b.cols / s)),
                    static_cast<int>(std::lround(b.rows / s)));
        const int w = swaps ? sz.height : sz.width, h = swaps ? sz.width : sz.height;
        if (w < window.width || h < window.height) break;
        levels.push_back({i, l, t, sz});
        if (scaleFactor <= 1.0) break;
      }
    }
  }
  std::vector<std::vector<Candidate>> found(levels.size());
  std::vector<std::uint64_t> scanned(levels.size(), 0), accepted(levels.size(), 0),
      flat(levels.size(), 0);
  tbb::parallel_for(std::size_t{0}, levels.size(), [&](std::size_t li) {
    const Level& L = levels[li];
    cv::Mat img = levelImage(backgrounds[L.image], L.size, L.transform);
    const auto test = makeLevel(img);
    // A max-heap of the `count` smallest keys seen on this level.
    std::priority_queue<Candidate> heap;
    std::uint64_t sc = 0, acc = 0, fl = 0;
    for (int y = 0; y + window.height <= img.rows; y += stride)
      for (int x = 0; x + window.width <= img.cols; x += stride) {
        const int verdict = test(x, y);
        if (verdict < 0) {
          ++fl;
          continue;
        }
        ++sc;
        if (verdict == 0) continue;
        ++acc;
        // The identity's keys are those of mining without transforms.
        const std::uint64_t key =
            L.transform == 0
                ? hashKey({seed, 0x6E6567ull, static_cast<std::uint64_t>(stageIndex),
                           static_cast<std::uint64_t>(L.image), static_cast<std::uint64_t>(L.level),
                           static_cast<std::uint64_t>(y), static_cast<std::uint64_t>(x)})
                : hashKey({seed, 0x6E6567ull, static_cast<std::uint64_t>(stageIndex),
                           static_cast<std::uint64_t>(L.image), static_cast<std::uint64_t>(L.level),
                           static_cast<std::uint64_t>(y), static_cast<std::uint64_t>(x),
                           static_cast<std::uint64_t>(L.transform)});
        Candidate c{key, L.image, L.level, L.transform, x, y};
        if (static_cast<int>(heap.size()) < count) {
          heap.push(c);
        } else if (count > 0 && c < heap.top()) {
          heap.pop();
          heap.push(c);
        }
      }
    scanned[li] = sc;
    accepted[li] = acc;
    flat[li] = fl;
    auto& out = found[li];
    while (!heap.empty()) {
      out.push_back(heap.top());
      heap.pop();
    }
  });
  MinedNegatives result;
  std::vector<Candidate> all;
  for (std::size_t li = 0; li < levels.size(); ++li) {
    result.scanned += scanned[li];
    result.accepted += accepted[li];
    result.flat += flat[li];
    all.insert(all.end(), found[li].begin(), found[li].end());
  }
  std::sort(all.begin(), all.end());
  if (static_cast<int>(all.size()) > count) all.resize(count);

  // Cut the chosen windows out of their levels, one resize per level.
  std::map<std::tuple<int, int, int>, std::vector<int>> byLevel;
  for (int k = 0; k < static_cast<int>(all.size()); ++k)
    byLevel[{all[k].image, all[k].level, all[k].transform}].push_back(k);
  std::vector<std::pair<std::tuple<int, int, int>, std::vector<int>>> groups(byLevel.begin(),
                                                                             byLevel.end());
  result.windows.resize(all.size());
  tbb::parallel_for(std::size_t{0}, groups.size(), [&](std::size_t g) {
    const auto [image, level, transform] = groups[g].first;
    const cv::Mat& b = backgrounds[image];
    const double s = std::pow(scaleFactor, level);
    cv::Mat img = levelImage(b,
                             cv::Size(static_cast<int>(std::lround(b.cols / s)),
                                      static_cast<int>(std::lround(b.rows / s))),
                             transform);
    for (int k : groups[g].second)
      result.windows[k] = img(cv::Rect(all[k].x, all[k].y, window.width, window.height)).clone();
  });
  return result;
}

// The LBP detector's verdict on one window-sized image.
struct LbpWindowTest {
  LbpCascadeEvaluator eval;
  bool operator()(const cv::Mat& w) const {
    cv::Mat sum;
    cv::integral(w, sum, CV_32S);
    return eval.accepts(sum.ptr<int>());
  }
};

}  // namespace

cv::Mat dihedralTransform(const cv::Mat& img, int transform) {
  cv::Mat out;
  switch (transform) {
    case 0:
      return img;
    case 1:
      cv::flip(img, out, 1);
      return out;  // mirrored left-right
    case 2:
      cv::flip(img, out, -1);
      return out;  // turned by 180 degrees
    case 3:
      cv::flip(img, out, 0);
      return out;  // mirrored top-bottom
    case 4:
      cv::transpose(img, out);
      return out;  // mirrored about the main diagonal
    case 5:
      cv::rotate(img, out, cv::ROTATE_90_CLOCKWISE);
      return out;
    case 6:
      cv::rotate(img, out, cv::ROTATE_90_COUNTERCLOCKWISE);
      return out;
    case 7:  // mirrored about the other diagonal
      cv::transpose(img, out);
      cv::flip(out, out, -1);
      return out;
    default:
      throw std::invalid_argument("dihedralTransform: transform must be in [0, 7]");
  }
}

MinedNegatives mineNegatives(const std::vector<cv::Mat>& backgrounds, cv::Size window,
                             const std::vector<Stage>& stages,
                             const std::vector<HaarFeature>& features, int count,
                             double scaleFactor, int stride, std::uint64_t seed, int stageIndex,
                             int transforms) {
  return mineDense(backgrounds, window, count, scaleFactor, stride, seed, stageIndex, transforms,
                   [&](const cv::Mat& img) { return HaarLevel(img, stages, features, window); });
}

MinedNegatives mineNegatives(const std::vector<cv::Mat>& backgrounds, cv::Size window,
                             const std::vector<Stage>& stages,
                             const std::vector<LbpFeature>& features, int count, double scaleFactor,
                             int stride, std::uint64_t seed, int stageIndex, int transforms) {
  return mineDense(backgrounds, window, count, scaleFactor, stride, seed, stageIndex, transforms,
                   [&](const cv::Mat& img) { return LbpLevel(img, stages, features); });
}

SequentialNegatives::SequentialNegatives(const std::vector<cv::Mat>& backgrounds, cv::Size window)
    : backgrounds_(backgrounds),
      reader_(backgrounds, window, BackgroundWindowReader::Order::Sequential),
      window_(window),
      cycle_(cycleOf(backgrounds, window)) {}

std::uint64_t SequentialNegatives::cycleOf(const std::vector<cv::Mat>& backgrounds,
                                           cv::Size window) {
  // One pass at offset (0, 0) per image, times the w*h offsets the reader
  // cycles through: after that many windows without an acceptance, every
  // window there is has been refused.
  std::uint64_t pass = 0;
  for (const cv::Mat& b : backgrounds)
    pass += BackgroundWindowReader::windowsInImage(b.size(), window, {0, 0});
  return pass * static_cast<std::uint64_t>(window.area());
}

void SequentialNegatives::backgroundsAdded() {
  cycle_ = cycleOf(backgrounds_, window_);
  exhausted_ = false;
}

MinedNegatives SequentialNegatives::take(const std::vector<Stage>& stages,
                                         const std::vector<HaarFeature>& features, int count,
                                         std::uint64_t maxScanned, const StreamStop& stop) {
  return takeWith(
      [&](const cv::Mat& level) { return HaarLevel(level, stages, features, window_, false); },
      count, maxScanned, stop);
}

MinedNegatives SequentialNegatives::take(const std::vector<Stage>& stages,
                                         const std::vector<LbpFeature>& features, int count,
                                         std::uint64_t maxScanned, const StreamStop& stop) {
  return takeWith([&](const cv::Mat& level) { return LbpLevel(level, stages, features); }, count,
                  maxScanned, stop);
}

template <class MakeLevel>
MinedNegatives SequentialNegatives::takeWith(const MakeLevel& makeLevel, int count,
                                             std::uint64_t maxScanned, const StreamStop& stop) {
  MinedNegatives out;
  // traincascade's test before each window: (accepted + 1) / consumed <= ratio.
  auto ratioReached = [&] {
    const std::uint64_t scanned = stop.scannedBefore + out.scanned;
    return stop.ratio > 0 && scanned > 0 &&
           static_cast<double>(stop.acceptedBefore + out.accepted + 1) /
                   static_cast<double>(scanned) <=
               stop.ratio;
  };
  constexpr int kBlock = 4096;
  std::uint64_t sinceAccepted = 0;
  std::vector<Item> block;
  std::vector<signed char> verdict;  // -1 flat, 0 refused, 1 accepted
  while (static_cast<int>(out.windows.size()) < count && out.scanned < maxScanned && !exhausted_ &&
         !ratioReached()) {
    block.clear();
    while (static_cast<int>(block.size()) < kBlock && !pending_.empty()) {
      block.push_back(std::move(pending_.front()));
      pending_.pop_front();
    }
    Item it;
    while (static_cast<int>(block.size()) < kBlock && reader_.nextAt(it.level, it.at))
      block.push_back(it);
    if (block.empty()) {
      exhausted_ = true;  // no image holds a window
      break;
    }
    // Runs of windows on one level share that level's integral images.
    verdict.assign(block.size(), 0);
    for (std::size_t start = 0; start < block.size();) {
      std::size_t end = start + 1;
      while (end < block.size() && block[end].level.data == block[start].level.data) ++end;
      const auto test = makeLevel(block[start].level);
      tbb::parallel_for(start, end, [&](std::size_t k) {
        verdict[k] = static_cast<signed char>(test(block[k].at.x, block[k].at.y));
      });
      start = end;
    }
    std::size_t k = 0;
    for (; k < block.size(); ++k) {
      if (static_cast<int>(out.windows.size()) >= count || out.scanned >= maxScanned ||
          ratioReached())
        break;
      if (verdict[k] <= 0) {
        // A flat window counts towards a cycle without acceptance too: a list
        // whose windows are all flat is exhausted, not read forever.
        if (verdict[k] < 0)
          ++out.flat;
        else
          ++out.scanned;
        if (++sinceAccepted > cycle_) {
          exhausted_ = true;
          ++k;
          break;
        }
        continue;
      }
      ++out.scanned;
      ++out.accepted;
      sinceAccepted = 0;
      out.windows.push_back(block[k].level(cv::Rect(block[k].at, window_)).clone());
    }
    // Windows read ahead but not consumed go back to the front of the stream.
    for (std::size_t j = block.size(); j > k; --j) pending_.push_front(std::move(block[j - 1]));
  }
  return out;
}

PickedPositives pickPositives(const std::vector<cv::Mat>& pool, const std::vector<Stage>& stages,
                              const std::vector<HaarFeature>& features, int count, bool skipFlat) {
  PickedPositives out;
  if (pool.empty() || count <= 0) return out;
  const cv::Size window = pool[0].size();
  CascadeEvaluator eval(stages, features, window.width + 1);
  // Decide in parallel blocks, then take them in order.
  constexpr int kBlock = 512;
  std::vector<char> pass;
  for (int start = 0; start < static_cast<int>(pool.size()); start += kBlock) {
    const int end = std::min<int>(static_cast<int>(pool.size()), start + kBlock);
    pass.assign(end - start, 0);
    tbb::parallel_for(start, end, [&](int i) {
      IntegralImages ii = computeIntegrals(pool[i]);
      WindowNorm nf = windowNorm(ii, window);
      pass[i - start] =
          skipFlat ? nf.passes && eval.accepts(ii.sum.ptr<int>(), ii.tilted.ptr<int>(), nf.factor)
                   : eval.accepts(ii.sum.ptr<int>(), ii.tilted.ptr<int>(), nf.sampleFactor);
    });
    for (int i = start; i < end; ++i) {
      out.consumed = i + 1;
      if (pass[i - start]) out.indices.push_back(i);
      if (static_cast<int>(out.indices.size()) == count) return out;
    }
  }
  return out;
}

PickedPositives pickPositives(const std::vector<cv::Mat>& pool, const std::vector<Stage>& stages,
                              const std::vector<LbpFeature>& features, int count) {
  PickedPositives out;
  if (pool.empty() || count <= 0) return out;
  const LbpWindowTest test{LbpCascadeEvaluator(stages, features, pool[0].cols + 1)};
  constexpr int kBlock = 512;
  std::vector<char> pass;
  for (int start = 0; start < static_cast<int>(pool.size()); start += kBlock) {
    const int end = std::min<int>(static_cast<int>(pool.size()), start + kBlock);
    pass.assign(end - start, 0);
    tbb::parallel_for(start, end, [&](int i) { pass[i - start] = test(pool[i]); });
    for (int i = start; i < end; ++i) {
      out.consumed = i + 1;
      if (pass[i - start]) out.indices.push_back(i);
      if (static_cast<int>(out.indices.size()) == count) return out;
    }
  }
  return out;
}

std::vector<cv::Mat> augmentWithRotations(const std::vector<cv::Mat>& samples, double maxDeg,
                                          int copies, std::uint64_t seed) {
  if (maxDeg <= 0 || copies <= 0) return samples;
  std::vector<cv::Mat> out(samples.size() * (1 + copies));
  tbb::parallel_for(std::size_t{0}, samples.size(), [&](std::size_t i) {
    const cv::Mat& s = samples[i];
    out[i * (1 + copies)] = s;
    for (int k = 0; k < copies; ++k) {
      Rng rng{seed, 0x726F74ull, static_cast<std::uint64_t>(i), static_cast<std::uint64_t>(k)};
      const double angle = rng.uniform(-maxDeg, maxDeg);
      const cv::Point2f centre((s.cols - 1) * 0.5f, (s.rows - 1) * 0.5f);
      cv::Mat m = cv::getRotationMatrix2D(centre, angle, 1.0), r;
      cv::warpAffine(s, r, m, s.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT_101);
      out[i * (1 + copies) + 1 + k] = r;
    }
  });
  return out;
}

}  // namespace projmark::trainer
