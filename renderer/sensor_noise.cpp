// The random stages of the sensor: charge collection (shot noise and dark
// current) and read-out (read noise, gain, offset, ADC), and the sensor's
// fixed pattern (PRNU, DSNU, hot pixels).
//
// Every pixel draws from its own counter-based stream keyed by (seed, stage,
// pixel index), so an exposure is a pure function of (radiance, seed) and rows
// can be processed on any number of threads in any order. The fixed pattern
// is keyed by (fixed_pattern_seed, full-frame x, y) instead: a property of
// the sensor, the same in every exposure whatever its noise seed.
#include <algorithm>
#include <cmath>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/rng.h"
#include "renderer/sensor.h"

namespace projmark {
namespace {

// Stream tags, so the charge and read-out stages never share random numbers.
enum class SensorStream : std::uint64_t {
  Charge = 0x5e11c4a46eull,
  ReadOut = 0x5e11ead0ull,
  FixedPattern = 0x5e11f1ed9a7ull
};

template <typename Fn>
void forEachRow(int rows, Fn&& fn) {
  tbb::parallel_for(tbb::blocked_range<int>(0, rows, 16), [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y != r.end(); ++y) fn(y);
  });
}

}  // namespace

FixedPattern SensorModel::fixedPattern(cv::Size size, cv::Point origin) const {
  FixedPattern fp;
  const bool gain = p_.prnuSigma > 0;
  const bool dark = p_.dsnuEPerS > 0 || p_.hotPixelFraction > 0;
  if (gain) fp.gain.create(size, CV_64FC1);
  if (dark) fp.darkCurrentEPerS.create(size, CV_64FC1);
  if (!gain && !dark) return fp;
  std::vector<std::int64_t> hot(size.height, 0);
  forEachRow(size.height, [&](int y) {
    const std::int64_t fy = static_cast<std::int64_t>(origin.y) + y;
    double* g = gain ? fp.gain.ptr<double>(y) : nullptr;
    double* d = dark ? fp.darkCurrentEPerS.ptr<double>(y) : nullptr;
    for (int x = 0; x < size.width; ++x) {
      const std::int64_t fx = static_cast<std::int64_t>(origin.x) + x;
      Rng rng{p_.fixedPatternSeed, static_cast<std::uint64_t>(SensorStream::FixedPattern),
              static_cast<std::uint64_t>(fx), static_cast<std::uint64_t>(fy)};
      // Always three draws in this order: each part's pattern is the same
      // whichever of the others is on. A gain or a dark current below 0
      // cannot be (clipped; negligible while sigma <= mean / 3).
      const double nGain = rng.normal(), nDark = rng.normal(), uHot = rng.uniform();
      if (g) g[x] = std::max(0.0, 1.0 + p_.prnuSigma * nGain);
      if (d) {
        const bool isHot = uHot < p_.hotPixelFraction;
        hot[y] += isHot;
        d[x] = isHot ? p_.hotPixelDarkCurrentEPerS
                     : std::max(0.0, p_.darkCurrentEPerS + p_.dsnuEPerS * nDark);
      }
    }
  });
  for (std::int64_t h : hot) fp.hotPixels += h;
  return fp;
}

cv::Mat SensorModel::sampleCharge(const cv::Mat& meanElectrons, std::uint64_t seed,
                                  const SensorNoiseSwitches& sw,
                                  const cv::Mat& darkCurrentEPerS) const {
  CV_Assert(meanElectrons.type() == CV_64FC1);
  if (!darkCurrentEPerS.empty()) {
    CV_Assert(darkCurrentEPerS.type() == CV_64FC1 &&
              darkCurrentEPerS.size() == meanElectrons.size());
    return sampleChargeWithDarkMap(meanElectrons, seed, sw, darkCurrentEPerS);
  }
  const double darkMean = p_.darkCurrentEPerS * p_.exposureTimeS;
  // Rng::poisson's inversion branch (0 < mean <= 64) with exp(-mean) hoisted.
  const bool darkByInversion = darkMean > 0 && darkMean <= 64.0;
  const double darkExp = darkByInversion ? std::exp(-darkMean) : 0.0;
  cv::Mat charge(meanElectrons.size(), CV_64FC1);
  const int width = meanElectrons.cols;
  forEachRow(meanElectrons.rows, [&](int y) {
    const double* in = meanElectrons.ptr<double>(y);
    double* out = charge.ptr<double>(y);
    for (int x = 0; x < width; ++x) {
      const std::uint64_t pixel = static_cast<std::uint64_t>(y) * width + x;
      Rng rng{seed, static_cast<std::uint64_t>(SensorStream::Charge), pixel};
      const double photo = sw.shot ? static_cast<double>(rng.poisson(in[x])) : in[x];
      const double dark =
          !sw.dark ? darkMean
                   : static_cast<double>(darkByInversion ? rng.poissonSmall(darkMean, darkExp)
                                                         : rng.poisson(darkMean));
      out[x] = photo + dark;
    }
  });
  return charge;
}

cv::Mat SensorModel::sampleChargeWithDarkMap(const cv::Mat& meanElectrons, std::uint64_t seed,
                                             const SensorNoiseSwitches& sw,
                                             const cv::Mat& darkCurrentEPerS) const {
  // The same stream and draw order as the uniform dark current below.
  cv::Mat charge(meanElectrons.size(), CV_64FC1);
  const int width = meanElectrons.cols;
  const double t = p_.exposureTimeS;
  forEachRow(meanElectrons.rows, [&](int y) {
    const double* in = meanElectrons.ptr<double>(y);
    const double* rate = darkCurrentEPerS.ptr<double>(y);
    double* out = charge.ptr<double>(y);
    for (int x = 0; x < width; ++x) {
      const std::uint64_t pixel = static_cast<std::uint64_t>(y) * width + x;
      Rng rng{seed, static_cast<std::uint64_t>(SensorStream::Charge), pixel};
      const double photo = sw.shot ? static_cast<double>(rng.poisson(in[x])) : in[x];
      const double darkMean = rate[x] * t;
      out[x] = photo + (sw.dark ? static_cast<double>(rng.poisson(darkMean)) : darkMean);
    }
  });
  return charge;
}

cv::Mat SensorModel::readOut(const cv::Mat& charge, std::uint64_t seed,
                             const SensorNoiseSwitches& sw) const {
  CV_Assert(charge.type() == CV_64FC1);
  cv::Mat dn(charge.size(), CV_16UC1);
  const int width = charge.cols;
  const double invGain = 1.0 / p_.gainEPerDn;
  const double maxDn = p_.adcMax();
  forEachRow(charge.rows, [&](int y) {
    const double* in = charge.ptr<double>(y);
    std::uint16_t* out = dn.ptr<std::uint16_t>(y);
    for (int x = 0; x < width; ++x) {
      double e = in[x];
      if (sw.read && p_.readNoiseE > 0) {
        const std::uint64_t pixel = static_cast<std::uint64_t>(y) * width + x;
        Rng rng{seed, static_cast<std::uint64_t>(SensorStream::ReadOut), pixel};
        e += p_.readNoiseE * rng.normal();
      }
      // The ADC rounds to the nearest code and clips at both ends of its range.
      const double v = std::floor(e * invGain + p_.blackOffsetDn + 0.5);
      out[x] = static_cast<std::uint16_t>(std::clamp(v, 0.0, maxDn));
    }
  });
  return dn;
}

}  // namespace projmark
