#include "realtime.h"

#include <errno.h>
#include <sched.h>
#include <sys/mman.h>

#include <cmath>
#include <cstdio>
#include <cstring>

#include "lcm_io.h"

namespace ikinqp::daemon {

int apply_realtime(const config::DaemonConfig& config) noexcept {
  int refused = 0;
  if (config.lock_memory && mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    std::fprintf(stderr, "ikinqp-daemon: warning: mlockall: %s (running without)\n",
                 std::strerror(errno));
    ++refused;
  }
  if (config.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<std::size_t>(config.cpu), &set);
    if (sched_setaffinity(0, sizeof(set), &set) != 0) {
      std::fprintf(stderr, "ikinqp-daemon: warning: pinning to CPU %d: %s (running unpinned)\n",
                   config.cpu, std::strerror(errno));
      ++refused;
    }
  }
  if (config.sched_priority > 0) {
    sched_param param{};
    param.sched_priority = config.sched_priority;
    // Only the calling (cycle) thread: the receive thread stays at normal priority.
    if (sched_setscheduler(0, SCHED_FIFO, &param) != 0) {
      std::fprintf(stderr,
                   "ikinqp-daemon: warning: SCHED_FIFO priority %d: %s (normal scheduling)\n",
                   config.sched_priority, std::strerror(errno));
      ++refused;
    }
  }
  return refused;
}

Pacer::Pacer(double period_s) noexcept
    : period_ns_(static_cast<std::int64_t>(std::llround(period_s * 1e9))) {}

void Pacer::start() noexcept {
  next_ns_ = monotonic_ns();
  late_ = false;
}

void Pacer::wait_next() noexcept {
  if (late_) {
    next_ns_ = monotonic_ns();
    late_ = false;
    return;
  }
  next_ns_ += period_ns_;
  timespec t{};
  t.tv_sec = static_cast<time_t>(next_ns_ / 1000000000);
  t.tv_nsec = static_cast<long>(next_ns_ % 1000000000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr) == EINTR) {
  }
}

bool Pacer::finish() noexcept {
  late_ = monotonic_ns() > next_ns_ + period_ns_;
  if (late_) ++misses_;
  return late_;
}

}  // namespace ikinqp::daemon
