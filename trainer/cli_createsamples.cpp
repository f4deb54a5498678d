// `projmark createsamples`: opencv_createsamples' four modes with its flags and
// defaults (trainer/createsamples.h has the sample making):
//   -info F -vec V       crops of the boxes listed in an info.dat
//   -img M -vec V [-bg]  distorted copies of one marker template
//   -img M -bg B -info F test images with one distorted marker each + info list
//   -vec V -show [S]     a PNG mosaic of a .vec (the tool opens a window)
// -show in the first two modes also writes the mosaic of the written .vec.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/vec_file.h"
#include "trainer/createsamples.h"
#include "trainer/flags.h"

namespace projmark {

namespace {

namespace fs = std::filesystem;

cv::Mat readTemplate(const fs::path& file) {
  return trainer::decodeTemplate(readFile(file), file.string());
}

std::vector<cv::Mat> readBackgrounds(const fs::path& list) {
  std::vector<cv::Mat> out = readBackgroundImages(readBackgroundList(list), list);
  if (out.empty()) throwInputError(list.string(), "", "-bg: the list names no image");
  return out;
}

fs::path mosaicPath(const trainer::Flags& flags) {
  if (!flags.text("-o").empty()) return flags.text("-o");
  fs::path p = flags.text("-vec");
  return p.replace_extension(".png");
}

void writeMosaic(const std::vector<cv::Mat>& samples, const trainer::Flags& flags) {
  const fs::path out = mosaicPath(flags);
  std::vector<uchar> png;
  cv::imencode(".png", trainer::sampleMosaic(samples, flags.real("--show-scale")), png);
  writeFileAtomic(out, std::string(png.begin(), png.end()));
  std::cout << "wrote " << out.string() << " (" << samples.size() << " samples)" << std::endl;
}

void writeVec(const fs::path& path, const std::vector<cv::Mat>& samples, cv::Size size) {
  VecWriter out(path, size.width, size.height);
  for (const cv::Mat& s : samples) out.add(s);
  out.commit();
}

}  // namespace

int createSamplesCommand(int argc, char** argv) {
  using trainer::FlagType;
  trainer::Flags flags(
      argv[0],
      "Makes positive samples as opencv_createsamples does: -info F -vec V (crops of listed "
      "boxes), -img M -vec V [-bg B] (distorted copies of a marker), -img M -bg B -info F (test "
      "images + info list), -vec V -show (a PNG mosaic of a .vec).",
      {
          {"-info", FlagType::String, "",
           "info.dat: 'PATH N x y w h ...' per line (read with -vec, written with -img -bg)"},
          {"-img", FlagType::String, "", "marker template image (distortion modes)"},
          {"-vec", FlagType::String, "", "the .vec file (written, or read by -show alone)"},
          {"-bg", FlagType::String, "", "background image list (bg.txt)"},
          {"-num", FlagType::Int, "1000", "number of samples to write at most", 1, 1e9},
          {"-bgcolor", FlagType::Int, "0", "template background grey (transparent)", 0, 255},
          {"-bgthresh", FlagType::Int, "80",
           "template pixels within this of -bgcolor are transparent", 0, 255},
          {"-inv", FlagType::Switch, "", "invert the marker's grey levels"},
          {"-randinv", FlagType::Switch, "", "invert each sample with probability 1/2"},
          {"-maxidev", FlagType::Int, "40", "marker grey shifted by up to +-this", 0, 255},
          {"-maxxangle", FlagType::Double, "1.1", "rotation about x up to +-this (radians)", 0,
           3.2},
          {"-maxyangle", FlagType::Double, "1.1", "rotation about y up to +-this (radians)", 0,
           3.2},
          {"-maxzangle", FlagType::Double, "0.5", "in-plane rotation up to +-this (radians)", 0,
           3.2},
          {"-maxscale", FlagType::Double, "-1",
           "test images: marker size up to this x the window (-1: 0.7 x the first image over the "
           "window)",
           -1, 1e4},
          {"-show", FlagType::Switch, "",
           "write a PNG mosaic of the .vec (-o, default the .vec's name with .png); an optional "
           "number after it is the tile scale"},
          {"--show-scale", FlagType::Double, "4", "tile scale of the -show mosaic", 0.01, 64},
          {"--context", FlagType::Double, "1",
           "-img -vec: pad the template with -bgcolor to this x its size first, so that the "
           "marker fills 1/context of each sample (2: the rendered positives' 2:1 crops)",
           1, 16},
          {"-o", FlagType::String, "", "the -show mosaic's path"},
          {"-w", FlagType::Int, "24", "sample width", 1, 1024},
          {"-h", FlagType::Int, "24", "sample height", 1, 1024},
          {"-rngseed", FlagType::Int, "12345", "seed of cv::RNG (distortion modes)", -2147483648.0,
           2147483647.0},
      });
  // The tool's "-show [scale]": a number right after -show is its scale.
  std::vector<std::string> args(argv, argv + argc);
  for (std::size_t i = 1; i + 1 < args.size(); ++i)
    if (args[i] == "-show" && !args[i + 1].empty() && args[i + 1][0] != '-') {
      char* end = nullptr;
      std::strtod(args[i + 1].c_str(), &end);
      if (*end == '\0') args.insert(args.begin() + static_cast<long>(i) + 1, "--show-scale");
    }
  std::vector<char*> av;
  for (std::string& a : args) av.push_back(a.data());
  if (auto code = flags.parse(static_cast<int>(av.size()), av.data())) return *code;

  const cv::Size size(static_cast<int>(flags.integer("-w")), static_cast<int>(flags.integer("-h")));
  const int num = static_cast<int>(flags.integer("-num"));
  const bool hasInfo = !flags.text("-info").empty(), hasImg = !flags.text("-img").empty(),
             hasVec = !flags.text("-vec").empty(), hasBg = !flags.text("-bg").empty();
  if (flags.on("-inv") && flags.on("-randinv"))
    throw InputError("-inv, -randinv: give one of them, not both");
  trainer::DistortParams dp;
  dp.bgColor = static_cast<int>(flags.integer("-bgcolor"));
  dp.bgThresh = static_cast<int>(flags.integer("-bgthresh"));
  dp.invert = flags.on("-randinv") ? trainer::Invert::Random
              : flags.on("-inv")   ? trainer::Invert::Yes
                                   : trainer::Invert::No;
  dp.maxIntensityDev = static_cast<int>(flags.integer("-maxidev"));
  dp.maxXAngle = flags.real("-maxxangle");
  dp.maxYAngle = flags.real("-maxyangle");
  dp.maxZAngle = flags.real("-maxzangle");
  const int seed = static_cast<int>(flags.integer("-rngseed"));

  // The tool's order of modes.
  const double context = flags.real("--context");
  if (context != 1 && !(hasImg && hasVec))
    throw InputError("--context: only for -img -vec (distorted samples)");
  if (hasImg && hasVec) {
    const cv::Mat marker =
        trainer::padTemplate(readTemplate(flags.text("-img")), context, dp.bgColor);
    const std::vector<cv::Mat> bgs =
        hasBg ? readBackgrounds(flags.text("-bg")) : std::vector<cv::Mat>{};
    std::vector<cv::Mat> samples;
    try {
      samples = trainer::distortedSamples(marker, dp, bgs, num, size, seed);
    } catch (const trainer::TemplateError& e) {
      throwInputError(flags.text("-img"), "", std::string("-img: ") + e.what());
    } catch (const std::invalid_argument& e) {
      throwInputError(flags.text("-bg"), "", e.what());
    }
    writeVec(flags.text("-vec"), samples, size);
    std::cout << "Done. Created " << samples.size() << " samples in " << flags.text("-vec")
              << std::endl;
    if (flags.on("-show")) writeMosaic(samples, flags);
    return kExitOk;
  }
  if (hasImg && hasBg && hasInfo) {
    const cv::Mat marker = readTemplate(flags.text("-img"));
    const std::vector<cv::Mat> bgs = readBackgrounds(flags.text("-bg"));
    std::vector<trainer::TestSample> tests;
    try {
      tests = trainer::testSamples(marker, dp, bgs, num, size, flags.real("-maxscale"), seed);
    } catch (const trainer::TemplateError& e) {
      throwInputError(flags.text("-img"), "", std::string("-img: ") + e.what());
    } catch (const std::invalid_argument& e) {
      throwInputError(flags.text("-bg"), "", e.what());
    }
    const fs::path info = flags.text("-info");
    if (info.has_parent_path()) fs::create_directories(info.parent_path());
    std::string list;
    for (const trainer::TestSample& t : tests) {
      std::vector<uchar> jpg;
      cv::imencode(".jpg", t.image, jpg);
      writeFileAtomic(info.parent_path() / t.fileName(), std::string(jpg.begin(), jpg.end()));
      list += t.fileName() + " 1 " + std::to_string(t.box.x) + " " + std::to_string(t.box.y) + " " +
              std::to_string(t.box.width) + " " + std::to_string(t.box.height) + "\n";
    }
    writeFileAtomic(info, list);
    std::cout << "Done. Created " << tests.size() << " test images listed in " << info.string()
              << std::endl;
    return kExitOk;
  }
  if (hasInfo && hasVec) {
    const fs::path info = flags.text("-info");
    VecWriter out(flags.text("-vec"), size.width, size.height);
    std::vector<cv::Mat> written;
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
        cv::Mat sample = trainer::infoSample(img, b, size);
        out.add(sample);
        if (flags.on("-show")) written.push_back(sample);
      }
    }
    out.commit();
    std::cout << "Done. Created " << out.count() << " samples in " << flags.text("-vec")
              << std::endl;
    if (flags.on("-show")) writeMosaic(written, flags);
    return kExitOk;
  }
  if (hasVec && !hasImg && !hasInfo) {
    if (!flags.on("-show"))
      throw InputError("-vec alone: add -show to write a mosaic of its samples");
    const VecHeader h = readVecHeader(flags.text("-vec"));
    cv::Size s = size;
    if (h.vecSize != s.area()) {
      // The tool's guess when -w x -h does not match: the largest square side.
      const int gw = static_cast<int>(std::floor(std::sqrt(static_cast<float>(h.vecSize))));
      if (gw <= 0 || h.vecSize % gw != 0)
        throwInputError(flags.text("-vec"), "",
                        "vecSize " + std::to_string(h.vecSize) + " is not -w x -h (" +
                            std::to_string(s.area()) + ") and not w x h of a near-square window");
      s = cv::Size(gw, h.vecSize / gw);
      std::cerr << "warning: -w " << size.width << " -h " << size.height
                << " does not match the .vec's vecSize " << h.vecSize << "; using " << s.width
                << "x" << s.height << "\n";
    }
    writeMosaic(readVecFile(flags.text("-vec"), s.width, s.height, num), flags);
    return kExitOk;
  }
  throw InputError(
      "nothing to do: give -info F -vec V, -img M -vec V [-bg B], -img M -bg B -info F, or "
      "-vec V -show (see --help)");
}

}  // namespace projmark
