// opencv_createsamples' sample making, in our own code:
//
//  - info boxes: each box is resized to the window with INTER_AREA when it is
//    at least the window in both dimensions, INTER_LINEAR_EXACT otherwise
//    (so the .vec bytes equal the tool's);
//  - distortion: a marker template seen under a random 3D rotation, placed on
//    a background window (or on bgcolor), with an intensity deviation and an
//    optional inversion. Random numbers come from cv::RNG seeded with
//    -rngseed and are drawn in the tool's order (background pick, inversion,
//    rotation, distance, shift, scale, intensity), so a seed gives the same
//    rotations, backgrounds and intensities as the tool; the warp is
//    cv::warpPerspective, which may differ from the tool's own scanline warp
//    by a grey level at the marker's edge.
//
// DistortParams (the tool's flags and defaults):
//   name             type    unit     default  meaning
//   bgColor          int     DN       0        template background grey (-bgcolor)
//   bgThresh         int     DN       80       |pixel - bgColor| <= this is transparent
//   invert           enum    -        No       No | Yes (-inv) | Random (-randinv, 50 %)
//   maxIntensityDev  int     DN       40       marker grey shifted by U(-dev, dev)
//   maxXAngle        double  radians  1.1      rotation about x: U(-max, max)
//   maxYAngle        double  radians  1.1      about y: (max - |x angle|) * U(-1, 1)
//   maxZAngle        double  radians  0.5      about z (in-plane): U(-max, max)
// The rotated template is projected from a distance of (3 + U(-1, 1)) x its
// width.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

namespace projmark::trainer {

// The tool's interpolation for an info box of size `box` and window `window`.
int infoInterpolation(cv::Size box, cv::Size window);
cv::Mat infoSample(const cv::Mat& image, const cv::Rect& box, cv::Size window);

// A marker template (-img) from the bytes of its image file, decoded as grey
// by cv::imdecode (any format OpenCV reads). InputError naming `file` when the
// bytes do not decode; LimitError beyond image_pixels, checked before the
// distortion allocates its canvas of twice the template's size. The decoding
// itself is bounded by OpenCV's OPENCV_IO_MAX_IMAGE_PIXELS (2^30 px).
cv::Mat decodeTemplate(std::string_view bytes, const std::string& file);

enum class Invert { No, Yes, Random };

struct DistortParams {
  int bgColor = 0;
  int bgThresh = 80;
  Invert invert = Invert::No;
  int maxIntensityDev = 40;
  double maxXAngle = 1.1, maxYAngle = 1.1, maxZAngle = 0.5;
};

// A template the distortion cannot place: at a drawn rotation a corner
// passes behind the viewpoint, or the projected marker misses its canvas.
// The viewing distance follows the template's width (2 to 4 widths), so a
// template several times taller than wide, tilted about x, reaches it.
struct TemplateError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

class SampleDistorter {
 public:
  // `marker`: CV_8UC1 template. Its transparent pixels (within bgThresh of
  // bgColor) take the eroded or dilated neighbour value where that differs
  // from bgColor by more than bgThresh, so the blur of the mask edge blends
  // marker grey rather than background grey.
  SampleDistorter(const cv::Mat& marker, const DistortParams& params);
  // Draws one distortion from `rng` and blends it into `target` (CV_8UC1, any
  // size) in place. `inscribe`: fit the rotated marker's bounding box to the
  // target (test images) rather than the template's own box (.vec samples).
  // TemplateError when the draw cannot be placed (see there).
  void place(cv::Mat& target, cv::RNG& rng, bool inverse, bool inscribe) const;
  const DistortParams& params() const { return p_; }

 private:
  DistortParams p_;
  cv::Mat src_, mask_;
};

// The template centred on a canvas `context` times its size (rounded, at
// least its own), the margin bgColor: transparent to the distortion, so the
// samples show the marker at 1/context of the window with the background
// around it, as the rendered positives show it (their crop is
// primitive_to_background x the marker box). `context` 1: the template.
cv::Mat padTemplate(const cv::Mat& marker, double context, int bgColor);

// -img -vec: `count` window-sized samples. Backgrounds (CV_8UC1) are read as
// opencv_createsamples reads them (BackgroundWindowReader, Random order);
// none: the samples start as bgColor.
std::vector<cv::Mat> distortedSamples(const cv::Mat& marker, const DistortParams& params,
                                      const std::vector<cv::Mat>& backgrounds, int count,
                                      cv::Size window, int rngSeed);

// -img -bg -info: test images, one marker each, at most one per background
// image (count is capped at the list's length). `maxScale` < 0: 0.7 x the
// first image's size over the window, as the tool does. An image whose
// maxScale is below 1 is skipped.
struct TestSample {
  cv::Mat image;
  cv::Rect box;
  int number = 0;                // 1-based position in the run (the file name's first field)
  std::string fileName() const;  // NNNN_XXXX_YYYY_WWWW_HHHH.jpg as the tool names it
};
std::vector<TestSample> testSamples(const cv::Mat& marker, const DistortParams& params,
                                    const std::vector<cv::Mat>& backgrounds, int count,
                                    cv::Size window, double maxScale, int rngSeed);

// The samples tiled row-major in a near-square grid, each resized by `scale`
// (ceil(scale * side) pixels, INTER_LINEAR_EXACT as the tool's viewer does),
// one pixel of grey 128 between tiles.
cv::Mat sampleMosaic(const std::vector<cv::Mat>& samples, double scale);

}  // namespace projmark::trainer
