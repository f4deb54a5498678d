// Running another program (in practice this same `projmark` binary, through
// /proc/self/exe) as a child process: a module can use another module's
// command without linking it (eval's experiment steps, the trainer's
// --more-negatives rounds), and a crash or limit in the child cannot take the
// caller down.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace projmark {

// Runs `exe` with argv = {argv0, args...}, its stdout and stderr appended to
// `log` (created if missing), and waits for it. Returns its exit code, or 128
// + the signal number if a signal ended it (127: `exe` could not be started).
// Throws std::runtime_error if fork or waitpid fail.
int runSubprocess(const std::filesystem::path& exe, const std::string& argv0,
                  const std::vector<std::string>& args, const std::filesystem::path& log);

// This very program, by absolute path (/proc/self/exe): what child processes
// and farm jobs run, so that they run the build that started them (on a
// cluster, from a shared file system). Throws std::runtime_error if the link
// cannot be read.
std::filesystem::path selfExecutable();

// The last `lines` lines of a text file, each indented by two spaces ("" if
// it cannot be read): the part of a child's log an error message quotes.
std::string tailOfFile(const std::filesystem::path& file, std::size_t lines);

}  // namespace projmark
