#include "generator/sensor_radiance_noise.h"

#include <cmath>
#include <stdexcept>

namespace projmark {

double outputStepElectrons(const SensorParams& sensor) {
  const int dropped = sensor.outputBits == 8 ? sensor.adcBits - 8 : 0;
  return sensor.gainEPerDn * std::ldexp(1.0, dropped);
}

SensorRadianceNoise sensorRadianceNoise(const SensorParams& sensor,
                                        const SensorNoiseSwitches& noise) {
  const double k = SensorModel(sensor).electronsPerRadiance();
  if (!(k > 0))
    throw std::invalid_argument("sensorRadianceNoise: the sensor collects no charge (t = 0?)");
  const double q = outputStepElectrons(sensor);
  double varE = q * q / 12.0;
  if (noise.dark) varE += sensor.darkCurrentEPerS * sensor.exposureTimeS;
  if (noise.read) varE += sensor.readNoiseE * sensor.readNoiseE;
  SensorRadianceNoise n;
  n.varConst = varE / (k * k);
  n.varPerRadiance = noise.shot ? 1.0 / k : 0.0;
  return n;
}

}  // namespace projmark
