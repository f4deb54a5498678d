#include "generator/labels.h"

#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "core/math.h"
#include "core/rng.h"

namespace projmark {
namespace {

// A synthetic frame: one square marker (id 0) of side 12 at (20, 20) in a
// 64 x 64 image, background DN 100, marker DN 2000, 12-bit sensor.
struct Synthetic {
  LabelInputs in;
  cv::Rect box{20, 20, 12, 12};
  Synthetic() {
    in.dn = cv::Mat(64, 64, CV_16UC1, cv::Scalar(100));
    in.radiance = cv::Mat(64, 64, CV_32FC1, cv::Scalar(0.01));
    in.projectorLight = cv::Mat(64, 64, CV_32FC1, cv::Scalar(0.0));
    in.markerId = cv::Mat(64, 64, CV_32SC1, cv::Scalar(-1));
    in.blackDn = 64;
    in.saturationDn = 3900;
    in.fillFactor = 1.0;
    in.markerId(box).setTo(0);
    in.dn(box).setTo(2000);
    in.projectorLight(box).setTo(1.0);
    in.radiance(box).setTo(1.01);
  }
  ExposureClass classify() const {
    auto labels = labelMarkers(in);
    EXPECT_EQ(labels.size(), 1u);
    return labels.empty() ? ExposureClass::Normal : labels[0].exposure;
  }
};

TEST(Labels, MarkerRegionsGiveTightBoxesPerId) {
  cv::Mat ids(40, 50, CV_32SC1, cv::Scalar(-1));
  ids(cv::Rect(3, 4, 5, 6)).setTo(7);
  ids(cv::Rect(30, 10, 2, 9)).setTo(2);
  ids.at<int>(20, 35) = 2;  // a stray pixel of marker 2 grows its box
  auto r = markerRegions(ids);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].id, 2);
  EXPECT_EQ(r[0].box, cv::Rect(30, 10, 6, 11));
  EXPECT_EQ(r[0].pixels, 19);
  EXPECT_EQ(r[1].id, 7);
  EXPECT_EQ(r[1].box, cv::Rect(3, 4, 5, 6));
  EXPECT_EQ(r[1].pixels, 30);
}

TEST(Labels, CleanMarkerIsNormal) {
  Synthetic s;
  auto labels = labelMarkers(s.in);
  ASSERT_EQ(labels.size(), 1u);
  EXPECT_EQ(labels[0].region.box, s.box);
  EXPECT_EQ(labels[0].exposure, ExposureClass::Normal);
  EXPECT_NEAR(labels[0].evidence.ringProjectorRatio, 0.0, 1e-9);
  EXPECT_GT(labels[0].evidence.signalFraction, 0.4);
}

TEST(Labels, ProjectorLightInTheRingIsOverexposed) {
  Synthetic s;
  // Stray/defocused projector light around the marker: a halo at 30% of the
  // marker's projector radiance, out to 6 px.
  cv::Rect halo(14, 14, 24, 24);
  cv::Mat ring = s.in.projectorLight(halo);
  ring.setTo(0.3);
  s.in.projectorLight(s.box).setTo(1.0);
  EXPECT_EQ(s.classify(), ExposureClass::Overexposed);
  // Just below the threshold: normal.
  Synthetic t;
  t.in.projectorLight(halo).setTo(0.1);
  t.in.projectorLight(t.box).setTo(1.0);
  EXPECT_EQ(t.classify(), ExposureClass::Normal);
}

TEST(Labels, SaturatedOrBloomedMarkerIsOverexposed) {
  Synthetic s;
  s.in.dn(s.box).setTo(4000);
  EXPECT_EQ(s.classify(), ExposureClass::Overexposed);
  Synthetic t;  // bloom: saturated pixels in the ring only
  t.in.dn(cv::Rect(14, 20, 3, 12)).setTo(4000);
  EXPECT_EQ(t.classify(), ExposureClass::Overexposed);
}

// The projector grid resolved by the camera: 4 camera pixels per panel pixel,
// fill factor 0.5 (lit square side 0.707), gap pixels darker than the core.
void paintGrid(Synthetic& s, double coreDn, double gapDn, double noiseDn) {
  s.in.fillFactor = 0.5;
  s.in.projectorPx = cv::Mat(64, 64, CV_32FC2, cv::Scalar(0, 0));
  Rng rng{42};
  const double side = std::sqrt(0.5);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      float u = 100.0f + 0.25f * x + 0.125f, v = 50.0f + 0.25f * y + 0.125f;
      s.in.projectorPx.at<cv::Vec2f>(y, x) = {u, v};
      if (!s.box.contains({x, y})) continue;
      double du = std::abs(u - std::floor(u) - 0.5), dv = std::abs(v - std::floor(v) - 0.5);
      bool lit = std::max(du, dv) < 0.5 * side;
      s.in.dn.at<std::uint16_t>(y, x) =
          static_cast<std::uint16_t>(std::lround((lit ? coreDn : gapDn) + noiseDn * rng.normal()));
    }
}

TEST(Labels, VisiblePixelGridIsUnderexposed) {
  Synthetic s;
  paintGrid(s, 600, 420, 10);
  auto labels = labelMarkers(s.in);
  ASSERT_EQ(labels.size(), 1u);
  EXPECT_EQ(labels[0].exposure, ExposureClass::Underexposed);
  EXPECT_GT(labels[0].evidence.gridZ, 4);
  EXPECT_NEAR(labels[0].evidence.gridContrast, (600.0 - 420.0) / (600.0 - 64.0), 0.08);
}

TEST(Labels, GridBuriedInNoiseOrAbsentIsNotUnderexposed) {
  Synthetic s;
  paintGrid(s, 1500, 1495, 30);  // 5 DN of grid under 30 DN of noise
  EXPECT_EQ(s.classify(), ExposureClass::Normal);
  Synthetic t;
  paintGrid(t, 1500, 1500, 10);
  t.in.fillFactor = 1.0;  // no grid at all
  EXPECT_EQ(t.classify(), ExposureClass::Normal);
}

TEST(Labels, DimMarkerIsUnderexposed) {
  Synthetic s;
  s.in.dn(s.box).setTo(200);  // (200 - 100) / (3900 - 64) < 5%
  EXPECT_EQ(s.classify(), ExposureClass::Underexposed);
}

TEST(Labels, BorderAndReflectionAreExcluded) {
  Synthetic s;
  s.in.markerId(cv::Rect(0, 40, 5, 5)).setTo(3);  // touches the left border
  s.in.dn(cv::Rect(0, 40, 5, 5)).setTo(2000);
  s.in.projectorLight(cv::Rect(0, 40, 5, 5)).setTo(1.0);
  auto labels = labelMarkers(s.in);
  ASSERT_EQ(labels.size(), 2u);
  EXPECT_EQ(labels[0].exposure, ExposureClass::Normal);
  EXPECT_EQ(labels[1].region.id, 3);
  EXPECT_TRUE(labels[1].evidence.touchesBorder);
  EXPECT_EQ(labels[1].exposure, ExposureClass::Excluded);

  Synthetic r;  // a lamp's highlight twice as bright as the projection on it
  r.in.radiance(r.box).setTo(3.0);
  EXPECT_EQ(r.classify(), ExposureClass::Excluded);
}

// A saturated marker whose surround is clipped too (an exposure several times
// the nominal on a lit part) has no contrast left: excluded. With the ring
// only partly saturated (a bloom halo) it stays overexposed, and so does a
// saturated marker on a saturated ring that still stands out.
TEST(Labels, MarkerClippedIntoItsSaturatedSurroundIsExcluded) {
  Synthetic s;
  s.in.dn.setTo(4000);  // marker and everything around it at the ADC's top
  auto labels = labelMarkers(s.in);
  ASSERT_EQ(labels.size(), 1u);
  EXPECT_EQ(labels[0].exposure, ExposureClass::Excluded);
  EXPECT_EQ(labels[0].evidence.saturatedRing, 1.0);
  EXPECT_LT(labels[0].evidence.signalFraction, 0.05);

  Synthetic halo;  // the marker saturated, a bloom over part of its ring only
  halo.in.dn(halo.box).setTo(4000);
  halo.in.dn(cv::Rect(14, 14, 24, 6)).setTo(4000);
  EXPECT_EQ(halo.classify(), ExposureClass::Overexposed);

  // The threshold: a ring at 3950 DN (saturated, 50 DN under the marker's
  // 4000) excluded; the same ring well below saturation makes the marker
  // stand out: overexposed.
  Synthetic near;
  near.in.dn.setTo(3950);
  near.in.dn(near.box).setTo(4000);
  EXPECT_EQ(near.classify(), ExposureClass::Excluded);
  Synthetic lit;
  lit.in.dn.setTo(3000);
  lit.in.dn(lit.box).setTo(4000);
  EXPECT_EQ(lit.classify(), ExposureClass::Overexposed);
}

TEST(Labels, PositiveCropIsCentredAtTheRatio) {
  EXPECT_EQ(positiveCropRect({20, 20, 10, 10}, 2.0, {100, 100}), cv::Rect(15, 15, 20, 20));
  EXPECT_EQ(positiveCropRect({20, 20, 10, 6}, 2.0, {100, 100}), cv::Rect(15, 13, 20, 20));
  EXPECT_EQ(positiveCropRect({0, 0, 10, 10}, 3.0, {100, 50}), cv::Rect(-25, -10, 60, 30));
}

// Decodes COCO's column-major 0/1 runs back into a mask (as eval/ does).
cv::Mat decodeRle(const std::vector<std::uint32_t>& counts, cv::Size size) {
  cv::Mat m = cv::Mat::zeros(size, CV_8U);
  std::uint64_t k = 0;
  for (std::size_t r = 0; r < counts.size(); ++r) {
    for (std::uint64_t i = 0; i < counts[r]; ++i, ++k)
      if (r % 2 == 1)
        m.at<std::uint8_t>(static_cast<int>(k % size.height), static_cast<int>(k / size.height)) =
            255;
  }
  return m;
}

TEST(Labels, MarkerRleIsTheAovMaskAndACircleFillsPiOverFourOfItsBox) {
  cv::Mat ids(90, 120, CV_32SC1, cv::Scalar(-1));
  cv::circle(ids, {40, 45}, 20, cv::Scalar(3), cv::FILLED);
  cv::rectangle(ids, cv::Rect(90, 10, 12, 30), cv::Scalar(5), cv::FILLED);
  ids.at<int>(0, 0) = 5;  // a run starting at pixel 0: the leading 0-run is empty
  for (const MarkerRegion& r : markerRegions(ids)) {
    std::vector<std::uint32_t> counts = markerRleCounts(ids, r.id);
    std::uint64_t total = 0;
    for (auto c : counts) total += c;
    EXPECT_EQ(total, static_cast<std::uint64_t>(ids.total()));
    cv::Mat mask = decodeRle(counts, ids.size());
    cv::Mat truth = ids == r.id;
    EXPECT_EQ(cv::countNonZero(mask != truth), 0) << "marker " << r.id;
    EXPECT_EQ(cv::countNonZero(mask), r.pixels);
    EXPECT_EQ(cv::boundingRect(mask), r.box);
    if (r.id == 5) {
      EXPECT_EQ(counts[0], 0u);
    }
    // A digital disc of radius 20 px: pi r^2 pixels in a (2r + 1)^2 box, ~pi/4.
    if (r.id == 3) {
      EXPECT_NEAR(double(r.pixels) / r.box.area(), kPi * 400 / (41.0 * 41.0), 0.01);
    }
  }
  // An absent id: one run of zeros over the whole image.
  EXPECT_EQ(markerRleCounts(ids, 9), std::vector<std::uint32_t>{90u * 120u});
}

}  // namespace
}  // namespace projmark
