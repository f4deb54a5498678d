// SobolBatch's fill (renderer/sampler.h).
#include "renderer/sampler.h"

#if defined(__AVX2__)
#include <immintrin.h>
#endif

namespace projmark {

#if defined(__AVX2__)
namespace {
// The scalar steps of renderer/sampler.h on eight lanes. Why by hand: the
// compiler vectorises the scalar loop, but reverses bits with three rounds
// of shifts and masks where two nibble lookups (vpshufb) do, and reloads
// its broadcast constants on every round; the fill was still ~8 % of the
// integrator's time.
inline __m256i reverseBits8(__m256i x) {
  // Each nibble's bits reversed by table, the nibbles swapped, then the
  // bytes of each 32-bit lane reversed.
  const __m256i table = _mm256_setr_epi8(0x0, 0x8, 0x4, 0xC, 0x2, 0xA, 0x6, 0xE, 0x1, 0x9, 0x5, 0xD,
                                         0x3, 0xB, 0x7, 0xF, 0x0, 0x8, 0x4, 0xC, 0x2, 0xA, 0x6, 0xE,
                                         0x1, 0x9, 0x5, 0xD, 0x3, 0xB, 0x7, 0xF);
  const __m256i low = _mm256_set1_epi8(0x0F);
  const __m256i lo = _mm256_shuffle_epi8(table, _mm256_and_si256(x, low));
  const __m256i hi = _mm256_shuffle_epi8(table, _mm256_and_si256(_mm256_srli_epi16(x, 4), low));
  // lo's bytes are at most 0x0F: shifting 16-bit lanes by 4 moves no bit across a byte.
  const __m256i bytes = _mm256_or_si256(_mm256_slli_epi16(lo, 4), hi);
  const __m256i swap = _mm256_setr_epi8(3, 2, 1, 0, 7, 6, 5, 4, 11, 10, 9, 8, 15, 14, 13, 12, 3, 2,
                                        1, 0, 7, 6, 5, 4, 11, 10, 9, 8, 15, 14, 13, 12);
  return _mm256_shuffle_epi8(bytes, swap);
}
inline __m256i mul8(__m256i x, std::uint32_t c) {
  return _mm256_mullo_epi32(x, _mm256_set1_epi32(int(c)));
}
// nestedScramble(x, seed); the last multiply and xor-multiply as two
// independent products: y ^ y c = y ^ x (c3 c) for y = x c3.
inline __m256i nestedScramble8(__m256i x, std::uint32_t seed) {
  const std::uint32_t odd = (seed * 0x2545F491u) | 1u;
  const std::uint32_t even = ((seed ^ (seed >> 15)) * 0x9E3779B9u) << 1;
  x = _mm256_add_epi32(x, _mm256_set1_epi32(int(seed)));
  x = _mm256_xor_si256(x, mul8(x, 0x5851F42Cu));
  x = mul8(x, odd);
  x = _mm256_xor_si256(x, mul8(x, even));
  x = _mm256_add_epi32(x, _mm256_set1_epi32(int(even ^ 0x7F4A7C15u)));
  x = _mm256_xor_si256(x, mul8(x, 0xD2B74406u));
  return _mm256_xor_si256(mul8(x, 0x2C1B3C6Du), mul8(x, 0x2C1B3C6Du * 0x1B873594u));
}
inline __m256i sobolDimension1Reversed8(__m256i i) {
  i = _mm256_xor_si256(i, _mm256_and_si256(_mm256_srli_epi32(i, 1), _mm256_set1_epi32(0x55555555)));
  i = _mm256_xor_si256(i, _mm256_and_si256(_mm256_srli_epi32(i, 2), _mm256_set1_epi32(0x33333333)));
  i = _mm256_xor_si256(i, _mm256_and_si256(_mm256_srli_epi32(i, 4), _mm256_set1_epi32(0x0F0F0F0F)));
  i = _mm256_xor_si256(i, _mm256_and_si256(_mm256_srli_epi32(i, 8), _mm256_set1_epi32(0x00FF00FF)));
  return _mm256_xor_si256(i, _mm256_srli_epi32(i, 16));
}
// double(b) * 2^-32 of eight lanes into out[0..8), through the signed
// conversion (AVX2 has no unsigned one): b - 2^31 is an int32, and adding
// 2^31 back is exact in double.
inline void toUnit8(__m256i b, double* out) {
  const __m256i t = _mm256_xor_si256(b, _mm256_set1_epi32(int(0x80000000u)));
  const __m256d offset = _mm256_set1_pd(0x1.0p31), scale = _mm256_set1_pd(0x1.0p-32);
  const __m256d lo = _mm256_cvtepi32_pd(_mm256_castsi256_si128(t));
  const __m256d hi = _mm256_cvtepi32_pd(_mm256_extracti128_si256(t, 1));
  _mm256_storeu_pd(out, _mm256_mul_pd(_mm256_add_pd(lo, offset), scale));
  _mm256_storeu_pd(out + 4, _mm256_mul_pd(_mm256_add_pd(hi, offset), scale));
}
}  // namespace
#endif

__attribute__((noinline)) void SobolBatch::fill(const PairScramble& sc, std::uint32_t first,
                                                int count, double* u, double* v) {
  static_assert(kLanes == 8);
  for (int k0 = 0; k0 < count; k0 += kLanes) {
#if defined(__AVX2__)
    const __m256i s = _mm256_add_epi32(_mm256_set1_epi32(int(first + std::uint32_t(k0))),
                                       _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
    // sobolPointBits: i = owenScramble(s, sc.index), then both coordinates.
    const __m256i i = reverseBits8(nestedScramble8(reverseBits8(s), sc.index));
    toUnit8(reverseBits8(nestedScramble8(i, sc.u)), u + k0);
    toUnit8(reverseBits8(nestedScramble8(sobolDimension1Reversed8(i), sc.v)), v + k0);
#else
    // Every lane the same straight-line steps: nothing depends on the lane
    // but its index, so the compiler makes each step one vector instruction.
    for (int l = 0; l < kLanes; ++l) {
      const std::array<std::uint32_t, 2> b = sobolPointBits(sc, first + std::uint32_t(k0 + l));
      // double(b) * 2^-32 through the signed conversion, as toUnit8 above.
      u[k0 + l] = (double(std::int32_t(b[0] ^ 0x80000000u)) + 0x1.0p31) * 0x1.0p-32;
      v[k0 + l] = (double(std::int32_t(b[1] ^ 0x80000000u)) + 0x1.0p31) * 0x1.0p-32;
    }
#endif
  }
}

}  // namespace projmark
