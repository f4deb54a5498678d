// COCO JSON: the same bytes as ground truth, and as results checked against
// a small valid ground truth (ids must exist in it).
#include "core/coco.h"
#include "core/json_reader.h"
#include "fuzz/fuzz_support.h"

namespace {

const projmark::CocoDataset& truth() {
  static const projmark::CocoDataset t = [] {
    auto doc = projmark::JsonDocument::parse(
        R"({"images": [{"id": 1, "file_name": "a.png", "width": 64, "height": 48}],
            "categories": [{"id": 1, "name": "marker"}],
            "annotations": [{"id": 1, "image_id": 1, "category_id": 1,
                             "bbox": [4, 4, 10, 10], "area": 100, "iscrowd": 0}]})",
        "truth.json");
    return projmark::parseCoco(doc, "/nonexistent");
  }();
  return t;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto text = projmark::fuzz::asText(data, size);
  projmark::fuzz::fuzzInput("fuzz_coco", [&] {
    auto doc = projmark::JsonDocument::parse(text, "fuzz.json");
    projmark::parseCoco(doc, "/nonexistent");
  });
  projmark::fuzz::fuzzInput("fuzz_coco", [&] {
    auto doc = projmark::JsonDocument::parse(text, "fuzz.json");
    projmark::parseDetections(doc, &truth());
  });
  return 0;
}
