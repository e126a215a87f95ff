// The cycle clock: on-time cycles start one period apart; a late cycle counts one miss and the
// clock restarts from it instead of running the following cycles back to back to catch up.
// Only lower bounds of time are asserted (a sleep never ends early); the periods are long so a
// loaded machine does not make an on-time cycle late.
#include "realtime.h"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

namespace ikinqp::daemon {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kPeriod = 0.1;  // [s]

double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

TEST(Pacer, OnTimeCyclesStartOnePeriodApart) {
  Pacer pacer(kPeriod);
  EXPECT_EQ(pacer.period_ns(), 100000000);
  const auto t0 = Clock::now();
  pacer.start();
  for (int k = 0; k < 3; ++k) {
    EXPECT_FALSE(pacer.finish()) << "cycle " << k;
    pacer.wait_next();
  }
  EXPECT_GE(since(t0), 3 * kPeriod - 1e-3);  // cycles 1, 2, 3 each waited for their start
  EXPECT_EQ(pacer.misses(), 0);
}

TEST(Pacer, ALateCycleCountsOnceAndTheClockRestartsFromIt) {
  Pacer pacer(kPeriod);
  pacer.start();
  std::this_thread::sleep_for(std::chrono::duration<double>(3.5 * kPeriod));
  EXPECT_TRUE(pacer.finish());  // ended 2.5 periods after its deadline
  EXPECT_EQ(pacer.misses(), 1);
  // Had the clock kept its old schedule, the next cycles would be due in the past: they would
  // run at once and each end after its deadline too.
  const auto t1 = Clock::now();
  pacer.wait_next();  // the late cycle's successor starts now
  EXPECT_FALSE(pacer.finish());
  pacer.wait_next();
  EXPECT_FALSE(pacer.finish());
  pacer.wait_next();
  EXPECT_FALSE(pacer.finish());
  EXPECT_GE(since(t1), 2 * kPeriod - 1e-3);  // two of them waited a full period
  EXPECT_EQ(pacer.misses(), 1);
}

}  // namespace
}  // namespace ikinqp::daemon
