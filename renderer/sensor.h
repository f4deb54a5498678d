// Camera sensor: in-band radiance at each pixel -> digital numbers (DN).
//
// Stages, in the order the charge sees them (each callable on its own):
//   1. meanElectrons: the camera equation (below) -> mean photo-electrons
//   2. sampleCharge:  Poisson shot noise on photo-electrons, plus dark current
//                     (Poisson with mean dark_current * t)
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
// | name (JSON)           | type   | unit      | zeiss default | meaning |
// |-----------------------|--------|-----------|---------------|--------------------------------------|
// | width, height         | int    | px        | 4896 x 3264   | resolution | | pixel_pitch_um |
// double | um        | 3.45          | pixel pitch (square pixels)          | | focal_length_mm |
// double | mm        | 16            | the preset's lens (FOV ~ 600 mm wide | | |        | | | at
// 570 mm); the scene camera uses it | |                       |        |           | | unless it
// sets its own               | | f_number              | double | -         | 8             | lens
// f-number (brightness)           | | exposure_ms           | double | ms        | 250           |
// exposure time                        | | lens_transmittance    | double | -         | 0.85 | lens
// (+ band-pass filter) T          | | quantum_efficiency    | double | e-/photon | 0.65          |
// QE in the band (incl. fill factor)   | | band_min_nm           | double | nm        | 440 |
// spectral band of the radiance        | | band_max_nm           | double | nm        | 480 | | |
// dark_current_e_per_s  | double | e-/s      | 1.0           | dark current | | read_noise_e |
// double | e- rms    | 2.3           | read noise                           | | full_well_e |
// double | e-        | 10500         | full-well capacity                   | | blooming | bool   |
// -         | true          | spill charge above the full well     | | bloom_spill           |
// double | -         | 0.5           | fraction of the excess that spills   | | gain_e_per_dn |
// double | e-/DN     | 2.7           | conversion gain                      | | adc_bits | int    |
// bit       | 12            | 8, 10, 12, 14 or 16                  | | black_offset_dn       |
// double | DN        | 64            | offset added before the ADC          | | output_bits | int
// | bit       | 8             | PNG depth, 8 or 16                   |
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
  // the same seed gives the same bytes on any thread count.
  cv::Mat expose(const cv::Mat& radiance, std::uint64_t seed,
                 const SensorNoiseSwitches& sw = {}) const;
  // expose() followed by toOutput(): CV_8UC1 (output_bits 8) or CV_16UC1.
  cv::Mat exposeToOutput(const cv::Mat& radiance, std::uint64_t seed,
                         const SensorNoiseSwitches& sw = {}) const;

  // Stages (see the top of this file). Charge images are CV_64FC1 in e-.
  cv::Mat meanElectrons(const cv::Mat& radiance) const;
  cv::Mat sampleCharge(const cv::Mat& meanElectrons, std::uint64_t seed,
                       const SensorNoiseSwitches& sw = {}) const;
  BloomStats bloom(cv::Mat& charge) const;  // in place; clips at the full well
  cv::Mat readOut(const cv::Mat& charge, std::uint64_t seed,
                  const SensorNoiseSwitches& sw = {}) const;  // -> CV_16UC1 DN
  // Raw DN -> output depth: 8 bit keeps the top 8 ADC bits (DN >> (bits-8)),
  // 16 bit shifts left (DN << (16-bits)). CV_8UC1 or CV_16UC1.
  cv::Mat toOutput(const cv::Mat& dn) const;

 private:
  SensorParams p_;
};

// Encodes an output image (CV_8UC1 or CV_16UC1) as a grey PNG and writes it
// atomically. Throws std::runtime_error naming the file on failure.
void writeSensorPng(const std::filesystem::path& path, const cv::Mat& image);

}  // namespace projmark
