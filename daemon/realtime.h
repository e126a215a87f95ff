// Real-time set-up and pacing: SCHED_FIFO, CPU pinning, mlockall (each optional; failing to get
// one is a warning, the daemon still runs), and an absolute-deadline cycle clock.
#pragma once

#include <time.h>

#include <cstdint>

#include "ikinqp_common/scenario.h"

namespace ikinqp::daemon {

// Applies what the scenario's daemon section asks for; prints a warning per refusal. Returns the
// number of refusals.
int apply_realtime(const config::DaemonConfig& config) noexcept;

// Cycle k is due to start at start + k period and to end one period later (its deadline).
class Pacer {
 public:
  explicit Pacer(double period_s) noexcept;

  void start() noexcept;  // cycle 0 starts now
  // Sleeps (clock_nanosleep, TIMER_ABSTIME) until the next cycle's start. When the last cycle
  // ended past its deadline it counts one miss and re-anchors on now: a late cycle does not make
  // the following ones run back to back to catch up.
  void wait_next() noexcept;
  // Ends the current cycle: true when it finished after its deadline.
  bool finish() noexcept;

  std::int64_t misses() const noexcept { return misses_; }
  std::int64_t period_ns() const noexcept { return period_ns_; }

 private:
  std::int64_t period_ns_;
  std::int64_t next_ns_ = 0;  // start of the current cycle [ns, CLOCK_MONOTONIC]
  std::int64_t misses_ = 0;
  bool late_ = false;
};

}  // namespace ikinqp::daemon
