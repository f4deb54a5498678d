// Names of the samplers (renderer/sampler.h) for command lines and reports.
#include "renderer/sampler.h"

#include "core/error.h"

namespace projmark {

const char* samplerName(Sampler s) {
  return s == Sampler::Sobol ? "sobol" : "independent";
}

Sampler samplerFromName(const std::string& name) {
  if (name == "sobol") return Sampler::Sobol;
  if (name == "independent") return Sampler::Independent;
  throw InputError("sampler: expected \"sobol\" or \"independent\", got \"" + name + "\"");
}

}  // namespace projmark
