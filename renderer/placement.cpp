#include "renderer/placement.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

#include <Eigen/Eigenvalues>

#include "core/error.h"
#include "core/math.h"
#include "core/rng.h"
#include "renderer/projection.h"
#include "scenes/coded_marker.h"

namespace projmark {
namespace {

double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  double c = a.normalized().dot(b.normalized());
  return degrees(std::acos(std::clamp(c, -1.0, 1.0)));
}

// Footprint sample offsets on the panel, in units of the footprint radius:
// the centre and rings at 1/3, 2/3 and 1 with 8, 12 and 12 directions.
const std::vector<Eigen::Vector2d>& footprintPattern() {
  static const std::vector<Eigen::Vector2d> pattern = [] {
    std::vector<Eigen::Vector2d> p{{0, 0}};
    const std::pair<double, int> rings[] = {{1.0 / 3, 8}, {2.0 / 3, 12}, {1.0, 12}};
    for (auto [r, n] : rings)
      for (int k = 0; k < n; ++k) {
        double a = 2 * kPi * (k + 0.5 * (n == 12)) / n;
        p.emplace_back(r * std::cos(a), r * std::sin(a));
      }
    return p;
  }();
  return pattern;
}

bool partAllowed(const Scene& scene, const MarkerPlacementSpec& spec, int part) {
  if (spec.parts.empty()) return true;
  return std::find(spec.parts.begin(), spec.parts.end(), scene.parts.at(part).name) !=
         spec.parts.end();
}

}  // namespace

FootprintCheck checkFootprint(const Scene& scene, const SceneGeometry& geometry, int projectorIndex,
                              const MarkerPlacementSpec& spec, const Eigen::Vector2d& panelPx) {
  FootprintCheck out;
  const ProjectorModel& proj = scene.projectors.at(projectorIndex);
  const CameraModel& cam = scene.camera;
  double markerR = markerBoundingRadius(spec.marker);
  double r = spec.footprintScale * markerR;
  out.marker.panelPx = panelPx;
  if (panelPx.x() - markerR - 1 < 0 || panelPx.y() - markerR - 1 < 0 ||
      panelPx.x() + markerR + 1 > proj.panelWidth || panelPx.y() + markerR + 1 > proj.panelHeight) {
    out.reason = "marker outside the panel";
    return out;
  }
  const auto& pattern = footprintPattern();
  std::vector<Eigen::Vector3d> pts, nrm;
  pts.reserve(pattern.size());
  int part = -1;
  for (const Eigen::Vector2d& o : pattern) {
    auto hit = geometry.intersect(panelRay(proj, panelPx + r * o));
    if (!hit) {
      out.reason = "footprint leaves the part";
      return out;
    }
    if (part < 0) part = hit->part;
    if (hit->part != part) {
      out.reason = "footprint spans two parts";
      return out;
    }
    pts.push_back(hit->position);
    nrm.push_back(hit->shadingNormal);
  }
  out.marker.part = part;
  out.marker.world = pts[0];
  if (!partAllowed(scene, spec, part)) {
    out.reason = "part not selected";
    return out;
  }
  // Least-squares plane: normal = eigenvector of the smallest eigenvalue.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) cov += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  Eigen::Vector3d n = eig.eigenvectors().col(0).normalized();
  Eigen::Vector3d toProjector = proj.worldFromProjector.translation() - pts[0];
  if (n.dot(toProjector) < 0) n = -n;
  out.marker.normal = n;
  double planarity = 0, normalDev = 0;
  for (std::size_t k = 0; k < pts.size(); ++k) {
    planarity = std::max(planarity, std::abs((pts[k] - mean).dot(n)));
    normalDev = std::max(normalDev, angleDeg(nrm[k], n));
  }
  out.marker.planarityM = planarity;
  out.marker.normalDeviationDeg = normalDev;
  if (planarity > spec.planarityToleranceM) {
    out.reason = "surface not flat within planarity_tolerance_m";
    return out;
  }
  if (normalDev > spec.normalToleranceDeg) {
    out.reason = "surface normals vary beyond normal_tolerance_deg";
    return out;
  }
  out.marker.incidenceDeg = angleDeg(n, toProjector);
  if (out.marker.incidenceDeg > spec.maxIncidenceDeg) {
    out.reason = "incidence angle above max_incidence_deg";
    return out;
  }
  Eigen::Vector3d camPos = cam.worldFromCamera.translation();
  out.marker.viewDeg = angleDeg(n, camPos - pts[0]);
  if (out.marker.viewDeg > spec.maxViewDeg) {
    out.reason = "viewing angle above max_view_deg (or camera behind the surface)";
    return out;
  }
  for (const auto& p : pts) {
    auto px = projectToImage(cam, p);
    if (!px || px->x() < spec.imageMarginPx || px->y() < spec.imageMarginPx ||
        px->x() > cam.width - 1 - spec.imageMarginPx ||
        px->y() > cam.height - 1 - spec.imageMarginPx) {
      out.reason = "footprint outside the camera image";
      return out;
    }
    if (geometry.occluded(p, camPos)) {
      out.reason = "footprint hidden from the camera";
      return out;
    }
  }
  out.marker.imagePx = *projectToImage(cam, pts[0]);
  out.ok = true;
  return out;
}

std::vector<PlacedMarker> placeMarkers(const Scene& scene, const SceneGeometry& geometry,
                                       int projectorIndex, const MarkerPlacementSpec& spec,
                                       const ProgressCallback& progress) {
  if (projectorIndex < 0 || projectorIndex >= static_cast<int>(scene.projectors.size()))
    throw InputError("placement: no projector " + std::to_string(projectorIndex));
  for (const auto& name : spec.parts) {
    bool found = std::any_of(scene.parts.begin(), scene.parts.end(),
                             [&](const Part& p) { return p.name == name; });
    if (!found) throw InputError("placement: no part named \"" + name + "\" in the scene");
  }
  validateMarkerSpec(spec.marker);
  const ProjectorModel& proj = scene.projectors[projectorIndex];
  double markerR = markerBoundingRadius(spec.marker);
  double footprintR = spec.footprintScale * markerR;
  int firstId = 0;
  if (!proj.markerIds.empty()) {
    double mn, mx;
    cv::minMaxLoc(proj.markerIds, &mn, &mx);
    firstId = static_cast<int>(std::max(-1.0, mx)) + 1;
  }

  std::vector<PlacedMarker> placed;
  auto assignCodes = [&](std::vector<PlacedMarker>& list) {
    if (spec.marker.shape != MarkerShape::Coded) return;
    for (std::size_t k = 0; k < list.size(); ++k)
      list[k].codeId = static_cast<int>((spec.marker.codeId + k) % codedMarkerIdCount());
  };
  auto spacedOut = [&](const PlacedMarker& m) {
    for (const auto& q : placed) {
      if ((q.panelPx - m.panelPx).norm() < 2 * footprintR) return false;
      if ((q.world - m.world).norm() < spec.minSpacingM) return false;
    }
    return true;
  };

  if (!spec.targets.empty()) {
    for (std::size_t i = 0; i < spec.targets.size(); ++i) {
      const MarkerTarget& t = spec.targets[i];
      Eigen::Vector3d world = t.position;
      if (!t.part.empty()) {
        auto it = std::find_if(scene.parts.begin(), scene.parts.end(),
                               [&](const Part& p) { return p.name == t.part; });
        if (it == scene.parts.end())
          throw InputError("placement: target " + std::to_string(i) + ": no part named \"" +
                           t.part + "\"");
        world = it->worldFromPart * (it->scale * t.position);
      }
      std::ostringstream where;
      where << "placement: target " << i << " at (" << world.transpose() << ") m";
      auto panel = projectToPanel(proj, world);
      if (!panel || !insidePanel(proj, *panel))
        throw InputError(where.str() + " is outside the projector's field of view");
      auto hit = geometry.intersect(panelRay(proj, *panel));
      if (!hit || (hit->position - world).norm() > 0.002)
        throw InputError(where.str() +
                         " is not on the first surface the projector lights there (hidden or off "
                         "the part by more than 2 mm)");
      FootprintCheck c = checkFootprint(scene, geometry, projectorIndex, spec, *panel);
      if (!c.ok) throw InputError(where.str() + ": " + c.reason);
      c.marker.id = firstId + static_cast<int>(i);
      placed.push_back(c.marker);
    }
    assignCodes(placed);
    return placed;
  }

  // Seeded, jittered candidate grid visited in a seeded random order.
  double step = spec.candidateStepPx, margin = markerR + 1;
  std::vector<Eigen::Vector2d> candidates;
  Rng jitter{spec.seed, 0x706c6163ull};
  for (double y = margin + 0.5 * step; y <= proj.panelHeight - margin; y += step)
    for (double x = margin + 0.5 * step; x <= proj.panelWidth - margin; x += step) {
      double jx = jitter.uniform(-0.5, 0.5) * step, jy = jitter.uniform(-0.5, 0.5) * step;
      candidates.emplace_back(std::clamp(x + jx, margin, proj.panelWidth - margin),
                              std::clamp(y + jy, margin, proj.panelHeight - margin));
    }
  Rng order{spec.seed, 0x6f726465ull};
  for (std::size_t i = candidates.size(); i > 1; --i)
    std::swap(candidates[i - 1], candidates[order.below(i)]);

  Progress pr{"placement", 0, candidates.size(), "candidates"};
  for (std::size_t i = 0; i < candidates.size() && static_cast<int>(placed.size()) < spec.count;
       ++i) {
    if (progress && i % 256 == 0) {
      pr.done = i;
      progress(pr);
    }
    PlacedMarker probe;
    probe.panelPx = candidates[i];
    // Cheap panel-spacing test first; the 3-D test needs the hit.
    bool panelFree = std::all_of(placed.begin(), placed.end(), [&](const PlacedMarker& q) {
      return (q.panelPx - probe.panelPx).norm() >= 2 * footprintR;
    });
    if (!panelFree) continue;
    FootprintCheck c = checkFootprint(scene, geometry, projectorIndex, spec, candidates[i]);
    if (!c.ok || !spacedOut(c.marker)) continue;
    c.marker.id = firstId + static_cast<int>(placed.size());
    placed.push_back(c.marker);
  }
  if (progress) {
    pr.done = candidates.size();
    progress(pr);
  }
  assignCodes(placed);
  if (static_cast<int>(placed.size()) < spec.count && !spec.allowFewer) {
    std::ostringstream msg;
    msg << "placement: only " << placed.size() << " of " << spec.count
        << " markers fit on flat, visible regions (min_spacing_m " << spec.minSpacingM
        << ", planarity_tolerance_m " << spec.planarityToleranceM
        << "); relax the limits, lower count, or set allow_fewer";
    throw InputError(msg.str());
  }
  return placed;
}

void drawPlacedMarkers(ProjectorModel& projector, const MarkerSpec& marker,
                       const std::vector<PlacedMarker>& placed) {
  if (projector.panel.empty()) projector.clearPanel();
  for (const auto& m : placed) {
    MarkerSpec spec = marker;
    if (spec.shape == MarkerShape::Coded && m.codeId >= 0) spec.codeId = m.codeId;
    drawMarker(spec, {m.panelPx.x(), m.panelPx.y()}, m.id, projector.panel, projector.markerIds);
  }
}

std::vector<std::vector<PlacedMarker>> applyPlacements(Scene& scene,
                                                       const SceneGeometry& geometry) {
  std::vector<std::vector<PlacedMarker>> out(scene.projectors.size());
  for (std::size_t i = 0; i < scene.projectors.size(); ++i) {
    ProjectorModel& p = scene.projectors[i];
    if (!p.placement) continue;
    out[i] = placeMarkers(scene, geometry, static_cast<int>(i), *p.placement);
    drawPlacedMarkers(p, p.placement->marker, out[i]);
  }
  return out;
}

}  // namespace projmark
