#include "core/progress.h"

#include <unistd.h>

#include <cstdio>

namespace projmark {

namespace {
std::string formatDuration(double s) {
  if (!(s >= 0) || s > 1e7) return "?";
  int t = static_cast<int>(s + 0.5);
  char buf[32];
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%dh%02dm", t / 3600, (t / 60) % 60);
  else if (t >= 60)
    std::snprintf(buf, sizeof buf, "%dm%02ds", t / 60, t % 60);
  else
    std::snprintf(buf, sizeof buf, "%ds", t);
  return buf;
}
}  // namespace

ProgressBar::ProgressBar(bool quiet) : quiet_(quiet), tty_(::isatty(STDERR_FILENO) == 1) {}

ProgressBar::~ProgressBar() {
  finish();
}

void ProgressBar::update(const Progress& p) {
  if (quiet_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  auto now = std::chrono::steady_clock::now();
  if (p.stage != stage_) {
    if (dirty_) draw(lastProgress_, true);
    stage_ = p.stage;
    start_ = now;
    last_ = now - std::chrono::hours(1);
  }
  // A stage already reported complete is not drawn again when a caller
  // repeats its last update.
  bool repeat = !dirty_ && p.total && p.done >= p.total && lastProgress_.done == p.done &&
                lastProgress_.stage == p.stage;
  lastProgress_ = p;
  if (repeat) return;
  dirty_ = true;
  // Terminals redraw at 10 Hz, logs get a line every 5 s.
  auto period = tty_ ? std::chrono::milliseconds(100) : std::chrono::milliseconds(5000);
  bool complete = p.total && p.done >= p.total;
  if (now - last_ >= period || complete) {
    draw(p, complete);
    last_ = now;
    if (complete) dirty_ = false;
  }
}

void ProgressBar::finish() {
  if (quiet_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  if (dirty_) draw(lastProgress_, true);
  dirty_ = false;
}

void ProgressBar::draw(const Progress& p, bool final) {
  double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  // Below a quarter of a second the rate is noise (the first update of a stage
  // often carries work resumed from disk), so it is not shown.
  double rate = elapsed > 0.25 ? static_cast<double>(p.done) / elapsed : 0.0;
  double left = (rate > 0 && p.total >= p.done) ? static_cast<double>(p.total - p.done) / rate : -1;
  char line[256];
  if (tty_) {
    constexpr int kWidth = 30;
    int filled =
        p.total
            ? static_cast<int>(kWidth * static_cast<double>(p.done) / static_cast<double>(p.total))
            : 0;
    if (filled > kWidth) filled = kWidth;
    std::string bar(static_cast<std::size_t>(filled), '#');
    bar.append(static_cast<std::size_t>(kWidth - filled), '.');
    std::snprintf(line, sizeof line, "\r%-12s [%s] %llu/%llu %s  %.1f %s/s  %s %s\033[K",
                  p.stage.c_str(), bar.c_str(), static_cast<unsigned long long>(p.done),
                  static_cast<unsigned long long>(p.total), p.unit.c_str(), rate, p.unit.c_str(),
                  final ? "took" : "left", formatDuration(final ? elapsed : left).c_str());
    std::fputs(line, stderr);
    if (final) std::fputc('\n', stderr);
  } else {
    std::snprintf(line, sizeof line, "%s: %llu/%llu %s, %.1f %s/s, %s %s\n", p.stage.c_str(),
                  static_cast<unsigned long long>(p.done), static_cast<unsigned long long>(p.total),
                  p.unit.c_str(), rate, p.unit.c_str(), final ? "took" : "left",
                  formatDuration(final ? elapsed : left).c_str());
    std::fputs(line, stderr);
  }
  std::fflush(stderr);
}

}  // namespace projmark
