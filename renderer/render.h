// The path tracer's entry point: a Scene in, linear radiance and AOVs out.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "core/enum_names.h"
#include "core/progress.h"
#include "renderer/sampler.h"
#include "scenes/scene.h"

namespace projmark {

class RayObserver;  // renderer/ray_observer.h

// Where a render's rays went, per path vertex depth (0 = the camera ray and
// the lights sampled at its hit); depths past the last slot are added to it.
struct DepthRays {
  std::uint64_t intersect = 0;          // camera (depth 0) or BSDF-sampled rays cast
  std::uint64_t escaped = 0;            // of those, met nothing (the dome's radiance, maybe 0)
  std::uint64_t lowThroughput = 0;      // of those, cast with path throughput < 0.1
  std::uint64_t projectorShadow = 0;    // next-event rays to a projector aperture
  std::uint64_t projectorOccluded = 0;  // of those, blocked (contributed nothing)
  std::uint64_t lampShadow = 0;         // next-event rays to a lamp
  std::uint64_t lampOccluded = 0;       // of those, blocked
};
inline constexpr int kStatDepths = 8;

struct RenderStats {
  std::uint64_t intersectRays = 0;  // camera, bounce and AOV chief rays (rtcIntersect1)
  std::uint64_t shadowRays = 0;     // next-event and AOV visibility rays (rtcOccluded1)
  double seconds = 0;               // wall time of the tracing (not the BVH build)
  std::uint64_t cameraSamples = 0;  // camera paths traced (pixels x spp without adaptive sampling)
  std::uint64_t aovRays = 0;  // of the rays above, the AOV chief and visibility rays (0: aovs off)
  std::uint64_t rouletteStops = 0;  // paths ended by Russian roulette
  // projector next-event rays not traced (RenderSettings::blackLevelRayRate)
  std::uint64_t blackLevelSkipped = 0;
  // Projector next-event estimates at camera hits that averaged the panel
  // over the pixel's footprint (RenderSettings::projectorFootprint), and of
  // those the ones whose footprint was too large and took the point.
  std::uint64_t footprintSamples = 0, footprintPointed = 0;
  double bvhBuildSeconds = 0;  // wall time of the traced scene's BVH build (TraceScene), if built
  int bvhBuilds = 0;  // renders that built their traced scene (lamps not in SceneGeometry's cache)
  DepthRays byDepth[kStatDepths];
  void add(const RenderStats& o);  // sums every count and the BVH builds (not seconds)
};

// How next-event estimation reaches the area lamps at a path vertex. Every
// is the default: with a few similar lamps one-sample selection saves rays
// but costs more in variance (docs/scene-format.md); it can pay with many
// lamps of which few matter at a point.
enum class LampSampling {
  Every,           // one shadow ray to every emitting lamp
  OneByIntensity,  // one lamp, picked with probability proportional to its
                   // radiance x area / distance^2 (renderer/render.cpp);
                   // unbiased, 1 ray instead of one per lamp
};
inline constexpr EnumNames<LampSampling, 2> kLampSamplingNames{
    "lamp sampling",
    {{{LampSampling::Every, "every"}, {LampSampling::OneByIntensity, "one_by_intensity"}}}};

// Per-pixel adaptive sample count (off by default): once a pixel's Monte
// Carlo standard error is well below the sensor's own noise sigma(L), more
// samples change nothing the sensor can show, so the pixel stops. Sample k
// of a pixel uses the same random stream whether or not the pixel stops
// later, so a pixel that stops at n samples has the bytes of the spp = n
// render. Stopping on an estimated variance is biased toward runs of
// samples that agree; docs/scene-format.md "Adaptive sampling" gives the
// bias and why minSpp 4 is the least to use.
//
// SampleVariance stops a pixel on s^2 / n. With Sampler::Sobol the scrambled
// net's error falls faster than s / sqrt(n) says, so NetHalves compares the
// two halves of a pixel's n = 2^k samples (each a net), pooled over aligned
// 4 x 4 blocks that stop together; A - B is uncorrelated with A + B, so
// stopping on it does not favour one side.
enum class AdaptiveCriterion {
  SampleVariance,  // per pixel: s^2 / n <= tolerance^2 sigma^2(mean)
  NetHalves,       // per 4 x 4 block: (A - B)^2 / 4 against tolerance^2 sigma^2
};

struct AdaptiveSampling {
  int minSpp = 0;  // 0: off, every pixel gets RenderSettings::spp samples
  // A pixel stops once it has n >= minSpp samples (checked every minSpp samples, n <= spp)
  // and the standard error of its mean radiance, s / sqrt(n) (s: the sample standard
  // deviation of its per-sample `radiance` values), is at most tolerance * sigma(mean),
  // sigma^2(L) = varConst + varPerRadiance * L: a sensor's noise in radiance units.
  // A pixel with sigma^2 = 0 never stops early (no sensor noise to hide in), nor
  // one with a single sample (no variance estimate).
  double tolerance = 0.5;
  double varConst = 0;        // (W/(m^2 sr))^2
  double varPerRadiance = 0;  // W/(m^2 sr)
  // NetHalves: checked every minSpp samples (minSpp even); with r_p =
  // (A_p - B_p)^2 / (4 sigma^2(mean_p)) per pixel (A_p, B_p: the means of
  // its first and second n / 2 samples), a block stops once the mean of its
  // r_p is <= tolerance^2 and no r_p exceeds pixelFactor x tolerance^2 (one
  // edge pixel among smooth ones keeps its block going). A pixel with sigma
  // = 0 keeps its block going.
  AdaptiveCriterion criterion = AdaptiveCriterion::SampleVariance;
  double pixelFactor = 8;
  // Marker pixels (the pixel's AOV ray, traced before its samples, finds a
  // marker: markerId >= 0) stop against markerTolerance instead and may take
  // up to markerSpp samples instead of RenderSettings::spp (a sampleCap
  // still applies; NetHalves: a block holding a marker pixel is a marker
  // block). The markers are what a dataset's labels and crops are about, a
  // few percent of a frame's pixels: their render noise can sit well below
  // the sensor's at little cost. 0 (the defaults): tolerance and spp, the
  // bytes of a render without them. Needs RenderSettings::aovs.
  double markerTolerance = 0;
  int markerSpp = 0;
};

struct RenderSettings {
  int spp = 16;                     // samples per pixel (camera paths); with adaptive: the most
  std::uint64_t seed = 0;           // with imageIndex keys every random stream
  std::uint64_t imageIndex = 0;     // a second key so dataset frames differ with one seed
  int threads = 0;                  // 0 = all hardware threads
  int maxDepth = 4;                 // path vertices after the camera (1 = direct light only)
  ProgressCallback progress;        // called with done/total tiles ("render")
  RayObserver* observer = nullptr;  // sees the render's rays (renderer/ray_observer.h)
  // false: lamps are reached by BSDF-sampled rays only (no next-event
  // estimation, no MIS), the unbiased reference the MIS test compares with.
  bool lampNextEvent = true;
  // Russian roulette on the path throughput from the second bounce on: at a
  // vertex of depth >= 1 the path goes on with probability min(1, beta)
  // (beta: the product of the BSDF weights so far) and carries beta / that
  // probability (unbiased). Off by default: on open sheet-metal scenes few
  // paths get past the first bounce, so it saves few rays and adds variance;
  // it pays in closed, bright cavities.
  bool russianRoulette = false;
  // Russian roulette on projector next-event rays that carry only the
  // projector's black level (its panel pixel is 0: 1 / contrast ratio of
  // white, lighting the whole frustum): such a ray is traced with this
  // probability q and its contribution divided by q, so the estimate stays
  // unbiased; the variance it adds per sample is (1 / q - 1) c^2 for a
  // contribution c (black-level light is 1/2000 of white for the default
  // projector). 1 traces every ray (the default here); in (0, 1].
  double blackLevelRayRate = 1.0;
  LampSampling lampSampling = LampSampling::Every;
  // true: next-event estimates of the projectors at camera hits take the
  // panel's transmission averaged over the camera pixel's footprint, in
  // closed form (renderer/projector.h); the pixel grid and the pattern's
  // edges add no Monte Carlo noise there. false: the panel at the point
  // the sample hits (the unbiased reference the footprint tests compare
  // with, and bench_render --compare footprint).
  bool projectorFootprint = true;
  // With projectorFootprint: the most aperture points per projector
  // next-event estimate at a camera hit, in [1, 32]. The panel lookup is
  // averaged over about two per panel pixel of the lens's defocus disc
  // (renderer/projector.h), so that the defocus adds little noise; 1: the
  // sampled aperture point only. The expectation is the same; pinhole and
  // in-focus projectors, and black or uniform panel regions, take one.
  int projectorLensPoints = 16;
  AdaptiveSampling adaptive;
  // Where the depth-0 dimension pairs (pixel jitter, lens, each projector's
  // aperture point, each lamp's point, the BSDF sample's first two numbers)
  // come from: a per-pixel Owen-scrambled Sobol' (0,2)-sequence (default),
  // or the path's independent stream (renderer/sampler.h).
  Sampler sampler = Sampler::Sobol;
  // Per-pixel cap on the camera samples: empty (every pixel up to spp), or
  // CV_8UC1 of the camera's size, where v > 0 gives the pixel at most
  // min(v, spp) samples and 0 spp. For pixels that feed only wide effects
  // (the generator's positive windows: the gaps between the crops, which
  // reach the crops through veiling glare and blooming alone). With
  // AdaptiveCriterion::NetHalves a 4 x 4 block takes the largest cap of its
  // pixels, so its pixels still pool and stop together. A capped pixel has
  // the bytes of the spp = cap render.
  cv::Mat sampleCap;
  // false: no AOV rays (the pixel-centre chief ray and its projector
  // visibility rays, RenderResult's markerId ... normal) are traced or
  // counted, and every AOV image holds its "no hit" value (markerId -1,
  // projectorPx NaN, depth +inf, normal 0). For renders whose AOVs nobody
  // reads (the generator's negatives and power probe): radiance and
  // projectorLight are the same bytes either way (the chief ray uses no
  // random numbers).
  bool aovs = true;
};

struct RenderResult {
  // CV_32FC1, camera-band radiance arriving at each sensor pixel, W/(m^2 sr),
  // averaged over the pixel footprint and the lens.
  cv::Mat radiance;
  // CV_32FC1, the part of `radiance` whose light came from the projector(s),
  // direct and interreflected, same units.
  cv::Mat projectorLight;
  // The AOVs below hold their "no hit" values everywhere when
  // RenderSettings::aovs is false.
  // CV_32SC1, panel id-map value of the marker whose light reaches the pixel's
  // primary hit (through the pixel centre, lens centre) directly and
  // unoccluded from the projector's aperture centre; -1 if none. A primary
  // ray that meets an area lamp first has no hit for all AOVs.
  cv::Mat markerId;
  // CV_32FC2, continuous panel coordinates (x right, y down; pixel i covers
  // [i, i+1)) of the primary hit seen from projector 0; NaN if outside its
  // panel, behind it, or occluded.
  cv::Mat projectorPx;
  // CV_32FC1, distance along the camera z axis to the primary hit (m), +inf
  // for no hit.
  cv::Mat depth;
  // CV_32FC3, world-space shading normal (x, y, z) of the primary hit, 0 if none.
  cv::Mat normal;
  RenderStats stats;

  // Gives every image `width` x `height` and its type; create() keeps a
  // buffer whose size and type already fit, so a reused result faults in no
  // new pages. Contents are left as they were (or uninitialised).
  void allocate(int width, int height);
};

// Loads the parts and renders. Throws InputError for unloadable parts.
RenderResult render(const Scene& scene, const RenderSettings& settings);

class SceneGeometry;
// Renders with geometry already built (the generator renders many frames of
// one part): `geometry` must have been built from `scene`'s parts.
RenderResult render(const Scene& scene, const SceneGeometry& geometry,
                    const RenderSettings& settings);
// The same, into `out`, whose images are reused in place when their size and
// type fit (no new allocation and page faults per frame; the generator's
// frames are 64 MB each at 1632 x 1088): clone what must outlive the next
// render. Same bytes as render().
void renderInto(const Scene& scene, const SceneGeometry& geometry, const RenderSettings& settings,
                RenderResult& out);

}  // namespace projmark
