#include "core/cli.h"

#include <iostream>
#include <thread>

#include "core/error.h"

namespace projmark {

std::optional<int> parseCommandLine(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help();
    return kExitOk;
  } catch (const CLI::CallForAllHelp&) {
    std::cout << app.help("", CLI::AppFormatMode::All);
    return kExitOk;
  } catch (const CLI::ParseError& e) {
    std::cerr << "error: " << app.get_name() << ": " << e.what() << "\n"
              << "run '" << app.get_name() << " --help' for usage\n";
    return kExitBadInput;
  }
  return std::nullopt;
}

int resolveThreads(int requested) {
  if (requested > 0) return requested;
  unsigned n = std::thread::hardware_concurrency();
  return n ? static_cast<int>(n) : 1;
}

}  // namespace projmark
