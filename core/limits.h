// Resource limits: absurd requests (a 10^6 x 10^6 image, 10^9 samples per
// pixel, a mesh of 10^9 triangles, a .vec header claiming 2^31 samples) are
// refused before anything is allocated, with a message that names the limit
// and says how to raise it.
//
// One mechanism raises every limit: the environment variable named in the
// table, e.g. `PROJMARK_MAX_IMAGE_PIXELS=400000000 projmark render ...`. The
// value is a positive integer; it is read once per process (the first check
// of that limit). A malformed value is an InputError naming the variable.
//
// Each limit's variable is PROJMARK_MAX_ + its name in capitals.
//
//   limit              default          unit       bounds
//   image_pixels       100,000,000      px         camera and projector panel width x height
//   samples_per_pixel  65,536           samples    spp of one render
//   camera_samples     100,000,000,000  samples    width x height x spp of one render
//   dataset_items      10,000,000       items      each count of a dataset spec
//   mesh_triangles     50,000,000       triangles  one glTF file (from accessor counts)
//   mesh_vertices      50,000,000       vertices   one glTF file (from accessor counts)
//   vec_samples        10,000,000       samples    a .vec header, trainer -numPos/-numNeg
//   window_side        64               px         trainer -w/-h (features grow as side^4)
//   file_bytes         4,294,967,296    bytes      one input file read whole into memory
//   texture_pixels     16,777,216       px         one glTF texture image, width x height
//                                                  (4096^2: its 11-channel float copy is 740 MB)
//
// docs/reliability.md repeats this table with the reasoning behind each value.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace projmark {

enum class Limit {
  ImagePixels,
  SamplesPerPixel,
  CameraSamples,
  DatasetItems,
  MeshTriangles,
  MeshVertices,
  VecSamples,
  WindowSide,
  FileBytes,
  TexturePixels,
};

struct LimitInfo {
  Limit limit;
  std::string_view name;    // "image_pixels"
  std::string_view envVar;  // "PROJMARK_MAX_IMAGE_PIXELS"
  std::int64_t defaultValue;
  std::string_view unit;     // "px"
  std::string_view meaning;  // what it bounds
};

// The table above, in enum order.
const LimitInfo& limitInfo(Limit limit);
// All limits (for documentation and `--help` texts).
const LimitInfo* limitTable(std::size_t* count);

// The limit in force: the environment override if set, else the default.
std::int64_t limitValue(Limit limit);

// Throws LimitError when value > limitValue(limit). `value` is a double so a
// caller can pass a product (width * height * spp) without overflowing.
// `file` and `path` (a JSON pointer, a line, an option name) say where the
// request came from; either may be empty. The message:
//   "FILE: PATH: 1000000000000 px exceeds the image_pixels limit of 100000000 px
//    (camera width x height); raise it with the environment variable
//    PROJMARK_MAX_IMAGE_PIXELS=N"
void checkLimit(Limit limit, double value, std::string_view file, std::string_view path,
                std::string_view what = {});

// Test hook: overrides a limit for this process (negative restores the
// environment/default value).
void setLimitOverride(Limit limit, std::int64_t value);

// Resolves `relative` (a path a spec names for an output) inside `outDir`.
// Throws InputError naming `file`/`path` if `relative` is empty, absolute, or
// climbs out of `outDir` with "..". The result is outDir / relative with "."
// and inner ".." folded lexically (symlinks are not followed: the output
// directory is the caller's).
std::filesystem::path resolveInside(const std::filesystem::path& outDir,
                                    const std::filesystem::path& relative,
                                    std::string_view file = {}, std::string_view path = {});

}  // namespace projmark
