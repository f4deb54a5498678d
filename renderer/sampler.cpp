// Names of the samplers (renderer/sampler.h) for command lines and reports,
// and SobolBatch's fill.
#include "renderer/sampler.h"

#include "core/error.h"

namespace projmark {

const char* samplerName(Sampler s) {
  return s == Sampler::Sobol ? "sobol" : "independent";
}

Sampler samplerFromName(const std::string& name) {
  if (name == "sobol") return Sampler::Sobol;
  if (name == "independent") return Sampler::Independent;
  throw InputError("sampler: expected \"sobol\" or \"independent\", got \"" + name + "\"");
}

__attribute__((noinline)) void SobolBatch::fill(const PairScramble& sc, std::uint32_t first,
                                                int count, double* u, double* v) {
  for (int k0 = 0; k0 < count; k0 += kLanes) {
    // Every lane the same straight-line steps: nothing depends on the lane
    // but its index, so each step is one vector instruction for all lanes.
    for (int l = 0; l < kLanes; ++l) {
      const std::array<std::uint32_t, 2> b = sobolPointBits(sc, first + std::uint32_t(k0 + l));
      // double(b) * 2^-32, through the signed conversion (one instruction
      // per vector, unlike the unsigned one before AVX-512): b - 2^31 is an
      // int32, and adding 2^31 back is exact in double.
      u[k0 + l] = (double(std::int32_t(b[0] ^ 0x80000000u)) + 0x1.0p31) * 0x1.0p-32;
      v[k0 + l] = (double(std::int32_t(b[1] ^ 0x80000000u)) + 0x1.0p31) * 0x1.0p-32;
    }
  }
}

}  // namespace projmark
