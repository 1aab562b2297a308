#include <riw/core/progress.hpp>

#include <unistd.h>

#include <cmath>

namespace riw {

std::string formatDuration(double seconds) {
  if (!(seconds >= 0) || !std::isfinite(seconds)) return "--:--";
  const long s = static_cast<long>(std::lround(seconds));
  char buf[32];
  if (s >= 3600) std::snprintf(buf, sizeof(buf), "%ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
  else std::snprintf(buf, sizeof(buf), "%02ld:%02ld", s / 60, s % 60);
  return buf;
}

Progress::Progress(std::string label, size_t total, bool enabled, std::FILE* out, double min_interval_s)
    : label_(std::move(label)), total_(total), enabled_(enabled), tty_(out && ::isatty(::fileno(out))),
      out_(out), min_interval_s_(min_interval_s) {}

Progress::~Progress() {
  if (!finished_ && done_ > 0) print(true);
}

double Progress::rate() const {
  const double t = watch_.elapsedSeconds();
  return t > 0 ? done_ / t : 0.0;
}

double Progress::etaSeconds() const {
  const double r = rate();
  if (r <= 0 || done_ == 0) return -1.0;
  return (total_ > done_ ? total_ - done_ : 0) / r;
}

std::string Progress::line() const {
  char buf[256];
  const double pct = total_ ? 100.0 * done_ / total_ : 100.0;
  std::snprintf(buf, sizeof(buf), "%s %zu/%zu (%.0f%%) %.1f it/s ETA %s elapsed %s", label_.c_str(), done_, total_,
                pct, rate(), formatDuration(etaSeconds()).c_str(), formatDuration(watch_.elapsedSeconds()).c_str());
  return buf;
}

void Progress::print(bool final) {
  if (!enabled_ || !out_) return;
  const double now = watch_.elapsedSeconds();
  if (!final && now - last_print_s_ < min_interval_s_) return;
  last_print_s_ = now;
  if (tty_) std::fprintf(out_, "\r%s%s", line().c_str(), final ? "\n" : "");
  else std::fprintf(out_, "%s\n", line().c_str());
  std::fflush(out_);
}

void Progress::tick(size_t n) {
  done_ += n;
  print(done_ >= total_);
  if (done_ >= total_) finished_ = true;
}

void Progress::done() {
  if (!finished_) print(true);
  finished_ = true;
}

}  // namespace riw
