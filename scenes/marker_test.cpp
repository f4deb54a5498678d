#include "scenes/marker.h"

#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/math.h"
#include "scenes/coded_marker.h"

namespace projmark {
namespace {

MarkerSpec spec(MarkerShape shape, double size) {
  MarkerSpec m;
  m.shape = shape;
  m.sizePx = size;
  return m;
}

cv::Point2d centroid(const cv::Mat& img) {
  cv::Moments mo = cv::moments(img);
  return {mo.m10 / mo.m00, mo.m01 / mo.m00};
}

// cv::moments uses pixel centres at integer coordinates; ours are at +0.5.
cv::Point2d centroidContinuous(const cv::Mat& img) {
  cv::Point2d c = centroid(img);
  return {c.x + 0.5, c.y + 0.5};
}

TEST(Marker, ShapeNames) {
  EXPECT_EQ(parseMarkerShape("square"), MarkerShape::Square);
  EXPECT_EQ(parseMarkerShape("circle"), MarkerShape::Circle);
  EXPECT_EQ(parseMarkerShape("cross"), MarkerShape::Cross);
  EXPECT_EQ(parseMarkerShape("coded"), MarkerShape::Coded);
  EXPECT_EQ(parseMarkerShape("template"), MarkerShape::Template);
  try {
    parseMarkerShape("triangle");
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("square, circle, cross, coded, template"),
              std::string::npos)
        << e.what();
  }
}

TEST(Marker, SquareAreaSizeAndCentroid) {
  MarkerSpec m = spec(MarkerShape::Square, 26);
  cv::Mat r = rasterizeMarker(m, 0.3, -0.2);
  ASSERT_EQ(r.type(), CV_32FC1);
  EXPECT_EQ(r.cols, 28);
  EXPECT_EQ(r.rows, 28);
  EXPECT_NEAR(cv::sum(r)[0], 26.0 * 26.0, 1e-3);
  cv::Point2d c = centroidContinuous(r);
  EXPECT_NEAR(c.x, 14.3, 1e-4);
  EXPECT_NEAR(c.y, 13.8, 1e-4);
  double mn, mx;
  cv::minMaxLoc(r, &mn, &mx);
  EXPECT_GE(mn, 0.0);
  EXPECT_LE(mx, 1.0);
  // Anti-aliased edge: a 0.3 px shift leaves partially covered columns.
  EXPECT_NEAR(r.at<float>(14, 1), 0.7, 1e-5);
  EXPECT_NEAR(r.at<float>(14, 27), 0.3, 1e-5);
}

TEST(Marker, CircleAreaIsPiRSquared) {
  for (double d : {10.0, 26.0, 41.5}) {
    cv::Mat r = rasterizeMarker(spec(MarkerShape::Circle, d), -0.45, 0.25);
    EXPECT_EQ(r.cols, static_cast<int>(std::ceil(d)) + 2);
    double area = kPi * d * d / 4;
    EXPECT_NEAR(cv::sum(r)[0], area, 0.01 * area) << d;
    cv::Point2d c = centroidContinuous(r);
    EXPECT_NEAR(c.x, 0.5 * r.cols - 0.45, 0.02);
    EXPECT_NEAR(c.y, 0.5 * r.rows + 0.25, 0.02);
  }
}

TEST(Marker, CrossArea) {
  MarkerSpec m = spec(MarkerShape::Cross, 26);
  m.crossBarFraction = 0.3;
  cv::Mat r = rasterizeMarker(m);
  double w = 0.3 * 26;
  EXPECT_NEAR(cv::sum(r)[0], 2 * 26 * w - w * w, 1e-3);
  // The corners of the bounding square stay dark, the centre is lit.
  EXPECT_EQ(r.at<float>(3, 3), 0.0f);
  EXPECT_EQ(r.at<float>(14, 14), 1.0f);
}

TEST(Marker, RotationKeepsAreaAndGrowsRaster) {
  MarkerSpec m = spec(MarkerShape::Square, 20);
  m.rotationDeg = 45;
  cv::Mat r = rasterizeMarker(m);
  EXPECT_EQ(r.cols, static_cast<int>(std::ceil(20 * std::sqrt(2.0))) + 2);
  EXPECT_NEAR(cv::sum(r)[0], 400.0, 1e-3);
  // A 45-degree square is a diamond: the axis-aligned corners are dark.
  int n = r.cols;
  EXPECT_EQ(r.at<float>(n / 2, n / 2), 1.0f);
  EXPECT_EQ(r.at<float>(4, 4), 0.0f);
  EXPECT_GT(r.at<float>(n / 2, 2), 0.5f);  // the tip of the diamond on the left
  // 90 degrees gives the unrotated raster size back.
  m.rotationDeg = 90;
  EXPECT_EQ(rasterizeMarker(m).cols, 22);
}

TEST(Marker, RotationIsCounterClockwiseInTheImage) {
  // A template that is lit only on its right half, rotated by 90 degrees CCW
  // in a y-down image, is lit only on its upper half.
  MarkerSpec m = spec(MarkerShape::Template, 20);
  m.templateImage = cv::Mat(20, 20, CV_32FC1, cv::Scalar(0));
  m.templateImage(cv::Rect(10, 0, 10, 20)).setTo(1.0f);
  m.rotationDeg = 90;
  cv::Mat r = rasterizeMarker(m);
  cv::Point2d c = centroidContinuous(r);
  EXPECT_NEAR(c.x, 0.5 * r.cols, 0.05);
  EXPECT_LT(c.y, 0.5 * r.rows - 4);
}

// Placement keeps a marker's bounding radius (+1 px) inside the panel, so a
// rotated cross must be drawable there at every angle and keep its whole area
// in its raster (the bars' corners, not the enclosing square's, set its
// extent; the 35-degree cross of the rotation experiment was refused).
TEST(Marker, RotatedCrossFitsInsideItsBoundingRadius) {
  MarkerSpec m = spec(MarkerShape::Cross, 26);
  m.crossBarFraction = 0.3;
  double w = 0.3 * 26, area = 2 * 26 * w - w * w;
  double r = markerBoundingRadius(m);
  for (double deg = 0; deg <= 90; deg += 5) {
    m.rotationDeg = deg;
    EXPECT_NEAR(cv::sum(rasterizeMarker(m))[0], area, 1e-3) << deg << " deg";
    cv::Mat panel(100, 120, CV_32FC1, cv::Scalar(0));
    cv::Mat ids(100, 120, CV_32SC1, cv::Scalar(-1));
    EXPECT_NO_THROW(drawMarker(m, {r + 0.01, 100 - r - 0.01}, 1, panel, ids)) << deg << " deg";
    EXPECT_NEAR(cv::sum(panel)[0], area, 1e-3) << deg << " deg";
  }
}
// The window a positive frame renders is sized from these extents, so they
// must hold every covered pixel, and be tight (no more than a pixel spare).
TEST(Marker, PanelHalfExtentsHoldTheRasterizedMarkerTightly) {
  for (MarkerShape shape : {MarkerShape::Square, MarkerShape::Circle, MarkerShape::Cross}) {
    for (double deg : {0.0, 20.0, 45.0}) {
      MarkerSpec m = spec(shape, 26);
      m.rotationDeg = deg;
      const cv::Point2d e = markerPanelHalfExtents(m);
      EXPECT_LE(std::max(e.x, e.y), markerBoundingRadius(m) + 1e-9);
      cv::Mat r = rasterizeMarker(m);
      const double c = 0.5 * r.cols;  // continuous centre
      double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
      for (int y = 0; y < r.rows; ++y)
        for (int x = 0; x < r.cols; ++x)
          if (r.at<float>(y, x) > 1e-6f) {
            x0 = std::min<double>(x0, x), x1 = std::max<double>(x1, x + 1);
            y0 = std::min<double>(y0, y), y1 = std::max<double>(y1, y + 1);
          }
      const std::string what = markerShapeName(shape) + " at " + std::to_string(deg) + " deg";
      // Covered pixels lie within the pixels the continuous extent touches,
      // and the extent reaches into the outermost covered pixel.
      EXPECT_GE(x0, std::floor(c - e.x + 1e-6)) << what;
      EXPECT_LE(x1, std::ceil(c + e.x - 1e-6)) << what;
      EXPECT_GE(y0, std::floor(c - e.y + 1e-6)) << what;
      EXPECT_LE(y1, std::ceil(c + e.y - 1e-6)) << what;
      EXPECT_LT(c - e.x, x0 + 1) << what;
      EXPECT_LT(c - e.y, y0 + 1) << what;
    }
  }
  MarkerSpec square = spec(MarkerShape::Square, 26);
  EXPECT_DOUBLE_EQ(markerPanelHalfExtents(square).x, 13);
  square.rotationDeg = 45;
  EXPECT_NEAR(markerPanelHalfExtents(square).x, 13 * std::sqrt(2.0), 1e-9);
}

TEST(Marker, CodedMarkerAreaMatchesItsCode) {
  MarkerSpec m = spec(MarkerShape::Coded, 60);
  m.codeId = 17;
  std::uint32_t code = codedMarkerCode(m.codeId);
  int lit = __builtin_popcount(code);
  double R = 30;
  double dot = kPi * std::pow(R * kCodedDotRadius, 2);
  double ring = kPi * (R * R - std::pow(R * kCodedRingInner, 2));
  double expected = dot + ring * lit / kCodedMarkerBits;
  cv::Mat r = rasterizeMarker(m);
  EXPECT_NEAR(cv::sum(r)[0], expected, 0.01 * expected);
  // Centre dot lit, gap dark.
  EXPECT_EQ(r.at<float>(31, 31), 1.0f);
  EXPECT_EQ(r.at<float>(31, 31 + 15), 0.0f);
}

TEST(Marker, TemplateAreaFollowsTheImage) {
  std::filesystem::path dir = PROJMARK_TEST_OUTPUT_DIR;
  std::filesystem::create_directories(dir);
  cv::Mat t(40, 20, CV_8UC1, cv::Scalar(0));
  t(cv::Rect(0, 0, 20, 20)).setTo(255);
  std::filesystem::path file = dir / "marker_template_test.png";
  ASSERT_TRUE(cv::imwrite(file.string(), t));
  MarkerSpec m = spec(MarkerShape::Template, 30);  // longer side (40 px) -> 30 px
  m.templateImage = loadMarkerTemplate(file);
  cv::Mat r = rasterizeMarker(m);
  // Lit part is 15 x 15 projector pixels (bilinear edges keep the area).
  EXPECT_NEAR(cv::sum(r)[0], 225.0, 4.0);
  cv::Point2d c = centroidContinuous(r);
  EXPECT_NEAR(c.x, 0.5 * r.cols, 0.05);
  EXPECT_NEAR(c.y, 0.5 * r.rows - 7.5, 0.3);
}

TEST(Marker, DrawMarkerIntoPanel) {
  cv::Mat panel(100, 120, CV_32FC1, cv::Scalar(0.1));
  cv::Mat ids(100, 120, CV_32SC1, cv::Scalar(-1));
  MarkerSpec m = spec(MarkerShape::Circle, 26);
  drawMarker(m, {40.25, 50.5}, 7, panel, ids);
  cv::Mat lit = panel - 0.1f;
  cv::Mat litPos;
  cv::threshold(lit, litPos, 0, 0, cv::THRESH_TOZERO);
  cv::Point2d c = centroidContinuous(litPos);
  // Max-combination with 0.1 biases the fringe a little; the centroid stays.
  EXPECT_NEAR(c.x, 40.25, 0.03);
  EXPECT_NEAR(c.y, 50.5, 0.03);
  int idCount = cv::countNonZero(ids == 7);
  EXPECT_NEAR(idCount, kPi * 13 * 13, 12);
  EXPECT_EQ(ids.at<int>(50, 40), 7);
  EXPECT_EQ(ids.at<int>(10, 10), -1);
  EXPECT_FLOAT_EQ(panel.at<float>(10, 10), 0.1f);
  // Max combination: a second marker overlapping keeps lit values lit.
  drawMarker(spec(MarkerShape::Square, 10), {40.5, 50.5}, 8, panel, ids);
  EXPECT_FLOAT_EQ(panel.at<float>(50, 40), 1.0f);
  EXPECT_EQ(ids.at<int>(50, 40), 8);
}

TEST(Marker, DrawMarkerOutsidePanelThrows) {
  cv::Mat panel(100, 120, CV_32FC1, cv::Scalar(0));
  cv::Mat ids(100, 120, CV_32SC1, cv::Scalar(-1));
  MarkerSpec m = spec(MarkerShape::Square, 26);
  EXPECT_THROW(drawMarker(m, {12.0, 50.0}, 1, panel, ids), InputError);
  EXPECT_THROW(drawMarker(m, {60.0, 90.0}, 1, panel, ids), InputError);
  EXPECT_NO_THROW(drawMarker(m, {13.0, 13.0}, 1, panel, ids));
  EXPECT_EQ(cv::countNonZero(ids == 1), 26 * 26);
}

TEST(Marker, ParseSpec) {
  auto doc = JsonDocument::parse(
      R"({"a": {"shape": "cross", "size_px": 30, "rotation_deg": 15, "cross_bar_fraction": 0.25},
          "b": {"shape": "coded", "code_id": 5},
          "c": {}})",
      "m.json");
  MarkerSpec a = parseMarkerSpec(doc.root().object("a"));
  EXPECT_EQ(a.shape, MarkerShape::Cross);
  EXPECT_DOUBLE_EQ(a.sizePx, 30);
  EXPECT_DOUBLE_EQ(a.rotationDeg, 15);
  EXPECT_DOUBLE_EQ(a.crossBarFraction, 0.25);
  MarkerSpec b = parseMarkerSpec(doc.root().object("b"));
  EXPECT_EQ(b.shape, MarkerShape::Coded);
  EXPECT_EQ(b.codeId, 5);
  EXPECT_DOUBLE_EQ(b.sizePx, 26);
  MarkerSpec c = parseMarkerSpec(doc.root().object("c"));
  EXPECT_EQ(c.shape, MarkerShape::Square);
}

std::string parseError(const std::string& json) {
  auto doc = JsonDocument::parse(json, "bad.json");
  try {
    JsonReader r = doc.root().object("marker");
    parseMarkerSpec(r);
    r.finish();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Marker, ParseErrorsNameFileAndPath) {
  std::string e = parseError(R"({"marker": {"shape": "triangle"}})");
  EXPECT_NE(e.find("bad.json"), std::string::npos) << e;
  EXPECT_NE(e.find("/marker/shape"), std::string::npos) << e;
  e = parseError(R"({"marker": {"size_px": -3}})");
  EXPECT_NE(e.find("/marker/size_px"), std::string::npos) << e;
  e = parseError(R"({"marker": {"shape": "coded", "code_id": 100000}})");
  EXPECT_NE(e.find("/marker/code_id"), std::string::npos) << e;
  // A shape-specific key on another shape is an unknown field.
  e = parseError(R"({"marker": {"shape": "square", "code_id": 3}})");
  EXPECT_NE(e.find("code_id"), std::string::npos) << e;
  e = parseError(R"({"marker": {"shape": "template", "template": "does_not_exist.png"}})");
  EXPECT_NE(e.find("/marker/template"), std::string::npos) << e;
  EXPECT_NE(e.find("does_not_exist.png"), std::string::npos) << e;
  e = parseError(R"({"marker": {"shape": "template"}})");
  EXPECT_NE(e.find("/marker"), std::string::npos) << e;
}

}  // namespace
}  // namespace projmark
