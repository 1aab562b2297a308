#include <riw/core/interrupt.hpp>

#include <atomic>
#include <csignal>

namespace riw {

namespace {

std::atomic<int> g_signal{0};  // written by the handler only (lock-free, async-signal-safe)
static_assert(std::atomic<int>::is_always_lock_free, "the signal flag must be lock-free");

/// The first signal raises the flag; a second one (Ctrl-C pressed again while the run saves)
/// gets the default action, so a user can always stop the process. Both calls are
/// async-signal-safe.
extern "C" void onInterrupt(int sig) {
  if (g_signal.exchange(sig) != 0) {
    std::signal(sig, SIG_DFL);
    std::raise(sig);
  }
}

}  // namespace

struct InterruptGuard::Saved {
  struct sigaction sigint, sigterm;
};

InterruptGuard::InterruptGuard() : saved_(std::make_unique<Saved>()) {
  g_signal.store(0);
  struct sigaction action {};
  action.sa_handler = onInterrupt;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;  // no SA_RESTART: a blocking read returns and the loop sees the flag
  sigaction(SIGINT, &action, &saved_->sigint);
  sigaction(SIGTERM, &action, &saved_->sigterm);
}

InterruptGuard::~InterruptGuard() {
  sigaction(SIGINT, &saved_->sigint, nullptr);
  sigaction(SIGTERM, &saved_->sigterm, nullptr);
}

bool InterruptGuard::interrupted() const { return g_signal.load() != 0; }
int InterruptGuard::signal() const { return g_signal.load(); }

}  // namespace riw
