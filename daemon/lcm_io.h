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
#include <span>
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

// SETs waiting in the obstacle ring with their primitives (each buffer holds a whole set).
inline constexpr std::size_t kSetBuffers = 8;

// Where an input stands in its channel's stream as received: packets counted from 1 (refused ones
// too) and a chained FNV-1a hash of their bytes. STATUS records it, so a replay finds the inputs
// of each cycle in a log, and knows when the log lacks one.
struct InputTag {
  static constexpr std::uint64_t kSeed = 14695981039346656037ULL;
  std::int64_t seq = 0;
  std::uint64_t hash = kSeed;
  void add(const void* data, int size) noexcept;
};

class LcmIo {
 public:
  enum class Channel { kState, kWaypoint, kObstacle };
  // STATEs held between two reads of the cycle thread; more are refused, the newest first
  // (REFUSED_FULL). A replay feeds at most this many between two cycles.
  static constexpr std::size_t kStateQueue = 64;

  // Throws std::runtime_error naming the URL when LCM cannot start, config::ConfigError or
  // std::invalid_argument when the scenario's arms or obstacle sets do not fit the protocol.
  LcmIo(const std::string& url, const config::Scenario& scenario);
  ~LcmIo();
  LcmIo(const LcmIo&) = delete;
  LcmIo& operator=(const LcmIo&) = delete;

  void start();          // the receive thread
  void stop() noexcept;  // joins it

  // Runs the receive path on one packet (the receive thread's handler; tests call it directly).
  void on_packet(Channel channel, const void* data, int size) noexcept;
  // A replay's: a packet the live receive thread refused for a full ring. It is counted in the
  // channel's tag, as that thread counted it; the count of refusals comes from STATUS.
  void on_refused_packet(Channel channel, const void* data, int size) noexcept {
    received_[static_cast<int>(channel)].add(data, size);
  }

  // Cycle thread.
  bool pop_state(StateInput& out) noexcept { return pop(states_, Channel::kState, out); }
  bool pop_waypoint(WaypointInput& out) noexcept {
    return pop(waypoints_, Channel::kWaypoint, out);
  }
  // A SET's primitives are in popped_set() until release_set().
  bool pop_obstacle(ObstacleInput& out) noexcept;
  std::span<Shape> popped_set() noexcept;  // world frame [m]; out.set_size of them
  void release_set() noexcept;
  // The tag of the last input popped from a channel's ring.
  const InputTag& popped(Channel c) const noexcept { return popped_[static_cast<int>(c)]; }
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
  template <typename T>
  struct Tagged {
    T value;
    InputTag tag;
    std::int64_t set_buffer = -1;  // OBSTACLE SET: its primitives in sets_
  };
  template <typename Ring, typename T>
  bool pop(Ring& ring, Channel c, T& out) noexcept {
    Tagged<T> t;
    if (!ring.pop(t)) return false;
    out = t.value;
    popped_[static_cast<int>(c)] = t.tag;
    return true;
  }

  static void on_state(const lcm::ReceiveBuffer* rbuf, const std::string&, LcmIo* self);
  static void on_waypoint(const lcm::ReceiveBuffer* rbuf, const std::string&, LcmIo* self);
  static void on_obstacle(const lcm::ReceiveBuffer* rbuf, const std::string&, LcmIo* self);
  void reject(const Rejection& why) noexcept;
  void receive_loop() noexcept;

  // The rings first: their indices are cache-line aligned, so members between them would pad.
  SpscRing<Tagged<StateInput>, kStateQueue> states_;
  SpscRing<Tagged<WaypointInput>, 256> waypoints_;
  SpscRing<Tagged<ObstacleInput>, 256> obstacles_;
  SpscRing<Rejection, 64> rejections_;
  SpscBuffers<Shape> sets_;  // primitives of the SETs in obstacles_
  Tagged<ObstacleInput> popped_obstacle_;
  config::LcmConfig channels_;
  lcm::LCM lcm_;
  protocol::Decoder decoder_;  // receive thread only
  std::array<std::atomic<std::int64_t>, protocol::kNumRefusals> lost_{};
  std::counting_semaphore<1 << 20> state_arrived_{0};
  std::atomic<bool> running_{false};
  std::atomic<bool> failed_{false};
  std::thread thread_;
  std::array<InputTag, 3> received_{};  // receive thread, by Channel
  std::array<InputTag, 3> popped_{};    // cycle thread, by Channel
};

std::int64_t monotonic_ns() noexcept;  // CLOCK_MONOTONIC [ns]

}  // namespace ikinqp::daemon
