#include "run_loop.h"

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <ctime>

namespace ikinqp::sim {
namespace {

volatile std::sig_atomic_t g_stop = 0;

void on_signal(int) {
  g_stop = 1;
}

double now_s() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

bool done(const Simulator& sim, const LoopOptions& o) {
  return g_stop != 0 || (o.duration > 0.0 && sim.state().time >= o.duration - 0.5 * sim.timestep());
}

// Says once when the sim starts holding for want of COMMAND, and once when COMMAND resumes.
class HoldReporter {
 public:
  void update(const Simulator& sim, double timeout) {
    const bool h = sim.state().holding;
    if (h && !holding_) {
      std::fprintf(stderr, "ikinqp-sim: no COMMAND for %.3f s: holding position (step %lld)\n",
                   timeout, static_cast<long long>(sim.state().step));
    } else if (!h && holding_) {
      std::fprintf(stderr, "ikinqp-sim: COMMAND resumed (cycle %lld)\n",
                   static_cast<long long>(sim.state().command_cycle));
    }
    holding_ = h;
  }

 private:
  bool holding_ = false;
};

class FrameClock {
 public:
  // True when a frame is due (60 Hz wall) and the callback wants to go on.
  bool tick(const Simulator& sim, const LoopOptions& o) {
    if (!o.frame) return true;
    const double t = now_s();
    if (t < next_) return true;
    next_ = t + 1.0 / 60.0;
    return o.frame(sim);
  }

 private:
  double next_ = 0.0;
};

}  // namespace

void install_stop_signals() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool stop_requested() {
  return g_stop != 0;
}

int run_lockstep(Simulator& sim, LcmBridge& lcm, const LoopOptions& o) {
  FrameClock frames;
  lcm.publish_state();
  double last_publish = now_s();
  while (!done(sim, o)) {
    if (!lcm.handle(10)) {
      std::fprintf(stderr, "ikinqp-sim: LCM receive failed\n");
      return 1;
    }
    if (std::optional<ReceivedCommand> rc = lcm.take_command()) {
      if (rc->state_step == sim.state().step || rc->state_step < 0) {
        const std::string why = sim.apply(rc->command);
        if (why.empty()) {
          sim.step();
          lcm.publish_state();
          last_publish = now_s();
        } else {
          lcm.refuse_command(why);
        }
      }
    }
    if (now_s() - last_publish > 0.1) {
      lcm.publish_state();
      last_publish = now_s();
    }
    if (!frames.tick(sim, o)) break;
  }
  return 0;
}

int run_realtime(Simulator& sim, LcmBridge& lcm, const LoopOptions& o) {
  FrameClock frames;
  HoldReporter hold;
  const long period_ns = std::lround(sim.timestep() * 1e9);
  timespec next{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  long long overruns = 0;
  lcm.publish_state();
  while (!done(sim, o)) {
    if (!lcm.handle(0)) {
      std::fprintf(stderr, "ikinqp-sim: LCM receive failed\n");
      return 1;
    }
    if (std::optional<ReceivedCommand> rc = lcm.take_command()) {
      const std::string why = sim.apply(rc->command);
      if (!why.empty()) lcm.refuse_command(why);
    }
    sim.step();
    lcm.publish_state();
    hold.update(sim, sim.command_timeout());
    if (!frames.tick(sim, o)) break;

    next.tv_nsec += period_ns;
    while (next.tv_nsec >= 1000000000L) {
      next.tv_nsec -= 1000000000L;
      ++next.tv_sec;
    }
    timespec now{};
    clock_gettime(CLOCK_MONOTONIC, &now);
    const double behind = static_cast<double>(now.tv_sec - next.tv_sec) +
                          1e-9 * static_cast<double>(now.tv_nsec - next.tv_nsec);
    if (behind > 0.05) {
      // More than 50 ms late (a viewer frame, a stalled machine): restart the clock from now
      // rather than run steps back to back to catch up.
      next = now;
      if (++overruns == 1 || overruns % 100 == 0) {
        std::fprintf(stderr, "ikinqp-sim: fell %.3f s behind the wall clock (%lld times)\n", behind,
                     overruns);
      }
    }
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr) == EINTR &&
           g_stop == 0) {
    }
  }
  return 0;
}

}  // namespace ikinqp::sim
