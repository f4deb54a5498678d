// projmark: one program, subcommands registered by the modules (see
// projmark_command() in cmake/ProjmarkModule.cmake). This main only dispatches
// and maps errors to exit codes: 2 for bad input, 1 for anything else.
#include <cstdio>
#include <cstring>
#include <exception>
#include <iostream>
#include <string_view>

#include "core/error.h"

struct Command {
  const char* name;
  const char* summary;
  int (*run)(int argc, char** argv);
};
#include "commands.inc"

namespace {
void printUsage(std::FILE* out) {
  std::fprintf(out,
               "projmark %s - render, label, train and evaluate projected-marker detectors\n\n"
               "usage: projmark COMMAND [options]   (projmark COMMAND --help for its options)\n\n"
               "commands:\n",
               PROJMARK_VERSION);
  for (const Command& c : kCommands) std::fprintf(out, "  %-14s %s\n", c.name, c.summary);
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::string_view(argv[1]) == "--help" || std::string_view(argv[1]) == "-h" ||
      std::string_view(argv[1]) == "help") {
    printUsage(stdout);
    return argc < 2 ? projmark::kExitBadInput : projmark::kExitOk;
  }
  if (std::string_view(argv[1]) == "--version") {
    std::printf("projmark %s\n", PROJMARK_VERSION);
    return projmark::kExitOk;
  }
  for (const Command& c : kCommands) {
    if (std::string_view(argv[1]) != c.name) continue;
    // The subcommand sees "projmark NAME" as its program name.
    std::string prog = std::string("projmark ") + c.name;
    argv[1] = prog.data();
    try {
      return c.run(argc - 1, argv + 1);
    } catch (const projmark::InputError& e) {
      std::cerr << "error: " << e.what() << "\n";
      return projmark::kExitBadInput;
    } catch (const std::exception& e) {
      std::cerr << "error: " << e.what() << "\n";
      return projmark::kExitFailure;
    }
  }
  std::fprintf(stderr, "error: unknown command '%s'\n\n", argv[1]);
  printUsage(stderr);
  return projmark::kExitBadInput;
}
