// The trainer's resume files: params.xml (readParams) and stageN.xml
// (readStage with the BASIC 24x24 feature count, and as an LBP stage with the
// 24x24 LBP count), both OpenCV XML.
#include "fuzz/fuzz_support.h"
#include "trainer/cascade.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  auto path = projmark::fuzz::scratchFile("stage.xml", projmark::fuzz::asText(data, size));
  projmark::fuzz::fuzzInput("fuzz_cascade_xml", [&] { projmark::trainer::readParams(path); });
  projmark::fuzz::fuzzInput("fuzz_cascade_xml",
                            [&] { projmark::trainer::readStage(path, 0, 162336); });
  projmark::fuzz::fuzzInput("fuzz_cascade_xml",
                            [&] { projmark::trainer::readStage(path, 0, 8464, true); });
  return 0;
}
