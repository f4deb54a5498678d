// One command-line style for every subcommand: CLI11 options declared with
// help text and defaults; unknown flags are errors (exit 2); --help exits 0.
#pragma once

#include <optional>
#include <string>

#include <CLI/CLI.hpp>

namespace projmark {

// Parses argv into `app`. Returns std::nullopt to continue, or the exit code to
// return right away (0 after --help, 2 after a usage error, printed to stderr).
std::optional<int> parseCommandLine(CLI::App& app, int argc, char** argv);

// Number of worker threads for --threads: 0 means all hardware threads.
int resolveThreads(int requested);

}  // namespace projmark
