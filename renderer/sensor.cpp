// Sensor parameters, presets, JSON factory and the exposure pipeline. The
// random stages live in sensor_noise.cpp, blooming in sensor_blooming.cpp.
#include "renderer/sensor.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <opencv2/imgcodecs.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/json_reader.h"
#include "core/math.h"
#include "scenes/scene.h"

namespace projmark {
namespace {

constexpr double kPlanck = 6.62607015e-34;      // J s
constexpr double kSpeedOfLight = 2.99792458e8;  // m/s

[[noreturn]] void badParam(const std::string& name, const std::string& what) {
  throwInputError("", "", "sensor parameter " + name + ": " + what);
}

}  // namespace

void SensorParams::validate() const {
  auto positive = [](const char* n, double v) {
    if (!(v > 0) || !std::isfinite(v)) badParam(n, "expected a finite number > 0");
  };
  auto nonNegative = [](const char* n, double v) {
    if (!(v >= 0) || !std::isfinite(v)) badParam(n, "expected a finite number >= 0");
  };
  auto unit = [](const char* n, double v) {
    if (!(v >= 0 && v <= 1)) badParam(n, "expected a number in [0, 1]");
  };
  if (width < 1 || height < 1) badParam("width/height", "expected >= 1 px");
  positive("pixel_pitch_um", pixelPitchUm);
  positive("focal_length_mm", focalLengthMm);
  positive("f_number", fNumber);
  nonNegative("exposure_ms", exposureTimeS);
  unit("lens_transmittance", lensTransmittance);
  unit("quantum_efficiency", quantumEfficiency);
  positive("band_min_nm", bandMinNm);
  if (!(bandMaxNm >= bandMinNm)) badParam("band_max_nm", "expected >= band_min_nm");
  nonNegative("dark_current_e_per_s", darkCurrentEPerS);
  nonNegative("read_noise_e", readNoiseE);
  positive("full_well_e", fullWellE);
  unit("bloom_spill", bloomSpill);
  positive("gain_e_per_dn", gainEPerDn);
  if (adcBits != 8 && adcBits != 10 && adcBits != 12 && adcBits != 14 && adcBits != 16)
    badParam("adc_bits", "expected 8, 10, 12, 14 or 16");
  nonNegative("black_offset_dn", blackOffsetDn);
  if (blackOffsetDn > adcMax()) badParam("black_offset_dn", "expected <= 2^adc_bits - 1");
  if (outputBits != 8 && outputBits != 16) badParam("output_bits", "expected 8 or 16");
  if (!(vignettingExponent >= 0 && vignettingExponent <= 16))
    badParam("vignetting_exponent", "expected a number in [0, 16]");
  if (!(prnuSigma >= 0 && prnuSigma <= 0.5))
    badParam("prnu_sigma", "expected a number in [0, 0.5]");
  nonNegative("dsnu_e_per_s", dsnuEPerS);
  unit("hot_pixel_fraction", hotPixelFraction);
  nonNegative("hot_pixel_dark_current_e_per_s", hotPixelDarkCurrentEPerS);
}

SensorParams sensorPreset(const std::string& name) {
  SensorParams p;  // the member defaults are the "zeiss" preset
  if (name == "zeiss") return p;
  if (name == "dslr") {
    // Canon EOS 760D-like: APS-C 22.3 x 14.9 mm CMOS, 6000 x 4000 px, 14-bit
    // raw, ISO 100: full well ~25 ke-, read noise ~8 e-, Canon black level
    // 2048 DN. White light over the visible band.
    p.width = 6000;
    p.height = 4000;
    p.pixelPitchUm = 3.72;
    p.focalLengthMm = 18.0;
    p.fNumber = 8.0;
    p.exposureTimeS = 0.05;
    p.lensTransmittance = 0.9;
    p.quantumEfficiency = 0.40;
    p.bandMinNm = 400.0;
    p.bandMaxNm = 700.0;
    p.darkCurrentEPerS = 0.5;
    p.readNoiseE = 8.0;
    p.fullWellE = 25000.0;
    p.gainEPerDn = 1.75;
    p.adcBits = 14;
    p.blackOffsetDn = 2048.0;
    return p;
  }
  if (name == "smartphone") {
    // Xiaomi Mi A2-like main camera: Sony IMX486-class BSI sensor, 4000 x 3000
    // px of 1.25 um, f/1.75, ~4 mm lens, 10-bit raw: full well ~4.6 ke-.
    p.width = 4000;
    p.height = 3000;
    p.pixelPitchUm = 1.25;
    p.focalLengthMm = 3.94;
    p.fNumber = 1.75;
    p.exposureTimeS = 0.02;
    p.lensTransmittance = 0.85;
    p.quantumEfficiency = 0.70;
    p.bandMinNm = 400.0;
    p.bandMaxNm = 700.0;
    p.darkCurrentEPerS = 5.0;
    p.readNoiseE = 2.0;
    p.fullWellE = 4600.0;
    p.gainEPerDn = 4.6;
    p.adcBits = 10;
    p.blackOffsetDn = 16.0;
    return p;
  }
  throwInputError("", "",
                  "unknown sensor preset \"" + name + "\" (expected zeiss, dslr or smartphone)");
}

const std::vector<std::string>& sensorPresetNames() {
  static const std::vector<std::string> names = {"zeiss", "dslr", "smartphone"};
  return names;
}

SensorParams SensorModel::paramsFromJson(const JsonReader& r) {
  SensorParams p = sensorPreset(r.choice("preset", sensorPresetNames(), std::string("zeiss")));
  const NumberRange positive{.min = 0.0, .max = std::nullopt, .exclusiveMin = true};
  const NumberRange nonNegative{.min = 0.0, .max = std::nullopt};
  const NumberRange unit{.min = 0.0, .max = 1.0};
  p.width = static_cast<int>(r.integer("width", p.width, {.min = 1, .max = 65536}));
  p.height = static_cast<int>(r.integer("height", p.height, {.min = 1, .max = 65536}));
  p.pixelPitchUm = r.number("pixel_pitch_um", p.pixelPitchUm, positive);
  p.focalLengthMm = r.number("focal_length_mm", p.focalLengthMm, positive);
  p.fNumber = r.number("f_number", p.fNumber, positive);
  p.exposureTimeS = 1e-3 * r.number("exposure_ms", p.exposureTimeS * 1e3, nonNegative);
  p.lensTransmittance = r.number("lens_transmittance", p.lensTransmittance, unit);
  p.quantumEfficiency = r.number("quantum_efficiency", p.quantumEfficiency, unit);
  p.bandMinNm = r.number("band_min_nm", p.bandMinNm, positive);
  p.bandMaxNm = r.number("band_max_nm", p.bandMaxNm, {.min = p.bandMinNm, .max = std::nullopt});
  p.darkCurrentEPerS = r.number("dark_current_e_per_s", p.darkCurrentEPerS, nonNegative);
  p.readNoiseE = r.number("read_noise_e", p.readNoiseE, nonNegative);
  p.fullWellE = r.number("full_well_e", p.fullWellE, positive);
  p.blooming = r.boolean("blooming", p.blooming);
  p.bloomSpill = r.number("bloom_spill", p.bloomSpill, unit);
  p.gainEPerDn = r.number("gain_e_per_dn", p.gainEPerDn, positive);
  if (r.has("adc_bits")) {
    const auto bits = r.integer("adc_bits", {.min = 8, .max = 16});
    if (bits % 2 != 0) r.failAt("adc_bits", "expected 8, 10, 12, 14 or 16");
    p.adcBits = static_cast<int>(bits);
  }
  p.blackOffsetDn = r.number("black_offset_dn", p.blackOffsetDn,
                             {.min = 0.0, .max = static_cast<double>(p.adcMax())});
  if (r.has("output_bits")) {
    const auto bits = r.integer("output_bits");
    if (bits != 8 && bits != 16) r.failAt("output_bits", "expected 8 or 16");
    p.outputBits = static_cast<int>(bits);
  }
  p.cos4Falloff = r.boolean("cos4_falloff", p.cos4Falloff);
  p.vignettingExponent =
      r.number("vignetting_exponent", p.vignettingExponent, {.min = 0.0, .max = 16.0});
  p.prnuSigma = r.number("prnu_sigma", p.prnuSigma, {.min = 0.0, .max = 0.5});
  p.dsnuEPerS = r.number("dsnu_e_per_s", p.dsnuEPerS, nonNegative);
  p.hotPixelFraction = r.number("hot_pixel_fraction", p.hotPixelFraction, unit);
  p.hotPixelDarkCurrentEPerS =
      r.number("hot_pixel_dark_current_e_per_s", p.hotPixelDarkCurrentEPerS, nonNegative);
  // Integers up to 2^53: exact in the JSON number a spec carries.
  p.fixedPatternSeed = static_cast<std::uint64_t>(
      r.integer("fixed_pattern_seed", static_cast<std::int64_t>(p.fixedPatternSeed),
                {.min = 0.0, .max = 9007199254740992.0}));
  r.finish();
  p.validate();
  return p;
}

SensorModel::SensorModel(SensorParams p) : p_(std::move(p)) {
  p_.validate();
}

SensorModel SensorModel::fromJson(const JsonReader& r) {
  return SensorModel(paramsFromJson(r));
}

double SensorModel::electronsPerRadiance() const {
  const double irradiancePerRadiance = p_.lensTransmittance * kPi / (4.0 * p_.fNumber * p_.fNumber);
  const double pixelArea = std::pow(p_.pixelPitchUm * 1e-6, 2);      // m^2
  const double lambda = 0.5 * (p_.bandMinNm + p_.bandMaxNm) * 1e-9;  // m
  const double photonEnergy = kPlanck * kSpeedOfLight / lambda;      // J
  return irradiancePerRadiance * pixelArea * p_.exposureTimeS * p_.quantumEfficiency / photonEnergy;
}

double SensorModel::saturationRadiance() const {
  const double k = electronsPerRadiance();
  return k > 0 ? p_.fullWellE / k : std::numeric_limits<double>::infinity();
}

SensorImageGeometry fullFrameGeometry(const SensorParams& p) {
  SensorImageGeometry g;
  g.fxPx = g.fyPx = p.focalLengthMm / (p.pixelPitchUm * 1e-3);
  g.cxPx = 0.5 * (p.width - 1);
  g.cyPx = 0.5 * (p.height - 1);
  return g;
}

SensorImageGeometry sensorImageGeometry(const CameraModel& camera, cv::Point origin) {
  SensorImageGeometry g;
  g.origin = origin;
  g.fxPx = camera.fxPx();
  g.fyPx = camera.fyPx();
  g.cxPx = camera.cxPx();
  g.cyPx = camera.cyPx();
  return g;
}

cv::Mat SensorModel::relativeIllumination(cv::Size size, const SensorImageGeometry& g) const {
  cv::Mat ri(size, CV_64FC1, cv::Scalar(1.0));
  if (!p_.hasVignetting()) return ri;
  if (!(g.fxPx > 0) || !(g.fyPx > 0))
    throw std::invalid_argument(
        "SensorModel::relativeIllumination: focal length in px must be > 0");
  // cos^n(theta) = (1 + tan^2 theta)^(-n/2).
  const double halfPower = -0.5 * ((p_.cos4Falloff ? 4.0 : 0.0) + p_.vignettingExponent);
  tbb::parallel_for(tbb::blocked_range<int>(0, size.height, 32),
                    [&](const tbb::blocked_range<int>& r) {
                      for (int y = r.begin(); y != r.end(); ++y) {
                        const double v = (y - g.cyPx) / g.fyPx;
                        double* out = ri.ptr<double>(y);
                        for (int x = 0; x < size.width; ++x) {
                          const double u = (x - g.cxPx) / g.fxPx;
                          out[x] = std::pow(1.0 + u * u + v * v, halfPower);
                        }
                      }
                    });
  return ri;
}

cv::Mat SensorModel::meanElectrons(const cv::Mat& radiance) const {
  return meanElectrons(radiance, fullFrameGeometry(p_));
}

cv::Mat SensorModel::meanElectrons(const cv::Mat& radiance,
                                   const SensorImageGeometry& geometry) const {
  const cv::Mat gain =
      p_.prnuSigma > 0 ? fixedPattern(radiance.size(), geometry.origin).gain : cv::Mat();
  return meanElectrons(radiance, geometry, gain);
}

cv::Mat SensorModel::meanElectrons(const cv::Mat& radiance, const SensorImageGeometry& geometry,
                                   const cv::Mat& gain) const {
  cv::Mat e = cameraEquation(radiance);
  if (p_.hasVignetting()) e = e.mul(relativeIllumination(e.size(), geometry));
  if (!gain.empty()) e = e.mul(gain);
  return e;
}

cv::Mat SensorModel::cameraEquation(const cv::Mat& radiance) const {
  if (radiance.empty() || radiance.channels() != 1)
    throw std::invalid_argument("SensorModel::meanElectrons: expected a 1-channel radiance image");
  const double k = electronsPerRadiance();
  cv::Mat e;
  if (radiance.depth() != CV_32F) {
    radiance.convertTo(e, CV_64FC1, k);
    // Negative or NaN radiance cannot come from light; treat it as dark.
    cv::Mat bad = ~(e >= 0.0);  // also catches NaN (comparisons are false)
    e.setTo(0.0, bad);
    return e;
  }
  // The renderer's float radiance: one pass over rows on the threads instead
  // of convertTo, a comparison mask and a masked setTo (three serial passes
  // and a mask image per frame); the same values (a float times k in double,
  // negative or NaN to 0; +0 for a zero, which every later stage treats as
  // -0). Sensor.MeanElectronsOfFloatRadianceMatchesConvertTo compares.
  e.create(radiance.size(), CV_64FC1);
  tbb::parallel_for(tbb::blocked_range<int>(0, radiance.rows, 32),
                    [&](const tbb::blocked_range<int>& r) {
                      for (int y = r.begin(); y != r.end(); ++y) {
                        const float* in = radiance.ptr<float>(y);
                        double* out = e.ptr<double>(y);
                        for (int x = 0; x < radiance.cols; ++x) {
                          const double v = static_cast<double>(in[x]) * k;
                          out[x] = v > 0.0 ? v : 0.0;
                        }
                      }
                    });
  return e;
}

cv::Mat SensorModel::expose(const cv::Mat& radiance, std::uint64_t seed,
                            const SensorNoiseSwitches& sw) const {
  return expose(radiance, seed, sw, fullFrameGeometry(p_));
}

cv::Mat SensorModel::expose(const cv::Mat& radiance, std::uint64_t seed,
                            const SensorNoiseSwitches& sw,
                            const SensorImageGeometry& geometry) const {
  // One pattern for both stages (gain and dark current); empty when off.
  const FixedPattern fp = fixedPattern(radiance.size(), geometry.origin);
  cv::Mat charge =
      sampleCharge(meanElectrons(radiance, geometry, fp.gain), seed, sw, fp.darkCurrentEPerS);
  bloom(charge);
  return readOut(charge, seed, sw);
}

cv::Mat SensorModel::exposeToOutput(const cv::Mat& radiance, std::uint64_t seed,
                                    const SensorNoiseSwitches& sw) const {
  return toOutput(expose(radiance, seed, sw));
}

cv::Mat SensorModel::exposeToOutput(const cv::Mat& radiance, std::uint64_t seed,
                                    const SensorNoiseSwitches& sw,
                                    const SensorImageGeometry& geometry) const {
  return toOutput(expose(radiance, seed, sw, geometry));
}

cv::Mat SensorModel::toOutput(const cv::Mat& dn) const {
  CV_Assert(dn.type() == CV_16UC1);
  // 8 bit keeps the top 8 bits of the ADC range (truncation, like a camera's
  // 8-bit output of a higher-bit ADC); 16 bit scales the ADC range up.
  const bool eight = p_.outputBits == 8;
  const int shift = eight ? p_.adcBits - 8 : 16 - p_.adcBits;
  cv::Mat out(dn.size(), eight ? CV_8UC1 : CV_16UC1);
  for (int y = 0; y < dn.rows; ++y) {
    const std::uint16_t* in = dn.ptr<std::uint16_t>(y);
    if (eight) {
      std::uint8_t* o = out.ptr<std::uint8_t>(y);
      for (int x = 0; x < dn.cols; ++x)
        o[x] = static_cast<std::uint8_t>(std::min(in[x] >> shift, 255));
    } else {
      std::uint16_t* o = out.ptr<std::uint16_t>(y);
      for (int x = 0; x < dn.cols; ++x) o[x] = static_cast<std::uint16_t>(in[x] << shift);
    }
  }
  return out;
}

void writeSensorPng(const std::filesystem::path& path, const cv::Mat& image) {
  if (image.type() != CV_8UC1 && image.type() != CV_16UC1)
    throw std::runtime_error(path.string() + ": sensor PNG must be CV_8UC1 or CV_16UC1");
  std::vector<uchar> bytes;
  if (!cv::imencode(".png", image, bytes))
    throw std::runtime_error(path.string() + ": PNG encoding failed");
  writeFileAtomic(path,
                  std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

}  // namespace projmark
