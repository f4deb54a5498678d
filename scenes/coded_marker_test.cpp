#include "scenes/coded_marker.h"

#include <set>

#include <gtest/gtest.h>

namespace projmark {
namespace {

TEST(CodedMarker, IdsRoundTripAndAreRotationInvariant) {
  int n = codedMarkerIdCount();
  EXPECT_GT(n, 100);  // enough distinct IDs for a scene full of markers
  std::set<std::uint32_t> seen;
  for (int id = 0; id < n; ++id) {
    std::uint32_t code = codedMarkerCode(id);
    EXPECT_EQ(canonicalRotation(code), code);
    EXPECT_TRUE(seen.insert(code).second);
    for (int k = 0; k < kCodedMarkerBits; ++k) {
      std::uint32_t rotated =
          ((code << k) | (code >> (kCodedMarkerBits - k))) & ((1u << kCodedMarkerBits) - 1);
      ASSERT_EQ(codedMarkerIdFromCode(rotated), id) << id << " rotated by " << k;
    }
  }
  EXPECT_FALSE(codedMarkerIdFromCode(0).has_value());
  EXPECT_FALSE(codedMarkerIdFromCode((1u << kCodedMarkerBits) - 1).has_value());
  EXPECT_FALSE(codedMarkerIdFromCode(1u << kCodedMarkerBits).has_value());
  EXPECT_THROW(codedMarkerCode(n), std::out_of_range);
  EXPECT_THROW(codedMarkerCode(-1), std::out_of_range);
}

TEST(CodedMarker, GeometryOfDotGapAndRing) {
  std::uint32_t code = 0b000000000001;  // only sector 0 (angles 0..30 deg) lit
  EXPECT_TRUE(codedMarkerInside(code, 0, 0));
  EXPECT_TRUE(codedMarkerInside(code, 0.3, 0));
  EXPECT_FALSE(codedMarkerInside(code, 0.5, 0));  // gap
  // Sector 0 is just above the +x axis in a y-down image (counter-clockwise).
  EXPECT_TRUE(codedMarkerInside(code, 0.8, -0.1));
  EXPECT_FALSE(codedMarkerInside(code, 0.8, 0.1));
  EXPECT_FALSE(codedMarkerInside(code, 1.01, -0.05));
}

}  // namespace
}  // namespace projmark
