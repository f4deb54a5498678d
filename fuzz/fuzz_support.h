// Shared pieces of the fuzz targets (fuzz/fuzz_*.cpp).
//
// A target feeds one input to one parser and returns. The parser may refuse
// the input only with projmark::InputError (LimitError included): that is the
// "clear error, exit code 2" the charter asks for. Anything else escaping the
// parser - std::out_of_range from a JSON library, cv::Exception, bad_alloc, a
// crash, undefined behaviour, a leak - is a finding: fuzzInput() aborts so
// libFuzzer records the input.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>

namespace projmark::fuzz {

// Runs `parse`, swallowing InputError (printed when PROJMARK_FUZZ_VERBOSE is
// set) and aborting (with the message) on any other exception.
void fuzzInput(const char* target, const std::function<void()>& parse);

// Writes `bytes` to a scratch file of this process named `name` (for readers
// that take a path) and returns its path. The folder is private to the
// process (under $TMPDIR, default /tmp) and removed at exit.
std::filesystem::path scratchFile(std::string_view name, std::string_view bytes);

// Points TMPDIR at a folder inside this process's scratch folder (once), so
// the combined textures GltfSurface caches in TMPDIR/projmark-textures stay
// private to the run and go with the scratch folder at exit.
void usePrivateTempDir();
// Empties that cache: each input that builds a combined texture has sources
// of other sizes or times, hence another cache file, so the cache is
// cleared after every input instead of growing with the run.
void clearTextureCache();

// The image_pixels limit while fuzzing (LLVMFuzzerInitialize in
// fuzz_support.cpp): 256 x 256 px, so one input never spends more than a few
// milliseconds allocating and drawing a projector panel under ASan.
inline constexpr std::int64_t kFuzzImagePixels = 65536;
// The texture_pixels limit while fuzzing, for the same reason: a 256 x 256
// texture's 11-channel float copy and MIP levels take milliseconds.
inline constexpr std::int64_t kFuzzTexturePixels = 65536;

inline std::string_view asText(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

}  // namespace projmark::fuzz

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);
extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv);
