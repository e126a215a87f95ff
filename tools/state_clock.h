// The clock of STATE (state_t.utime: the robot's or the sim's) for the tools. They stamp and pace
// by it, so a lockstep run (sim faster or slower than real time) behaves as a real-time one: the
// daemon and the sim carry an obstacle on by velocity x STATE time, and so must its sender.
#pragma once

#include <lcm/lcm-cpp.hpp>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>

namespace ikinqp::tools {

class StateClock {
 public:
  // Follows STATE on `channel` of `lcm`; `tool` prefixes the stderr notes; `stop` (a signal flag)
  // ends every wait. With `wall_clock`, no STATE: stamps CLOCK_REALTIME, paces by CLOCK_MONOTONIC.
  StateClock(lcm::LCM& lcm, const std::string& channel, const std::atomic<bool>& stop,
             std::string tool, bool wall_clock);
  ~StateClock();
  StateClock(const StateClock&) = delete;
  StateClock& operator=(const StateClock&) = delete;

  // Handles LCM until the first STATE: false on stop; throws std::runtime_error when none
  // arrives within `timeout` [s] of wall time.
  bool start(double timeout);
  // Handles LCM until now() >= `t` [us]: false on stop.
  bool wait_until(std::int64_t t);

  std::int64_t utime() const;  // newest STATE utime [us]: what messages are stamped with
  // [us] utime() plus every set-back of a restarted STATE clock: never decreases, so schedules
  // and elapsed times survive a restart of the sim.
  std::int64_t now() const;
  int restarts() const { return restarts_; }         // times the STATE clock went backwards
  std::int64_t ignored() const { return ignored_; }  // undecodable STATE packets

 private:
  using Wall = std::chrono::steady_clock;

  static void on_state(const lcm::ReceiveBuffer* rbuf, const std::string& channel,
                       StateClock* self);
  void take(std::int64_t utime);
  void handle(int timeout_ms);
  void drain();
  void note_silence();

  lcm::LCM& lcm_;
  lcm::Subscription* subscription_ = nullptr;
  std::string channel_;
  const std::atomic<bool>& stop_;
  std::string tool_;
  bool wall_clock_;

  bool started_ = false;
  std::int64_t utime_ = 0;   // [us] newest STATE
  std::int64_t offset_ = 0;  // [us] added to utime_ by now()
  int restarts_ = 0;
  std::int64_t ignored_ = 0;
  Wall::time_point last_state_{};  // wall time of the newest STATE
  bool silent_ = false;            // said that STATE stopped
};

}  // namespace ikinqp::tools
