#include "eval/feature_extraction.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace projmark {
namespace {

// Uneven illumination, the case predetection is for: the left third of the
// frame is dark (40), the rest a ramp up to a bright reflection (250); a dim
// square marker (+25) sits in the dark part. Global parameters follow the
// bright majority of the frame and lose the marker; local ones find it.
cv::Mat unevenFrame(const cv::Rect& marker) {
  cv::Mat img(300, 600, CV_8U);
  for (int x = 0; x < img.cols; ++x) {
    double v = x < 200 ? 40.0 : 40.0 + 210.0 * (x - 200) / 399.0;
    img.col(x).setTo(cv::Scalar(v));
  }
  img(marker) += cv::Scalar(25);
  cv::Mat noise(img.size(), CV_8U);
  cv::theRNG().state = 12345;
  cv::randn(noise, 0, 2);
  cv::Mat noisy;
  cv::add(img, noise, noisy);
  return noisy;
}

TEST(FeatureExtraction, LocalBeatsGlobalUnderUnevenIllumination) {
  cv::Rect marker(80, 120, 30, 30);
  cv::Mat grey = unevenFrame(marker);
  cv::Rect roi(65, 105, 60, 60);  // a 2:1 proposal around the marker
  cv::Mat mask = cv::Mat::zeros(grey.size(), CV_8U);
  mask(marker).setTo(255);
  GlobalFeatureMaps global = computeGlobalFeatureMaps(grey);
  std::array<double, 4> iou = extractFeatures(grey, global, roi, mask);
  EXPECT_GT(iou[0], 0.9) << "otsu local";
  EXPECT_LT(iou[1], 0.3) << "otsu global";
  EXPECT_GT(iou[2], 0.8) << "canny local";
  EXPECT_LT(iou[3], 0.3) << "canny global";
  if (testing::Test::HasFailure()) {
    cv::imwrite(std::string(PROJMARK_TEST_OUTPUT_DIR) + "/eval_feature_frame.png", grey);
    for (FeatureMethod m : kFeatureMethods)
      cv::imwrite(std::string(PROJMARK_TEST_OUTPUT_DIR) + "/eval_feature_" +
                      std::string(featureMethodName(m)) + ".png",
                  extractRegion(grey, global, roi, m));
  }
}

TEST(FeatureExtraction, EvenIlluminationBothWork) {
  cv::Mat grey(200, 200, CV_8U, cv::Scalar(40));
  cv::Rect marker(80, 80, 30, 30);
  grey(marker).setTo(200);
  cv::Mat mask = grey > 100;
  GlobalFeatureMaps global = computeGlobalFeatureMaps(grey);
  std::array<double, 4> iou = extractFeatures(grey, global, {65, 65, 60, 60}, mask);
  for (std::size_t k = 0; k < 4; ++k)
    EXPECT_GT(iou[k], 0.85) << featureMethodName(kFeatureMethods[k]);
  EXPECT_DOUBLE_EQ(iou[0], 1.0);  // a clean step: Otsu recovers the exact square
}

TEST(FeatureExtraction, MaskFromPolygonOrBox) {
  CocoAnnotation a;
  a.bbox = {10, 20, 5, 4};
  cv::Mat m = markerMask(a, {40, 40});
  EXPECT_EQ(cv::countNonZero(m), 20);
  EXPECT_EQ(m.at<uchar>(20, 10), 255);
  EXPECT_EQ(m.at<uchar>(19, 10), 0);
  a.polygons = {{10, 10, 20, 10, 20, 20, 10, 20}};  // a 10x10 square of pixel corners
  m = markerMask(a, {40, 40});
  EXPECT_NEAR(cv::countNonZero(m), 100, 21);
  EXPECT_EQ(m.at<uchar>(15, 15), 255);
  EXPECT_EQ(m.at<uchar>(25, 25), 0);
}

TEST(FeatureExtraction, TableAveragesPerExposureClass) {
  FeatureTable t;
  cv::Mat grey(100, 100, CV_8U, cv::Scalar(40));
  grey(cv::Rect(40, 40, 20, 20)).setTo(220);
  CocoImage image;
  CocoAnnotation a;
  a.bbox = {40, 40, 20, 20};
  a.exposure = MarkerExposure::Overexposed;
  ImageEvaluation ev;
  ev.image = &image;
  ev.annotations = {&a};
  ev.truth = {{a.bbox, a.exposure}};
  ev.proposals = {{0, 1, {30, 30, 40, 40}, 1}, {0, 1, {0, 0, 10, 10}, 1}};
  ev.match.proposals = {{ProposalOutcome::TruePositive, 0}, {ProposalOutcome::Background, -1}};
  ev.match.markerMatchedBy = {0};
  addFeatureExtraction(t, grey, ev);
  EXPECT_EQ(t.overall.regions, 1);
  EXPECT_EQ(t.byExposure.at(MarkerExposure::Overexposed).regions, 1);
  EXPECT_EQ(t.byExposure.at(MarkerExposure::Normal).regions, 0);
  EXPECT_DOUBLE_EQ(t.overall.meanIou(FeatureMethod::OtsuLocal), 1.0);
  std::string csv = featureTableToCsv(t);
  EXPECT_NE(csv.find("overexposed,1,1,"), std::string::npos) << csv;
  EXPECT_NE(csv.find("normal,0,,,,"), std::string::npos) << csv;
}

}  // namespace
}  // namespace projmark
