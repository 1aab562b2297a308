#include <riw/core/interrupt.hpp>

#include <gtest/gtest.h>

#include <atomic>
#include <csignal>

namespace riw {
namespace {

std::atomic<int> g_previous_handler_calls{0};
extern "C" void countingHandler(int) { g_previous_handler_calls.fetch_add(1); }

TEST(InterruptGuard, RaisesTheFlagAndRestoresThePreviousHandler) {
  struct sigaction counting {};
  counting.sa_handler = countingHandler;
  sigemptyset(&counting.sa_mask);
  struct sigaction before {};
  ASSERT_EQ(sigaction(SIGTERM, &counting, &before), 0);
  g_previous_handler_calls = 0;
  {
    InterruptGuard guard;
    EXPECT_FALSE(guard.interrupted());
    EXPECT_EQ(guard.signal(), 0);
    std::raise(SIGTERM);
    EXPECT_TRUE(guard.interrupted());
    EXPECT_EQ(guard.signal(), SIGTERM);
    EXPECT_EQ(g_previous_handler_calls.load(), 0);  // the guard took the signal
  }
  std::raise(SIGTERM);  // the guard is gone: the handler from before gets it again
  EXPECT_EQ(g_previous_handler_calls.load(), 1);
  InterruptGuard fresh;  // a new guard starts without the old flag
  EXPECT_FALSE(fresh.interrupted());
  sigaction(SIGTERM, &before, nullptr);
}

TEST(InterruptGuardDeathTest, ASecondSignalKillsTheProcess) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        InterruptGuard guard;
        std::raise(SIGINT);  // first: only the flag
        if (!guard.interrupted()) std::_Exit(3);
        std::raise(SIGINT);  // second: the default action
        std::_Exit(4);       // not reached
      },
      testing::KilledBySignal(SIGINT), "");
}

}  // namespace
}  // namespace riw
