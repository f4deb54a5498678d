// Shared by the end-to-end tests: run the real `projmark` program and capture
// its exit code, stdout and stderr (through files in a scratch folder, so a
// large output cannot block a pipe).
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

namespace pmtest {

struct CmdResult {
  int code = -1;
  std::string out, err;
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Removes `dir` if it exists and creates it empty: each test starts clean.
inline std::filesystem::path freshDir(const std::filesystem::path& dir) {
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline void writeText(const std::filesystem::path& p, const std::string& s) {
  std::ofstream(p, std::ios::binary) << s;
}

// Every regular file below `dir` (relative path -> bytes). With skipHidden,
// files whose name starts with '.' (the generator's temporaries) are left out;
// without it they are kept, for tests that check none is left behind.
inline std::map<std::string, std::string> fileTree(const std::filesystem::path& dir,
                                                   bool skipHidden = false) {
  std::map<std::string, std::string> files;
  if (!std::filesystem::exists(dir)) return files;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    if (skipHidden && e.path().filename().string().rfind(".", 0) == 0) continue;
    files[e.path().lexically_relative(dir).generic_string()] = slurp(e.path());
  }
  return files;
}

// Runs `PROJMARK_BINARY args`; the captured streams go to scratch/stdout.txt
// and scratch/stderr.txt, or scratch/TAG.stdout.txt and scratch/TAG.stderr.txt.
inline CmdResult runProjmark(const std::string& args, const std::filesystem::path& scratch,
                             const std::string& tag = "") {
  std::filesystem::create_directories(scratch);
  const std::string prefix = tag.empty() ? "" : tag + ".";
  const std::filesystem::path o = scratch / (prefix + "stdout.txt"),
                              e = scratch / (prefix + "stderr.txt");
  const std::string cmd =
      std::string(PROJMARK_BINARY) + " " + args + " >" + o.string() + " 2>" + e.string();
  const int status = std::system(cmd.c_str());
  CmdResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(o);
  r.err = slurp(e);
  return r;
}

}  // namespace pmtest
