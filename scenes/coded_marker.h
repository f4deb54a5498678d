// Circular coded markers: a centre dot and a ring of code sectors carrying an
// ID, like the ring-coded targets of close-range photogrammetry.
//
// Geometry (R = outer radius = size_px / 2, angles counter-clockwise in the
// panel image, from +x):
//
// | element     | radius range       | meaning                                   |
// |-------------|--------------------|-------------------------------------------|
// | centre dot  | [0, R/3]           | always lit; the decoder fits its ellipse  |
// | gap         | (R/3, 2R/3)        | always dark                               |
// | code ring   | [2R/3, R]          | kCodedMarkerBits sectors of 360/bits deg; |
// |             |                    | sector k lit iff bit k of the code is 1   |
//
// Encoding: a code is a cyclic word of kCodedMarkerBits = 12 bits. Rotating
// the marker rotates the word, so an ID names a necklace (the class of a word
// under cyclic shifts), represented by its smallest rotation. The all-dark
// and all-lit rings are excluded (they read as a plain dot or a ring); so are
// words with a lit or dark run longer than kCodedMarkerMaxRun sectors, which
// would leave long featureless arcs for the phase search. IDs number the
// remaining necklaces in increasing order of their smallest rotation.
#pragma once

#include <cstdint>
#include <optional>

#include <opencv2/core.hpp>

namespace projmark {

inline constexpr int kCodedMarkerBits = 12;
inline constexpr int kCodedMarkerMaxRun = 6;
inline constexpr double kCodedDotRadius = 1.0 / 3.0;  // x outer radius
inline constexpr double kCodedRingInner = 2.0 / 3.0;  // x outer radius

// Number of valid IDs: 0 .. codedMarkerIdCount() - 1.
int codedMarkerIdCount();

// The canonical (smallest-rotation) code word of `id`; throws
// std::out_of_range for an invalid id.
std::uint32_t codedMarkerCode(int id);

// The ID of any rotation of a valid code word; nullopt if the word (of
// kCodedMarkerBits bits) is no valid code.
std::optional<int> codedMarkerIdFromCode(std::uint32_t code);

// Smallest cyclic rotation of a kCodedMarkerBits-bit word.
std::uint32_t canonicalRotation(std::uint32_t code);

// Coverage (0 or 1) of coded marker `code` (a code word, not an ID) at a
// point given in units of the outer radius relative to the centre (x right,
// y down).
bool codedMarkerInside(std::uint32_t code, double x, double y);
// The ring sector index (0 .. kCodedMarkerBits - 1) of the direction (x, y).
int codedMarkerSector(double x, double y);

// Reads the ID of a coded marker from a grey image (any depth, one channel,
// bright marker on a darker background) seen through blur, noise and
// perspective:
// 1. Otsu threshold of a mildly smoothed window around `approxCenter`
//    (radius 1.6 x approxRadiusPx);
// 2. the connected component nearest the centre is the dot; the ellipse of its
//    second moments is the image of the dot circle (semi-axes 2 sqrt(eigen-
//    values) for a filled ellipse), which fixes the affine map circle -> image
//    up to a rotation;
// 3. the ring is sampled on the concentric ellipses at 2.25, 2.5 and 2.75 dot
//    radii (the ring spans 2..3), 32 samples per sector;
// 4. the sector phase that maximises the contrast of the sector centres
//    against the dot/gap mid level gives the bits; the necklace gives the ID.
// nullopt when no dot is found, the contrast between dot and gap is too low,
// or the word is no valid code. The marker must be seen unmirrored (camera
// and projector on the same side of the surface).
struct CodedMarkerReading {
  int id = -1;
  std::uint32_t code = 0;  // as read, in image orientation
  cv::Point2d center;      // dot ellipse centre, image px (OpenCV convention)
  cv::Size2d dotAxes;      // semi-axes of the dot ellipse, px
  double contrast = 0;     // (dot level - gap level) / dot level
};
std::optional<CodedMarkerReading> readCodedMarker(const cv::Mat& greyImage,
                                                  cv::Point2d approxCenter, double approxRadiusPx);
std::optional<int> decodeCodedMarker(const cv::Mat& greyImage, cv::Point2d approxCenter,
                                     double approxRadiusPx);

}  // namespace projmark
