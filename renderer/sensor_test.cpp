#include "renderer/sensor.h"

#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
#include <numeric>
#include <vector>

#include <gtest/gtest.h>
#include <tbb/task_arena.h>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "core/json_reader.h"
#include "core/math.h"
#include "core/rng.h"

namespace projmark {
namespace {

SensorParams smallSensor(const std::string& preset = "zeiss", int w = 128, int h = 128) {
  SensorParams p = sensorPreset(preset);
  p.width = w;
  p.height = h;
  return p;
}

// Sample mean and (unbiased) variance of an image.
std::pair<double, double> meanVariance(const cv::Mat& m) {
  cv::Mat d;
  m.convertTo(d, CV_64F);
  cv::Scalar mean, stddev;
  cv::meanStdDev(d, mean, stddev);
  const double n = static_cast<double>(d.total());
  return {mean[0], stddev[0] * stddev[0] * n / (n - 1)};
}

TEST(Sensor, CameraEquationClosedForm) {
  SensorParams p = sensorPreset("zeiss");
  const SensorModel model(p);
  // E = L T pi / (4 N^2); electrons = E A t QE lambda / (h c).
  const double lambda = 460e-9;
  const double expected = 0.85 * kPi / (4 * 64.0) * std::pow(3.45e-6, 2) * 0.25 * 0.65 * lambda /
                          (6.62607015e-34 * 2.99792458e8);
  EXPECT_NEAR(model.electronsPerRadiance(), expected, 1e-9 * expected);
  // Linear in exposure time and in 1/N^2.
  p.exposureTimeS *= 2;
  p.fNumber *= 2;
  EXPECT_NEAR(SensorModel(p).electronsPerRadiance(), expected / 2, 1e-9 * expected);
  EXPECT_NEAR(model.saturationRadiance() * model.electronsPerRadiance(), p.fullWellE, 1e-6);
}

// Variance of round(X) for X ~ N(mu, sigma^2): the ADC's rounding adds about
// 1/12 DN^2 when sigma is well above 1/2 DN, less when it is not (the
// smartphone's 0.43 DN read noise), so the quantisation part is computed
// exactly here rather than taken as 1/12.
double roundedGaussianVariance(double mu, double sigma) {
  double m0 = 0, m1 = 0, m2 = 0;
  for (double k = std::floor(mu - 12 * sigma - 2); k <= mu + 12 * sigma + 2; k += 1) {
    const double p = 0.5 * (std::erf((k + 0.5 - mu) / (sigma * M_SQRT2)) -
                            std::erf((k - 0.5 - mu) / (sigma * M_SQRT2)));
    m0 += p;
    m1 += p * k;
    m2 += p * k * k;
  }
  return m2 / m0 - (m1 / m0) * (m1 / m0);
}

// Photon transfer: var(DN) = (mean_e + read^2) / g^2 + quantisation and
// mean(DN) = mean_e / g + offset, so the variance without its quantisation part
// is linear in (mean DN - offset) with slope 1/g and intercept (read/g)^2.
void checkPhotonTransfer(const std::string& preset) {
  SensorParams p = smallSensor(preset, 256, 256);
  const SensorModel model(p);
  const double lSat = model.saturationRadiance();
  const double dark = p.darkCurrentEPerS * p.exposureTimeS;
  std::vector<double> xs, vs, ws;
  for (int level = 0; level < 16; ++level) {
    const double fraction = 0.9 * level / 15.0;  // up to 90% of the full well
    const cv::Mat radiance(p.height, p.width, CV_32FC1, cv::Scalar(fraction * lSat));
    const auto [mean, var] = meanVariance(model.expose(radiance, 1000 + level));
    // Quantisation part predicted for this level: exact rounded variance
    // minus the unrounded one.
    const double meanE = fraction * p.fullWellE + dark;
    const double sigma = std::sqrt(meanE + p.readNoiseE * p.readNoiseE) / p.gainEPerDn;
    const double quantisation =
        roundedGaussianVariance(meanE / p.gainEPerDn + p.blackOffsetDn, sigma) - sigma * sigma;
    xs.push_back(mean - p.blackOffsetDn);
    vs.push_back(var - quantisation);
    ws.push_back(1.0 / (var * var));  // var of a sample variance is ~ 2 var^2 / n
  }
  // Weighted least squares fit var = a + b x.
  double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    sw += ws[i];
    sx += ws[i] * xs[i];
    sy += ws[i] * vs[i];
    sxx += ws[i] * xs[i] * xs[i];
    sxy += ws[i] * xs[i] * vs[i];
  }
  const double b = (sw * sxy - sx * sy) / (sw * sxx - sx * sx);
  const double a = (sy - b * sx) / sw;
  const double slope = 1.0 / p.gainEPerDn;
  const double readVariance = std::pow(p.readNoiseE / p.gainEPerDn, 2);
  std::cout << preset << ": photon transfer slope " << b << " (1/gain " << slope << "), intercept "
            << a << " ((read/gain)^2 " << std::pow(p.readNoiseE / p.gainEPerDn, 2) << ")\n";
  EXPECT_NEAR(b, slope, 0.05 * slope) << preset;
  EXPECT_NEAR(a, readVariance, 0.05 * readVariance) << preset;
  const double intercept = readVariance + 1.0 / 12.0;
  // Saturation: far above the full well the mean sits at full_well / g + offset
  // (the preset's ADC range is above it) and only read noise is left.
  const cv::Mat bright(p.height, p.width, CV_32FC1, cv::Scalar(5.0 * lSat));
  const auto [mean, var] = meanVariance(model.expose(bright, 7));
  const double fullDn = p.fullWellE / p.gainEPerDn + p.blackOffsetDn;
  ASSERT_LT(fullDn + 5 * p.readNoiseE / p.gainEPerDn, p.adcMax()) << preset;
  EXPECT_NEAR(mean, fullDn, 0.01 * fullDn) << preset;
  EXPECT_NEAR(var, intercept, 0.1 * intercept) << preset;
}

TEST(Sensor, PhotonTransferZeiss) {
  checkPhotonTransfer("zeiss");
}
TEST(Sensor, PhotonTransferDslr) {
  checkPhotonTransfer("dslr");
}
TEST(Sensor, PhotonTransferSmartphone) {
  checkPhotonTransfer("smartphone");
}

TEST(Sensor, BloomingConservesCharge) {
  SensorParams p = smallSensor("zeiss", 64, 48);
  p.bloomSpill = 1.0;
  const SensorModel lossless(p);
  cv::Mat charge(p.height, p.width, CV_64FC1, cv::Scalar(100.0));
  // An overexposed 4x4 marker (30x the full well) and a single hot pixel at the border.
  charge(cv::Rect(20, 20, 4, 4)).setTo(30.0 * p.fullWellE);
  charge.at<double>(0, 0) = 3.0 * p.fullWellE;
  const double before = cv::sum(charge)[0];
  cv::Mat c1 = charge.clone();
  const BloomStats s1 = lossless.bloom(c1);
  EXPECT_NEAR(s1.totalBefore, before, 1e-9 * before);
  EXPECT_NEAR(cv::sum(c1)[0], before, 1e-9 * before);  // all spilled, nothing drained
  EXPECT_LT(s1.drained, 1e-6 * before);
  double maxCharge;
  cv::minMaxLoc(c1, nullptr, &maxCharge);
  EXPECT_LE(maxCharge, p.fullWellE);
  EXPECT_GT(s1.saturatedPixels, 16 * 30 / 2);  // the halo grew well beyond the marker

  // Partial spill: what is not in the pixels went to the drain.
  p.bloomSpill = 0.5;
  cv::Mat c2 = charge.clone();
  const BloomStats s2 = SensorModel(p).bloom(c2);
  EXPECT_NEAR(cv::sum(c2)[0] + s2.drained, before, 1e-9 * before);
  EXPECT_NEAR(s2.totalAfter, cv::sum(c2)[0], 1e-9 * before);
  EXPECT_GT(s2.drained, 0.1 * before);
  // A neighbour of the marker got charge; a pixel far away did not.
  EXPECT_GT(c2.at<double>(19, 21), 100.0);
  EXPECT_EQ(c2.at<double>(40, 60), 100.0);

  // Blooming off: plain clipping, no halo.
  p.blooming = false;
  cv::Mat c3 = charge.clone();
  const BloomStats s3 = SensorModel(p).bloom(c3);
  EXPECT_EQ(c3.at<double>(19, 21), 100.0);
  EXPECT_EQ(s3.saturatedPixels, 17);
  EXPECT_NEAR(cv::sum(c3)[0] + s3.drained, before, 1e-9 * before);
}

TEST(Sensor, BloomingWithMoreChargeThanWells) {
  SensorParams p = smallSensor("zeiss", 8, 8);
  p.bloomSpill = 1.0;
  cv::Mat charge(8, 8, CV_64FC1, cv::Scalar(0.0));
  charge.at<double>(3, 3) = 100.0 * p.fullWellE;  // more than 64 wells hold
  const BloomStats s = SensorModel(p).bloom(charge);
  EXPECT_EQ(s.saturatedPixels, 64);
  EXPECT_NEAR(s.totalAfter + s.drained, 100.0 * p.fullWellE, 1e-6);
}

TEST(Sensor, NoiseOffGivesTheMeanAndIsRepeatable) {
  const SensorParams p = smallSensor("zeiss", 64, 64);
  const SensorModel model(p);
  cv::Mat radiance(p.height, p.width, CV_32FC1);
  cv::randu(radiance, 0.0, 0.8 * model.saturationRadiance());
  const cv::Mat a = model.expose(radiance, 1, SensorNoiseSwitches::none());
  const cv::Mat b = model.expose(radiance, 2, SensorNoiseSwitches::none());
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  // Equal to the rounded mean signal.
  const double dark = p.darkCurrentEPerS * p.exposureTimeS;
  for (int y = 0; y < p.height; y += 7)
    for (int x = 0; x < p.width; x += 5) {
      const double e = radiance.at<float>(y, x) * model.electronsPerRadiance() + dark;
      EXPECT_EQ(a.at<std::uint16_t>(y, x), std::floor(e / p.gainEPerDn + p.blackOffsetDn + 0.5));
    }
  // With noise on, two seeds differ and the same seed repeats.
  const cv::Mat n1 = model.expose(radiance, 1), n2 = model.expose(radiance, 2);
  EXPECT_GT(cv::norm(n1, n2, cv::NORM_L1), 0.0);
  EXPECT_EQ(cv::norm(n1, model.expose(radiance, 1), cv::NORM_INF), 0.0);
}

TEST(Sensor, SameBytesOnAnyThreadCount) {
  const SensorParams p = smallSensor("smartphone", 96, 80);
  const SensorModel model(p);
  cv::Mat radiance(p.height, p.width, CV_32FC1);
  cv::randu(radiance, 0.0, 2.0 * model.saturationRadiance());
  const cv::Mat reference = model.expose(radiance, 42);
  cv::Mat single;
  tbb::task_arena oneThread(1);
  oneThread.execute([&] { single = model.expose(radiance, 42); });
  EXPECT_EQ(cv::norm(reference, single, cv::NORM_INF), 0.0);
}

// meanElectrons' one-pass float path against the convertTo / mask / setTo
// pipeline it replaces: dark, bright, negative, NaN, infinite and signed-zero
// radiance.
TEST(Sensor, MeanElectronsOfFloatRadianceMatchesConvertTo) {
  const SensorParams p = smallSensor("zeiss", 173, 61);
  const SensorModel model(p);
  cv::Mat radiance(p.height, p.width, CV_32FC1);
  cv::randu(radiance, -0.2 * model.saturationRadiance(), 3.0 * model.saturationRadiance());
  radiance.at<float>(0, 0) = std::numeric_limits<float>::quiet_NaN();
  radiance.at<float>(0, 1) = std::numeric_limits<float>::infinity();
  radiance.at<float>(0, 2) = -std::numeric_limits<float>::infinity();
  radiance.at<float>(0, 3) = -0.0f;
  radiance.at<float>(0, 4) = 0.0f;
  radiance.at<float>(0, 5) = std::numeric_limits<float>::denorm_min();
  cv::Mat expected;
  radiance.convertTo(expected, CV_64FC1, model.electronsPerRadiance());
  expected.setTo(0.0, ~(expected >= 0.0));
  const cv::Mat e = model.meanElectrons(radiance);
  ASSERT_EQ(e.type(), CV_64FC1);
  ASSERT_EQ(e.size(), radiance.size());
  int differing = 0;
  for (int y = 0; y < e.rows; ++y)
    for (int x = 0; x < e.cols; ++x)
      differing += !(e.at<double>(y, x) == expected.at<double>(y, x));  // -0 == +0
  EXPECT_EQ(differing, 0);
  EXPECT_EQ(e.at<double>(0, 0), 0.0);
  EXPECT_TRUE(std::isinf(e.at<double>(0, 1)));
}

// sampleCharge's hoisted exp(-dark mean) draws what Rng::poisson draws: the
// charge of every pixel equals the per-pixel reference (the stage's stream
// tag 0x5e11c4a46e, renderer/sensor_noise.cpp) for a small, a medium and a
// large dark mean (the last through Rng::poisson's normal branch).
TEST(Sensor, SampleChargeMatchesPerPixelPoisson) {
  for (double darkRate : {1.0, 40.0, 400.0}) {
    SensorParams p = smallSensor("zeiss", 67, 45);
    p.darkCurrentEPerS = darkRate;
    const SensorModel model(p);
    cv::Mat mean(p.height, p.width, CV_64FC1);
    cv::randu(mean, 0.0, 200.0);  // both branches of the photo-electron Poisson
    const std::uint64_t seed = 99;
    const cv::Mat q = model.sampleCharge(mean, seed, SensorNoiseSwitches{});
    const double darkMean = p.darkCurrentEPerS * p.exposureTimeS;
    int differing = 0;
    for (int y = 0; y < p.height; ++y)
      for (int x = 0; x < p.width; ++x) {
        Rng rng{seed, 0x5e11c4a46eull, static_cast<std::uint64_t>(y) * p.width + x};
        const double photo = static_cast<double>(rng.poisson(mean.at<double>(y, x)));
        const double dark = static_cast<double>(rng.poisson(darkMean));
        differing += q.at<double>(y, x) != photo + dark;
      }
    EXPECT_EQ(differing, 0) << "dark rate " << darkRate;
  }
}

TEST(Sensor, OutputDepth) {
  SensorParams p = smallSensor("zeiss", 4, 1);
  cv::Mat dn = (cv::Mat_<std::uint16_t>(1, 4) << 0, 15, 16, 4095);
  EXPECT_EQ(SensorModel(p).toOutput(dn).type(), CV_8UC1);
  cv::Mat o8 = SensorModel(p).toOutput(dn);
  EXPECT_EQ(o8.at<uchar>(0, 1), 0);
  EXPECT_EQ(o8.at<uchar>(0, 2), 1);
  EXPECT_EQ(o8.at<uchar>(0, 3), 255);
  p.outputBits = 16;
  cv::Mat o16 = SensorModel(p).toOutput(dn);
  EXPECT_EQ(o16.type(), CV_16UC1);
  EXPECT_EQ(o16.at<std::uint16_t>(0, 3), 4095 * 16);

  const std::filesystem::path file =
      std::filesystem::path(PROJMARK_TEST_OUTPUT_DIR) / "sensor_out.png";
  writeSensorPng(file, o16);
  cv::Mat back = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(back.type(), CV_16UC1);
  EXPECT_EQ(cv::norm(back, o16, cv::NORM_INF), 0.0);
}

TEST(Sensor, PresetsMatchThePaperDevices) {
  const SensorParams z = sensorPreset("zeiss"), d = sensorPreset("dslr"),
                     s = sensorPreset("smartphone");
  EXPECT_EQ(z.width, 4896);
  EXPECT_EQ(z.height, 3264);
  EXPECT_EQ(d.width, 6000);
  EXPECT_EQ(d.height, 4000);
  EXPECT_EQ(s.width, 4000);
  EXPECT_EQ(s.height, 3000);
  // ZEISS: ~600 mm wide field at 570 mm working distance.
  EXPECT_NEAR(z.sensorWidthMm() * 570.0 / z.focalLengthMm, 600.0, 30.0);
  EXPECT_NEAR(z.exposureTimeS, 0.25, 1e-12);  // the paper's 250 ms
  for (const auto& name : sensorPresetNames()) EXPECT_NO_THROW(sensorPreset(name).validate());
  EXPECT_THROW(sensorPreset("webcam"), InputError);
}

TEST(Sensor, FromJsonOverridesAndRejectsUnknownFields) {
  auto doc = JsonDocument::parse(
      R"({"preset": "dslr", "exposure_ms": 125, "adc_bits": 12, "output_bits": 16,
          "blooming": false, "black_offset_dn": 128})",
      "cam.json");
  const SensorParams p = SensorModel::paramsFromJson(doc.root());
  EXPECT_EQ(p.width, 6000);
  EXPECT_NEAR(p.exposureTimeS, 0.125, 1e-12);
  EXPECT_EQ(p.adcBits, 12);
  EXPECT_EQ(p.outputBits, 16);
  EXPECT_FALSE(p.blooming);

  auto expectError = [](const std::string& text, const std::string& needle) {
    auto d = JsonDocument::parse(text, "cam.json");
    try {
      SensorModel::fromJson(d.root());
      FAIL() << "no error for " << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("cam.json"), std::string::npos) << e.what();
    }
  };
  expectError(R"({"exposure_time": 3})", "exposure_time");
  expectError(R"({"adc_bits": 11})", "/adc_bits");
  expectError(R"({"output_bits": 12})", "/output_bits");
  expectError(R"({"preset": "webcam"})", "/preset");
  expectError(R"({"quantum_efficiency": 1.5})", "/quantum_efficiency");
  expectError(R"({"black_offset_dn": 5000})", "/black_offset_dn");
}

}  // namespace
}  // namespace projmark
