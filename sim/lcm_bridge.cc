#include "lcm_bridge.h"

#include <sys/select.h>

#include <cerrno>
#include <cstdio>
#include <limits>
#include <random>

#include "ikinqp_protocol/lcm_url.h"
#include "lcm_messages.h"
#include "setup_error.h"

namespace ikinqp::sim {

namespace {

// A new id at every start, never 0: a restarted sim is a new STATE stream for the daemon.
std::int64_t new_sender_id() {
  std::random_device entropy;
  std::uniform_int_distribution<std::int64_t> id(1, std::numeric_limits<std::int64_t>::max());
  return id(entropy);
}

}  // namespace

LcmBridge::LcmBridge(Simulator& sim, const config::LcmConfig& channels, const std::string& url)
    : sim_(sim),
      channels_(channels),
      lcm_(url),
      decoder_(sim.scenario()),
      sender_(new_sender_id()) {
  if (!lcm_.good()) throw SetupError("LCM: cannot start provider '" + url + "'");
  // LCM's default queue would drop a burst unseen (ikinqp_protocol/lcm_url.h).
  for (lcm::Subscription* sub :
       {lcm_.subscribeFunction(channels_.command_channel, &LcmBridge::on_command, this),
        lcm_.subscribeFunction(channels_.obstacle_channel, &LcmBridge::on_obstacle, this)}) {
    sub->setQueueCapacity(protocol::kLcmQueueCapacity);
  }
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
  const ikinqp::state_t msg = to_message(sim_.state(), sender_, refusals_);
  lcm_.publish(channels_.state_channel, &msg);
}

void LcmBridge::reject(const std::string& channel, const protocol::Rejection& why) noexcept {
  ++rejected_;
  ++refusals_[static_cast<std::size_t>(protocol::wire(why.code))];
  // One line per new reason: a sender repeating the same mistake at 1 kHz must not flood.
  try {
    if (why.view() != last_rejection_) {
      std::fprintf(stderr, "ikinqp-sim: refused %s message: %s\n", channel.c_str(),
                   why.text.data());
      last_rejection_ = why.view();
    }
  } catch (const std::exception&) {
    // Only the log line is lost.
  }
}

void LcmBridge::log_set_size(int set) {
  // One line when a set's size changes, not one per frame: the mirror is visible in the log.
  const int n = sim_.obstacles().set_size(set);
  const auto s = static_cast<std::size_t>(set);
  if (set_sizes_.size() <= s) set_sizes_.resize(s + 1, 0);
  if (set_sizes_[s] == n) return;
  set_sizes_[s] = n;
  std::fprintf(stderr, "ikinqp-sim: obstacle set %d: %d primitives mirrored\n", set, n);
}

void LcmBridge::refuse_command(const std::string& why) {
  protocol::Rejection r;
  protocol::refuse(r, protocol::Refusal::kOutOfRange, "COMMAND: %.140s", why.c_str());
  reject(channels_.command_channel, r);
}

void LcmBridge::on_command(const lcm::ReceiveBuffer* rbuf, const std::string&, LcmBridge* self) {
  self->on_command_packet(rbuf->data, static_cast<int>(rbuf->data_size));
}

void LcmBridge::on_obstacle(const lcm::ReceiveBuffer* rbuf, const std::string&, LcmBridge* self) {
  self->on_obstacle_packet(rbuf->data, static_cast<int>(rbuf->data_size));
}

void LcmBridge::on_command_packet(const void* data, int size) noexcept {
  protocol::CommandInput in;
  protocol::Rejection why;
  if (!decoder_.decode_command(data, size, in, why)) return reject(channels_.command_channel, why);
  try {
    ReceivedCommand rc;
    rc.command = to_command(in, sim_.arms());
    rc.state_step = in.state_step;
    pending_ = std::move(rc);
  } catch (const std::exception& e) {
    protocol::refuse(why, protocol::Refusal::kUndecodable, "COMMAND: %.100s", e.what());
    reject(channels_.command_channel, why);
  }
}

void LcmBridge::on_obstacle_packet(const void* data, int size) noexcept {
  protocol::ObstacleInput in;
  protocol::Rejection why;
  if (!decoder_.decode_obstacle(data, size, in, why)) {
    return reject(channels_.obstacle_channel, why);
  }
  try {
    const std::string refused = apply_obstacle(in, decoder_.arms(), sim_.obstacles(),
                                               sim_.state().time, decoder_.set_shapes(in.set_size));
    if (refused.empty()) {
      if (in.action == protocol::ObstacleAction::kSet) log_set_size(in.id);
      return;
    }
    const protocol::Refusal code =
        refused.find("full") != std::string::npos      ? protocol::Refusal::kFull
        : refused.find("unknown") != std::string::npos ? protocol::Refusal::kUnknownId
                                                       : protocol::Refusal::kAttachment;
    protocol::refuse(why, code, "OBSTACLE %d: %.120s", in.id, refused.c_str());
  } catch (const std::exception& e) {
    protocol::refuse(why, protocol::Refusal::kUndecodable, "OBSTACLE %d: %.100s", in.id, e.what());
  }
  reject(channels_.obstacle_channel, why);
}

}  // namespace ikinqp::sim
