#include "trainer/boost.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <string>

#include "core/error.h"

namespace projmark::trainer {

namespace {

constexpr int kBins = 256;
constexpr int kFineBins = 1024;

// Equal-frequency quantisation of one feature's values: a fine uniform
// histogram between min and max, then fine bins are merged into 256 bins of
// roughly equal counts. The mapping is monotone in the value (float
// subtraction and multiplication by a positive constant are monotone), so
// "bin <= b" is "value < some threshold" for every sample. `fine` is scratch
// of n entries.
void quantise(const float* v, int n, std::uint8_t* out, std::uint16_t* fine) {
  float mn = v[0], mx = v[0];
  for (int i = 1; i < n; ++i) {
    mn = v[i] < mn ? v[i] : mn;
    mx = v[i] > mx ? v[i] : mx;
  }
  if (!(mx > mn)) {
    std::fill(out, out + n, 0);
    return;
  }
  const float scale = static_cast<float>(kFineBins / (static_cast<double>(mx) - mn));
  for (int i = 0; i < n; ++i) {
    const int j = static_cast<int>((v[i] - mn) * scale);
    fine[i] = static_cast<std::uint16_t>(j < kFineBins ? j : kFineBins - 1);
  }
  // Four interleaved counters: nearly constant features put long runs of
  // samples into one fine bin, and a single counter would then serialise on
  // its own store-to-load latency.
  std::array<std::array<int, kFineBins>, 4> part{};
  int i = 0;
  for (; i + 4 <= n; i += 4) {
    ++part[0][fine[i]];
    ++part[1][fine[i + 1]];
    ++part[2][fine[i + 2]];
    ++part[3][fine[i + 3]];
  }
  for (; i < n; ++i) ++part[0][fine[i]];
  // Fine bin j goes to bin floor((cum_j + count_j / 2) * 256 / n): the bin of
  // its middle sample's rank.
  std::array<std::uint8_t, kFineBins> map{};
  const double toBin = 0.5 * kBins / n;
  int cum2 = 0;  // twice the samples below fine bin j
  for (int j = 0; j < kFineBins; ++j) {
    const int c = part[0][j] + part[1][j] + part[2][j] + part[3][j];
    map[j] = static_cast<std::uint8_t>(std::min(kBins - 1, static_cast<int>((cum2 + c) * toBin)));
    cum2 += 2 * c;
  }
  for (int i = 0; i < n; ++i) out[i] = map[fine[i]];
}

struct Split {
  double gain = 0;  // improvement of sum S^2/W over the unsplit node
  int feature = -1;
  int bin = -1;
};

Split better(const Split& a, const Split& b) {
  if (a.feature < 0) return b;
  if (b.feature < 0) return a;
  if (a.gain != b.gain) return a.gain > b.gain ? a : b;
  return a.feature < b.feature ? a : b;
}

// Best split of the samples `idx` over all features: maximises
// S_L^2/W_L + S_R^2/W_R (weighted least squares on targets z; with z = y it
// is also the Gini criterion of a classification tree).
Split findSplit(const FeatureMatrix& m, const std::vector<int>& idx, const std::vector<double>& wz,
                const std::vector<double>& w, std::vector<float>* perFeature = nullptr) {
  double S = 0, W = 0;
  for (int i : idx) {
    S += wz[i];
    W += w[i];
  }
  if (!(W > 0)) return {};
  const double base = S * S / W;
  // With targets +-1 (every boost type but LogitBoost) a bin needs only the
  // positive and the negative weight: one float add per sample, into bin
  // b + 256 * (label < 0). Otherwise sum w*z and w. Bins accumulate in float
  // (a node's weights sum to at most 1; 2,000 samples lose < 1e-6 relative).
  const std::size_t n = idx.size();
  bool plusMinusOne = true;
  std::vector<float> wc(n), wzc(n);
  std::vector<std::uint16_t> side(n);
  for (std::size_t k = 0; k < n; ++k) {
    wc[k] = static_cast<float>(w[idx[k]]);
    wzc[k] = static_cast<float>(wz[idx[k]]);
    plusMinusOne &= std::abs(wz[idx[k]]) == w[idx[k]];
    side[k] = wz[idx[k]] < 0 ? kBins : 0;
  }
  const bool all = static_cast<int>(n) == m.samples();
  // The trainer adds positives before negatives, so the labels of idx
  // (ascending) are usually one run of each: then two loops, one per class
  // histogram, need no per-sample side load.
  std::size_t firstNeg = 0;
  while (firstNeg < n && side[firstNeg] == 0) ++firstNeg;
  bool twoRuns = plusMinusOne;
  for (std::size_t k = firstNeg; k < n && twoRuns; ++k) twoRuns = side[k] != 0;
  // Bins and gains in float: the gains of different splits differ far above
  // float rounding of sums of at most a few thousand weights; the winner is
  // re-scored exactly in double (exactThreshold) anyway.
  const float Sf = static_cast<float>(S), Wf = static_cast<float>(W);
  const float minSide = static_cast<float>(W * 1e-6);
  const double minGain = 1e-6 * (std::abs(base) + W);
  return tbb::parallel_reduce(
      tbb::blocked_range<int>(0, m.features(), 256), Split{},
      [&](const tbb::blocked_range<int>& r, Split best) {
        std::array<float, 2 * kBins> ha, hb;
        for (int f = r.begin(); f != r.end(); ++f) {
          const std::uint8_t* row = m.row(f);
          ha.fill(0.f);
          if (twoRuns) {
            float* hn = ha.data() + kBins;
            if (all) {
              for (std::size_t k = 0; k < firstNeg; ++k) ha[row[k]] += wc[k];
              for (std::size_t k = firstNeg; k < n; ++k) hn[row[k]] += wc[k];
            } else {
              for (std::size_t k = 0; k < firstNeg; ++k) ha[row[idx[k]]] += wc[k];
              for (std::size_t k = firstNeg; k < n; ++k) hn[row[idx[k]]] += wc[k];
            }
          } else if (plusMinusOne) {
            if (all)
              for (std::size_t k = 0; k < n; ++k) ha[row[k] + side[k]] += wc[k];
            else
              for (std::size_t k = 0; k < n; ++k) ha[row[idx[k]] + side[k]] += wc[k];
          } else {
            hb.fill(0.f);
            for (std::size_t k = 0; k < n; ++k) {
              const int b = row[idx[k]];
              ha[b] += wc[k];
              hb[b] += wzc[k];
            }
          }
          // Prefix sums, then every bin's gain in one branch-free (vectorisable)
          // pass, then the first maximum. An empty bin repeats the previous
          // bin's partition and gain, so the first maximum is the same split
          // a scan that skipped empty bins would pick.
          alignas(32) std::array<float, kBins> cs, cw, g;
          float sl = 0, wl = 0;
          for (int b = 0; b < kBins; ++b) {
            const float bs = plusMinusOne ? ha[b] - ha[b + kBins] : hb[b];
            const float bw = plusMinusOne ? ha[b] + ha[b + kBins] : ha[b];
            sl += bs;
            wl += bw;
            cs[b] = sl;
            cw[b] = wl;
          }
          for (int b = 0; b < kBins - 1; ++b) {
            const float l = cw[b], r = Wf - cw[b];
            const float sr = Sf - cs[b];
            const float gain = cs[b] * cs[b] / std::max(l, 1e-30f) + sr * sr / std::max(r, 1e-30f);
            g[b] = (l > 0.f && r > minSide) ? gain : -1.f;
          }
          float top = -1.f;
          for (int b = 0; b < kBins - 1; ++b) {
            const double gain = static_cast<double>(g[b]) - base;
            top = std::max(top, g[b]);
            if (g[b] >= 0.f && gain > minGain && (gain > best.gain || best.feature < 0))
              best = {gain, f, b};
          }
          if (perFeature) (*perFeature)[f] = top;
        }
        return best;
      },
      better);
}

float leafValue(BoostType type, double S, double W) {
  if (!(W > 0)) return 0.f;
  switch (type) {
    case BoostType::Gentle:
      return static_cast<float>(S / W);
    case BoostType::Logit:
      return static_cast<float>(0.5 * S / W);
    case BoostType::Real: {
      const double eps = 1e-10 + 1e-7 * W;
      const double wp = 0.5 * (W + S), wn = 0.5 * (W - S);
      return static_cast<float>(0.5 *
                                std::log((std::max(wp, 0.0) + eps) / (std::max(wn, 0.0) + eps)));
    }
    case BoostType::Discrete:
      return S >= 0 ? 1.f : -1.f;
  }
  return 0.f;
}

class TreeBuilder {
 public:
  TreeBuilder(const SampleSet& s, const std::vector<CompiledFeature>& f, const FeatureMatrix& m,
              const StageParams& p, const std::vector<double>& wz, const std::vector<double>& w)
      : samples_(s), features_(f), m_(m), p_(p), wz_(wz), w_(w) {}

  // Returns false if not even the root can be split.
  bool build(const std::vector<int>& active, WeakTree& tree, std::vector<int>& leafOf) {
    tree = {};
    if (!grow(active, 0, tree, true)) return false;
    // Every sample (trimmed ones too) goes to its leaf by "value < threshold"
    // on the float values, as the detector decides.
    leafOf.assign(samples_.size(), 0);
    for (int i = 0; i < samples_.size(); ++i) {
      int node = 0;
      while (true) {
        const TreeNode& n = tree.nodes[node];
        int next = samples_.value(features_[n.feature], i) < n.threshold ? n.left : n.right;
        if (next <= 0) {
          leafOf[i] = -next;
          break;
        }
        node = next;
      }
    }
    return true;
  }

 private:
  // Grows the subtree for `idx`; returns its child code (internal index > 0
  // or -leaf). For the root, returns false if it cannot be split.
  int grow(const std::vector<int>& idx, int depth, WeakTree& tree, bool root) {
    Split s;
    std::optional<float> exactT;
    if (depth < p_.maxDepth && static_cast<int>(idx.size()) >= p_.minSplitSamples) {
      std::vector<float> perFeature;
      if (p_.exactCandidates > 0) perFeature.assign(m_.features(), -1.f);
      s = findSplit(m_, idx, wz_, w_, p_.exactCandidates > 0 ? &perFeature : nullptr);
      if (s.feature >= 0 && p_.exactCandidates > 0) {
        std::vector<int> order(perFeature.size());
        std::iota(order.begin(), order.end(), 0);
        const auto k = std::min<std::size_t>(p_.exactCandidates, order.size());
        std::partial_sort(order.begin(), order.begin() + k, order.end(), [&](int a, int b) {
          return perFeature[a] > perFeature[b] || (perFeature[a] == perFeature[b] && a < b);
        });
        double bestGain = -1;
        for (std::size_t j = 0; j < k; ++j) {
          double gain = -1;
          const float t = exactThreshold(order[j], idx, &gain);
          if (gain > bestGain || (gain == bestGain && order[j] < s.feature)) {
            bestGain = gain;
            s.feature = order[j];
            exactT = t;
          }
        }
      }
    }
    if (s.feature < 0) {
      if (root) return 0;
      double S = 0, W = 0;
      for (int i : idx) {
        S += wz_[i];
        W += w_[i];
      }
      tree.leaves.push_back(leafValue(p_.boost, S, W));
      return -static_cast<int>(tree.leaves.size() - 1);
    }
    const int self = static_cast<int>(tree.nodes.size());
    const float t = exactT               ? *exactT
                    : p_.exactThresholds ? exactThreshold(s.feature, idx)
                                         : binThreshold(s);
    tree.nodes.push_back({0, 0, s.feature, t});
    std::vector<int> left, right;
    for (int i : idx) (samples_.value(features_[s.feature], i) < t ? left : right).push_back(i);
    int l = grow(left, depth + 1, tree, false);
    int r = grow(right, depth + 1, tree, false);
    tree.nodes[self].left = l;
    tree.nodes[self].right = r;
    return root ? 1 : self;
  }

  // A float threshold with every sample of bin <= s.bin strictly below it and
  // every other sample at or above it, midway between the two groups.
  float binThreshold(const Split& s) const {
    const std::uint8_t* row = m_.row(s.feature);
    float maxLeft = -std::numeric_limits<float>::infinity();
    float minRight = std::numeric_limits<float>::infinity();
    for (int i = 0; i < samples_.size(); ++i) {
      float v = samples_.value(features_[s.feature], i);
      if (row[i] <= s.bin)
        maxLeft = std::max(maxLeft, v);
      else
        minRight = std::min(minRight, v);
    }
    return midway(maxLeft, minRight);
  }

  // The best threshold of feature f over its exact sorted values on `idx`
  // (the same criterion as findSplit, in double). The bins' splits are among
  // the candidates, so this is never worse than the bin the search picked.
  float exactThreshold(int f, const std::vector<int>& idx, double* bestGain = nullptr) const {
    std::vector<std::pair<float, int>> v;
    v.reserve(idx.size());
    double S = 0, W = 0;
    for (int i : idx) {
      v.emplace_back(samples_.value(features_[f], i), i);
      S += wz_[i];
      W += w_[i];
    }
    std::sort(v.begin(), v.end());
    double sl = 0, wl = 0, best = -1;
    std::size_t bestK = 0;
    for (std::size_t k = 0; k + 1 < v.size(); ++k) {
      sl += wz_[v[k].second];
      wl += w_[v[k].second];
      if (v[k].first == v[k + 1].first) continue;
      const double wr = W - wl;
      if (wl <= 0 || wr <= W * 1e-12) continue;
      const double sr = S - sl;
      const double gain = sl * sl / wl + sr * sr / wr;
      if (gain > best) {
        best = gain;
        bestK = k;
      }
    }
    if (bestGain) *bestGain = best;
    return midway(v[bestK].first, v[bestK + 1].first);
  }

  static float midway(float maxLeft, float minRight) {
    float t = 0.5f * (maxLeft + minRight);
    if (!(t > maxLeft) || !(t <= minRight)) t = minRight;
    return t;
  }

  const SampleSet& samples_;
  const std::vector<CompiledFeature>& features_;
  const FeatureMatrix& m_;
  const StageParams& p_;
  const std::vector<double>& wz_;
  const std::vector<double>& w_;
};

std::vector<int> trimmed(const std::vector<double>& w, double rate) {
  std::vector<double> sorted(w);
  std::sort(sorted.begin(), sorted.end());
  double total = 0;
  for (double x : sorted) total += x;
  const double drop = (1.0 - rate) * total;
  double cum = 0, thr = sorted.empty() ? 0 : sorted.back();
  for (double x : sorted) {
    if (cum + x > drop) {
      thr = x;
      break;
    }
    cum += x;
  }
  std::vector<int> idx;
  for (int i = 0; i < static_cast<int>(w.size()); ++i)
    if (w[i] >= thr && w[i] > 0) idx.push_back(i);
  return idx;
}

}  // namespace

void FeatureMatrix::compute(const SampleSet& samples, const std::vector<CompiledFeature>& features,
                            std::size_t bufferBytes) {
  numFeatures_ = static_cast<int>(features.size());
  numSamples_ = samples.size();
  const std::size_t need = static_cast<std::size_t>(numFeatures_) * numSamples_;
  if (need > bufferBytes)
    throw LimitError(
        "the quantised feature matrix needs " + std::to_string((need >> 20) + 1) + " MB (" +
        std::to_string(numFeatures_) + " features x " + std::to_string(numSamples_) +
        " samples, one byte each) but the buffers allow " + std::to_string(bufferBytes >> 20) +
        " MB: raise -precalcValBufSize/-precalcIdxBufSize or lower -numPos/-numNeg");
  if (need > capacity_) {
    bins_.reset();                        // release first: never two matrices at the peak
    bins_.reset(new std::uint8_t[need]);  // not value-initialised: every byte is written below
    capacity_ = need;
  }
  // Integral tables transposed to cell-major (cell c of every sample
  // contiguous), so one feature's values over all samples are a few streaming,
  // vectorisable passes instead of scattered reads per sample. The arithmetic
  // is the one of CompiledFeature::eval, operation for operation, so the values
  // are bit-identical to what the detector computes.
  const int N = numSamples_;
  const cv::Size win = samples.window();
  const int cells = (win.width + 1) * (win.height + 1);
  std::vector<int> sumT(static_cast<std::size_t>(cells) * N), tiltT(sumT.size());
  std::vector<float> norm(N);
  for (int i = 0; i < N; ++i) {
    const int* s = samples.sum(i);
    const int* t = samples.tilted(i);
    for (int c = 0; c < cells; ++c) {
      sumT[static_cast<std::size_t>(c) * N + i] = s[c];
      tiltT[static_cast<std::size_t>(c) * N + i] = t[c];
    }
    norm[i] = samples.norm(i);
  }
  tbb::parallel_for(
      tbb::blocked_range<int>(0, numFeatures_, 32), [&](const tbb::blocked_range<int>& r) {
        std::vector<float> vals(N);
        std::vector<std::uint16_t> fine(N);
        for (int f = r.begin(); f != r.end(); ++f) {
          const CompiledFeature& cf = features[f];
          const int* base = cf.tilted ? tiltT.data() : sumT.data();
          auto row = [&](int k) { return base + static_cast<std::size_t>(cf.ofs[k]) * N; };
          const int *a0 = row(0), *a1 = row(1), *a2 = row(2), *a3 = row(3);
          const int *b0 = row(4), *b1 = row(5), *b2 = row(6), *b3 = row(7);
          const float w0 = cf.weight[0], w1 = cf.weight[1], w2 = cf.weight[2];
          float* v = vals.data();
          if (cf.count > 2) {
            const int *c0 = row(8), *c1 = row(9), *c2 = row(10), *c3 = row(11);
            for (int i = 0; i < N; ++i) {
              float x = w0 * static_cast<float>(a0[i] - a1[i] - a2[i] + a3[i]) +
                        w1 * static_cast<float>(b0[i] - b1[i] - b2[i] + b3[i]);
              x += w2 * static_cast<float>(c0[i] - c1[i] - c2[i] + c3[i]);
              v[i] = x * norm[i];
            }
          } else {
            for (int i = 0; i < N; ++i) {
              const float x = w0 * static_cast<float>(a0[i] - a1[i] - a2[i] + a3[i]) +
                              w1 * static_cast<float>(b0[i] - b1[i] - b2[i] + b3[i]);
              v[i] = x * norm[i];
            }
          }
          quantise(v, N, bins_.get() + static_cast<std::size_t>(f) * N, fine.data());
        }
      });
}

double stageScore(const Stage& stage, const std::vector<CompiledFeature>& features,
                  const SampleSet& samples, int i) {
  double score = 0;
  for (const WeakTree& t : stage.weak) {
    int node = 0;
    while (true) {
      const TreeNode& n = t.nodes[node];
      int next = samples.value(features[n.feature], i) < n.threshold ? n.left : n.right;
      if (next <= 0) {
        score += t.leaves[-next];
        break;
      }
      node = next;
    }
  }
  return score;
}

namespace {

// The boosting of one stage over any weak tree learner: weights, targets,
// trimming, leaf updates per boost type, the stage threshold and the stop.
using BuildTree =
    std::function<bool(const std::vector<int>& active, const std::vector<double>& wz,
                       const std::vector<double>& w, WeakTree& tree, std::vector<int>& leafOf)>;

Stage boostStage(const std::vector<int>& labels, const StageParams& params, StageTrace* trace,
                 const std::function<void(const StageProgress&)>& progress, const BuildTree& build,
                 const char* kind) {
  const int n = static_cast<int>(labels.size());
  int numPos = 0;
  for (int l : labels) numPos += l > 0;
  const int numNeg = n - numPos;
  std::vector<double> y(n), w(n, 1.0 / n), wz(n), F(n, 0.0);
  for (int i = 0; i < n; ++i) y[i] = labels[i];
  const bool logit = params.boost == BoostType::Logit;
  auto logitTargets = [&] {
    // LogitBoost: p = 1/(1+exp(-2F)), weights p(1-p), working response
    // z = (y01 - p) / (p(1-p)), clamped as OpenCV does.
    for (int i = 0; i < n; ++i) {
      const double p = 1.0 / (1.0 + std::exp(-2.0 * F[i]));
      w[i] = std::max(p * (1 - p), 1e-7);
      const double z = std::clamp(((y[i] > 0 ? 1.0 : 0.0) - p) / w[i], -10.0, 10.0);
      wz[i] = w[i] * z;
    }
  };
  if (logit)
    logitTargets();
  else
    for (int i = 0; i < n; ++i) wz[i] = w[i] * y[i];

  Stage stage;
  std::vector<int> leafOf;
  std::vector<double> posScores;
  while (static_cast<int>(stage.weak.size()) < params.maxWeakCount) {
    std::vector<int> active = trimmed(w, params.weightTrimRate);
    if (active.empty()) break;
    WeakTree tree;
    if (!build(active, wz, w, tree, leafOf)) break;  // nothing separates the samples any more
    if (trace) {
      double err = 0, tot = 0;
      for (int i = 0; i < n; ++i) {
        tot += w[i];
        if ((tree.leaves[leafOf[i]] > 0) != (y[i] > 0)) err += w[i];
      }
      trace->weightedError.push_back(tot > 0 ? err / tot : 0);
    }

    if (params.boost == BoostType::Discrete) {
      double err = 0, tot = 0;
      for (int i = 0; i < n; ++i) {
        tot += w[i];
        if (tree.leaves[leafOf[i]] * y[i] < 0) err += w[i];
      }
      err = std::clamp(err / tot, 1e-10, 1 - 1e-10);
      const double C = std::log((1 - err) / err);
      for (float& l : tree.leaves) l = static_cast<float>(l * C);
      for (int i = 0; i < n; ++i)
        if (tree.leaves[leafOf[i]] * y[i] < 0) w[i] *= std::exp(C);
    }
    for (int i = 0; i < n; ++i) F[i] += tree.leaves[leafOf[i]];
    if (logit) {
      logitTargets();
    } else {
      if (params.boost != BoostType::Discrete)
        for (int i = 0; i < n; ++i) w[i] *= std::exp(-y[i] * tree.leaves[leafOf[i]]);
      double tot = 0;
      for (double x : w) tot += x;
      for (int i = 0; i < n; ++i) {
        w[i] /= tot;
        wz[i] = w[i] * y[i];
      }
    }
    stage.weak.push_back(std::move(tree));

    // The threshold keeping ceil(minHitRate * numPos) positives; lowered by
    // a small margin so float rounding at detection time cannot drop them.
    posScores.clear();
    for (int i = 0; i < n; ++i)
      if (y[i] > 0) posScores.push_back(F[i]);
    std::sort(posScores.begin(), posScores.end());
    int keep = static_cast<int>(std::ceil(params.minHitRate * numPos - 1e-9));
    keep = std::clamp(keep, 1, numPos);
    const double t = posScores[numPos - keep];
    stage.threshold = static_cast<float>(t - 1e-5 * std::max(1.0, std::abs(t)));
    int hits = 0, falseAlarms = 0, errors = 0;
    double loss = 0;
    for (int i = 0; i < n; ++i) {
      const bool accepted = F[i] >= static_cast<double>(stage.threshold);
      if (y[i] > 0)
        hits += accepted;
      else
        falseAlarms += accepted;
      errors += (F[i] > 0) != (y[i] > 0);
      loss += std::exp(-y[i] * F[i]);
    }
    StageProgress pr{static_cast<int>(stage.weak.size()), static_cast<double>(hits) / numPos,
                     static_cast<double>(falseAlarms) / numNeg};
    if (trace) {
      trace->hitRate.push_back(pr.hitRate);
      trace->falseAlarm.push_back(pr.falseAlarm);
      trace->trainingError.push_back(static_cast<double>(errors) / n);
      trace->exponentialLoss.push_back(loss / n);
    }
    if (progress) progress(pr);
    if (pr.falseAlarm <= params.maxFalseAlarm) break;
  }
  if (stage.weak.empty())
    throw std::runtime_error("trainStage: no " + std::string(kind) +
                             " feature separates the positives from the negatives");
  return stage;
}

// Categorical trees on a CodeMatrix.
class CategoricalTreeBuilder {
 public:
  CategoricalTreeBuilder(const CodeMatrix& m, const StageParams& p, const std::vector<double>& wz,
                         const std::vector<double>& w)
      : m_(m), p_(p), wz_(wz), w_(w) {}

  bool build(const std::vector<int>& active, WeakTree& tree, std::vector<int>& leafOf) {
    tree = {};
    if (!grow(active, 0, tree, true)) return false;
    leafOf.assign(m_.samples, 0);
    for (int i = 0; i < m_.samples; ++i) {
      int node = 0;
      while (true) {
        const TreeNode& n = tree.nodes[node];
        const int next = inSubset(tree.subsets[node], m_.row(n.feature)[i]) ? n.left : n.right;
        if (next <= 0) {
          leafOf[i] = -next;
          break;
        }
        node = next;
      }
    }
    return true;
  }

 private:
  struct CatSplit {
    double gain = 0;
    int feature = -1;
    CodeSubset subset{};
  };

  CatSplit findSplit(const std::vector<int>& idx) const {
    double S = 0, W = 0;
    for (int i : idx) {
      S += wz_[i];
      W += w_[i];
    }
    if (!(W > 0)) return {};
    const double base = S * S / W;
    const double minGain = 1e-6 * (std::abs(base) + W), minSide = W * 1e-6;
    auto better = [](const CatSplit& a, const CatSplit& b) {
      if (a.feature < 0) return b;
      if (b.feature < 0) return a;
      if (a.gain != b.gain) return a.gain > b.gain ? a : b;
      return a.feature < b.feature ? a : b;
    };
    return tbb::parallel_reduce(
        tbb::blocked_range<int>(0, m_.features, 64), CatSplit{},
        [&](const tbb::blocked_range<int>& r, CatSplit best) {
          std::array<double, kBins> hs, hw;
          std::array<int, kBins> order;
          for (int f = r.begin(); f != r.end(); ++f) {
            const std::uint8_t* row = m_.row(f);
            hs.fill(0);
            hw.fill(0);
            for (int i : idx) {
              hs[row[i]] += wz_[i];
              hw[row[i]] += w_[i];
            }
            int used = 0;
            for (int c = 0; c < kBins; ++c)
              if (hw[c] > 0) order[used++] = c;
            if (used < 2) continue;
            std::sort(order.begin(), order.begin() + used, [&](int a, int b) {
              const double ma = hs[a] / hw[a], mb = hs[b] / hw[b];
              return ma != mb ? ma < mb : a < b;
            });
            double sl = 0, wl = 0, bestGain = -1;
            int bestK = -1;
            for (int k = 0; k + 1 < used; ++k) {
              sl += hs[order[k]];
              wl += hw[order[k]];
              const double wr = W - wl, sr = S - sl;
              if (wl <= minSide || wr <= minSide) continue;
              const double gain = sl * sl / wl + sr * sr / wr - base;
              if (gain > bestGain) {
                bestGain = gain;
                bestK = k;
              }
            }
            if (bestK < 0 || bestGain <= minGain || (best.feature >= 0 && bestGain <= best.gain))
              continue;
            CatSplit c;
            c.gain = bestGain;
            c.feature = f;
            for (int k = 0; k <= bestK; ++k)
              c.subset[order[k] >> 5] = static_cast<int>(
                  static_cast<unsigned>(c.subset[order[k] >> 5]) | (1u << (order[k] & 31)));
            best = c;
          }
          return best;
        },
        better);
  }

  int grow(const std::vector<int>& idx, int depth, WeakTree& tree, bool root) {
    CatSplit s;
    if (depth < p_.maxDepth && static_cast<int>(idx.size()) >= p_.minSplitSamples)
      s = findSplit(idx);
    if (s.feature < 0) {
      if (root) return 0;
      double S = 0, W = 0;
      for (int i : idx) {
        S += wz_[i];
        W += w_[i];
      }
      tree.leaves.push_back(leafValue(p_.boost, S, W));
      return -static_cast<int>(tree.leaves.size() - 1);
    }
    const int self = static_cast<int>(tree.nodes.size());
    tree.nodes.push_back({0, 0, s.feature, 0.f});
    tree.subsets.push_back(s.subset);
    std::vector<int> left, right;
    const std::uint8_t* row = m_.row(s.feature);
    for (int i : idx) (inSubset(s.subset, row[i]) ? left : right).push_back(i);
    const int l = grow(left, depth + 1, tree, false);
    const int r = grow(right, depth + 1, tree, false);
    tree.nodes[self].left = l;
    tree.nodes[self].right = r;
    return root ? 1 : self;
  }

  const CodeMatrix& m_;
  const StageParams& p_;
  const std::vector<double>& wz_;
  const std::vector<double>& w_;
};

}  // namespace

Stage trainCategoricalStage(const CodeMatrix& codes, const std::vector<int>& labels,
                            const StageParams& params, StageTrace* trace,
                            const std::function<void(const StageProgress&)>& progress) {
  if (static_cast<int>(labels.size()) != codes.samples)
    throw std::invalid_argument("trainCategoricalStage: one label per sample");
  int numPos = 0;
  for (int l : labels) numPos += l > 0;
  if (numPos == 0 || numPos == codes.samples)
    throw std::invalid_argument("trainCategoricalStage: needs both positive and negative samples");
  if (trace) trace->precalcSeconds = 0;  // the caller computed the codes
  return boostStage(
      labels, params, trace, progress,
      [&](const std::vector<int>& active, const std::vector<double>& wz,
          const std::vector<double>& w, WeakTree& tree, std::vector<int>& leafOf) {
        return CategoricalTreeBuilder(codes, params, wz, w).build(active, tree, leafOf);
      },
      "LBP");
}

Stage trainStage(const SampleSet& samples, const std::vector<CompiledFeature>& features,
                 const StageParams& params, StageTrace* trace,
                 const std::function<void(const StageProgress&)>& progress,
                 FeatureMatrix* workspace) {
  const int n = samples.size();
  const int numPos = samples.countLabel(1), numNeg = n - numPos;
  if (numPos == 0 || numNeg == 0)
    throw std::invalid_argument("trainStage: needs both positive and negative samples");
  const auto tPre = std::chrono::steady_clock::now();
  FeatureMatrix local;
  FeatureMatrix& matrix = workspace ? *workspace : local;
  matrix.compute(samples, features, params.bufferBytes);
  if (trace)
    trace->precalcSeconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - tPre).count();
  std::vector<int> labels(n);
  for (int i = 0; i < n; ++i) labels[i] = samples.label(i);
  return boostStage(
      labels, params, trace, progress,
      [&](const std::vector<int>& active, const std::vector<double>& wz,
          const std::vector<double>& w, WeakTree& tree, std::vector<int>& leafOf) {
        return TreeBuilder(samples, features, matrix, params, wz, w).build(active, tree, leafOf);
      },
      "Haar");
}

}  // namespace projmark::trainer
