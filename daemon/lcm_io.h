// The daemon's LCM side. A receive thread handles LCM with a timeout, decodes and checks STATE,
// WAYPOINT and OBSTACLE through the protocol (raw subscriptions: nothing is decoded inside LCM, so
// no packet can throw out of its handler, and one that is refused is counted by reason) and
// pushes plain structs into SPSC rings. The cycle thread drains the rings
// and publishes pre-encoded buffers; neither side allocates in steady state.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <lcm/lcm-cpp.hpp>
#include <semaphore>
#include <string>
#include <thread>
#include <vector>

#include "ikinqp_common/scenario.h"
#include "ikinqp_protocol/decoder.h"
#include "spsc_ring.h"

namespace ikinqp::daemon {

using protocol::ArmInfo;
using protocol::ObstacleInput;
using protocol::Rejection;
using protocol::StateInput;
using protocol::WaypointInput;

class LcmIo {
 public:
  enum class Channel { kState, kWaypoint, kObstacle };

  // Throws std::runtime_error naming the URL when LCM cannot start.
  LcmIo(const std::string& url, const config::LcmConfig& channels, std::vector<ArmInfo> arms);
  ~LcmIo();
  LcmIo(const LcmIo&) = delete;
  LcmIo& operator=(const LcmIo&) = delete;

  void start();          // the receive thread
  void stop() noexcept;  // joins it

  // Runs the receive path on one packet (the receive thread's handler; tests call it directly).
  void on_packet(Channel channel, const void* data, int size) noexcept;

  // Cycle thread.
  bool pop_state(StateInput& out) noexcept { return states_.pop(out); }
  bool pop_waypoint(WaypointInput& out) noexcept { return waypoints_.pop(out); }
  bool pop_obstacle(ObstacleInput& out) noexcept { return obstacles_.pop(out); }
  bool pop_rejection(Rejection& out) noexcept { return rejections_.pop(out); }
  // Rejections of a code whose text did not fit the ring (counted, text lost).
  std::int64_t rejections_lost(int code) const noexcept {
    return lost_[static_cast<std::size_t>(code)].load(std::memory_order_relaxed);
  }
  // Lockstep: waits until a STATE arrived (true) or timeout_s passed (false) [s].
  bool wait_state(double timeout_s) noexcept;

  // Publishes already encoded bytes; false on a transport error.
  bool publish(const std::string& channel, const std::uint8_t* data, int size) noexcept;

  const config::LcmConfig& channels() const noexcept { return channels_; }
  const protocol::Decoder& decoder() const noexcept { return decoder_; }
  bool transport_failed() const noexcept { return failed_.load(std::memory_order_relaxed); }

 private:
  static void on_state(const lcm::ReceiveBuffer* rbuf, const std::string&, LcmIo* self);
  static void on_waypoint(const lcm::ReceiveBuffer* rbuf, const std::string&, LcmIo* self);
  static void on_obstacle(const lcm::ReceiveBuffer* rbuf, const std::string&, LcmIo* self);
  void reject(const Rejection& why) noexcept;
  void receive_loop() noexcept;

  // The rings first: their indices are cache-line aligned, so members between them would pad.
  SpscRing<StateInput, 64> states_;
  SpscRing<WaypointInput, 256> waypoints_;
  SpscRing<ObstacleInput, 256> obstacles_;
  SpscRing<Rejection, 64> rejections_;
  config::LcmConfig channels_;
  lcm::LCM lcm_;
  protocol::Decoder decoder_;  // receive thread only
  std::array<std::atomic<std::int64_t>, protocol::kNumRefusals> lost_{};
  std::counting_semaphore<1 << 20> state_arrived_{0};
  std::atomic<bool> running_{false};
  std::atomic<bool> failed_{false};
  std::thread thread_;
};

std::int64_t monotonic_ns() noexcept;  // CLOCK_MONOTONIC [ns]

}  // namespace ikinqp::daemon
