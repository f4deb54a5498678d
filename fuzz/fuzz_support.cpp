#include "fuzz/fuzz_support.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>

#include "core/error.h"
#include "core/limits.h"

namespace projmark::fuzz {

namespace {

struct ScratchDir {
  std::filesystem::path dir;
  ScratchDir() {
    const char* tmp = std::getenv("TMPDIR");
    dir = std::filesystem::path(tmp && *tmp ? tmp : "/tmp") /
          ("projmark-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
};

const std::filesystem::path& scratchDir() {
  static ScratchDir d;
  return d.dir;
}

}  // namespace

void fuzzInput(const char* target, const std::function<void()>& parse) {
  try {
    parse();
  } catch (const InputError& e) {
    // The expected refusal of a bad input. PROJMARK_FUZZ_VERBOSE=1 prints it,
    // to see which seeds parse and which are refused, and why.
    static const bool verbose = std::getenv("PROJMARK_FUZZ_VERBOSE") != nullptr;
    if (verbose) std::fprintf(stderr, "%s: refused: %s\n", target, e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: the parser let a non-InputError escape: %s\n", target, e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "%s: the parser let a non-std::exception escape\n", target);
    std::abort();
  }
}

std::filesystem::path scratchFile(std::string_view name, std::string_view bytes) {
  // Written directly, not through AtomicFile: the write-failure hook and the
  // temp+rename dance are not what is being fuzzed.
  std::filesystem::path p = scratchDir() / std::string(name);
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) {
    std::fprintf(stderr, "cannot write scratch file %s\n", p.c_str());
    std::abort();
  }
  return p;
}

void usePrivateTempDir() {
  static const bool done = [] {
    const std::filesystem::path tmp = scratchDir() / "tmp";
    std::filesystem::create_directories(tmp);
    ::setenv("TMPDIR", tmp.c_str(), 1);
    return true;
  }();
  (void)done;
}

void clearTextureCache() {
  std::error_code ec;
  std::filesystem::remove_all(scratchDir() / "tmp" / "projmark-textures", ec);
}

}  // namespace projmark::fuzz

// libFuzzer calls this once before the first input (the replay tests never
// do, so they parse at the production limits). Under ASan a 1920 x 1200
// projector panel (the default panel_px) takes over a second to allocate and
// draw, which would leave the scene target below 1 exec/s; at 65,536 px the
// parser's own limit check refuses larger requests before allocating, so the
// fuzzer spends its time on the parsing code and still reaches the panel
// drawing with the small seeds (fuzz/corpus/scene/plate_small.json). An
// explicit PROJMARK_MAX_IMAGE_PIXELS in the environment wins. texture_pixels
// is lowered the same way (kFuzzTexturePixels, PROJMARK_MAX_TEXTURE_PIXELS).
extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  if (!std::getenv("PROJMARK_MAX_IMAGE_PIXELS"))
    projmark::setLimitOverride(projmark::Limit::ImagePixels, projmark::fuzz::kFuzzImagePixels);
  if (!std::getenv("PROJMARK_MAX_TEXTURE_PIXELS"))
    projmark::setLimitOverride(projmark::Limit::TexturePixels, projmark::fuzz::kFuzzTexturePixels);
  return 0;
}
