// .vec sample files: header, then all samples at the window the header
// implies (24x24 when vecSize is 576, else vecSize x 1), and once at a
// mismatching window (which must be refused, not misread).
#include <algorithm>

#include "core/vec_file.h"
#include "fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  auto path = projmark::fuzz::scratchFile("samples.vec", projmark::fuzz::asText(data, size));
  projmark::fuzz::fuzzInput("fuzz_vec", [&] {
    projmark::VecHeader h = projmark::readVecHeader(path);
    const int w = h.vecSize == 576 ? 24 : std::max(h.vecSize, 1);
    const int ht = h.vecSize == 576 ? 24 : 1;
    projmark::readVecFile(path, w, ht, size % 2 ? 3 : -1);
  });
  projmark::fuzz::fuzzInput("fuzz_vec", [&] { projmark::readVecFile(path, 24, 24); });
  return 0;
}
