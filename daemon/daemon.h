// The daemon's cycle: a thin adapter between LCM and ikinqp::Controller, run as
// read(); update(); write(); once per period (real time) or once per STATE (lockstep).
// Set-up (the constructor) allocates and throws; read, update and write are noexcept and do not
// allocate (except with --dump-qp, a debug switch).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <fstream>
#include <ikinqp/command_t.hpp>
#include <ikinqp/status_t.hpp>
#include <memory>
#include <span>
#include <string_view>
#include <vector>

#include "ikinqp/controller.h"
#include "ikinqp_common/scenario.h"
#include "ikinqp_protocol/refusal.h"
#include "lcm_io.h"
#include "options.h"
#include "realtime.h"
#include "state_stream.h"

namespace ikinqp::daemon {

// Set-up errors: the message names what and where (exit code 2).
class SetupError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Daemon {
 public:
  // Loads nothing itself: the scenario is already read. Throws SetupError.
  Daemon(const config::Scenario& scenario, const Options& options);
  ~Daemon();

  void read() noexcept;    // drains the receive rings: STATE, waypoints, obstacles, rejections
  void update() noexcept;  // one controller cycle, or hold / no-op when the state is stale / absent
  void write() noexcept;   // COMMAND (once a STATE arrived, never while it is stale) and STATUS

  // The loop until SIGINT/SIGTERM (request_stop) or options.cycles cycles. Returns the exit code.
  int run() noexcept;
  static void request_stop() noexcept;

  LcmIo& io() noexcept { return *io_; }
  Controller& controller() noexcept { return *controller_; }
  const ikinqp::command_t& command() const noexcept { return command_; }
  const ikinqp::status_t& status() const noexcept { return status_; }
  bool lockstep() const noexcept { return lockstep_; }
  std::int64_t updates() const noexcept { return updates_; }

  // Replay (ikinqp-replay): the clock readings a cycle takes, supplied from a log (nullptr: the
  // clocks). Everything else a cycle depends on is in its inputs.
  struct ClockReadings {
    double state_age = -1.0;  // STATUS.state_age [s]
    std::int64_t utime = 0;   // STATUS.utime (real time) [us]
    // STATUS.time_cap_*: where the live cycle's solves ran out of time
    std::array<SolveTimeCap, kMaxSolvesPerCycle> time_caps{};
    int num_time_caps = 0;
    // STATUS.refusals[REFUSED_FULL] and .last_rejection: a receive ring fills when the cycle
    // thread waits for a core, so how many were refused is a fact of the live run's timing.
    std::int64_t full_refusals = 0;
    std::string_view last_rejection;
  };
  void replay_clock(const ClockReadings* readings) noexcept { replay_clock_ = readings; }
  // Refusals for a full ring taken from the clock readings (those the replay did not make).
  std::int64_t adopted_refusals() const noexcept { return adopted_refusals_; }

 private:
  // Sender's obstacle id per collision-world slot (world id % capacity); -1 = free.
  struct ObstacleId {
    int sender = -1;
    int world = -1;
  };

  void read_states() noexcept;
  void read_rejections() noexcept;
  void read_inputs() noexcept;  // waypoints and obstacles
  void adopt_full_refusals() noexcept;
  void set_last_rejection(std::string_view text) noexcept;  // truncated to fit
  void read_waypoints() noexcept;
  void apply_obstacle(const ObstacleInput& o) noexcept;
  void apply_set(const ObstacleInput& o, std::span<Shape> shapes) noexcept;  // shapes: world [m]
  void add_obstacle(const ObstacleInput& o, ObstacleId* known) noexcept;
  ObstacleId* find_obstacle(int sender) noexcept;
  void measure() noexcept;  // q_measured_ from state_
  void note_obstacle_jumps() noexcept;
  // "<body>|<body>" of pair k, runtime obstacles named by their sender's id.
  void pair_name(int k, std::string& out) const noexcept;  // of the last update's pair k
  void pair_name(const BodyRef& a, const BodyRef& b, std::string& out) const noexcept;
  void reject(const Rejection& why) noexcept;
  void fill_command() noexcept;
  void fill_status() noexcept;
  void fill_waypoint_outcomes() noexcept;
  void fill_replay_record() noexcept;
  void set_time_caps(int count) noexcept;  // STATUS.num_time_caps and its arrays
  template <typename Message>
  void publish(const std::string& channel, const Message& msg) noexcept;
  void run_lockstep() noexcept;
  void run_realtime() noexcept;
  void watchdog() noexcept;

  config::Scenario scenario_;
  Options options_;
  bool lockstep_ = false;
  std::unique_ptr<Controller> controller_;
  std::unique_ptr<LcmIo> io_;
  Pacer pacer_;
  StateStream stream_;

  // Cycle state.
  bool started_ = false;           // a STATE arrived and the controller was reset from it
  bool new_state_ = false;         // read() saw a STATE step not cycled on yet (lockstep)
  bool resync_ = false;            // the next update() resyncs to the measured state
  bool stale_ = false;             // in a stale-state episode
  std::int64_t cycle_ = 0;         // controller cycles run (STATUS.cycle, COMMAND.cycle)
  std::int64_t updates_ = 0;       // update() calls, whatever they did (--cycles counts these)
  std::int64_t resyncs_ = 0;       // resyncs to the measured state, since start
  StateInput state_;               // newest STATE of the followed sender
  InputTag state_tag_;             // its place in the STATE stream
  std::int64_t cycled_step_ = -1;  // STATE step of the last update
  std::int64_t rejected_ = 0;
  protocol::RefusalCounts refusals_{};
  protocol::RefusalCounts lost_seen_{};  // LcmIo::rejections_lost() already counted
  std::array<char, protocol::kReasonSize> last_rejection_{};
  CycleOutcome outcome_ = CycleOutcome::kOk;
  std::int8_t status_outcome_ = ikinqp::status_t::NO_STATE;
  bool controller_ran_ = false;  // this cycle's update() ran the controller (its stats are new)
  const char* reason_ = "";
  double state_age_ = -1.0;  // [s]; -1 before the first STATE
  Eigen::VectorXd q_measured_;
  std::vector<ObstacleId> obstacle_ids_;  // by slot
  std::vector<bool> slot_moved_;          // by slot: an ADD/MOVE applied since the last cycle
  std::vector<bool> set_moved_;           // by set: a SET applied since the last cycle
  std::int64_t obstacle_jumps_ = 0;
  std::string last_obstacle_jump_;

  // Preallocated messages and their encoding buffers.
  ikinqp::command_t command_;
  ikinqp::status_t status_;
  std::vector<std::uint8_t> buffer_;
  std::int64_t publish_failures_ = 0;

  const ClockReadings* replay_clock_ = nullptr;
  std::int64_t adopted_refusals_ = 0;
  std::int64_t write_utime_ = 0;  // the clock reading of this write() [us]

  std::ofstream dump_;
  std::int64_t watchdog_interval_ns_ = 0;  // 0: not under a systemd watchdog
  std::int64_t watchdog_last_ns_ = 0;
};

}  // namespace ikinqp::daemon
