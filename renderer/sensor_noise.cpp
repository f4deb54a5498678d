// The random stages of the sensor: charge collection (shot noise and dark
// current) and read-out (read noise, gain, offset, ADC).
//
// Every pixel draws from its own counter-based stream keyed by (seed, stage,
// pixel index), so an exposure is a pure function of (radiance, seed) and rows
// can be processed on any number of threads in any order.
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/rng.h"
#include "renderer/sensor.h"

namespace projmark {
namespace {

// Stream tags, so the charge and read-out stages never share random numbers.
enum class SensorStream : std::uint64_t { Charge = 0x5e11c4a46eull, ReadOut = 0x5e11ead0ull };

template <typename Fn>
void forEachRow(int rows, Fn&& fn) {
  tbb::parallel_for(tbb::blocked_range<int>(0, rows, 16), [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y != r.end(); ++y) fn(y);
  });
}

}  // namespace

cv::Mat SensorModel::sampleCharge(const cv::Mat& meanElectrons, std::uint64_t seed,
                                  const SensorNoiseSwitches& sw) const {
  CV_Assert(meanElectrons.type() == CV_64FC1);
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
