// Replays fuzz inputs without libFuzzer: `fuzz_replay_NAME DIR...` feeds every
// regular file below each DIR (sorted, so runs are reproducible) to the
// target. The first DIR (the seed corpus) must hold at least one file, so a
// missing corpus fails instead of passing vacuously; later DIRs (regressions)
// may be absent.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "fuzz/fuzz_support.h"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s CORPUS_DIR [REGRESSION_DIR...]\n", argv[0]);
    return 2;
  }
  for (int a = 1; a < argc; ++a) {
    std::filesystem::path dir = argv[a];
    std::vector<std::filesystem::path> files;
    std::error_code ec;
    if (std::filesystem::is_directory(dir, ec))
      for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
        if (e.is_regular_file()) files.push_back(e.path());
    std::sort(files.begin(), files.end());
    if (a == 1 && files.empty()) {
      std::fprintf(stderr, "%s: no seed inputs in %s\n", argv[0], dir.c_str());
      return 1;
    }
    for (const auto& f : files) {
      std::ifstream in(f, std::ios::binary);
      std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      std::printf("%s\n", f.c_str());
      std::fflush(stdout);
      LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    }
    std::printf("%zu inputs from %s: ok\n", files.size(), dir.c_str());
  }
  return 0;
}
