// Progress reporting. Algorithms take a ProgressCallback and know nothing about
// terminals; commands hand them a ProgressBar, which draws a bar with rate and
// time left on a terminal and prints plain log lines otherwise.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>

namespace projmark {

struct Progress {
  std::string stage;        // what is being done, e.g. "render", "positives"
  std::uint64_t done = 0;   // units finished
  std::uint64_t total = 0;  // units in all (0 if unknown)
  std::string unit = "items";
};

using ProgressCallback = std::function<void(const Progress&)>;

class ProgressBar {
 public:
  // Writes to stderr. `quiet` suppresses everything.
  explicit ProgressBar(bool quiet = false);
  ~ProgressBar();
  // Thread-safe; rate-limited to a few updates per second.
  void update(const Progress& p);
  // Prints the final state of the current stage and a newline.
  void finish();
  ProgressCallback callback() {
    return [this](const Progress& p) { update(p); };
  }

 private:
  void draw(const Progress& p, bool final);
  bool quiet_;
  bool tty_;
  std::mutex mutex_;
  std::string stage_;
  std::chrono::steady_clock::time_point start_, last_;
  Progress lastProgress_;
  bool dirty_ = false;
};

}  // namespace projmark
