#include "lcm_bridge.h"

#include <sys/select.h>

#include <cerrno>
#include <cstdio>

#include "lcm_messages.h"
#include "setup_error.h"

namespace ikinqp::sim {

LcmBridge::LcmBridge(Simulator& sim, const config::LcmConfig& channels, const std::string& url)
    : sim_(sim), channels_(channels), lcm_(url) {
  if (!lcm_.good()) throw SetupError("LCM: cannot start provider '" + url + "'");
  lcm_.subscribe(channels_.command_channel, &LcmBridge::on_command, this);
  lcm_.subscribe(channels_.obstacle_channel, &LcmBridge::on_obstacle, this);
}

bool LcmBridge::handle(int timeout_ms) {
  // The first wait may block up to timeout_ms; the rest only drain what is already there.
  int wait = timeout_ms;
  for (;;) {
    const int r = lcm_.handleTimeout(wait);
    if (r == 0) return true;
    if (r < 0) return errno == EINTR;  // a signal ends the wait, not the loop
    wait = 0;
  }
}

std::optional<ReceivedCommand> LcmBridge::take_command() {
  std::optional<ReceivedCommand> c;
  c.swap(pending_);
  return c;
}

void LcmBridge::publish_state() {
  const ikinqp::state_t msg = to_message(sim_.state());
  lcm_.publish(channels_.state_channel, &msg);
}

void LcmBridge::reject(const std::string& channel, const std::string& why) {
  ++rejected_;
  // One line per new reason: a sender repeating the same mistake at 1 kHz must not flood.
  if (why != last_rejection_) {
    std::fprintf(stderr, "ikinqp-sim: refused %s message: %s\n", channel.c_str(), why.c_str());
    last_rejection_ = why;
  }
}

void LcmBridge::on_command(const lcm::ReceiveBuffer*, const std::string& channel,
                           const ikinqp::command_t* msg) {
  ReceivedCommand rc;
  const std::string why = from_message(*msg, sim_.arms(), rc.command);
  if (!why.empty()) return reject(channel, why);
  rc.state_step = msg->state_step;
  pending_ = std::move(rc);
}

void LcmBridge::on_obstacle(const lcm::ReceiveBuffer*, const std::string& channel,
                            const ikinqp::obstacle_t* msg) {
  const std::string why = apply_obstacle(*msg, sim_.obstacles(), sim_.state().time);
  if (!why.empty()) reject(channel, why);
}

}  // namespace ikinqp::sim
