#include "generator/frame_render.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "core/rng.h"
#include "renderer/projection.h"

namespace projmark {

namespace {

double secondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// Projector power that puts a white panel pixel at the target to
// marker_level x saturation radiance at the nominal exposure, measured with
// an 8 x 8 probe at the image point of the target, direct light only.
double calibrateProjectorPower(const FrameRecipe& recipe, const SceneGeometry& geo,
                               const FrameOptions& options) {
  Scene probe = recipe.scene;
  probe.lamps.clear();
  probe.dome = DomeLight{};
  const CameraModel& full = recipe.scene.camera;
  auto px = projectToImage(full, recipe.target);
  Eigen::Vector2d c = px ? *px : Eigen::Vector2d(full.cxPx(), full.cyPx());
  probe.camera = cameraWindow(full, cv::Rect(static_cast<int>(std::lround(c.x())) - 4,
                                             static_cast<int>(std::lround(c.y())) - 4, 8, 8));
  ProjectorModel& p = probe.projectors[0];
  p.powerW = 1.0;
  // A white panel with no markers: an empty panel is full white and an
  // empty id map gives every pixel -1 (ProjectorLight::panelTransmission,
  // the integrator's marker AOV), the same light as a panel of 1.0 and an id
  // map of -1, without filling two panel-sized images per frame (~18 MB at
  // 1920 x 1200). (cv::Mat copies share pixels: the frame keeps its panel.)
  p.panel = cv::Mat();
  p.markerIds = cv::Mat();
  RenderSettings rs;
  rs.spp = 4;
  rs.maxDepth = 1;
  // A white panel's mean over 64 pixels needs no aperture points: the
  // calibration keeps its bytes with every projector_lens_points.
  rs.projectorLensPoints = 1;
  rs.seed = recipe.probeSeed;
  rs.threads = options.threads;
  options.applyTo(rs);
  rs.aovs = false;  // only projectorLight is read
  RenderResult r = render(probe, geo, rs);
  double k = cv::mean(r.projectorLight)[0];  // radiance per watt
  SensorParams nominal = recipe.sensor;
  nominal.exposureTimeS = recipe.nominalExposureS;
  double lSat = SensorModel(nominal).saturationRadiance();
  if (!(k > 0)) return 1.0;
  return recipe.markerLevel * lSat / k;
}

// The inputs of the labels from a render (its radiance after the radiance
// effects) and its exposure.
LabelInputs labelInputs(const RenderResult& r, const cv::Mat& dn, const SensorParams& sensor,
                        double fillFactor) {
  LabelInputs in;
  in.dn = dn;
  in.radiance = r.radiance;
  in.projectorLight = r.projectorLight;
  in.markerId = r.markerId;
  in.projectorPx = r.projectorPx;
  in.blackDn = sensor.blackOffsetDn;
  double satDn = std::min<double>(sensor.adcMax(),
                                  sensor.blackOffsetDn + sensor.fullWellE / sensor.gainEPerDn);
  in.saturationDn = satDn - 3 * sensor.readNoiseE / sensor.gainEPerDn - 1;
  in.fillFactor = fillFactor;
  return in;
}

// The grid rule at the sensor's own pixel pitch. At resolution_scale 0.25 a
// frame pixel spans about two projector pixels, so no grid can show in it,
// but the paper labelled what the real (full-resolution) camera saw: each
// validation/test marker's box is rendered again at full sensor resolution
// (same scene, optics and per-pixel radiometry; a few pixels of margin) and
// its grid contrast measured there. Every other rule keeps the frame's
// evidence.
void labelGridAtSensorResolution(const FrameRecipe& recipe, const Scene& scene,
                                 const SensorParams& sensor, const RenderSettings& rs,
                                 const LabelInputs& in, const cv::Mat& unglared,
                                 const FrameOptions& options, RenderedFrame& out) {
  const double scale = recipe.resolutionScale;
  const double k = 1.0 / scale;
  const SceneGeometry& geo = recipe.geometry();
  // Veiling glare spreads light over 8-40 frame pixels, far wider than a
  // window, so a window cannot blur itself: it gets the frame's glare
  // term, recovered from the frame before and after the effect
  // (after = (1 - f) before + f spread), resampled to sensor pixels.
  cv::Mat spread;
  const double f = recipe.values.strayLightFraction.value_or(0);
  if (!unglared.empty()) spread = (out.aov.radiance - (1.0 - f) * unglared) / f;
  const CameraModel& cam = scene.camera;
  CameraModel sensorCam = cam;
  sensorCam.width = static_cast<int>(std::lround(cam.width * k));
  sensorCam.height = static_cast<int>(std::lround(cam.height * k));
  sensorCam.principalOffsetPx = cam.principalOffsetPx * k;
  for (MarkerLabel& l : out.labels) {
    // The window only replaces the grid evidence, and the grid rule comes
    // after the exclusion and overexposure rules, which read the frame's
    // evidence alone (classifyExposure): such a marker keeps its class
    // whatever the window shows.
    if (!recipe.gridWindowForEveryMarker && classPrecedesGridRule(l.exposure)) continue;
    const cv::Rect& b = l.region.box;
    constexpr int kMargin = 4;  // full-resolution px around the box
    cv::Rect w(static_cast<int>(std::floor(b.x * k)) - kMargin,
               static_cast<int>(std::floor(b.y * k)) - kMargin,
               static_cast<int>(std::ceil(b.width * k)) + 2 * kMargin,
               static_cast<int>(std::ceil(b.height * k)) + 2 * kMargin);
    w &= cv::Rect(0, 0, sensorCam.width, sensorCam.height);
    if (w.area() <= 0) continue;
    Scene zoom = scene;
    zoom.camera = cameraWindow(sensorCam, w);
    RenderSettings zs = rs;
    zs.seed = gridRenderSeed(recipe, l.region.id);
    // The window measures the grid's contrast for the label and is never an
    // output pixel: the marker pixels' lower tolerance (adaptive.
    // marker_tolerance / marker_spp) buys nothing here, and without it the
    // evidence is that of a spec without them.
    zs.adaptive.markerTolerance = 0;
    zs.adaptive.markerSpp = 0;
    RenderResult z = render(zoom, geo, zs);
    out.embreeRays += double(z.stats.intersectRays + z.stats.shadowRays);
    if (!spread.empty())
      z.radiance = (1.0 - f) * z.radiance + f * resampleToSensorWindow(spread, w, scale);
    SensorParams zsp = sensor;
    zsp.width = w.width;
    zsp.height = w.height;
    SensorModel zm(zsp);
    LabelInputs zin = in;
    // The window's full-resolution camera and its place on the sensor.
    zin.dn =
        zm.expose(z.radiance, gridSensorSeed(recipe, l.region.id),
                  sensorNoiseSwitches(recipe.effects), sensorImageGeometry(zoom.camera, w.tl()));
    zin.radiance = z.radiance;
    zin.projectorLight = z.projectorLight;
    zin.markerId = z.markerId;
    zin.projectorPx = z.projectorPx;
    for (const MarkerRegion& r : markerRegions(z.markerId)) {
      if (r.id != l.region.id) continue;
      const ExposureEvidence ze = measureMarker(zin, r, options.thresholds);
      l.evidence.gridContrast = ze.gridContrast;
      l.evidence.gridZ = ze.gridZ;
      l.evidence.gridMeasuredAtSensorResolution = true;
      l.exposure = classifyExposure(l.evidence, options.thresholds);
    }
  }
}

}  // namespace

RenderedFrame renderFrame(const DatasetSpec& spec, const FrameRecipe& recipe,
                          const FrameOptions& options) {
  const SceneGeometry& geo = recipe.geometry();
  const EffectSwitches& fx = recipe.effects;
  const EffectValues& values = recipe.values;
  const SetKind set = recipe.item.set;
  const bool valTest = set == SetKind::Validation || set == SetKind::Test;
  RenderedFrame out;
  out.markerRotationDeg.reserve(recipe.sites.size());
  for (const MarkerSite& s : recipe.sites) out.markerRotationDeg.push_back(s.rotationDeg);
  out.rotated = recipe.rotated;
  out.parameters = recipe.parameters;

  const auto tProbe = std::chrono::steady_clock::now();
  Scene scene = recipe.scene;
  ProjectorModel& proj = scene.projectors[0];
  proj.powerW =
      values.projectorPowerScale.value_or(1.0) * calibrateProjectorPower(recipe, geo, options);
  CameraModel& cam = scene.camera;
  if (recipe.window.area() > 0) cam = cameraWindow(cam, recipe.window);
  SensorParams sensor = recipe.sensor;
  sensor.width = cam.width;
  sensor.height = cam.height;
  const SensorParams asRendered = sensor;  // the radiance effects may shorten its exposure

  RenderSettings rs = recipe.render;
  rs.threads = options.threads;
  options.applyTo(rs);
  out.sensorNoise = sensorRadianceNoise(sensor, sensorNoiseSwitches(fx));
  if (rs.adaptive.minSpp > 0) {
    // Against the sensor this frame is exposed with; the class windows below
    // copy these settings (same per-pixel radiometry at full resolution).
    // No early stop for pixels past the full well: blooming (on with
    // overexposure, the only case that keeps such an exposure) spreads a
    // saturated region's excess charge into its neighbours, so those pixels
    // still need their radiance.
    rs.adaptive.varConst = out.sensorNoise.varConst;
    rs.adaptive.varPerRadiance = out.sensorNoise.varPerRadiance;
  }
  const bool glare = fx.overexposure && values.strayLightFraction.value_or(0) > 0 &&
                     values.glareSigmaPx.value_or(0) > 0;
  cv::Mat unglared;
  LabelInputs in;
  bool rerendered = false;
  out.renderSeconds = secondsSince(tProbe);  // the power probe
  for (bool capped = !recipe.windowCap.empty();;) {
    const auto tPass = std::chrono::steady_clock::now();
    rs.sampleCap = capped ? recipe.windowCap : cv::Mat();
    out.aov = render(scene, geo, rs);
    out.cameraRays += double(out.aov.stats.cameraSamples);
    out.fixedSppCameraRays = double(cam.width) * cam.height * rs.spp;
    unglared = valTest && glare ? out.aov.radiance.clone() : cv::Mat();
    RadianceAfterEffects after = applyRadianceEffects(fx, values, out.aov.radiance, asRendered);
    out.aov.radiance = after.radiance;
    sensor.exposureTimeS = after.exposureTimeS;
    out.embreeRays += double(out.aov.stats.intersectRays + out.aov.stats.shadowRays);
    out.renderSeconds += secondsSince(tPass);
    const auto tLabels = std::chrono::steady_clock::now();
    SensorModel model(sensor);
    out.dn = model.expose(out.aov.radiance, recipe.sensorSeed, sensorNoiseSwitches(fx),
                          sensorImageGeometry(cam, recipe.window.tl()));
    out.output = model.toOutput(out.dn);
    in = labelInputs(out.aov, out.dn, sensor, proj.fillFactor);
    if (recipe.markersWanted > 0) out.labels = labelMarkers(in, options.thresholds);
    out.sensorSeconds += secondsSince(tLabels);
    if (!capped) break;
    // Every crop that becomes a positive must lie in the pixels rendered at
    // spp. The crop rectangles come from the marker's predicted extent (5
    // px of margin); should a measured box outgrow its rectangle, the
    // window is rendered again without the cap (same seeds: the bytes of a
    // recipe without windowCap).
    bool inside = true;
    for (const PositiveCrop& pc : positiveCrops(spec, out, options.thresholds))
      inside = inside && cv::countNonZero(recipe.windowCap(pc.crop)) == 0;
    if (inside) break;
    capped = false;
    rerendered = true;
  }
  if (set == SetKind::Positives && out.parameters.contains("window")) {
    out.parameters["context_spp"] = recipe.windowCap.empty() ? spec.spp : kWindowContextSpp;
    if (rerendered) out.parameters["context_rerendered"] = true;
  }
  const auto tSensor = std::chrono::steady_clock::now();
  if (valTest && recipe.resolutionScale < 0.999 && !out.labels.empty())
    labelGridAtSensorResolution(recipe, scene, sensor, rs, in, unglared, options, out);
  out.sensorSeconds += secondsSince(tSensor);

  const double exposureMs = sensor.exposureTimeS * 1e3;
  out.parameters["effects"] = nlohmann::json::parse(values.toJson());
  out.parameters["exposure_ms"] = round4(exposureMs);
  out.parameters["markers_placed"] = static_cast<int>(recipe.sites.size());
  out.parameters["projector_power_w"] = proj.powerW;
  out.parameters["fill_factor"] = round4(proj.fillFactor);
  if (set == SetKind::Negatives && spec.negatives.litFraction > 0)
    out.parameters["panel_level"] = recipe.litLevel < 0 ? 0.0 : round4(recipe.litLevel);
  out.attributes = {{"part", recipe.partName},
                    {"sensor", recipe.sensorName},
                    {"exposure_ms", round4(exposureMs)},
                    {"tilt_deg", round4(values.tiltDeg.value_or(0))},
                    {"preset", spec.effects.preset}};
  if (recipe.item.pose >= 0) {
    out.attributes["pose"] = recipe.item.pose;
    out.attributes["session"] = recipe.item.session;
  }
  return out;
}

cv::Mat resampleToSensorWindow(const cv::Mat& frameImage, const cv::Rect& sensorWindow,
                               double scale) {
  // Sensor pixel (x, y) of the window has its centre at frame pixel
  // ((w.x + x + 0.5) scale - 0.5, ...): pixel centres, not corners, align.
  const cv::Rect& w = sensorWindow;
  cv::Matx23d m(scale, 0, (w.x + 0.5) * scale - 0.5, 0, scale, (w.y + 0.5) * scale - 0.5);
  cv::Mat up;
  cv::warpAffine(frameImage, up, m, w.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                 cv::BORDER_REFLECT);
  return up;
}

std::vector<PositiveCrop> positiveCrops(const DatasetSpec& spec, const RenderedFrame& fr,
                                        const LabelThresholds& thresholds) {
  std::vector<PositiveCrop> out;
  const cv::Rect frame(0, 0, fr.output.cols, fr.output.rows);
  for (std::size_t i = 0; i < fr.labels.size(); ++i) {
    const MarkerLabel& l = fr.labels[i];
    if (l.exposure == ExposureClass::Excluded) continue;
    // A positive must show its marker: one drowned in saturation (or too
    // dark) stands less than minSignalFraction out of its ring.
    if (l.evidence.signalFraction < thresholds.minSignalFraction) continue;
    cv::Rect crop = positiveCropRect(l.region.box, spec.primitiveToBackground, spec.sampleSize);
    if ((crop & frame) != crop) continue;
    // A positive shows exactly one marker.
    cv::Mat ids = fr.aov.markerId(crop);
    bool alone = true;
    for (int y = 0; y < ids.rows && alone; ++y)
      for (int x = 0; x < ids.cols; ++x) {
        int id = ids.at<int>(y, x);
        if (id >= 0 && id != l.region.id) {
          alone = false;
          break;
        }
      }
    if (alone) out.push_back({i, crop});
  }
  return out;
}

}  // namespace projmark
