// The scrambled (0,2)-sequence (renderer/sampler.h) as a sampler: nets in
// every power-of-two prefix, uniform points, independent pairs, a nested
// (not merely shifted) scramble; and in the renderer, lower error than
// independent samples on a closed-form edge integrand at the same spp.
#include "renderer/sampler.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <set>
#include <vector>

#include "core/error.h"
#include "renderer/image_output.h"
#include "renderer/render.h"
#include "renderer/test_scenes.h"

namespace projmark {
namespace {

const std::uint64_t kKeys[] = {0,        1, 0x9E3779B97F4A7C15ull, 123456789, 0xFFFFFFFFFFFFFFFFull,
                               mix64(42)};
const std::uint32_t kPairs[] = {
    sample_pair::kPixelJitter,   sample_pair::kLens, sample_pair::kBsdf,    sample_pair::kProjector,
    sample_pair::kProjector + 1, sample_pair::kLamp, sample_pair::kLamp + 3};

// Whether points [first, first + 2^m) of (key, pair) are a (0,m,2)-net: for
// every split of m into a + b, each of the 2^a x 2^b elementary intervals
// holds exactly one point.
::testing::AssertionResult isNet(std::uint64_t key, std::uint32_t pair, std::uint32_t first,
                                 int m) {
  const std::uint32_t n = std::uint32_t(1) << m;
  for (int a = 0; a <= m; ++a) {
    const int b = m - a;
    std::vector<int> count(n, 0);
    for (std::uint32_t s = first; s < first + n; ++s) {
      const auto p = sobolPairBits(key, pair, s);
      // The top a bits of x and top b bits of y name the interval.
      const std::uint32_t ix = a ? p[0] >> (32 - a) : 0, iy = b ? p[1] >> (32 - b) : 0;
      ++count[(ix << b) | iy];
    }
    for (std::uint32_t c = 0; c < n; ++c)
      if (count[c] != 1)
        return ::testing::AssertionFailure()
               << "key " << key << " pair " << pair << " points [" << first << ", " << first + n
               << "): interval " << c << " of the " << (1 << a) << " x " << (1 << b)
               << " split holds " << count[c] << " points";
  }
  return ::testing::AssertionSuccess();
}

TEST(SobolSampler, EveryPowerOfTwoPrefixIsANet) {
  for (std::uint64_t key : kKeys)
    for (std::uint32_t pair : kPairs)
      for (int m = 0; m <= 8; ++m) EXPECT_TRUE(isNet(key, pair, 0, m));
}

// Adaptive sampling takes batches of minSpp: samples [8, 16) are a net too,
// as is every aligned block of a (0,2)-sequence.
TEST(SobolSampler, AlignedBlocksAfterThePrefixAreNetsToo) {
  for (std::uint64_t key : kKeys)
    for (std::uint32_t pair : kPairs) {
      EXPECT_TRUE(isNet(key, pair, 8, 3));
      EXPECT_TRUE(isNet(key, pair, 16, 4));
      EXPECT_TRUE(isNet(key, pair, 96, 5));
    }
}

TEST(SobolSampler, PointsLieInTheUnitSquareAndAreDeterministic) {
  for (std::uint64_t key : kKeys)
    for (std::uint32_t s = 0; s < 4096; ++s) {
      const auto p = sobolPair(key, sample_pair::kLens, s);
      ASSERT_GE(p[0], 0.0);
      ASSERT_LT(p[0], 1.0);
      ASSERT_GE(p[1], 0.0);
      ASSERT_LT(p[1], 1.0);
      const auto q = sobolPair(key, sample_pair::kLens, s);
      ASSERT_EQ(p, q);
    }
  static_assert(sobolPairBits(7, 2, 5)[0] == sobolPairBits(7, 2, 5)[0]);
  // Different keys and pairs give different points.
  EXPECT_NE(sobolPair(1, 0, 0), sobolPair(2, 0, 0));
  EXPECT_NE(sobolPair(1, 0, 0), sobolPair(1, 1, 0));
}

// Across pixels, a given sample is an independent uniform point: its mean
// is 1/2 and each coordinate's histogram passes a chi-square test.
TEST(SobolSampler, EachSampleIsUniformAcrossPixels) {
  constexpr int kBins = 32, kKeysN = 20000;
  for (std::uint32_t s : {0u, 1u, 5u, 15u}) {
    for (int dim = 0; dim < 2; ++dim) {
      std::vector<int> hist(kBins, 0);
      double sum = 0;
      for (int k = 0; k < kKeysN; ++k) {
        const double u = sobolPair(mix64(std::uint64_t(k)), sample_pair::kBsdf, s)[dim];
        sum += u;
        ++hist[int(u * kBins)];
      }
      // Mean of 20000 uniforms: sd 0.289 / sqrt(20000) = 0.002.
      EXPECT_NEAR(sum / kKeysN, 0.5, 0.008) << "sample " << s << " dim " << dim;
      double chi2 = 0;
      const double expected = double(kKeysN) / kBins;
      for (int c : hist) chi2 += (c - expected) * (c - expected) / expected;
      // 31 degrees of freedom: P(chi2 > 61.1) = 0.001.
      EXPECT_LT(chi2, 61.1) << "sample " << s << " dim " << dim;
    }
  }
}

// Within a pixel, two pairs' points over its 16 samples are uncorrelated:
// the mean sample correlation r over many pixels is 0, and its mean square
// is what exactly random nested (Owen) index permutations give: 0.099 for
// 16 stratified points (a Python simulation with independent random flips
// per node; 1 / (n - 1) = 0.067 would be a uniformly random permutation).
// Without the index scramble the pairs share their stratification (van der
// Corput's first digit is the index's parity in every pair): mean r^2 0.6.
double meanSquaredCorrelation(std::uint32_t pairA, int dimA, std::uint32_t pairB, int dimB,
                              bool shuffled, double* meanR) {
  constexpr int kN = 16, kPixels = 4000;
  double sumR = 0, sumR2 = 0;
  for (int k = 0; k < kPixels; ++k) {
    const std::uint64_t key = mix64(std::uint64_t(k) + 77);
    double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
    for (int s = 0; s < kN; ++s) {
      double a, b;
      if (shuffled) {
        a = sobolPair(key, pairA, s)[dimA];
        b = sobolPair(key, pairB, s)[dimB];
      } else {  // the same van der Corput index in both, own value scrambles
        a = owenScramble(reverseBits(s), std::uint32_t(mix64(key + pairA))) * 0x1.0p-32;
        b = owenScramble(reverseBits(s), std::uint32_t(mix64(key + pairB))) * 0x1.0p-32;
      }
      sa += a;
      sb += b;
      saa += a * a;
      sbb += b * b;
      sab += a * b;
    }
    const double cov = sab - sa * sb / kN, va = saa - sa * sa / kN, vb = sbb - sb * sb / kN;
    const double r = cov / std::sqrt(va * vb);
    sumR += r;
    sumR2 += r * r;
  }
  *meanR = sumR / kPixels;
  return sumR2 / kPixels;
}

TEST(SobolSampler, PairsOfOnePixelAreUncorrelated) {
  const std::uint32_t pairs[][2] = {{sample_pair::kPixelJitter, sample_pair::kLens},
                                    {sample_pair::kPixelJitter, sample_pair::kProjector},
                                    {sample_pair::kBsdf, sample_pair::kLamp}};
  double meanR = 0;
  for (const auto& pp : pairs)
    for (int da = 0; da < 2; ++da)
      for (int db = 0; db < 2; ++db) {
        const double r2 = meanSquaredCorrelation(pp[0], da, pp[1], db, true, &meanR);
        // Mean r: sd about 0.3 / sqrt(4000) = 0.005.
        EXPECT_NEAR(meanR, 0.0, 0.02) << pp[0] << " vs " << pp[1];
        EXPECT_NEAR(r2, 0.099, 0.015) << pp[0] << " vs " << pp[1];
      }
  EXPECT_GT(meanSquaredCorrelation(0, 0, 1, 0, false, &meanR), 0.3)
      << "the unshuffled control should be correlated";
}

TEST(SobolSampler, NestedScrambleIsABijectionOnEveryLowBitPrefix) {
  for (std::uint32_t seed : {0u, 1u, 0xDEADBEEFu, 0x80000000u}) {
    for (int m = 1; m <= 12; ++m) {
      const std::uint32_t mask = (std::uint32_t(1) << m) - 1;
      std::set<std::uint32_t> seen;
      for (std::uint32_t x = 0; x <= mask; ++x) seen.insert(nestedScramble(x, seed) & mask);
      EXPECT_EQ(seen.size(), std::size_t(mask) + 1) << "seed " << seed << " m " << m;
    }
  }
}

// An Owen scramble flips digit j by a function of the digits above it: for
// two coordinates that differ above digit j, the flips of digit j agree for
// half the seeds. A random digital shift (xor with one word) would flip them
// alike for every seed.
TEST(SobolSampler, ScrambleFlipsDependOnTheHigherDigits) {
  constexpr int kSeeds = 4000;
  for (int j = 1; j <= 10; ++j) {
    // a and b differ in digit 0 (the most significant), have digit j = 0.
    const std::uint32_t a = 0x00000000u, b = 0x80000000u;
    const std::uint32_t bit = std::uint32_t(1) << (31 - j);
    int agree = 0;
    for (int k = 0; k < kSeeds; ++k) {
      const std::uint32_t seed = std::uint32_t(mix64(std::uint64_t(k) * 3 + 1));
      agree += ((owenScramble(a, seed) & bit) != 0) == ((owenScramble(b, seed) & bit) != 0);
    }
    EXPECT_NEAR(double(agree) / kSeeds, 0.5, 0.05) << "digit " << j;
    // ... and the top digit of a and of a with a lower digit changed are
    // flipped alike (the scramble never lets lower digits move higher ones).
    for (int k = 0; k < 64; ++k) {
      const std::uint32_t seed = std::uint32_t(mix64(std::uint64_t(k)));
      EXPECT_EQ(owenScramble(a, seed) >> (32 - j), owenScramble(a | bit, seed) >> (32 - j));
    }
  }
}

// The renderer asks a SobolBatch (points computed a pair at a time for the
// batch's samples): the same points as sobolPair, in any order of asking.
TEST(SobolSampler, BatchGivesTheSamePointsAsOneAtATime) {
  SobolBatch batch;
  for (std::uint64_t key : kKeys)
    for (std::uint32_t first : {0u, 8u, 16u, 40u})
      for (int count : {1, 5, 16}) {
        batch.reset(key, first, count);
        for (int i = count - 1; i >= 0; --i)
          for (std::uint32_t pair : kPairs)
            ASSERT_EQ(batch.point(pair, i), sobolPair(key, pair, first + i))
                << key << " " << first << " " << count << " " << pair << " " << i;
      }
}

// SobolBatch finds the renderer's pairs through a direct slot table
// (sample_pair: 0..31 and 16 lamps) and any other pair by search: both kinds
// mixed, asked repeatedly and after resets (a slot of the previous batch
// must not leak into the next), each pair keeps its own points.
TEST(SobolSampler, BatchKeepsDirectAndSearchedPairsApart) {
  const std::uint32_t pairs[] = {sample_pair::kLamp + 200,
                                 sample_pair::kBsdf,
                                 31u,
                                 32u,
                                 sample_pair::kLamp + 15,
                                 sample_pair::kLamp + 16,
                                 sample_pair::kProjector,
                                 sample_pair::kLamp - 1,
                                 sample_pair::kPixelJitter,
                                 sample_pair::kLamp};
  SobolBatch batch;
  for (std::uint64_t key : kKeys)
    for (int round = 0; round < 3; ++round) {
      batch.reset(key, std::uint32_t(16 * round), 16);
      // Round 1 asks the pairs in reverse order, round 2 only every other.
      for (int rep = 0; rep < 2; ++rep)
        for (int k = 0; k < 10; k += round == 2 ? 2 : 1) {
          const std::uint32_t pair = pairs[round == 1 ? 9 - k : k];
          for (int i : {0, 7, 15})
            ASSERT_EQ(batch.point(pair, i), sobolPair(key, pair, 16 * round + i))
                << key << " round " << round << " pair " << pair << " i " << i;
        }
    }
}

// The closed form of the second dimension (Lucas' theorem, renderer/sampler.h)
// against the definition: the xor of the direction numbers V_1 = 1/2,
// V_{k+1} = V_k xor V_k / 2 of the index's set bits. Both are linear over
// GF(2), so agreeing on the 32 unit indices proves them equal; random and
// small indices check the xor composition as well.
TEST(SobolSampler, SecondDimensionClosedFormMatchesTheDirectionNumbers) {
  std::uint32_t v[32];
  v[0] = 0x80000000u;
  for (int k = 1; k < 32; ++k) v[k] = v[k - 1] ^ (v[k - 1] >> 1);
  auto byDefinition = [&](std::uint32_t i) {
    std::uint32_t r = 0;
    for (int k = 0; k < 32; ++k)
      if (i >> k & 1u) r ^= v[k];
    return r;
  };
  for (int k = 0; k < 32; ++k)
    ASSERT_EQ(sobolDimension1(std::uint32_t(1) << k), v[k]) << "index bit " << k;
  for (std::uint32_t i = 0; i < 4096; ++i) ASSERT_EQ(sobolDimension1(i), byDefinition(i)) << i;
  std::uint64_t state = 7;
  for (int n = 0; n < 100000; ++n) {
    const std::uint32_t i = std::uint32_t(mix64(state++));
    ASSERT_EQ(sobolDimension1(i), byDefinition(i)) << i;
  }
  // The first points of the textbook sequence: 0, 1/2, 3/4, 1/4, 5/8, 1/8, 3/8, 7/8.
  const std::uint32_t expected[] = {0u,          0x80000000u, 0xC0000000u, 0x40000000u,
                                    0xA0000000u, 0x20000000u, 0x60000000u, 0xE0000000u};
  for (std::uint32_t i = 0; i < 8; ++i) EXPECT_EQ(sobolDimension1(i), expected[i]) << i;
}

// SobolBatch::fill (eight lanes at a time, signed conversion) against the
// scalar point for many keys, pairs, first samples (up to the 32-bit
// index's wrap) and counts: the same doubles, bit for bit.
TEST(SobolSampler, BatchFillMatchesTheScalarPointsBitForBit) {
  std::uint64_t state = 11;
  double u[SobolBatch::kMaxCount], v[SobolBatch::kMaxCount];
  for (int n = 0; n < 20000; ++n) {
    const std::uint64_t key = mix64(state++);
    const std::uint32_t pair = std::uint32_t(mix64(state++));
    const std::uint32_t r = std::uint32_t(mix64(state++));
    // Small, aligned, arbitrary and near-wrap first samples.
    const std::uint32_t first = n % 4 == 0   ? r % 64
                                : n % 4 == 1 ? (r % 64) * 16
                                : n % 4 == 2 ? r
                                             : 0xFFFFFFFFu - r % 20;
    const int count = 1 + n % SobolBatch::kMaxCount;
    const PairScramble sc = pairScramble(key, pair);
    SobolBatch::fill(sc, first, count, u, v);
    for (int k = 0; k < count; ++k) {
      const std::array<std::uint32_t, 2> b = sobolPointBits(sc, first + std::uint32_t(k));
      const double eu = double(b[0]) * 0x1.0p-32, ev = double(b[1]) * 0x1.0p-32;
      ASSERT_EQ(std::memcmp(&u[k], &eu, sizeof(double)), 0)
          << key << " " << pair << " " << first << " " << k << ": " << u[k] << " vs " << eu;
      ASSERT_EQ(std::memcmp(&v[k], &ev, sizeof(double)), 0)
          << key << " " << pair << " " << first << " " << k << ": " << v[k] << " vs " << ev;
    }
  }
}

TEST(SobolSampler, NamesRoundTripAndUnknownIsAnInputError) {
  EXPECT_EQ(samplerFromName(samplerName(Sampler::Sobol)), Sampler::Sobol);
  EXPECT_EQ(samplerFromName(samplerName(Sampler::Independent)), Sampler::Independent);
  EXPECT_THROW(samplerFromName("halton"), InputError);
}

// The renderer's two closed-form edge integrands, where a camera pixel sees
// two values: (1) the projector's pixel grid (fill factor 0.8, 14.2 camera
// pixels per panel pixel, pinhole projector: a 2-D integral over the pixel
// footprint); (2) a projected edge blurred by a 6 mm projector aperture
// (4-D: footprint x aperture). The RMS error of a 16-spp image against a
// 1024-spp reference is lower with the scrambled sequence than with
// independent samples (measured: 0.25x on the grid, 0.45x on the blurred
// edge, i.e. 16x and 5x less variance); both renders are unbiased, so each one's mean agrees
// with the reference's.
Scene gridScene() {
  using namespace testing;
  Scene s;
  s.parts.push_back(
      meshPart(makeRectangleMesh(4, 4), Transform::Identity(), LambertianMaterial{0.7}));
  const Eigen::Vector3d pos(0, 0, 1.0);
  s.projectors.push_back(uniformProjector(lookAtTransform(pos, {0, 0, 0}), 1.0, 0.8, 0.0));
  const double widthM = 4.5 / s.projectors[0].focalPx();  // 4.5 panel pixels across 64 px
  const double hfov = 2.0 * std::atan(0.5 * widthM) * 180.0 / kPi;
  s.camera =
      pinholeCamera(pos + Eigen::Vector3d(0.0005, 0.0003, 0), {0.0005, 0.0003, 0}, 64, 64, hfov);
  return s;
}

Scene blurredEdgeScene() {
  using namespace testing;
  Scene s;
  s.parts.push_back(
      meshPart(makeRectangleMesh(4, 4), Transform::Identity(), LambertianMaterial{0.8}));
  const Eigen::Vector3d pos(0, 0, 1.0);
  ProjectorModel p = uniformProjector(lookAtTransform(pos, {0, 0, 0}), 0.0, 1.0, 0.003);
  p.focusDistanceM = 0.9;  // blur disc radius 0.003 x 0.1 / 0.9 = 0.33 mm = 3.3 px
  p.contrastRatio = 1e9;
  p.panel(cv::Rect(0, 0, p.panelWidth / 2, p.panelHeight)).setTo(1.0);
  s.projectors.push_back(p);
  const double widthM = 0.0064;  // 0.1 mm per camera pixel
  const double hfov = 2.0 * std::atan(0.5 * widthM) * 180.0 / kPi;
  s.camera = pinholeCamera(pos, {0, 0, 0}, 64, 16, hfov);
  return s;
}

double rmsDifference(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat d = a - b;
  return std::sqrt(cv::mean(d.mul(d))[0]);
}

void expectLowerErrorThanIndependent(const Scene& scene, const char* name, double maxRatio) {
  RenderSettings rs;
  rs.maxDepth = 1;
  // The panel point-sampled: the grid and the edge as discontinuous
  // integrands, which the footprint average would integrate in closed form.
  rs.projectorFootprint = false;
  rs.seed = 3;
  rs.spp = 1024;
  const cv::Mat reference = render(scene, rs).radiance;
  rs.spp = 16;
  double error[2], mean[2];
  cv::Mat image[2];
  for (Sampler sampler : {Sampler::Independent, Sampler::Sobol}) {
    const int i = sampler == Sampler::Sobol;
    // Average the squared error over 4 seeds: the ratio is then good to ~10 %.
    double e2 = 0, m = 0;
    for (std::uint64_t seed : {11, 12, 13, 14}) {
      rs.seed = seed;
      rs.sampler = sampler;
      image[i] = render(scene, rs).radiance;
      const double e = rmsDifference(image[i], reference);
      e2 += e * e / 4;
      m += cv::mean(image[i])[0] / 4;
    }
    error[i] = std::sqrt(e2);
    mean[i] = m;
  }
  const double refMean = cv::mean(reference)[0];
  std::printf(
      "%s: rms error at 16 spp: independent %.4g, sobol %.4g (ratio %.3f); mean %.6g %.6g, "
      "reference %.6g\n",
      name, error[0], error[1], error[1] / error[0], mean[0], mean[1], refMean);
  EXPECT_LT(error[1], maxRatio * error[0]) << name;
  // Unbiased: the means of 64 x 64 x 16 x 4 samples agree with the
  // reference to well within their own edge-pixel noise (< 0.5 %).
  EXPECT_NEAR(mean[0] / refMean, 1.0, 0.005) << name;
  EXPECT_NEAR(mean[1] / refMean, 1.0, 0.005) << name;
  if (::testing::Test::HasFailure()) {
    const std::filesystem::path dir = PROJMARK_TEST_OUTPUT_DIR;
    writePng(dir / (std::string(name) + "_independent.png"), previewImage(image[0]));
    writePng(dir / (std::string(name) + "_sobol.png"), previewImage(image[1]));
    writePng(dir / (std::string(name) + "_reference.png"), previewImage(reference));
  }
}

TEST(SobolSampler, ProjectorGridPixelsHaveLowerErrorThanWithIndependentSamples) {
  expectLowerErrorThanIndependent(gridScene(), "sobol_grid", 0.4);
}

TEST(SobolSampler, BlurredEdgeHasLowerErrorThanWithIndependentSamples) {
  expectLowerErrorThanIndependent(blurredEdgeScene(), "sobol_blurred_edge", 0.65);
}

TEST(SobolSampler, IsTheDefault) {
  EXPECT_EQ(RenderSettings{}.sampler, Sampler::Sobol);
}

// AdaptiveCriterion::NetHalves: the properties the sample-variance
// criterion has (fixed-spp bytes when never met, min-spp bytes under a huge
// floor, the same bytes on any thread count, bad settings rejected), and on
// the closed-form fill-factor window an unbiased mean with fewer samples.
Scene adaptiveScene() {
  using namespace testing;
  Scene s = gridScene();
  s.dome.radiance = 0.05;  // a second, noisy light (bounce and NEE stay on PathRng at depth >= 1)
  return s;
}

void expectSameImages(const RenderResult& a, const RenderResult& b) {
  auto same = [](const cv::Mat& x, const cv::Mat& y) {
    return x.size() == y.size() && x.type() == y.type() &&
           std::memcmp(x.data, y.data, x.total() * x.elemSize()) == 0;
  };
  EXPECT_TRUE(same(a.radiance, b.radiance));
  EXPECT_TRUE(same(a.projectorLight, b.projectorLight));
  EXPECT_TRUE(same(a.markerId, b.markerId));
  EXPECT_TRUE(same(a.projectorPx, b.projectorPx));
  EXPECT_TRUE(same(a.depth, b.depth));
  EXPECT_TRUE(same(a.normal, b.normal));
}

RenderSettings netHalvesSettings() {
  RenderSettings rs;
  // Point-sampled grid pixels: the noisy pixels the criterion must keep going.
  rs.projectorFootprint = false;
  rs.maxDepth = 2;
  rs.spp = 16;
  rs.seed = 21;
  rs.adaptive.minSpp = 4;  // checked after 4, 8 and 12 samples
  rs.adaptive.criterion = AdaptiveCriterion::NetHalves;
  return rs;
}

TEST(NetHalvesAdaptive, NeverMetCriterionGivesTheFixedSppBytes) {
  const Scene s = adaptiveScene();
  RenderSettings rs = netHalvesSettings();
  RenderResult adaptive = render(s, rs);  // sigma = 0: no block may stop
  rs.adaptive.minSpp = 0;
  RenderResult fixed = render(s, rs);
  expectSameImages(fixed, adaptive);
  EXPECT_EQ(adaptive.stats.cameraSamples, 64u * 64u * 16u);
  EXPECT_EQ(adaptive.stats.intersectRays, fixed.stats.intersectRays);
  EXPECT_EQ(adaptive.stats.shadowRays, fixed.stats.shadowRays);
}

TEST(NetHalvesAdaptive, HugeNoiseFloorStopsEveryPixelAtMinSpp) {
  const Scene s = adaptiveScene();
  RenderSettings rs = netHalvesSettings();
  rs.adaptive.varConst = 1e30;
  RenderResult adaptive = render(s, rs);
  rs.adaptive.minSpp = 0;
  rs.spp = 4;
  RenderResult four = render(s, rs);
  expectSameImages(four, adaptive);
  EXPECT_EQ(adaptive.stats.cameraSamples, 64u * 64u * 4u);
  EXPECT_EQ(adaptive.stats.intersectRays, four.stats.intersectRays);
}

TEST(NetHalvesAdaptive, OneAndTwoThreadsGiveTheSameBytes) {
  const Scene s = adaptiveScene();
  RenderSettings rs = netHalvesSettings();
  rs.adaptive.varPerRadiance = 2e-4;
  rs.adaptive.tolerance = 0.5;
  rs.threads = 1;
  RenderResult a = render(s, rs);
  rs.threads = 2;
  RenderResult b = render(s, rs);
  expectSameImages(a, b);
  EXPECT_EQ(a.stats.cameraSamples, b.stats.cameraSamples);
  const std::uint64_t full = 64u * 64u * 16u;
  EXPECT_LT(a.stats.cameraSamples, full * 9 / 10) << "too few blocks stopped early";
  EXPECT_GT(a.stats.cameraSamples, full * 3 / 10) << "too many blocks stopped at minSpp";
}

TEST(NetHalvesAdaptive, BadSettingsAreInputErrors) {
  const Scene s = adaptiveScene();
  RenderSettings rs = netHalvesSettings();
  rs.adaptive.minSpp = 3;  // the halves need an even count
  EXPECT_THROW(render(s, rs), InputError);
  rs.adaptive.minSpp = 4;
  rs.adaptive.pixelFactor = 0.5;
  EXPECT_THROW(render(s, rs), InputError);
}

// The FillFactor test's window (9 x 9 periods of a panel with fill factor
// 0.8 across 128 px): its mean over the lit level is the lit fraction 0.8.
// With a sensor-like floor the interior pixels (exact after any number of
// samples) stop at minSpp and the grid lines' pixels go on; the mean stays
// within the FillFactor test's tolerance with fewer samples. The
// sample-variance criterion is run beside it for the figures.
TEST(NetHalvesAdaptive, FillFactorWindowStaysUnbiasedWithFewerSamples) {
  using namespace testing;
  const double ff = 0.8;
  Scene s;
  s.parts.push_back(
      meshPart(makeRectangleMesh(4, 4), Transform::Identity(), LambertianMaterial{0.7}));
  const Eigen::Vector3d pos(0, 0, 1.0);
  s.projectors.push_back(uniformProjector(lookAtTransform(pos, {0, 0, 0}), 1.0, ff, 0.0));
  const double widthM = 9 / s.projectors[0].focalPx();
  const double hfov = 2.0 * std::atan(0.5 * widthM) * 180.0 / kPi;
  s.camera =
      pinholeCamera(pos + Eigen::Vector3d(0.0005, 0.0003, 0), {0.0005, 0.0003, 0}, 128, 128, hfov);
  RenderSettings rs;
  rs.spp = 16;
  rs.maxDepth = 1;
  rs.seed = 4;
  const RenderResult fixed = render(s, rs);
  double maxV = 0;
  cv::minMaxLoc(fixed.radiance, nullptr, &maxV);
  std::vector<float> lit;
  for (auto it = fixed.radiance.begin<float>(); it != fixed.radiance.end<float>(); ++it)
    if (*it >= 0.5 * maxV) lit.push_back(*it);
  std::nth_element(lit.begin(), lit.begin() + lit.size() / 2, lit.end());
  const double litLevel = lit[lit.size() / 2];
  // sigma = 2 % of the lit level there (shot-noise-like).
  rs.adaptive.minSpp = 4;
  rs.adaptive.tolerance = 0.5;
  rs.adaptive.varPerRadiance = 0.02 * 0.02 * litLevel;
  double fraction[2], byMean[2];
  for (AdaptiveCriterion c : {AdaptiveCriterion::SampleVariance, AdaptiveCriterion::NetHalves}) {
    const int i = c == AdaptiveCriterion::NetHalves;
    rs.adaptive.criterion = c;
    const RenderResult a = render(s, rs);
    fraction[i] = double(a.stats.cameraSamples) / double(fixed.stats.cameraSamples);
    byMean[i] = cv::mean(a.radiance)[0] / litLevel;
    if (i == 1 && ::testing::Test::HasFailure())
      writePng(std::filesystem::path(PROJMARK_TEST_OUTPUT_DIR) / "net_halves_fill_factor.png",
               previewImage(a.radiance));
  }
  const double fixedMean = cv::mean(fixed.radiance)[0] / litLevel;
  std::printf(
      "fill factor %.2f: lit fraction fixed %.5f; sample variance %.5f with %.3f of the "
      "samples; net halves %.5f with %.3f\n",
      ff, fixedMean, byMean[0], fraction[0], byMean[1], fraction[1]);
  EXPECT_NEAR(fixedMean, ff, 0.005);
  EXPECT_NEAR(byMean[1], ff, 0.005);
  EXPECT_LT(fraction[1], 0.75);  // measured 0.688 (sample variance: 0.469, lit fraction 0.80215)
}

}  // namespace
}  // namespace projmark
