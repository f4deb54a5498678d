// OpenCV bg.txt background lists. The scratch folder holds one real image
// name (bg.png) so that inputs naming it get past the existence check.
#include "core/vec_file.h"
#include "fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const auto image = projmark::fuzz::scratchFile("bg.png", "not decoded by the reader");
  auto path = projmark::fuzz::scratchFile("bg.txt", projmark::fuzz::asText(data, size));
  projmark::fuzz::fuzzInput("fuzz_bg_txt", [&] { projmark::readBackgroundList(path); });
  return 0;
}
