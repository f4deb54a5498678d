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
#include "scenes/scene.h"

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

// A radiance image from 0 to 2x the saturation radiance (blooming on) with
// a few negative pixels, the same on every machine (core/rng.h).
cv::Mat legacyRadiance(const SensorModel& model) {
  const SensorParams& p = model.params();
  cv::Mat radiance(p.height, p.width, CV_32FC1);
  Rng rng{0x1e6ac7ull};
  for (int y = 0; y < p.height; ++y)
    for (int x = 0; x < p.width; ++x)
      radiance.at<float>(y, x) =
          static_cast<float>(rng.uniform(-0.05, 2.0) * model.saturationRadiance());
  return radiance;
}

std::uint64_t imageHash(const cv::Mat& dn) {
  std::uint64_t h =
      hashKey({static_cast<std::uint64_t>(dn.rows), static_cast<std::uint64_t>(dn.cols)});
  for (int y = 0; y < dn.rows; ++y)
    for (int x = 0; x < dn.cols; ++x) h = hashKey({h, dn.at<std::uint16_t>(y, x)});
  return h;
}

// With every fixed-pattern and vignetting parameter at its default (off),
// expose() gives the bytes of the sensor before those stages existed: the
// hashes were taken with that code (commit 6d35ab0) on these images.
TEST(Sensor, DefectsOffGiveTheBytesOfTheSensorWithoutThem) {
  struct Expected {
    std::string preset;
    std::uint64_t noisy, mean;  // expose(radiance, 7) with noise on and off
  };
  const std::vector<Expected> expected = {
      {"zeiss", 0xbf62ad1df64a9769ull, 0xbed5a2edf1c722a4ull},
      {"dslr", 0xaffb7db48a29c4a0ull, 0x60730ff4c646116full},
      {"smartphone", 0x2a894e1e76dd8aceull, 0x6df91673979a7b2eull}};
  for (const Expected& x : expected) {
    SensorParams p = smallSensor(x.preset, 97, 61);
    p.fixedPatternSeed = 12345;  // unused while the pattern is off
    const SensorModel model(p);
    const cv::Mat radiance = legacyRadiance(model);
    EXPECT_EQ(imageHash(model.expose(radiance, 7)), x.noisy) << x.preset;
    EXPECT_EQ(imageHash(model.expose(radiance, 7, SensorNoiseSwitches::none())), x.mean)
        << x.preset;
    // A window's geometry changes nothing either.
    SensorImageGeometry g = fullFrameGeometry(p);
    g.origin = {300, 200};
    g.cxPx = -250;
    EXPECT_EQ(imageHash(model.expose(radiance, 7, {}, g)), x.noisy) << x.preset;
  }
}

// The zeiss preset's field of view on 1/10 of its pixels (10x the pitch):
// the corners' chief rays are ~32 deg off axis.
SensorParams zeissTenth() {
  SensorParams p = sensorPreset("zeiss");
  p.width = 490;
  p.height = 326;
  p.pixelPitchUm *= 10;
  p.exposureTimeS = 1e-3;  // the signal below the full well
  return p;
}

TEST(Sensor, VignettingIsCos4OfTheChiefRayAngle) {
  for (double extra : {0.0, 2.5}) {
    SensorParams p = zeissTenth();
    p.cos4Falloff = true;
    p.vignettingExponent = extra;
    const SensorModel model(p);
    const SensorImageGeometry g = fullFrameGeometry(p);
    const double fPx = p.focalLengthMm / (p.pixelPitchUm * 1e-3);
    EXPECT_DOUBLE_EQ(g.fxPx, fPx);
    const float radiance = 0.5f * static_cast<float>(model.saturationRadiance());
    const cv::Mat flat(p.height, p.width, CV_32FC1, cv::Scalar(radiance));
    const cv::Mat e = model.meanElectrons(flat, g);
    const double onAxis = radiance * model.electronsPerRadiance();
    // Corners, centre and an edge midpoint against cos^(4+e) of the angle
    // between the optical axis and the ray from the pixel to the lens centre.
    const std::vector<cv::Point> pixels = {{0, 0},
                                           {p.width - 1, 0},
                                           {0, p.height - 1},
                                           {p.width - 1, p.height - 1},
                                           {p.width / 2, p.height / 2},
                                           {p.width / 2, 0}};
    for (const cv::Point& px : pixels) {
      const double xMm = (px.x - 0.5 * (p.width - 1)) * p.pixelPitchUm * 1e-3;
      const double yMm = (px.y - 0.5 * (p.height - 1)) * p.pixelPitchUm * 1e-3;
      const double theta = std::atan(std::hypot(xMm, yMm) / p.focalLengthMm);
      const double expected = onAxis * std::pow(std::cos(theta), 4 + extra);
      EXPECT_NEAR(e.at<double>(px), expected, 1e-6 * expected) << px << " extra " << extra;
    }
    const double cornerTheta =
        std::atan(std::hypot(0.5 * (p.width - 1), 0.5 * (p.height - 1)) / fPx);
    std::cout << "corner chief-ray angle " << cornerTheta * 180 / M_PI
              << " deg, relative illumination " << e.at<double>(0, 0) / onAxis << " (cos^"
              << 4 + extra << ")\n";
    // A window at `origin` whose principal point is the full frame's, in its
    // own pixels, sees the crop of the full map; a camera gives the same map.
    const cv::Rect w(300, 40, 150, 200);
    SensorImageGeometry gw = g;
    gw.origin = w.tl();
    gw.cxPx -= w.x;
    gw.cyPx -= w.y;
    const cv::Mat crop = model.relativeIllumination(w.size(), gw);
    EXPECT_EQ(cv::norm(crop, model.relativeIllumination(flat.size(), g)(w), cv::NORM_INF), 0.0);
    CameraModel cam;
    cam.width = p.width;
    cam.height = p.height;
    cam.sensorWidthMm = p.sensorWidthMm();
    cam.sensorHeightMm = p.sensorHeightMm();
    cam.focalLengthMm = p.focalLengthMm;
    EXPECT_LT(cv::norm(model.relativeIllumination(flat.size(), sensorImageGeometry(cam)),
                       model.relativeIllumination(flat.size(), g), cv::NORM_INF),
              1e-12);
  }
}

TEST(Sensor, PrnuIsTheSensorsOwnPattern) {
  SensorParams p = smallSensor("zeiss", 256, 256);
  p.prnuSigma = 0.01;
  p.fixedPatternSeed = 77;
  const SensorModel model(p);
  // ~8000 photo-electrons per pixel: PRNU (80 e- rms) against shot noise
  // (89 e- rms).
  const double mu = 8000;
  const cv::Mat flat(p.height, p.width, CV_32FC1, cv::Scalar(mu / model.electronsPerRadiance()));
  const double dark = p.darkCurrentEPerS * p.exposureTimeS;
  const double muExact =
      static_cast<float>(mu / model.electronsPerRadiance()) * model.electronsPerRadiance();
  // Noise off: the image is the pattern (quantised); std / mean = prnu_sigma.
  cv::Mat dn = model.expose(flat, 1, SensorNoiseSwitches::none());
  cv::Mat signal;
  dn.convertTo(signal, CV_64F, p.gainEPerDn, -p.blackOffsetDn * p.gainEPerDn - dark);
  auto [mean, var] = meanVariance(signal);
  // Rounding to DN adds gain^2 / 12 e-^2.
  const double ratio = std::sqrt(var - p.gainEPerDn * p.gainEPerDn / 12.0) / mean;
  std::cout << "PRNU: spatial std / mean " << ratio << " (prnu_sigma " << p.prnuSigma << "), mean "
            << mean << " e- (" << muExact << ")\n";
  // The std of a 65536-pixel sample: relative standard error 1/sqrt(2N) = 0.28%.
  EXPECT_NEAR(ratio, p.prnuSigma, 4 * p.prnuSigma / std::sqrt(2.0 * flat.total()));
  EXPECT_NEAR(mean, muExact, 4 * p.prnuSigma * muExact / std::sqrt(double(flat.total())) + 0.1);

  // Two frames with different noise seeds share the pattern: their
  // correlation is pattern variance / (pattern + temporal variance); with
  // another fixed_pattern_seed it is 0.
  auto correlation = [](const cv::Mat& a, const cv::Mat& b) {
    cv::Mat da, db;
    a.convertTo(da, CV_64F);
    b.convertTo(db, CV_64F);
    da -= cv::mean(da)[0];
    db -= cv::mean(db)[0];
    return da.dot(db) / std::sqrt(da.dot(da) * db.dot(db));
  };
  const cv::Mat f1 = model.expose(flat, 1), f2 = model.expose(flat, 2);
  SensorParams other = p;
  other.fixedPatternSeed = 78;
  const cv::Mat g2 = SensorModel(other).expose(flat, 2);
  const double pattern = std::pow(p.prnuSigma * muExact, 2);
  const double temporal =
      muExact + dark + p.readNoiseE * p.readNoiseE + p.gainEPerDn * p.gainEPerDn / 12.0;
  const double expected = pattern / (pattern + temporal);
  const double same = correlation(f1, f2), different = correlation(f1, g2);
  std::cout << "PRNU: frame correlation, same sensor " << same << " (expected " << expected
            << "), other fixed_pattern_seed " << different << "\n";
  // Standard error of a correlation over 65536 pixels: < 0.004.
  EXPECT_NEAR(same, expected, 0.02);
  EXPECT_NEAR(different, 0.0, 0.02);
  // The pattern of a window is the crop of the full frame's.
  const FixedPattern full = model.fixedPattern(flat.size(), {0, 0});
  const FixedPattern win = model.fixedPattern({64, 32}, {100, 50});
  EXPECT_EQ(cv::norm(win.gain, full.gain(cv::Rect(100, 50, 64, 32)), cv::NORM_INF), 0.0);
  EXPECT_TRUE(full.darkCurrentEPerS.empty());
}

TEST(Sensor, DarkFramesShowDsnuAndHotPixels) {
  SensorParams p = smallSensor("zeiss", 256, 256);
  p.exposureTimeS = 1.0;
  p.darkCurrentEPerS = 50;
  p.dsnuEPerS = 10;
  p.hotPixelFraction = 0.002;
  p.hotPixelDarkCurrentEPerS = 3000;
  p.fixedPatternSeed = 5;
  const SensorModel model(p);
  const cv::Mat dark(p.height, p.width, CV_32FC1, cv::Scalar(0.0f));
  const FixedPattern fp = model.fixedPattern(dark.size(), {0, 0});
  ASSERT_FALSE(fp.darkCurrentEPerS.empty());
  EXPECT_TRUE(fp.gain.empty());
  // Hot pixels: binomial count (n = 65536, p = 0.002: 131 +- 11).
  const double n = static_cast<double>(dark.total());
  const double expectedHot = n * p.hotPixelFraction;
  const double sdHot = std::sqrt(n * p.hotPixelFraction * (1 - p.hotPixelFraction));
  std::cout << "hot pixels " << fp.hotPixels << " (binomial " << expectedHot << " +- " << sdHot
            << ")\n";
  EXPECT_NEAR(static_cast<double>(fp.hotPixels), expectedHot, 4 * sdHot);
  // DSNU: the other pixels' dark currents have mean dark_current and rms
  // dsnu (the clip at 0 is 5 sigma away).
  const cv::Mat hot = fp.darkCurrentEPerS == p.hotPixelDarkCurrentEPerS;
  EXPECT_EQ(cv::countNonZero(hot), fp.hotPixels);
  cv::Scalar m, sd;
  cv::meanStdDev(fp.darkCurrentEPerS, m, sd, ~hot);
  std::cout << "DSNU: dark current " << m[0] << " +- " << sd[0] << " e-/s (model "
            << p.darkCurrentEPerS << " +- " << p.dsnuEPerS << ")\n";
  const double nCold = n - fp.hotPixels;
  EXPECT_NEAR(m[0], p.darkCurrentEPerS, 4 * p.dsnuEPerS / std::sqrt(nCold));
  EXPECT_NEAR(sd[0], p.dsnuEPerS, 4 * p.dsnuEPerS / std::sqrt(2 * nCold));

  // Dark frames: each pixel's mean over K frames (different noise seeds) is
  // offset + its dark current x t / gain; the residuals are the temporal
  // noise of a K-frame mean, (dark charge + read noise^2 + rounding) / K.
  constexpr int kFrames = 48;
  cv::Mat sum(dark.size(), CV_64FC1, cv::Scalar(0.0));
  for (int k = 0; k < kFrames; ++k) {
    cv::Mat dn;
    model.expose(dark, 1000 + k).convertTo(dn, CV_64F);
    sum += dn;
  }
  const cv::Mat average = sum / kFrames;
  double residual2 = 0, predicted2 = 0, bias = 0;
  for (int y = 0; y < dark.rows; ++y)
    for (int x = 0; x < dark.cols; ++x) {
      const double q = fp.darkCurrentEPerS.at<double>(y, x) * p.exposureTimeS;
      const double model_dn = p.blackOffsetDn + q / p.gainEPerDn;
      const double r = average.at<double>(y, x) - model_dn;
      bias += r;
      residual2 += r * r;
      predicted2 +=
          ((q + p.readNoiseE * p.readNoiseE) / (p.gainEPerDn * p.gainEPerDn) + 1.0 / 12) / kFrames;
    }
  const double rms = std::sqrt(residual2 / n), predictedRms = std::sqrt(predicted2 / n);
  std::cout << "dark frames: per-pixel mean - model: bias " << bias / n << " DN, rms " << rms
            << " DN (temporal noise of a " << kFrames << "-frame mean " << predictedRms << ")\n";
  EXPECT_NEAR(bias / n, 0.0, 4 * predictedRms / std::sqrt(n));
  EXPECT_NEAR(rms, predictedRms, 0.05 * predictedRms);
  // The spatial spread of the frames is the pattern's (3.7 DN rms), far above
  // that residual.
  EXPECT_GT(p.dsnuEPerS * p.exposureTimeS / p.gainEPerDn, 5 * predictedRms);
  // Noise off, every hot pixel is exactly the hot charge.
  const cv::Mat mean = model.expose(dark, 1, SensorNoiseSwitches::none());
  const double hotDn = std::floor(p.hotPixelDarkCurrentEPerS * p.exposureTimeS / p.gainEPerDn +
                                  p.blackOffsetDn + 0.5);
  EXPECT_EQ(cv::countNonZero(mean == hotDn), fp.hotPixels);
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
  expectError(R"({"prnu_sigma": 0.7})", "/prnu_sigma");
  expectError(R"({"vignetting_exponent": -1})", "/vignetting_exponent");
  expectError(R"({"hot_pixel_fraction": 1.5})", "/hot_pixel_fraction");
  expectError(R"({"dsnu_e_per_s": -2})", "/dsnu_e_per_s");
  expectError(R"({"fixed_pattern_seed": -1})", "/fixed_pattern_seed");
  expectError(R"({"cos4_falloff": 1})", "/cos4_falloff");

  auto defects = JsonDocument::parse(
      R"({"cos4_falloff": true, "vignetting_exponent": 1.5, "prnu_sigma": 0.008,
          "dsnu_e_per_s": 3, "hot_pixel_fraction": 1e-4, "hot_pixel_dark_current_e_per_s": 900,
          "fixed_pattern_seed": 4242})",
      "cam.json");
  const SensorParams d = SensorModel::paramsFromJson(defects.root());
  EXPECT_TRUE(d.cos4Falloff);
  EXPECT_EQ(d.vignettingExponent, 1.5);
  EXPECT_EQ(d.prnuSigma, 0.008);
  EXPECT_EQ(d.dsnuEPerS, 3.0);
  EXPECT_EQ(d.hotPixelFraction, 1e-4);
  EXPECT_EQ(d.hotPixelDarkCurrentEPerS, 900.0);
  EXPECT_EQ(d.fixedPatternSeed, 4242u);
  // The presets leave all of it off.
  for (const auto& name : sensorPresetNames()) {
    const SensorParams s = sensorPreset(name);
    EXPECT_FALSE(s.hasVignetting() || s.hasFixedPattern()) << name;
  }
}

}  // namespace
}  // namespace projmark
