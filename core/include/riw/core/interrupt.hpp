#pragma once
// Clean stops on Ctrl-C / kill: while an InterruptGuard lives, SIGINT and SIGTERM only raise a
// flag that long loops poll (interrupted()), so they can save what they computed and exit with
// kInterruptedExitCode; a second signal kills the process as if no guard were installed. The
// previous handlers come back when the guard ends. A signal is
// process-wide by nature, so the flag is the one piece of static state (an atomic, set only by
// the handler); nothing else is shared.
#include <memory>

namespace riw {

/// Exit code of a run stopped by SIGINT/SIGTERM (128 + SIGINT, as shells report it).
constexpr int kInterruptedExitCode = 130;

class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;
  /// True once SIGINT or SIGTERM arrived while a guard was installed.
  bool interrupted() const;
  /// Which signal (0 when none).
  int signal() const;

 private:
  struct Saved;  // the handlers to restore
  std::unique_ptr<Saved> saved_;
};

}  // namespace riw
