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
  } catch (const InputError&) {
    // The expected refusal of a bad input.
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

}  // namespace projmark::fuzz

// libFuzzer calls this once before the first input (the replay tests never
// do, so they parse at the production limits). Under ASan a 1920 x 1200
// projector panel (the default panel_px) takes over a second to allocate and
// draw, which would leave the scene target below 1 exec/s; at 65,536 px the
// parser's own limit check refuses larger requests before allocating, so the
// fuzzer spends its time on the parsing code and still reaches the panel
// drawing with the small seeds (fuzz/corpus/scene/plate_small.json). An
// explicit PROJMARK_MAX_IMAGE_PIXELS in the environment wins.
extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  if (!std::getenv("PROJMARK_MAX_IMAGE_PIXELS"))
    projmark::setLimitOverride(projmark::Limit::ImagePixels, projmark::fuzz::kFuzzImagePixels);
  return 0;
}
