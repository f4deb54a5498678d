// Low-discrepancy sample points for the path tracer: per pixel and per
// dimension pair, an Owen-scrambled Sobol' (0,2)-sequence.
//
// | name    | type    | unit | default | meaning                                              |
// |---------|---------|------|---------|------------------------------------------------------|
// | sampler | Sampler | -    | Sobol   | RenderSettings::sampler: Independent or Sobol        |
//
// Why: a camera pixel that covers a projector pixel and its dark grid line
// (or a marker edge) sees a two-valued integrand; with independent random
// numbers the error of its 16-sample mean falls as 1/sqrt(n), and the
// noise study (bench_generate --noise-study 3 --sampler independent)
// measures it at 12-16x the sensor's noise on marker pixels. Stratified
// points of a (0,m,2)-net put exactly one sample into every elementary
// interval of area 2^-m, so such edges are integrated with an error that
// falls about as n^-3/4 (Owen's scrambled-net variance, O(n^-3/2) for a
// discontinuity along a curve).
//
// The sequence. Dimension 0 is van der Corput (the sample index's bits
// reversed), dimension 1 the second Sobol' dimension (generator matrix from
// the primitive polynomial x + 1: direction numbers V_1 = 1/2,
// V_{k+1} = V_k xor V_k / 2). Together they are a (0,2)-sequence in base 2:
// every aligned block of 2^m consecutive points is a (0,m,2)-net.
//
// The scrambles, all keyed by hashes of (pixel key, pair id), so every pixel
// and every pair of a pixel has its own, independent ones:
// - each coordinate gets a nested uniform (Owen) scramble: digit j of the
//   point (from the most significant) is flipped by a pseudo-random function
//   of the digits above it. This keeps every elementary interval's count, so
//   the nets stay nets, and makes each point uniform on [0,1)^2: every
//   estimator stays unbiased.
// - the sample index gets the same scramble (its bits read from the most
//   significant down), which maps every aligned block of 2^m indices onto
//   another aligned block of 2^m, permuted: the first 2^m samples of a pair
//   are still an aligned block of the sequence, hence a net, but which
//   sample gets which of its points differs from pair to pair, so the pairs
//   of one sample (pixel jitter, lens, projector aperture, ...) are not
//   correlated with each other. (Scrambling the index from its least
//   significant bit would change its high bits, and the second dimension's
//   generator matrix lets high index bits move the leading digits: the
//   prefixes would not be nets.)
// The nested scramble is hash based (in the manner of Laine and Karras,
// 2011): a sequence of steps that each change bit j of a word only by a
// function of its lower bits (adding a constant, xor with the word times an
// even number, multiplying by an odd number), with seed-dependent operands.
// It is bijective on every prefix of bits, which is all the net property
// needs; the flips are pseudo-random rather than fully independent.
//
// Point s of a pair is a pure function of (pixel key, pair, s): sample k of
// a pixel does not depend on how many samples the pixel takes, as adaptive
// sampling needs.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/enum_names.h"
#include "core/rng.h"

namespace projmark {

// Where a render's first dimension pairs come from (RenderSettings::sampler).
enum class Sampler : std::uint8_t {
  Independent,  // every random number from the path's counter-based stream
  Sobol,        // the depth-0 pairs from the per-pixel scrambled (0,2)-sequence
};
inline constexpr EnumNames<Sampler, 2> kSamplerNames{
    "sampler", {{{Sampler::Independent, "independent"}, {Sampler::Sobol, "sobol"}}}};
inline const char* samplerName(Sampler s) {
  return kSamplerNames.name(s);
}
// InputError naming `option` for another name.
inline Sampler samplerFromName(std::string_view name, std::string_view option = {}) {
  return kSamplerNames.parse(name, {}, option);
}

// Pair ids of the depth-0 dimension pairs (any id gives an independent
// scramble; these name the renderer's).
namespace sample_pair {
inline constexpr std::uint32_t kPixelJitter = 0;
inline constexpr std::uint32_t kLens = 1;
inline constexpr std::uint32_t kBsdf = 2;                       // the BSDF sample's (u1, u2)
inline constexpr std::uint32_t kProjector = 16;                 // + projector index: aperture point
inline constexpr std::uint32_t kLamp = std::uint32_t(1) << 16;  // + lamp index: point on the lamp
}  // namespace sample_pair

constexpr std::uint32_t reverseBits(std::uint32_t x) {
  x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
  x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
  x = ((x >> 4) & 0x0F0F0F0Fu) | ((x & 0x0F0F0F0Fu) << 4);
  return __builtin_bswap32(x);  // the bytes' order (one instruction)
}

// Nested uniform scramble of the bits of x read from bit 0 up: bit j of the
// result is bit j of x flipped by a pseudo-random function of (seed, bits
// 0..j-1 of x). Every step below has that form, so the composition does
// too; in particular the low m bits of the result are a bijection of the
// low m bits of x, for every m.
constexpr std::uint32_t nestedScramble(std::uint32_t x, std::uint32_t seed) {
  const std::uint32_t odd = (seed * 0x2545F491u) | 1u;
  const std::uint32_t even = ((seed ^ (seed >> 15)) * 0x9E3779B9u) << 1;
  x += seed;
  x ^= x * 0x5851F42Cu;
  x *= odd;
  x ^= x * even;
  x += even ^ 0x7F4A7C15u;
  x ^= x * 0xD2B74406u;
  x *= 0x2C1B3C6Du;
  x ^= x * 0x1B873594u;
  return x;
}

// Owen scramble of a 32-bit fixed-point coordinate (bit 31 the most
// significant digit).
constexpr std::uint32_t owenScramble(std::uint32_t v, std::uint32_t seed) {
  return reverseBits(nestedScramble(reverseBits(v), seed));
}

// The second Sobol' dimension in closed form. Its direction numbers follow
// V_{k+1} = V_k xor V_k / 2 from V_1 = 1/2, which is Pascal's rule mod 2:
// digit j (from the most significant, j = 0..31) of V_{k+1} is C(k, j) mod 2,
// and by Lucas' theorem C(k, j) is odd exactly when the bits of j are a
// subset of those of k. So digit j of the point of index i is the parity of
// the index bits k of i with k a superset of j: the superset (zeta)
// transform over GF(2) of i's bits, five shift-mask-xor steps, one per bit
// of the digit position. Returned with digit j at bit j (reversed), which is
// how the Owen scramble wants it. Why not the direction numbers' tables:
// four table lookups per point do not vectorise (no gathers worth it), these
// steps do, and SobolBatch fills eight points at a time.
constexpr std::uint32_t sobolDimension1Reversed(std::uint32_t i) {
  i ^= (i >> 1) & 0x55555555u;  // positions j with bit 0 of j clear take j | 1's
  i ^= (i >> 2) & 0x33333333u;
  i ^= (i >> 4) & 0x0F0F0F0Fu;
  i ^= (i >> 8) & 0x00FF00FFu;
  i ^= (i >> 16) & 0x0000FFFFu;
  return i;
}

// The unscrambled second Sobol' dimension of index i, 32-bit fixed point.
constexpr std::uint32_t sobolDimension1(std::uint32_t i) {
  return reverseBits(sobolDimension1Reversed(i));
}

// The scramble seeds of one pair of the sequence keyed by `key` (the
// renderer: a pixel's key): the index's, and each coordinate's.
struct PairScramble {
  std::uint32_t index, u, v;
};
constexpr PairScramble pairScramble(std::uint64_t key, std::uint32_t pair) {
  const std::uint64_t h = mix64(key ^ mix64(std::uint64_t(pair) + 0xA24BAED4963EE407ull));
  return {std::uint32_t(h), std::uint32_t(h >> 32), std::uint32_t(mix64(h))};
}

// Point s (32-bit fixed point per coordinate) of a pair with scramble `sc`.
constexpr std::array<std::uint32_t, 2> sobolPointBits(const PairScramble& sc, std::uint32_t s) {
  const std::uint32_t i = owenScramble(s, sc.index);
  // van der Corput's point is reverseBits(i); its Owen scramble
  // reverseBits(nestedScramble(reverseBits(reverseBits(i)))) needs one
  // reversal, and so does the second dimension's, whose digits come reversed.
  return {reverseBits(nestedScramble(i, sc.u)),
          reverseBits(nestedScramble(sobolDimension1Reversed(i), sc.v))};
}

// Point s of pair `pair` of the sequence keyed by `key`.
constexpr std::array<std::uint32_t, 2> sobolPairBits(std::uint64_t key, std::uint32_t pair,
                                                     std::uint32_t s) {
  return sobolPointBits(pairScramble(key, pair), s);
}

// The same point in [0, 1)^2.
inline std::array<double, 2> sobolPair(std::uint64_t key, std::uint32_t pair, std::uint32_t s) {
  const std::array<std::uint32_t, 2> b = sobolPairBits(key, pair, s);
  return {double(b[0]) * 0x1.0p-32, double(b[1]) * 0x1.0p-32};
}

// The points of samples [first, first + count) of one pixel (key), each
// pair's computed together the first time the pair is asked for. Why: one
// point is a chain of dependent multiplies (~40 ns on its own), and the
// points of different samples are independent, so a loop over the samples
// pipelines them; on demand inside each path they cost the plate 40 % more
// render time (4 spp, one thread, five pairs per sample). The fill works
// kLanes samples at a time in plain arrays, which the compiler turns into
// vector code (AVX2: one register per step for all eight); the same bits as
// sobolPointBits one at a time.
class SobolBatch {
 public:
  static constexpr int kMaxCount = 16;
  static constexpr int kLanes = 8;  // the fill's vector width; kMaxCount is a multiple
  static_assert(kMaxCount % kLanes == 0);
  void reset(std::uint64_t key, std::uint32_t first, int count) {
    key_ = key;
    first_ = first;
    count_ = count < kMaxCount ? count : kMaxCount;
    used_ = 0;
    slot_.fill(0);
  }
  // Point i (0 <= i < count) of the batch, of pair `pair`: sobolPair(key, pair, first + i).
  std::array<double, 2> point(std::uint32_t pair, int i) {
    // The renderer's pairs (sample_pair: 0..2, 16 + projector, 2^16 + lamp)
    // map to slots directly: a path asks five or more times per camera
    // sample, and searching the entries cost ~5 % of the integrator's
    // instructions. Other pairs are searched for.
    const int s = directSlot(pair);
    if (s >= 0 && slot_[s] > 0) {
      const Entry& e = entries_[slot_[s] - 1];
      return {e.u[i], e.v[i]};
    }
    if (s < 0)
      for (int k = 0; k < used_; ++k)
        if (entries_[k].pair == pair) return {entries_[k].u[i], entries_[k].v[i]};
    if (used_ == int(entries_.size())) entries_.emplace_back();
    Entry& e = entries_[used_++];
    e.pair = pair;
    if (s >= 0) slot_[s] = used_;
    fill(pairScramble(key_, pair), first_, count_, e.u, e.v);
    return {e.u[i], e.v[i]};
  }

  // Points [first, first + count) (count <= kMaxCount) of the pair with
  // scramble `sc` into u[] and v[] (kMaxCount each: whole groups of kLanes
  // are written, the ones past count too). Out of line so that the
  // renderer's hot loop stays small and the vector code is in one place.
  static void fill(const PairScramble& sc, std::uint32_t first, int count, double* u, double* v);

 private:
  struct Entry {
    std::uint32_t pair = 0;
    double u[kMaxCount], v[kMaxCount];
  };
  static constexpr int kDirectSlots = 48;
  // Slot of `pair` in slot_, or -1: pairs 0..15, 16..31 (projectors 0..15)
  // and 2^16..2^16 + 15 (lamps 0..15).
  static int directSlot(std::uint32_t pair) {
    if (pair < 32) return int(pair);
    const std::uint32_t lamp = pair - sample_pair::kLamp;
    return lamp < 16 ? 32 + int(lamp) : -1;
  }
  std::vector<Entry> entries_;  // the first used_ are this batch's
  // 1 + the entry of a directly mapped pair, 0 if not filled yet this batch.
  std::array<int, kDirectSlots> slot_{};
  int used_ = 0, count_ = 0;
  std::uint64_t key_ = 0;
  std::uint32_t first_ = 0;
};

}  // namespace projmark
