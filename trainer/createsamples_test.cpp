// opencv_createsamples' modes: the -info bytes against cv::resize with the
// tool's interpolations, the distortion mode's draws, placement, inversion
// and intensity statistics on the marker templates in assets/markers/, and
// the -show mosaic.
#include "trainer/createsamples.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/limits.h"
#include "core/vec_file.h"
#include "trainer/background_reader.h"

namespace projmark {
int createSamplesCommand(int argc, char** argv);
}

namespace projmark::trainer {
namespace {

namespace fs = std::filesystem;

const fs::path kOut = fs::path(PROJMARK_TEST_OUTPUT_DIR) / "createsamples";
const fs::path kMarkers = fs::path(PROJMARK_SOURCE_DIR) / "assets" / "markers";

int run(std::vector<std::string> args) {
  args.insert(args.begin(), "createsamples");
  std::vector<char*> av;
  for (std::string& a : args) av.push_back(a.data());
  return createSamplesCommand(static_cast<int>(av.size()), av.data());
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The .vec bytes of `samples` as the format defines them, written here by hand.
std::string vecBytes(const std::vector<cv::Mat>& samples, cv::Size win) {
  std::string b;
  auto i32 = [&](int v) {
    for (int k = 0; k < 4; ++k) b.push_back(static_cast<char>((v >> (8 * k)) & 0xFF));
  };
  i32(static_cast<int>(samples.size()));
  i32(win.area());
  i32(0);
  for (const cv::Mat& s : samples) {
    b.push_back('\0');
    for (int r = 0; r < s.rows; ++r)
      for (int c = 0; c < s.cols; ++c) {
        b.push_back(static_cast<char>(s.at<uchar>(r, c)));
        b.push_back('\0');
      }
  }
  return b;
}

// A textured image: smooth gradients plus a hash pattern, so that every
// interpolation gives different bytes.
cv::Mat texture(cv::Size size) {
  cv::Mat img(size, CV_8UC1);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      img.at<uchar>(y, x) = static_cast<uchar>((x * 7 + y * 3 + ((x * 31) ^ (y * 17)) % 90) % 256);
  return img;
}

TEST(CreateSamplesInfo, WritesTheToolsBytesForLargerSmallerAndMixedBoxes) {
  const fs::path dir = kOut / "info";
  fs::create_directories(dir);
  const cv::Mat img = texture({160, 120});
  cv::imwrite((dir / "scene.png").string(), img);
  const cv::Size win(24, 20);
  // Each box with the interpolation the tool uses for it, chosen by hand.
  struct Box {
    cv::Rect r;
    int interp;
  };
  const std::vector<Box> boxes = {
      {{3, 4, 61, 47}, cv::INTER_AREA},            // larger in both
      {{70, 10, 24, 20}, cv::INTER_AREA},          // exactly the window
      {{100, 60, 13, 9}, cv::INTER_LINEAR_EXACT},  // smaller in both
      {{10, 70, 50, 14}, cv::INTER_LINEAR_EXACT},  // wider, not as tall
      {{120, 5, 17, 33}, cv::INTER_LINEAR_EXACT},  // taller, not as wide
      {{64, 64, 30, 19}, cv::INTER_LINEAR_EXACT},  // one row short
  };
  std::ofstream((dir / "info.dat").string()) << "scene.png " << boxes.size() << [&] {
    std::string s;
    for (const Box& b : boxes)
      s += " " + std::to_string(b.r.x) + " " + std::to_string(b.r.y) + " " +
           std::to_string(b.r.width) + " " + std::to_string(b.r.height);
    return s;
  }() << "\n";
  ASSERT_EQ(run({"-info", (dir / "info.dat").string(), "-vec", (dir / "out.vec").string(), "-num",
                 "6", "-w", "24", "-h", "20"}),
            0);
  std::vector<cv::Mat> expect, bilinear;
  for (const Box& b : boxes) {
    cv::Mat e, l;
    cv::resize(img(b.r), e, win, 0, 0, b.interp);
    cv::resize(img(b.r), l, win, 0, 0, cv::INTER_LINEAR);
    expect.push_back(e);
    bilinear.push_back(l);
  }
  const std::string got = slurp(dir / "out.vec");
  EXPECT_EQ(got, vecBytes(expect, win));
  // The case is sharp: plain bilinear resizing gives other bytes.
  EXPECT_NE(vecBytes(bilinear, win), vecBytes(expect, win));
  // -num stops early, in file order.
  ASSERT_EQ(run({"-info", (dir / "info.dat").string(), "-vec", (dir / "three.vec").string(), "-num",
                 "3", "-w", "24", "-h", "20"}),
            0);
  EXPECT_EQ(slurp(dir / "three.vec"), vecBytes({expect[0], expect[1], expect[2]}, win));
}

cv::Mat marker(const char* name) {
  cv::Mat m = cv::imread((kMarkers / name).string(), cv::IMREAD_GRAYSCALE);
  EXPECT_FALSE(m.empty()) << name;
  return m;
}

TEST(CreateSamplesDistort, SameSeedSameBytesOtherSeedOtherBytes) {
  const cv::Mat m = marker("coded_0.png");
  DistortParams p;
  auto a = distortedSamples(m, p, {}, 20, {24, 24}, 7);
  auto b = distortedSamples(m, p, {}, 20, {24, 24}, 7);
  auto c = distortedSamples(m, p, {}, 20, {24, 24}, 8);
  ASSERT_EQ(a.size(), 20u);
  int diff = 0;
  for (int i = 0; i < 20; ++i) {
    EXPECT_EQ(cv::norm(a[i], b[i], cv::NORM_INF), 0) << i;
    diff += cv::norm(a[i], c[i], cv::NORM_INF) > 0;
  }
  EXPECT_GE(diff, 18);
}

// With every distortion off the sample is the template resized to the
// window (the mask's 3x3 blur only touches the edge).
TEST(CreateSamplesDistort, NoDistortionIsTheTemplateResized) {
  const cv::Mat m = marker("square.png");
  DistortParams p;
  p.maxXAngle = p.maxYAngle = p.maxZAngle = 0;
  p.maxIntensityDev = 0;
  const auto s = distortedSamples(m, p, {}, 3, {32, 32}, 1);
  cv::Mat expect;
  cv::resize(m, expect, {32, 32}, 0, 0, cv::INTER_AREA);
  for (const cv::Mat& x : s) {
    cv::Mat d;
    cv::absdiff(x, expect, d);
    EXPECT_LT(cv::mean(d)[0], 6.0);
  }
}

// The draws of one sample in the tool's order, made here with cv::RNG: the
// in-plane angle decides the orientation of a long bar template.
TEST(CreateSamplesDistort, InPlaneRotationFollowsTheToolsDraws) {
  cv::Mat bar(60, 60, CV_8UC1, cv::Scalar(0));
  cv::rectangle(bar, cv::Rect(5, 25, 50, 10), cv::Scalar(255), cv::FILLED);
  DistortParams p;
  p.maxXAngle = p.maxYAngle = 0;
  p.maxZAngle = 0.7;
  p.maxIntensityDev = 0;
  const int n = 40;
  const auto s = distortedSamples(bar, p, {}, n, {60, 60}, 99);
  cv::RNG rng(99);
  int checked = 0;
  for (int i = 0; i < n; ++i) {
    rng.uniform(-0.0, 0.0);  // x angle
    rng.uniform(-1.0, 1.0);  // y factor
    const double az = rng.uniform(-0.7, 0.7);
    rng.uniform(-1.0, 1.0);  // distance
    for (int k = 0; k < 3; ++k) rng.uniform(0., 0.);
    // -maxidev 0 draws nothing (cv::RNG::uniform(0, 0) returns 0 unsampled).
    const cv::Moments mo = cv::moments(s[i], false);
    const double theta = 0.5 * std::atan2(2 * mo.mu11, mo.mu20 - mo.mu02);
    // Image y points down: a rotation by +az about z turns the bar by +az.
    EXPECT_NEAR(theta, az, 0.06) << i;
    checked += std::abs(az) > 0.3;
  }
  EXPECT_GT(checked, 5);  // the case spans large angles
}

TEST(CreateSamplesDistort, IntensityDeviationAndInversionStatistics) {
  cv::Mat flat(40, 40, CV_8UC1, cv::Scalar(0));
  cv::rectangle(flat, cv::Rect(8, 8, 24, 24), cv::Scalar(150), cv::FILLED);
  DistortParams p;
  p.maxXAngle = p.maxYAngle = p.maxZAngle = 0;
  p.maxIntensityDev = 40;
  const int n = 400;
  auto centre = [](const cv::Mat& s) { return static_cast<int>(s.at<uchar>(20, 20)); };
  const auto plain = distortedSamples(flat, p, {}, n, {40, 40}, 3);
  int lo = 255, hi = 0;
  double sum = 0;
  for (const cv::Mat& s : plain) {
    lo = std::min(lo, centre(s));
    hi = std::max(hi, centre(s));
    sum += centre(s);
  }
  EXPECT_GE(lo, 110);
  EXPECT_LE(hi, 190);
  EXPECT_LE(lo, 115);  // U(-40, 40) reaches both ends in 400 draws
  EXPECT_GE(hi, 185);
  EXPECT_NEAR(sum / n, 150, 5);
  p.invert = Invert::Yes;
  for (const cv::Mat& s : distortedSamples(flat, p, {}, 50, {40, 40}, 3)) {
    EXPECT_GE(centre(s), 255 - 190);
    EXPECT_LE(centre(s), 255 - 110);
  }
  p.invert = Invert::Random;
  int inverted = 0;
  for (const cv::Mat& s : distortedSamples(flat, p, {}, n, {40, 40}, 4))
    inverted += centre(s) < 128;
  EXPECT_NEAR(inverted / double(n), 0.5, 0.08);
}

TEST(CreateSamplesDistort, PlacesTheMarkerOnBackgroundWindows) {
  // Backgrounds of distinct flat greys: the sample's corner shows its image.
  std::vector<cv::Mat> bgs;
  for (int g : {60, 90, 120}) bgs.emplace_back(100, 80, CV_8UC1, cv::Scalar(g));
  const cv::Mat m = marker("circle.png");
  DistortParams p;
  const auto s = distortedSamples(m, p, bgs, 300, {24, 24}, 5);
  std::set<int> seen;
  for (const cv::Mat& x : s) {
    const int corner = x.at<uchar>(0, 0);
    EXPECT_TRUE(corner == 60 || corner == 90 || corner == 120) << corner;
    seen.insert(corner);
    EXPECT_GT(cv::mean(x(cv::Rect(9, 9, 6, 6)))[0], corner + 20);  // the bright disc on it
  }
  EXPECT_EQ(seen.size(), 3u);
}

TEST(CreateSamplesDistort, AContextMarginShowsTheBackgroundAroundTheMarker) {
  const cv::Mat m = marker("square.png");
  const cv::Mat padded = padTemplate(m, 2, 0);
  ASSERT_EQ(padded.size(), cv::Size(2 * m.cols, 2 * m.rows));
  EXPECT_EQ(cv::norm(padded(cv::Rect(m.cols / 2, m.rows / 2, m.cols, m.rows)), m, cv::NORM_INF), 0);
  EXPECT_EQ(cv::countNonZero(padded), cv::countNonZero(m));  // the margin is bgcolor
  EXPECT_EQ(padTemplate(m, 1, 0).data, m.data);
  // Undistorted samples on a flat grey: the square covers the middle half of
  // the window, the grey shows around it.
  std::vector<cv::Mat> bgs = {cv::Mat(100, 80, CV_8UC1, cv::Scalar(70))};
  DistortParams p;
  p.maxXAngle = p.maxYAngle = p.maxZAngle = 0;
  p.maxIntensityDev = 0;
  for (const cv::Mat& x : distortedSamples(padded, p, bgs, 5, {24, 24}, 3)) {
    EXPECT_NEAR(cv::mean(x(cv::Rect(8, 8, 8, 8)))[0], 255, 8);
    for (const cv::Rect band : {cv::Rect(0, 0, 24, 4), cv::Rect(0, 20, 24, 4),
                                cv::Rect(0, 0, 4, 24), cv::Rect(20, 0, 4, 24)})
      EXPECT_NEAR(cv::mean(x(band))[0], 70, 3);
    // A sample the detector's variance check keeps (std > 10), unlike a
    // square that fills the window.
    cv::Scalar mean, sd;
    cv::meanStdDev(x, mean, sd);
    EXPECT_GT(sd[0], 50);
  }
  // From the command line; and only for -img -vec.
  fs::create_directories(kOut);
  EXPECT_EQ(
      run({"-img", (kMarkers / "square.png").string(), "-vec", (kOut / "context.vec").string(),
           "-num", "3", "--context", "2", "-maxxangle", "0", "-maxyangle", "0", "-maxzangle", "0"}),
      0);
  EXPECT_THROW(run({"-vec", (kOut / "context.vec").string(), "-show", "--context", "2"}),
               InputError);
}

TEST(CreateSamplesTemplate, DecodesGreyAndRefusesBadBytesAndLargeTemplates) {
  cv::Mat rgb(6, 9, CV_8UC3, cv::Scalar(10, 20, 30));
  std::vector<uchar> png;
  ASSERT_TRUE(cv::imencode(".png", rgb, png));
  const std::string bytes(png.begin(), png.end());
  const cv::Mat grey = decodeTemplate(bytes, "m.png");
  EXPECT_EQ(grey.type(), CV_8UC1);
  EXPECT_EQ(grey.size(), cv::Size(9, 6));
  for (const std::string& bad : {std::string(), std::string("not an image"), bytes.substr(0, 20)})
    try {
      decodeTemplate(bad, "m.png");
      ADD_FAILURE() << "decoded " << bad.size() << " bad bytes";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("m.png"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("-img"), std::string::npos) << e.what();
    }
  // A chunk declaring more than the file holds is refused before libpng
  // allocates it (core/png_chunks.h): here 1426063455 bytes, as the fuzz
  // finding fuzz/regressions/createsamples/text_chunk_declaring_1_4_gb.png.
  const std::string huge =
      bytes.substr(0, 33) + std::string("\x55\x00\x00\x5f", 4) + "tEXt" + "Exif" + bytes.substr(33);
  try {
    decodeTemplate(huge, "m.png");
    ADD_FAILURE() << "decoded a PNG whose text chunk declares 1.4 GB";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("m.png"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("-img: PNG chunk 'tEXt' at byte 33 declares 1426063455"),
              std::string::npos)
        << e.what();
  }
  setLimitOverride(Limit::ImagePixels, 53);
  EXPECT_THROW(decodeTemplate(bytes, "m.png"), LimitError);
  setLimitOverride(Limit::ImagePixels, 54);
  EXPECT_EQ(decodeTemplate(bytes, "m.png").total(), 54u);
  setLimitOverride(Limit::ImagePixels, -1);
}

TEST(BackgroundReader, TraincascadeOrderLevelsAndGrid) {
  const std::vector<cv::Mat> imgs = {texture({100, 60}), texture({50, 50})};
  BackgroundWindowReader r(imgs, {20, 20}, BackgroundWindowReader::Order::Sequential);
  // Image 0: scale0 = max(20/100, 20/60) = 1/3 -> 33x20; windows x = 0, 10 (10 + 30 >= 33 stops).
  cv::Mat w;
  std::vector<std::pair<int, cv::Size>> seen;
  for (int k = 0; k < 60 && r.next(w); ++k) seen.push_back({r.image(), r.levelSize()});
  ASSERT_GE(seen.size(), 10u);
  EXPECT_EQ(seen[0], std::make_pair(0, cv::Size(33, 20)));
  EXPECT_EQ(seen[1], std::make_pair(0, cv::Size(33, 20)));
  // Level 1: scale 0.4714 -> (int)(47.14) x (int)(28.28) = 47 x 28: x 0, 10, 20; y 0 only.
  EXPECT_EQ(seen[2], std::make_pair(0, cv::Size(47, 28)));
  EXPECT_EQ(seen[4], std::make_pair(0, cv::Size(47, 28)));
  // windowsInImage counts one image's pass: 2 + 3 windows on levels 0 and 1, ...
  int pass0 = 0;
  while (pass0 < static_cast<int>(seen.size()) && seen[pass0].first == 0) ++pass0;
  EXPECT_EQ(BackgroundWindowReader::windowsInImage({100, 60}, {20, 20}, {0, 0}),
            static_cast<std::uint64_t>(pass0));
  // The window cut at level 0, x = 10 is the INTER_LINEAR_EXACT level's pixels.
  BackgroundWindowReader r2(imgs, {20, 20}, BackgroundWindowReader::Order::Sequential);
  r2.next(w);
  r2.next(w);
  cv::Mat level;
  cv::resize(imgs[0], level, {33, 20}, 0, 0, cv::INTER_LINEAR_EXACT);
  EXPECT_EQ(cv::norm(w, level(cv::Rect(10, 0, 20, 20)), cv::NORM_INF), 0);
}

TEST(CreateSamplesCli, ShowWritesAMosaicAndBadInputExitsTwo) {
  const fs::path dir = kOut / "show";
  fs::create_directories(dir);
  const std::string img = (kMarkers / "cross.png").string();
  ASSERT_EQ(run({"-img", img, "-vec", (dir / "x.vec").string(), "-num", "10", "-w", "20", "-h",
                 "20", "-rngseed", "3"}),
            0);
  const auto samples = readVecFile(dir / "x.vec", 20, 20);
  ASSERT_EQ(samples.size(), 10u);
  ASSERT_EQ(run({"-vec", (dir / "x.vec").string(), "-show", "2", "-w", "20", "-h", "20", "-o",
                 (dir / "m.png").string()}),
            0);
  const cv::Mat mosaic = cv::imread((dir / "m.png").string(), cv::IMREAD_GRAYSCALE);
  // 10 samples: 4 columns x 3 rows of 40 px tiles with 1 px gaps.
  ASSERT_EQ(mosaic.size(), cv::Size(4 * 41 - 1, 3 * 41 - 1));
  cv::Mat tile;
  cv::resize(samples[5], tile, {40, 40}, 0, 0, cv::INTER_LINEAR_EXACT);
  EXPECT_EQ(cv::norm(mosaic(cv::Rect(41, 41, 40, 40)), tile, cv::NORM_INF), 0);
  EXPECT_EQ(mosaic.at<uchar>(0, 40), 128);
  // Default path: beside the .vec.
  ASSERT_EQ(run({"-vec", (dir / "x.vec").string(), "-show", "-w", "20", "-h", "20"}), 0);
  EXPECT_TRUE(fs::exists(dir / "x.png"));
  auto code = [&](std::vector<std::string> a) {
    try {
      return run(std::move(a));
    } catch (const InputError&) {
      return kExitBadInput;
    }
  };
  EXPECT_EQ(code({"-img", img, "-vec", (dir / "y.vec").string(), "-inv", "-randinv"}), 2);
  EXPECT_EQ(code({"-vec", (dir / "x.vec").string()}), 2);
  EXPECT_EQ(code({"-img", img}), 2);
  EXPECT_EQ(code({"-img", img, "-vec", (dir / "y.vec").string(), "-maxidev", "300"}), 2);
  EXPECT_EQ(code({"-img", (dir / "missing.png").string(), "-vec", (dir / "y.vec").string()}), 2);
  EXPECT_EQ(code({"-bogus"}), 2);
  // A template 10 times taller than wide, tilted about x by up to 1.5 rad:
  // some draw passes behind the viewpoint; refused naming -img.
  const fs::path tall = dir / "tall.png";
  cv::Mat t(60, 6, CV_8UC1, cv::Scalar(0));
  t(cv::Rect(1, 1, 4, 58)).setTo(255);
  ASSERT_TRUE(cv::imwrite(tall.string(), t));
  try {
    run({"-img", tall.string(), "-vec", (dir / "t.vec").string(), "-num", "50", "-maxxangle", "1.5",
         "-w", "20", "-h", "20"});
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(tall.string() + ": -img: the 6x60 template passes behind the viewpoint"),
              std::string::npos)
        << m;
  }
}

TEST(CreateSamplesCli, TestImagesAndTheirInfoList) {
  const fs::path dir = kOut / "tests";
  fs::remove_all(dir);
  fs::create_directories(dir / "bg");
  std::vector<fs::path> list;
  for (int k = 0; k < 5; ++k) {
    fs::path f = dir / "bg" / ("b" + std::to_string(k) + ".png");
    cv::imwrite(f.string(), cv::Mat(120, 160, CV_8UC1, cv::Scalar(40 + 10 * k)));
    list.push_back(f);
  }
  writeBackgroundList(dir / "bg.txt", list);
  ASSERT_EQ(run({"-img", (kMarkers / "square.png").string(), "-bg", (dir / "bg.txt").string(),
                 "-info", (dir / "out" / "info.dat").string(), "-num", "8", "-w", "24", "-h", "24",
                 "-maxscale", "3"}),
            0);
  const auto info = readInfoFile(dir / "out" / "info.dat");
  ASSERT_EQ(info.size(), 5u);  // capped at the number of backgrounds
  for (const InfoEntry& e : info) {
    ASSERT_EQ(e.boxes.size(), 1u);
    const cv::Rect b = e.boxes[0];
    EXPECT_GE(b.width, 24);
    EXPECT_LE(b.width, 72);
    EXPECT_EQ(b.width, b.height);
    cv::Mat img = cv::imread(e.image.string(), cv::IMREAD_GRAYSCALE);
    ASSERT_EQ(img.size(), cv::Size(160, 120));
    // The bright square sits inside its box, the rest is background grey.
    EXPECT_GT(cv::mean(img(b))[0], cv::mean(img(cv::Rect(0, 0, 5, 5)))[0] + 30);
  }
}

}  // namespace
}  // namespace projmark::trainer
