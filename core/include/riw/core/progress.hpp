#pragma once
// The one progress reporter every long loop uses: "label  123/4541  27.1 it/s  ETA 02:41".
#include <cstdio>
#include <string>

#include <riw/core/timing.hpp>

namespace riw {

class Progress {
 public:
  /// Prints to `out` (stderr by default) at most every `min_interval_s` seconds; a carriage
  /// return redraws the line on a terminal, a newline is used otherwise. Quiet when disabled.
  Progress(std::string label, size_t total, bool enabled = true, std::FILE* out = stderr,
           double min_interval_s = 0.5);
  ~Progress();
  void tick(size_t n = 1);
  void done();
  /// Remaining seconds at the current rate (negative when unknown).
  double etaSeconds() const;
  double rate() const;
  /// The status line without printing (for tests).
  std::string line() const;

 private:
  void print(bool final);
  std::string label_;
  size_t total_, done_ = 0;
  bool enabled_, tty_, finished_ = false;
  std::FILE* out_;
  double min_interval_s_, last_print_s_ = -1e9;
  Stopwatch watch_;
};

/// Formats seconds as MM:SS or H:MM:SS.
std::string formatDuration(double seconds);

}  // namespace riw
