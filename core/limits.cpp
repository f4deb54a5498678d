#include "core/limits.h"

#include <array>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <mutex>
#include <optional>
#include <sstream>

#include "core/error.h"

namespace projmark {

namespace {

// Defaults: large enough that no honest run of the paper's experiments meets
// them, small enough that a refused request would have exhausted memory or
// run for weeks. See docs/reliability.md for the arithmetic.
constexpr std::array<LimitInfo, 10> kLimits{{
    {Limit::ImagePixels, "image_pixels", "PROJMARK_MAX_IMAGE_PIXELS", 100'000'000, "px",
     "pixels of one image (width x height)"},
    {Limit::SamplesPerPixel, "samples_per_pixel", "PROJMARK_MAX_SAMPLES_PER_PIXEL", 65'536,
     "samples", "samples per pixel of one render"},
    {Limit::CameraSamples, "camera_samples", "PROJMARK_MAX_CAMERA_SAMPLES", 100'000'000'000,
     "samples", "camera samples of one render (width x height x spp)"},
    {Limit::DatasetItems, "dataset_items", "PROJMARK_MAX_DATASET_ITEMS", 10'000'000, "items",
     "items one dataset spec asks for"},
    {Limit::MeshTriangles, "mesh_triangles", "PROJMARK_MAX_MESH_TRIANGLES", 50'000'000, "triangles",
     "triangles of one mesh file"},
    {Limit::MeshVertices, "mesh_vertices", "PROJMARK_MAX_MESH_VERTICES", 50'000'000, "vertices",
     "vertices of one mesh file"},
    {Limit::VecSamples, "vec_samples", "PROJMARK_MAX_VEC_SAMPLES", 10'000'000, "samples",
     "samples of one .vec file or training run"},
    {Limit::WindowSide, "window_side", "PROJMARK_MAX_WINDOW_SIDE", 64, "px",
     "side of the detection window"},
    {Limit::FileBytes, "file_bytes", "PROJMARK_MAX_FILE_BYTES", 4'294'967'296LL, "bytes",
     "size of one input file read into memory"},
    {Limit::TexturePixels, "texture_pixels", "PROJMARK_MAX_TEXTURE_PIXELS", 16'777'216, "px",
     "pixels of one texture image (width x height)"},
}};

constexpr std::size_t index(Limit l) {
  return static_cast<std::size_t>(l);
}

struct State {
  std::mutex mutex;
  std::array<std::optional<std::int64_t>, kLimits.size()> resolved;  // env or default
  std::array<std::int64_t, kLimits.size()> override_{};              // < 0: none
  State() { override_.fill(-1); }
};

State& state() {
  static State s;
  return s;
}

std::int64_t fromEnvironment(const LimitInfo& info) {
  const std::string var(info.envVar);
  const char* env = std::getenv(var.c_str());
  if (!env || !*env) return info.defaultValue;
  errno = 0;
  char* end = nullptr;
  long long v = std::strtoll(env, &end, 10);
  if (errno != 0 || end == env || *end != '\0' || v <= 0)
    throw InputError("environment variable " + var + "='" + env +
                     "': expected a positive integer (the " + std::string(info.name) +
                     " limit in " + std::string(info.unit) + ")");
  return v;
}

std::string integerText(double v) {
  if (std::isnan(v)) return "nan";
  std::ostringstream s;
  s.precision(0);
  s << std::fixed << v;
  return s.str();
}

}  // namespace

const LimitInfo& limitInfo(Limit limit) {
  return kLimits.at(index(limit));
}

const LimitInfo* limitTable(std::size_t* count) {
  if (count) *count = kLimits.size();
  return kLimits.data();
}

std::int64_t limitValue(Limit limit) {
  State& s = state();
  std::lock_guard lock(s.mutex);
  const std::size_t i = index(limit);
  if (s.override_[i] >= 0) return s.override_[i];
  if (!s.resolved[i]) s.resolved[i] = fromEnvironment(kLimits[i]);
  return *s.resolved[i];
}

void setLimitOverride(Limit limit, std::int64_t value) {
  State& s = state();
  std::lock_guard lock(s.mutex);
  s.override_[index(limit)] = value;
}

void checkLimit(Limit limit, double value, std::string_view file, std::string_view path,
                std::string_view what) {
  const std::int64_t max = limitValue(limit);
  // NaN compares false everywhere: treat it as over the limit, it is never a
  // request anyone meant.
  if (value <= static_cast<double>(max)) return;
  const LimitInfo& info = limitInfo(limit);
  std::string msg = integerText(value) + " " + std::string(info.unit) + " exceeds the " +
                    std::string(info.name) + " limit of " + std::to_string(max) + " " +
                    std::string(info.unit) + " (" +
                    std::string(what.empty() ? info.meaning : what) +
                    "); raise it with the environment variable " + std::string(info.envVar) + "=N";
  std::string full;
  if (!file.empty()) full.append(file).append(": ");
  if (!path.empty()) full.append(path).append(": ");
  full += msg;
  throw LimitError(full);
}

std::filesystem::path resolveInside(const std::filesystem::path& outDir,
                                    const std::filesystem::path& relative, std::string_view file,
                                    std::string_view path) {
  auto fail = [&](const std::string& what) { throwInputError(file, path, what); };
  const std::string shown = relative.generic_string();
  if (relative.empty()) fail("expected a path relative to the output directory, got \"\"");
  if (relative.is_absolute() || relative.has_root_name() || relative.has_root_directory())
    fail("\"" + shown +
         "\" is an absolute path; expected a path relative to the output directory " +
         outDir.generic_string());
  // Fold lexically and check that no prefix climbs above outDir ("a/../../b"
  // escapes even though it does not start with "..").
  int depth = 0;
  for (const auto& part : relative) {
    if (part == "..") {
      if (--depth < 0)
        fail("\"" + shown + "\" leaves the output directory " + outDir.generic_string() +
             " (\"..\" is not allowed to climb above it)");
    } else if (part != "." && !part.empty()) {
      ++depth;
    }
  }
  std::filesystem::path folded = relative.lexically_normal();
  if (folded == "." || folded.empty())
    fail("\"" + shown + "\" names the output directory itself; expected a file or folder in it");
  return outDir / folded;
}

}  // namespace projmark
