// `projmark createsamples -info info.dat -vec out.vec -num N -w W -h H`: the
// info-file mode of opencv_createsamples. Each box of each listed image
// (read as greyscale) is cut out and resized to W x H with bilinear
// interpolation, in file order, until N samples are written.
#include <iostream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/vec_file.h"
#include "trainer/flags.h"

namespace projmark {

int createSamplesCommand(int argc, char** argv) {
  using trainer::FlagType;
  trainer::Flags flags(
      argv[0], "Writes a .vec of marker crops from an info.dat list (opencv_createsamples -info).",
      {
          {"-info", FlagType::String, "", "info.dat: 'PATH N x y w h ...' per line (required)"},
          {"-vec", FlagType::String, "", "output .vec file (required)"},
          {"-num", FlagType::Int, "1000", "number of samples to write at most", 1, 1e9},
          {"-w", FlagType::Int, "24", "sample width", 1, 1024},
          {"-h", FlagType::Int, "24", "sample height", 1, 1024},
      });
  if (auto code = flags.parse(argc, argv)) return *code;
  if (flags.text("-info").empty()) throw InputError("-info: the info file is required");
  if (flags.text("-vec").empty()) throw InputError("-vec: the output file is required");
  const std::filesystem::path info = flags.text("-info");
  const int num = static_cast<int>(flags.integer("-num"));
  const cv::Size size(static_cast<int>(flags.integer("-w")), static_cast<int>(flags.integer("-h")));
  VecWriter out(flags.text("-vec"), size.width, size.height);
  for (const InfoEntry& e : readInfoFile(info)) {
    if (out.count() >= num) break;
    cv::Mat img = cv::imread(e.image.string(), cv::IMREAD_GRAYSCALE);
    if (img.empty())
      throwInputError(info.string(), "", "cannot read image '" + e.image.string() + "'");
    for (const cv::Rect& b : e.boxes) {
      if (out.count() >= num) break;
      if ((b & cv::Rect(0, 0, img.cols, img.rows)) != b)
        throwInputError(info.string(), e.image.string(),
                        "box " + std::to_string(b.x) + " " + std::to_string(b.y) + " " +
                            std::to_string(b.width) + " " + std::to_string(b.height) +
                            " lies outside the " + std::to_string(img.cols) + "x" +
                            std::to_string(img.rows) + " image");
      cv::Mat sample;
      cv::resize(img(b), sample, size, 0, 0, cv::INTER_LINEAR);
      out.add(sample);
    }
  }
  out.commit();
  std::cout << "Done. Created " << out.count() << " samples in " << flags.text("-vec") << std::endl;
  return kExitOk;
}

}  // namespace projmark
