// The sweep's path and schedule: exact in integer microseconds.
#include "sweep_plan.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

namespace {

using ikinqp::tools::Sweep;
using ikinqp::tools::SweepPlan;
using ikinqp::tools::SweepPoint;

Sweep two_passes() {
  Sweep s;
  s.from = {0.5, -0.3, 0.8};
  s.to = {0.5, 0.3, 0.8};  // 0.6 m: 1.2 s a pass at 0.5 m/s
  s.speed = 0.5;
  s.rate = 50.0;
  s.passes = 2;
  return s;
}

TEST(SweepPlan, MovesAtItsSpeedAndTurnsAtTheEnds) {
  const SweepPlan plan(two_passes());
  EXPECT_EQ(plan.total(), 2'400'000);
  const SweepPoint start = plan.at(0);
  EXPECT_DOUBLE_EQ(start.position[1], -0.3);
  EXPECT_DOUBLE_EQ(start.velocity[1], 0.5);
  EXPECT_FALSE(start.done);
  const SweepPoint turn = plan.at(1'200'000);  // at the turn: already on the way back
  EXPECT_NEAR(turn.position[1], 0.3, 1e-12);
  EXPECT_DOUBLE_EQ(turn.velocity[1], -0.5);
  const SweepPoint end = plan.at(2'400'000);
  EXPECT_TRUE(end.done);
  EXPECT_DOUBLE_EQ(end.position[1], -0.3);
  EXPECT_DOUBLE_EQ(end.velocity[1], 0.0);
}

TEST(SweepPlan, WithinAPassThePoseMovesByVelocityTimesTime) {
  const SweepPlan plan(two_passes());
  const std::vector<std::int64_t> times = {0, 7, 20'000, 333'333, 1'199'999};
  for (std::size_t i = 1; i < times.size(); ++i) {
    const SweepPoint a = plan.at(times[i - 1]);
    const SweepPoint b = plan.at(times[i]);
    const double dt = 1e-6 * static_cast<double>(times[i] - times[i - 1]);  // [s]
    for (std::size_t k = 0; k < 3; ++k) {
      EXPECT_NEAR(b.position[k], a.position[k] + a.velocity[k] * dt, 1e-12);
    }
  }
}

TEST(SweepPlan, NextIsTheNextPeriodOrTurnOrTheEnd) {
  Sweep s = two_passes();
  s.rate = 7.0;  // 142857 us: the turns fall between periods
  const SweepPlan plan(s);
  EXPECT_EQ(plan.next(0), 142'857);
  EXPECT_EQ(plan.next(142'857), 285'714);
  EXPECT_EQ(plan.next(150'000), 285'714);  // late: the missed part of the period is skipped
  EXPECT_EQ(plan.next(1'100'000), 1'142'856);
  EXPECT_EQ(plan.next(1'142'856), 1'200'000);  // the turn, before the next period
  EXPECT_EQ(plan.next(1'200'000), 1'285'713);
  EXPECT_EQ(plan.next(2'399'998), 2'400'000);  // the end
}

TEST(SweepPlan, AZeroLengthSweepIsDoneAtOnce) {
  Sweep s = two_passes();
  s.to = s.from;
  const SweepPlan plan(s);
  EXPECT_EQ(plan.total(), 0);
  EXPECT_TRUE(plan.at(0).done);
}

}  // namespace
