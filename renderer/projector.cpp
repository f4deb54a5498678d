#include "renderer/projector.h"

#include <cmath>

namespace projmark {

ProjectorLight::ProjectorLight(const ProjectorModel& m)
    : model_(&m),
      worldFromProjector_(m.worldFromProjector),
      projectorFromWorld_(m.worldFromProjector.inverse()),
      focal_(m.focalPx()),
      cx_(m.cxPx()),
      cy_(m.cyPx()),
      black_(1.0 / m.contrastRatio),
      invFill_(1.0 / m.fillFactor),
      halfSide_(0.5 * std::sqrt(m.fillFactor)),
      fluxPerPixel_(m.powerW / (double(m.panelWidth) * double(m.panelHeight))),
      invFocus_(1.0 / m.focusDistanceM) {}

}  // namespace projmark
