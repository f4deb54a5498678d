// OpenCV info.dat positive lists: "PATH N x y w h ...".
#include "core/vec_file.h"
#include "fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  auto path = projmark::fuzz::scratchFile("info.dat", projmark::fuzz::asText(data, size));
  projmark::fuzz::fuzzInput("fuzz_info_dat", [&] { projmark::readInfoFile(path); });
  return 0;
}
