// Counter-based random numbers: a stream is a pure function of its key
// (seed, image, pixel, sample, ...), so results do not depend on which thread
// draws them or in which order work items run. Same seed, same bytes.
#pragma once

#include <cmath>
#include <cstdint>
#include <initializer_list>

namespace projmark {

// SplitMix64 finaliser: a bijective avalanche mix of 64 bits.
constexpr std::uint64_t mix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Hashes a key of any number of 64-bit words into one 64-bit value.
constexpr std::uint64_t hashKey(std::initializer_list<std::uint64_t> words) {
  std::uint64_t h = 0x6A09E667F3BCC909ull;
  for (std::uint64_t w : words) h = mix64(h ^ mix64(w));
  return h;
}

class Rng {
 public:
  constexpr explicit Rng(std::uint64_t key) : key_(key) {}
  constexpr Rng(std::initializer_list<std::uint64_t> key) : key_(hashKey(key)) {}

  // The n-th draw is mix64(key + n * golden): a counter-based generator.
  constexpr std::uint64_t nextU64() { return mix64(key_ ^ mix64(counter_++)); }
  // Uniform in [0, 1) with 24 random bits (exactly representable floats).
  float uniformFloat() { return static_cast<float>(nextU64() >> 40) * 0x1.0p-24f; }
  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(nextU64() >> 11) * 0x1.0p-53; }
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  // Uniform integer in [0, n).
  std::uint64_t below(std::uint64_t n) {
    return n ? static_cast<std::uint64_t>(uniform() * static_cast<double>(n)) % n : 0;
  }
  // Standard normal (Box-Muller; one value per call keeps the stream simple).
  double normal() {
    double u1 = 1.0 - uniform();  // (0, 1]
    double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  // Poisson-distributed count with the given mean: exact inversion below a
  // mean of 64; above it a rounded normal with the same mean and variance
  // (skewness 1/sqrt(mean) < 0.13, below what a photon-transfer test resolves).
  std::uint64_t poisson(double mean) {
    if (!(mean > 0)) return 0;
    if (mean > 64.0) {
      double v = std::floor(mean + std::sqrt(mean) * normal() + 0.5);
      return v < 0 ? 0 : static_cast<std::uint64_t>(v);
    }
    return poissonSmall(mean, std::exp(-mean));
  }
  // poisson(mean) for 0 < mean <= 64 by inversion, with expNegMean =
  // exp(-mean) given: a caller drawing many counts of one mean (the
  // sensor's dark current) computes it once. The same draws and values.
  std::uint64_t poissonSmall(double mean, double expNegMean) {
    double u = uniform(), p = expNegMean, cdf = p;
    std::uint64_t k = 0;
    while (u > cdf && k < 1000) {
      ++k;
      p *= mean / static_cast<double>(k);
      cdf += p;
    }
    return k;
  }

 private:
  std::uint64_t key_;
  std::uint64_t counter_ = 0;
};

}  // namespace projmark
