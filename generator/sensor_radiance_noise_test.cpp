#include "generator/sensor_radiance_noise.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace projmark {
namespace {

// Exposes a flat radiance on a 128 x 128 sensor (16,384 independent pixel
// streams: as many exposures of one pixel) and returns the variance of the
// output image in radiance units: output levels x (q / k) per level.
double measuredRadianceVariance(const SensorParams& p, double radiance, std::uint64_t seed) {
  SensorParams s = p;
  s.width = s.height = 128;
  SensorModel m(s);
  cv::Mat flat(s.height, s.width, CV_32FC1, cv::Scalar(radiance));
  cv::Mat out = m.exposeToOutput(flat, seed);
  cv::Mat f;
  out.convertTo(f, CV_64F);
  if (s.outputBits == 16) f /= std::ldexp(1.0, 16 - s.adcBits);  // back to ADC codes
  cv::Scalar mean, sd;
  cv::meanStdDev(f, mean, sd);
  // An 8-bit level is q e- (outputStepElectrons); an ADC code is gain e-.
  const double electronsPerLevel = s.outputBits == 16 ? s.gainEPerDn : outputStepElectrons(s);
  return std::pow(sd[0] * electronsPerLevel / m.electronsPerRadiance(), 2);
}

struct Case {
  std::string preset;
  int outputBits;
  double electrons;  // mean photo-electrons of the flat exposure
};

// The model's sigma^2(L) against the sensor pipeline's own noise, converted
// back to radiance, at charge levels where the output rounding is dithered by
// the sensor's noise (sigma >~ q / 2) and below the full well.
TEST(SensorRadianceNoise, MatchesTheExposedVarianceOfAFlatRadiance) {
  const Case cases[] = {
      {"zeiss", 8, 600}, {"zeiss", 8, 2500},     {"zeiss", 8, 8000},      {"zeiss", 16, 0},
      {"zeiss", 16, 40}, {"zeiss", 16, 1000},    {"dslr", 8, 5000},       {"dslr", 8, 20000},
      {"dslr", 16, 100}, {"smartphone", 8, 300}, {"smartphone", 8, 3000}, {"smartphone", 16, 30},
  };
  std::uint64_t seed = 11;
  for (const Case& c : cases) {
    SensorParams p = sensorPreset(c.preset);
    p.outputBits = c.outputBits;
    p.blooming = false;
    const double k = SensorModel(p).electronsPerRadiance();
    const double L = c.electrons / k;
    const double model = sensorRadianceNoise(p).variance(L);
    const double measured = measuredRadianceVariance(p, L, ++seed);
    // 16,384 samples: the variance is known to ~1.1 % (1 sd).
    EXPECT_NEAR(measured / model, 1.0, 0.06)
        << c.preset << " " << c.outputBits << "-bit at " << c.electrons << " e-: measured "
        << measured << ", model " << model << " (W/(m^2 sr))^2";
  }
}

// A longer exposure collects more charge per radiance: the noise in radiance
// units falls (shot noise as 1/t, the constant terms as 1/t^2).
TEST(SensorRadianceNoise, ScalesWithExposureAndNoiseSwitches) {
  SensorParams a = sensorPreset("zeiss");
  SensorParams b = a;
  b.exposureTimeS = 2 * a.exposureTimeS;
  const SensorRadianceNoise na = sensorRadianceNoise(a), nb = sensorRadianceNoise(b);
  EXPECT_NEAR(nb.varPerRadiance, 0.5 * na.varPerRadiance, 1e-12 * na.varPerRadiance);
  // var_const holds dark current (linear in t) and the fixed terms.
  EXPECT_LT(nb.varConst, 0.5 * na.varConst);
  EXPECT_GT(nb.varConst, 0.25 * na.varConst);
  const SensorRadianceNoise off = sensorRadianceNoise(a, SensorNoiseSwitches::none());
  EXPECT_EQ(off.varPerRadiance, 0.0);
  const double k = SensorModel(a).electronsPerRadiance();
  const double q = a.gainEPerDn * 16;  // 12-bit ADC, 8-bit output
  EXPECT_NEAR(off.varConst, q * q / 12 / (k * k), 1e-9 * off.varConst);
}

}  // namespace
}  // namespace projmark
