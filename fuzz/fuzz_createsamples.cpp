// createsamples marker templates (-img): image bytes -> decodeTemplate
// (cv::imdecode as grey, image_pixels) -> the distortion of both modes that
// take a template: distortedSamples (-vec, on a background window) and
// testSamples (-bg -info, inscribed in a background image). The backgrounds
// are fixed; the input's length picks the template background grey and the
// inversion, so both sides of bgColor's transparency test are reached.
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/error.h"
#include "fuzz/fuzz_support.h"
#include "trainer/createsamples.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::vector<cv::Mat> backgrounds = [] {
    cv::Mat bg(48, 64, CV_8UC1);
    cv::randu(bg, 0, 256);
    return std::vector<cv::Mat>{bg};
  }();
  projmark::fuzz::fuzzInput("fuzz_createsamples", [&] {
    const cv::Mat marker =
        projmark::trainer::decodeTemplate(projmark::fuzz::asText(data, size), "marker.png");
    projmark::trainer::DistortParams p;
    p.bgColor = size % 2 ? 255 : 0;
    p.invert = size % 3 == 0 ? projmark::trainer::Invert::Random : projmark::trainer::Invert::No;
    try {
      projmark::trainer::distortedSamples(marker, p, backgrounds, 2, {24, 24}, int(size));
      projmark::trainer::distortedSamples(marker, p, {}, 1, {20, 12}, int(size));
      projmark::trainer::testSamples(marker, p, backgrounds, 1, {16, 16}, -1, int(size));
    } catch (const projmark::trainer::TemplateError& e) {
      // What projmark createsamples makes of it (cli_createsamples.cpp).
      projmark::throwInputError("marker.png", "", std::string("-img: ") + e.what());
    }
  });
  return 0;
}
