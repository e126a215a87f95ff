// The sim's LCM side: COMMAND and OBSTACLE in, STATE out. Received commands are decoded and
// queued; the run loop decides when they apply (at once in real time, one per step in lockstep).
#pragma once

#include <ikinqp/command_t.hpp>
#include <ikinqp/obstacle_t.hpp>
#include <lcm/lcm-cpp.hpp>
#include <optional>
#include <string>

#include "ikinqp_common/scenario.h"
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
  // Counts a refused COMMAND (the simulator refused it after decoding) and says why.
  void refuse_command(const std::string& why) { reject(channels_.command_channel, why); }

 private:
  void on_command(const lcm::ReceiveBuffer*, const std::string&, const ikinqp::command_t* msg);
  void on_obstacle(const lcm::ReceiveBuffer*, const std::string&, const ikinqp::obstacle_t* msg);
  void reject(const std::string& channel, const std::string& why);

  Simulator& sim_;
  config::LcmConfig channels_;
  lcm::LCM lcm_;
  std::optional<ReceivedCommand> pending_;
  std::int64_t rejected_ = 0;
  std::string last_rejection_;
};

}  // namespace ikinqp::sim
