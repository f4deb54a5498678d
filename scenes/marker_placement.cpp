#include "scenes/marker_placement.h"

namespace projmark {

MarkerPlacementSpec parseMarkerPlacement(const JsonReader& r) {
  MarkerPlacementSpec s;
  if (auto m = r.optionalObject("marker")) s.marker = parseMarkerSpec(*m);
  if (r.has("count") && r.has("targets"))
    r.fail("expected either \"count\" or \"targets\", not both");
  s.count = static_cast<int>(r.integer("count", 8, {.min = 1, .max = 10000}));
  if (auto t = r.optionalArray("targets")) {
    if (t->size() == 0) t->fail("expected at least one target");
    for (std::size_t i = 0; i < t->size(); ++i) {
      JsonReader e = (*t)[i];
      if (!e.isObject()) e.fail("expected an object {\"position_m\": [x, y, z], \"part\": NAME}");
      MarkerTarget target;
      auto p = e.numbers("position_m", 3);
      target.position = {p[0], p[1], p[2]};
      target.part = e.string("part", "");
      e.finish();
      s.targets.push_back(target);
    }
    s.count = static_cast<int>(s.targets.size());
  }
  s.minSpacingM = r.number("min_spacing_m", s.minSpacingM, {.min = 0});
  s.planarityToleranceM =
      r.number("planarity_tolerance_m", s.planarityToleranceM, {.min = 0, .exclusiveMin = true});
  s.normalToleranceDeg = r.number("normal_tolerance_deg", s.normalToleranceDeg,
                                  {.min = 0, .max = 90, .exclusiveMin = true});
  s.footprintScale = r.number("footprint_scale", s.footprintScale, {.min = 1, .max = 10});
  s.maxIncidenceDeg =
      r.number("max_incidence_deg", s.maxIncidenceDeg, {.min = 0, .max = 90, .exclusiveMin = true});
  s.maxViewDeg =
      r.number("max_view_deg", s.maxViewDeg, {.min = 0, .max = 90, .exclusiveMin = true});
  s.imageMarginPx = r.number("image_margin_px", s.imageMarginPx, {.min = 0});
  s.candidateStepPx = r.number("candidate_step_px", s.candidateStepPx, {.min = 1, .max = 1000});
  if (auto parts = r.optionalArray("parts")) {
    for (std::size_t i = 0; i < parts->size(); ++i) s.parts.push_back((*parts)[i].asString());
  }
  s.seed = static_cast<std::uint64_t>(r.integer("seed", 0, {.min = 0}));
  s.allowFewer = r.boolean("allow_fewer", false);
  r.finish();
  return s;
}

}  // namespace projmark
