// The sim's LCM side: COMMAND and OBSTACLE in, STATE out. Packets are decoded and checked by the
// protocol (raw subscriptions: nothing is decoded inside LCM's handler, so no packet can throw
// out of it); commands are queued and the run loop decides when they apply (at once in real
// time, one per step in lockstep).
#pragma once

#include <lcm/lcm-cpp.hpp>
#include <optional>
#include <string>
#include <vector>

#include "ikinqp_common/scenario.h"
#include "ikinqp_protocol/decoder.h"
#include "simulator.h"

namespace ikinqp::sim {

struct ReceivedCommand {
  Command command;
  std::int64_t state_step = -1;  // step of the STATE it was computed from, -1 if none
};

class LcmBridge {
 public:
  // Throws SetupError naming the URL when LCM cannot start.
  LcmBridge(Simulator& sim, const config::LcmConfig& channels, const std::string& url);

  // Handles messages arriving within timeout_ms [ms] (0: only those already waiting). Returns
  // false on a transport error.
  bool handle(int timeout_ms);

  // The newest decoded COMMAND not yet taken (older ones are superseded), if any.
  std::optional<ReceivedCommand> take_command();

  void publish_state();
  std::int64_t rejected() const { return rejected_; }  // refused COMMAND/OBSTACLE messages
  const protocol::RefusalCounts& refusals() const { return refusals_; }
  std::int64_t sender() const { return sender_; }  // this run's state_t.sender
  // Counts a refused COMMAND (the simulator refused it after decoding) and says why.
  void refuse_command(const std::string& why);

  // The receive path of one packet (LCM's handlers call them; tests too).
  void on_command_packet(const void* data, int size) noexcept;
  void on_obstacle_packet(const void* data, int size) noexcept;

 private:
  static void on_command(const lcm::ReceiveBuffer* rbuf, const std::string&, LcmBridge* self);
  static void on_obstacle(const lcm::ReceiveBuffer* rbuf, const std::string&, LcmBridge* self);
  void reject(const std::string& channel, const protocol::Rejection& why) noexcept;
  void log_set_size(int set);

  Simulator& sim_;
  config::LcmConfig channels_;
  lcm::LCM lcm_;
  protocol::Decoder decoder_;
  std::int64_t sender_;
  std::optional<ReceivedCommand> pending_;
  std::int64_t rejected_ = 0;
  protocol::RefusalCounts refusals_{};
  std::string last_rejection_;
  std::vector<int> set_sizes_;  // by set: the size last logged
};

}  // namespace ikinqp::sim
