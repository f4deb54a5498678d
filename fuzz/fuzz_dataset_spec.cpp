// Dataset specs: JSON text -> parseDatasetSpec.
#include "core/json_reader.h"
#include "fuzz/fuzz_support.h"
#include "generator/dataset_spec.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  projmark::fuzz::fuzzInput("fuzz_dataset_spec", [&] {
    auto doc = projmark::JsonDocument::parse(projmark::fuzz::asText(data, size), "fuzz.json");
    projmark::parseDatasetSpec(doc.root());
  });
  return 0;
}
