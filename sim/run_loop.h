// The two ways the sim runs: lockstep (one physics step per matching COMMAND) and real time
// (paced by the wall clock). Both end on SIGINT/SIGTERM, after `duration` of sim time, or when
// the frame callback returns false (viewer closed).
#pragma once

#include <functional>

#include "lcm_bridge.h"
#include "simulator.h"

namespace ikinqp::sim {

struct LoopOptions {
  double duration = 0.0;  // sim time to run [s]; 0 = until signalled
  // Called at most about 60 times per wall second (the viewer); false stops the loop.
  std::function<bool(const Simulator&)> frame;
};

// SIGINT and SIGTERM set a flag the loops poll; they end cleanly.
void install_stop_signals();
bool stop_requested();

// Publishes the initial STATE, then steps once per COMMAND whose state_step is the step of the
// last STATE published (or -1, a sender not tied to a STATE) and publishes the new STATE. While
// waiting it re-publishes the current STATE every 0.1 s, so a daemon started later still begins.
// Returns the exit status.
int run_lockstep(Simulator& sim, LcmBridge& lcm, const LoopOptions& options);

// Steps at the physics rate on CLOCK_MONOTONIC (clock_nanosleep TIMER_ABSTIME), applying the
// newest COMMAND before each step and publishing STATE after it. Returns the exit status.
int run_realtime(Simulator& sim, LcmBridge& lcm, const LoopOptions& options);

}  // namespace ikinqp::sim
