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

// ---- decoder on synthetic views ----
#include <cmath>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/rng.h"
#include "scenes/marker.h"

namespace projmark {
namespace {

struct View {
  int id = 0;
  double diameterPx = 40;  // image size of the marker at the centre (frontal scale)
  double tiltDeg = 0;      // rotation of the marker plane about an in-plane axis
  double tiltAxisDeg = 0;  // direction of that axis in the plane
  double rollDeg = 0;      // rotation of the marker in its plane
  double blurSigmaPx = 0.7;
  double noiseSigma = 0.02;  // on levels 0.1 (background) .. 0.8 (lit)
  std::uint64_t seed = 1;
};

// Renders a coded marker as a camera would see it: a pinhole camera at a
// distance of 4 marker diameters looks at the tilted marker plane (real
// perspective, not just an affine squeeze), then optical blur and Gaussian
// noise. Returns the image; the marker centre lands at `centre`.
cv::Mat renderView(const View& v, cv::Point2d& centre) {
  MarkerSpec m;
  m.shape = MarkerShape::Coded;
  m.codeId = v.id;
  m.rotationDeg = v.rollDeg;
  double srcScale = 4.0;  // source raster pixels per image pixel
  m.sizePx = v.diameterPx * srcScale;
  cv::Mat src = rasterizeMarker(m);
  // Pre-filter the source to the image's sampling rate (area-like resampling).
  cv::GaussianBlur(src, src, cv::Size(0, 0), 0.5 * srcScale);
  int n = src.cols;
  int size = static_cast<int>(v.diameterPx * 2.2) + 20;
  Rng rng{v.seed, 99};
  centre = {0.5 * size + rng.uniform(-0.5, 0.5), 0.5 * size + rng.uniform(-0.5, 0.5)};
  // Plane point (X, Y) in source pixels (centre at 0) -> camera.
  double D = 4 * m.sizePx;  // distance in source-pixel units
  double f = D / srcScale;  // image px per source px at the centre = 1/srcScale
  double t = v.tiltDeg * CV_PI / 180, ax = v.tiltAxisDeg * CV_PI / 180;
  cv::Vec3d axis(std::cos(ax), std::sin(ax), 0);
  // Rodrigues: R = I cos t + sin t [a]x + (1 - cos t) a a^T.
  cv::Matx33d ax3(0, -axis[2], axis[1], axis[2], 0, -axis[0], -axis[1], axis[0], 0);
  cv::Matx33d R =
      cv::Matx33d::eye() * std::cos(t) + ax3 * std::sin(t) + (axis * axis.t()) * (1 - std::cos(t));
  cv::Matx33d K(f, 0, centre.x, 0, f, centre.y, 0, 0, 1);
  // Columns r1, r2, t of [R | t] for plane points; plus the source offset.
  cv::Matx33d Rt(R(0, 0), R(0, 1), 0, R(1, 0), R(1, 1), 0, R(2, 0), R(2, 1), D);
  cv::Matx33d S(1, 0, -0.5 * n + 0.5, 0, 1, -0.5 * n + 0.5, 0, 0, 1);  // OpenCV index -> plane
  cv::Matx33d H = K * Rt * S;
  cv::Mat img;
  cv::warpPerspective(src, img, cv::Mat(H), cv::Size(size, size), cv::INTER_LINEAR,
                      cv::BORDER_CONSTANT, 0);
  img = 0.1 + 0.7 * img;
  if (v.blurSigmaPx > 0) cv::GaussianBlur(img, img, cv::Size(0, 0), v.blurSigmaPx);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      Rng px{v.seed, static_cast<std::uint64_t>(y), static_cast<std::uint64_t>(x)};
      img.at<float>(y, x) += static_cast<float>(v.noiseSigma * px.normal());
    }
  return img;
}

void expectDecodes(const View& v, const std::string& what) {
  cv::Point2d centre;
  cv::Mat img = renderView(v, centre);
  // The caller's guesses are rough: centre off by 15% of the radius, radius by 20%.
  Rng rng{v.seed, 7};
  double r = 0.5 * v.diameterPx;
  cv::Point2d guess =
      centre + cv::Point2d(rng.uniform(-0.15, 0.15) * r, rng.uniform(-0.15, 0.15) * r);
  double rGuess = r * rng.uniform(0.8, 1.2);
  auto got = readCodedMarker(img, guess, rGuess);
  if (!got || got->id != v.id) {
    std::filesystem::path dir = PROJMARK_TEST_OUTPUT_DIR;
    std::filesystem::create_directories(dir);
    cv::Mat out;
    img.convertTo(out, CV_8U, 255.0);
    std::string file = (dir / ("coded_marker_fail_" + std::to_string(v.id) + "_" +
                               std::to_string(static_cast<int>(v.diameterPx)) + "_" +
                               std::to_string(static_cast<int>(v.tiltDeg)) + ".png"))
                           .string();
    cv::imwrite(file, out);
    ADD_FAILURE() << what << ": expected id " << v.id << ", got "
                  << (got ? std::to_string(got->id) : "nothing") << " (image " << file << ")";
    return;
  }
  EXPECT_NEAR(got->center.x, centre.x, 0.1 * r + 0.5) << what;
  EXPECT_NEAR(got->center.y, centre.y, 0.1 * r + 0.5) << what;
}

TEST(CodedMarkerDecoder, ReadsIdsAcrossSizesTiltsAndNoise) {
  int n = codedMarkerIdCount();
  int cases = 0;
  for (double diameter : {24.0, 40.0, 80.0})
    for (double tilt : {0.0, 30.0, 50.0})
      for (double noise : {0.0, 0.03, 0.06}) {
        View v;
        v.seed = static_cast<std::uint64_t>(++cases);
        Rng rng{v.seed, 3};
        v.id = static_cast<int>(rng.below(static_cast<std::uint64_t>(n)));
        v.diameterPx = diameter;
        v.tiltDeg = tilt;
        v.tiltAxisDeg = rng.uniform(0, 180);
        v.rollDeg = rng.uniform(0, 360);
        v.noiseSigma = noise;
        v.blurSigmaPx = 0.5 + 0.01 * diameter;
        expectDecodes(v, "d=" + std::to_string(diameter) + " tilt=" + std::to_string(tilt) +
                             " noise=" + std::to_string(noise));
      }
}

TEST(CodedMarkerDecoder, EveryIdReadsBackFrontal) {
  for (int id = 0; id < codedMarkerIdCount(); ++id) {
    View v;
    v.id = id;
    v.diameterPx = 36;
    v.rollDeg = 7.0 * id;
    v.seed = 1000 + static_cast<std::uint64_t>(id);
    expectDecodes(v, "id " + std::to_string(id));
  }
}

TEST(CodedMarkerDecoder, StrongBlurAndTilt) {
  View v;
  v.id = 11;
  v.diameterPx = 60;
  v.tiltDeg = 45;
  v.tiltAxisDeg = 30;
  v.blurSigmaPx = 2.0;
  v.noiseSigma = 0.04;
  expectDecodes(v, "blur 2 px, tilt 45");
}

TEST(CodedMarkerDecoder, RejectsThingsThatAreNoCodedMarker) {
  cv::Mat img(80, 80, CV_32F, cv::Scalar(0.1));
  EXPECT_FALSE(decodeCodedMarker(img, {40, 40}, 20).has_value());  // flat
  cv::circle(img, {40, 40}, 20, cv::Scalar(0.8), -1, cv::LINE_AA);
  EXPECT_FALSE(decodeCodedMarker(img, {40, 40}, 20).has_value());  // a filled circle
  cv::Mat noise(80, 80, CV_32F);
  cv::randn(noise, 0.5, 0.2);
  EXPECT_FALSE(decodeCodedMarker(noise, {40, 40}, 20).has_value());
  cv::Mat dot(80, 80, CV_32F, cv::Scalar(0.1));
  cv::circle(dot, {40, 40}, 7, cv::Scalar(0.8), -1, cv::LINE_AA);
  EXPECT_FALSE(decodeCodedMarker(dot, {40, 40}, 20).has_value());  // a dot without ring
}

}  // namespace
}  // namespace projmark
