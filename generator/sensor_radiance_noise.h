// The sensor's noise in radiance units: what a render's Monte Carlo error is
// measured against when adaptive sampling decides a pixel has enough samples.
//
// A frame pixel's mean charge is N = k L (k = SensorModel::electronsPerRadiance
// at the frame's exposure; the generator keeps the full sensor's per-pixel
// radiometry at every resolution_scale, so k is the same at any scale). Its
// output value has the variance, in electrons^2,
//   var(N) = k L              shot noise (Poisson)               if shot on
//          + dark_current * t dark-current noise (Poisson)       if dark on
//          + read_noise^2     read noise (Gaussian)              if read on
//          + q^2 / 12         rounding to the output's step q
// with q = gain x 2^(adc_bits - 8) e- for 8-bit output (the PNG keeps the top
// 8 ADC bits) and q = gain e- for 16-bit output. In radiance units
//   sigma^2(L) = var(N) / k^2 = var_const + var_per_radiance * L,
//   var_per_radiance = 1 / k (shot on, else 0),
//   var_const = (dark t + read^2 + q^2 / 12) / k^2.
//
// clang-format off
// | input  | type                | unit | meaning                                        |
// |--------|---------------------|------|------------------------------------------------|
// | sensor | SensorParams        | -    | the frame's sensor, at the exposure the render |
// |        |                     |      | is made for (before any exposure cap)          |
// | noise  | SensorNoiseSwitches | -    | which random stages the sensor runs            |
// clang-format on
//
// Why this is safe to stop a pixel against (docs/dataset-spec.md, adaptive):
//   - the output rounding term is noise only where the sensor's own noise
//     dithers it (sigma >~ q / 2; zeiss 8-bit: q = 43 e-, i.e. from a few
//     hundred electrons up); below that the term still bounds the change of
//     output level a small radiance error can make, in the mean;
//   - effects between the render and the sensor only lower the Monte Carlo
//     error relative to this sigma: veiling glare mixes a pixel with a
//     smooth spread of its neighbourhood ((1 - f) L + f G*L, a convex
//     combination: the error shrinks by (1 - f), sigma^2 at most by (1 - f));
//     the exposure cap of overexposure-off frames (applyRadianceEffects) only
//     shortens t after the render, which lowers k and raises sigma in radiance
//     units; full-well clipping and blooming remove noise.
#pragma once

#include "renderer/sensor.h"

namespace projmark {

struct SensorRadianceNoise {
  double varConst = 0;        // (W/(m^2 sr))^2
  double varPerRadiance = 0;  // W/(m^2 sr)
  double variance(double radiance) const { return varConst + varPerRadiance * radiance; }
};

// Output rounding step of a sensor in electrons (see the top of this file).
double outputStepElectrons(const SensorParams& sensor);

SensorRadianceNoise sensorRadianceNoise(const SensorParams& sensor,
                                        const SensorNoiseSwitches& noise = {});

}  // namespace projmark
