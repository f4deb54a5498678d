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

}  // namespace projmark
