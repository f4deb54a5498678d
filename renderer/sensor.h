// Camera sensor: in-band radiance at each pixel -> digital numbers (DN).
//
// Stages, in the order the charge sees them (each callable on its own):
//   1. meanElectrons: the camera equation (below) x the relative
//                     illumination x the PRNU gain -> mean photo-electrons
//   2. sampleCharge:  Poisson shot noise on photo-electrons, plus dark current
//                     (Poisson with mean dark_current * t, per pixel with
//                     DSNU and hot pixels)
//   3. bloom:         charge above the full well spills into the 4 neighbours
//                     (fraction bloom_spill, the rest is drained by the
//                     anti-blooming gate); total charge is conserved; then
//                     every pixel is clipped at the full well
//   4. readOut:       Gaussian read noise (e-), gain (e-/DN), black offset,
//                     rounding to integers, ADC clipping to [0, 2^adc_bits - 1]
//   5. toOutput:      DN scaled to the output bit depth (8 or 16 bit PNG)
//
// Camera equation (on-axis, object far away compared with the focal length;
// magnification ~0.03 at 570 mm, so the (1+m)^2 term is dropped):
//   E [W/m^2] = L * T * pi / (4 N^2)
//   electrons = E * A_pixel * t * QE / (h c / lambda_eff)
// with L the renderer's in-band radiance [W/(m^2 sr)], T the lens
// transmittance, N the f-number of the camera lens, A_pixel = pitch^2 (fill
// factor folded into QE), t the exposure time. For a spectrum flat in
// [band_min, band_max], the photon count equals that at the band centre, so
// lambda_eff = (band_min + band_max) / 2. The f-number here sets brightness;
// the renderer's thin-lens aperture sets defocus (blur off -> pinhole camera
// with the same exposure), and the render command sets it from the scene's
// camera f-number.
//
// clang-format off
// | name (JSON)                    | type   | unit      | zeiss default | meaning                                   |
// |--------------------------------|--------|-----------|---------------|-------------------------------------------|
// | width, height                  | int    | px        | 4896 x 3264   | resolution                                |
// | pixel_pitch_um                 | double | um        | 3.45          | pixel pitch (square pixels)               |
// | focal_length_mm                | double | mm        | 16            | the preset's lens (FOV ~ 600 mm wide at   |
// |                                |        |           |               | 570 mm); the scene camera uses it unless  |
// |                                |        |           |               | it sets its own                           |
// | f_number                       | double | -         | 8             | lens f-number (brightness)                |
// | exposure_ms                    | double | ms        | 250           | exposure time                             |
// | lens_transmittance             | double | -         | 0.85          | lens (+ band-pass filter) T               |
// | quantum_efficiency             | double | e-/photon | 0.65          | QE in the band (incl. fill factor)        |
// | band_min_nm, band_max_nm       | double | nm        | 440, 480      | spectral band of the radiance             |
// | dark_current_e_per_s           | double | e-/s      | 1.0           | dark current                              |
// | read_noise_e                   | double | e- rms    | 2.3           | read noise                                |
// | full_well_e                    | double | e-        | 10500         | full-well capacity                        |
// | blooming                       | bool   | -         | true          | spill charge above the full well          |
// | bloom_spill                    | double | -         | 0.5           | fraction of the excess that spills        |
// | gain_e_per_dn                  | double | e-/DN     | 2.7           | conversion gain                           |
// | adc_bits                       | int    | bit       | 12            | 8, 10, 12, 14 or 16                       |
// | black_offset_dn                | double | DN        | 64            | offset added before the ADC               |
// | output_bits                    | int    | bit       | 8             | PNG depth, 8 or 16                        |
// | cos4_falloff                   | bool   | -         | false         | x cos^4 of the chief-ray angle            |
// | vignetting_exponent            | double | -         | 0 [0, 16]     | x cos^e of the chief-ray angle            |
// | prnu_sigma                     | double | -         | 0 [0, 0.5]    | rms of the per-pixel gain around 1        |
// | dsnu_e_per_s                   | double | e-/s      | 0 [0, inf)    | rms of the per-pixel dark current         |
// | hot_pixel_fraction             | double | -         | 0 [0, 1]      | share of hot pixels                       |
// | hot_pixel_dark_current_e_per_s | double | e-/s      | 1000 [0, inf) | a hot pixel's dark current                |
// | fixed_pattern_seed             | int    | -         | 0 [0, 2^53]   | key of the sensor's fixed pattern         |
// clang-format on
//
// Relative illumination (stage 1): cos^n(theta) of the image-space chief-ray
// angle (n = 4 with cos4_falloff, + vignetting_exponent for the lens's
// optical and mechanical vignetting). Fixed pattern (per pixel, the same in
// every exposure of the sensor): gain max(0, 1 + prnu_sigma z1) on the
// photo-electrons (stage 1), dark current max(0, dark_current + dsnu z2)
// in stage 2, or hot_pixel_dark_current for a share hot_pixel_fraction of
// the pixels; z1, z2 standard normal.
//
// See docs/sensor.md for the presets ("zeiss", "dslr", "smartphone") and the
// sources of their values.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace projmark {

class JsonReader;
struct CameraModel;

struct SensorParams {
  int width = 4896;
  int height = 3264;
  double pixelPitchUm = 3.45;
  double focalLengthMm = 16.0;
  double fNumber = 8.0;
  double exposureTimeS = 0.25;
  double lensTransmittance = 0.85;
  double quantumEfficiency = 0.65;
  double bandMinNm = 440.0;
  double bandMaxNm = 480.0;
  double darkCurrentEPerS = 1.0;
  double readNoiseE = 2.3;
  double fullWellE = 10500.0;
  bool blooming = true;
  double bloomSpill = 0.5;
  double gainEPerDn = 2.7;
  int adcBits = 12;
  double blackOffsetDn = 64.0;
  int outputBits = 8;
  // Relative illumination and fixed pattern (docs/sensor.md); the defaults
  // switch every one of them off.
  bool cos4Falloff = false;                  // natural fall-off: x cos^4 of the chief-ray angle
  double vignettingExponent = 0.0;           // optical/mechanical vignetting: x cos^e of that angle
  double prnuSigma = 0.0;                    // rms of the per-pixel gain around 1 (PRNU)
  double dsnuEPerS = 0.0;                    // e-/s rms of the per-pixel dark current (DSNU)
  double hotPixelFraction = 0.0;             // share of pixels with the hot dark current
  double hotPixelDarkCurrentEPerS = 1000.0;  // e-/s, a hot pixel's dark current
  std::uint64_t fixedPatternSeed = 0;  // the sensor's own pattern (not the frame's noise seed)

  bool hasVignetting() const { return cos4Falloff || vignettingExponent > 0; }
  bool hasFixedPattern() const { return prnuSigma > 0 || dsnuEPerS > 0 || hotPixelFraction > 0; }
  // Throws InputError naming the parameter if a value is out of range.
  void validate() const;
  double sensorWidthMm() const { return width * pixelPitchUm * 1e-3; }
  double sensorHeightMm() const { return height * pixelPitchUm * 1e-3; }
  int adcMax() const { return (1 << adcBits) - 1; }
};

// Presets by name: "zeiss" (ZEISS COMET Pro AE-like, 4896x3264, blue band),
// "dslr" (Canon EOS 760D-like, 6000x4000), "smartphone" (Xiaomi Mi A2-like,
// 4000x3000). Throws InputError for an unknown name.
SensorParams sensorPreset(const std::string& name);
const std::vector<std::string>& sensorPresetNames();

// Where an exposed image lies on the sensor. The fixed pattern of a pixel is
// keyed by its full-frame position (origin + image position), so a window
// of the frame shows the frame's pattern. The relative illumination follows
// the image-space chief ray of pixel (x, y) (image coordinates, pixel
// centres at integers): tan(theta) = |((x - cx) / fx, (y - cy) / fy)|.
struct SensorImageGeometry {
  cv::Point origin{0, 0};  // full-frame pixel of the image's pixel (0, 0)
  double fxPx = 0, fyPx = 0, cxPx = 0, cyPx = 0;
};
// The whole sensor behind its own lens: origin 0, fx = fy = focal length /
// pixel pitch, principal point at the image centre.
SensorImageGeometry fullFrameGeometry(const SensorParams& p);
// A scene camera's pixels (a window made with cameraWindow keeps the full
// frame's principal point in its own pixel coordinates) with the window's
// full-frame origin.
SensorImageGeometry sensorImageGeometry(const CameraModel& camera, cv::Point origin = {0, 0});

// The fixed pattern of an image: per-pixel gain (PRNU) and dark current
// (DSNU, hot pixels), CV_64FC1, empty when that part is off.
struct FixedPattern {
  cv::Mat gain;              // x photo-electrons
  cv::Mat darkCurrentEPerS;  // replaces dark_current_e_per_s
  std::int64_t hotPixels = 0;
};

// Which random parts of the sensor are simulated; all off gives the
// noise-free mean (still quantised), and repeated exposures are identical.
struct SensorNoiseSwitches {
  bool shot = true;  // Poisson photon noise
  bool dark = true;  // Poisson dark-current noise (its mean is always added)
  bool read = true;  // Gaussian read noise
  static SensorNoiseSwitches none() { return {false, false, false}; }
};

// Result of the blooming stage: how the charge moved.
struct BloomStats {
  double totalBefore = 0;  // e-
  double totalAfter = 0;   // e- left in pixels
  double drained = 0;      // e- removed by the anti-blooming drain
  std::int64_t saturatedPixels = 0;
};

class SensorModel {
 public:
  explicit SensorModel(SensorParams p);
  // {"preset": "zeiss", "exposure_ms": 250, ...overrides using the JSON names
  // of the table above}. Without "preset", "zeiss" is the base. Unknown
  // fields are rejected.
  static SensorModel fromJson(const JsonReader& r);
  // The same, returning the parameters only.
  static SensorParams paramsFromJson(const JsonReader& r);

  const SensorParams& params() const { return p_; }

  // Mean photo-electrons per unit radiance [e- per W/(m^2 sr)].
  double electronsPerRadiance() const;
  // Radiance that fills the full well in one exposure [W/(m^2 sr)].
  double saturationRadiance() const;

  // Full pipeline: radiance CV_32FC1 [W/(m^2 sr)] -> raw DN, CV_16UC1 in
  // [0, 2^adc_bits - 1]. Pixel noise is keyed by (seed, stage, pixel index):
  // the same seed gives the same bytes on any thread count. Without a
  // geometry the image is the whole sensor (fullFrameGeometry).
  cv::Mat expose(const cv::Mat& radiance, std::uint64_t seed,
                 const SensorNoiseSwitches& sw = {}) const;
  cv::Mat expose(const cv::Mat& radiance, std::uint64_t seed, const SensorNoiseSwitches& sw,
                 const SensorImageGeometry& geometry) const;
  // expose() followed by toOutput(): CV_8UC1 (output_bits 8) or CV_16UC1.
  cv::Mat exposeToOutput(const cv::Mat& radiance, std::uint64_t seed,
                         const SensorNoiseSwitches& sw = {}) const;
  cv::Mat exposeToOutput(const cv::Mat& radiance, std::uint64_t seed, const SensorNoiseSwitches& sw,
                         const SensorImageGeometry& geometry) const;

  // Stages (see the top of this file). Charge images are CV_64FC1 in e-.
  // meanElectrons: the camera equation, times the relative illumination
  // and the PRNU gain when they are on.
  cv::Mat meanElectrons(const cv::Mat& radiance) const;
  cv::Mat meanElectrons(const cv::Mat& radiance, const SensorImageGeometry& geometry) const;
  // darkCurrentEPerS: CV_64FC1 per-pixel dark current (FixedPattern), or
  // empty for dark_current_e_per_s everywhere.
  cv::Mat sampleCharge(const cv::Mat& meanElectrons, std::uint64_t seed,
                       const SensorNoiseSwitches& sw = {},
                       const cv::Mat& darkCurrentEPerS = cv::Mat()) const;
  BloomStats bloom(cv::Mat& charge) const;  // in place; clips at the full well
  cv::Mat readOut(const cv::Mat& charge, std::uint64_t seed,
                  const SensorNoiseSwitches& sw = {}) const;  // -> CV_16UC1 DN
  // Raw DN -> output depth: 8 bit keeps the top 8 ADC bits (DN >> (bits-8)),
  // 16 bit shifts left (DN << (16-bits)). CV_8UC1 or CV_16UC1.
  cv::Mat toOutput(const cv::Mat& dn) const;

  // cos^n(theta) per pixel (n = 4 with cos4_falloff, + vignetting_exponent),
  // CV_64FC1 of `size`; all 1 when both are off.
  cv::Mat relativeIllumination(cv::Size size, const SensorImageGeometry& geometry) const;
  // The sensor's fixed pattern over an image of `size` at `origin`: every
  // pixel draws from Rng{fixed_pattern_seed, tag, full-frame x, y}, so the
  // pattern is the same in every exposure and every window.
  FixedPattern fixedPattern(cv::Size size, cv::Point origin) const;

 private:
  // Radiance -> mean photo-electrons on axis (the camera equation alone).
  cv::Mat cameraEquation(const cv::Mat& radiance) const;
  // The camera equation x relative illumination x gain (empty: 1).
  cv::Mat meanElectrons(const cv::Mat& radiance, const SensorImageGeometry& geometry,
                        const cv::Mat& gain) const;
  cv::Mat sampleChargeWithDarkMap(const cv::Mat& meanElectrons, std::uint64_t seed,
                                  const SensorNoiseSwitches& sw,
                                  const cv::Mat& darkCurrentEPerS) const;

  SensorParams p_;
};

// Encodes an output image (CV_8UC1 or CV_16UC1) as a grey PNG and writes it
// atomically. Throws std::runtime_error naming the file on failure.
void writeSensorPng(const std::filesystem::path& path, const cv::Mat& image);

}  // namespace projmark
