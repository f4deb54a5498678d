// Shared by the end-to-end tests: run the real `projmark` program and capture
// its exit code, stdout and stderr (through files in a scratch folder, so a
// large output cannot block a pipe).
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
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
