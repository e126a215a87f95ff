#include "outcome_listener.h"

#include <cstdio>
#include <utility>

namespace ikinqp::tools {

std::string format_outcome(const ikinqp::status_t& s, std::size_t arm, const std::string& name) {
  using S = ikinqp::status_t;
  const char* what = "NONE";
  switch (s.waypoint_outcome[arm]) {
    case S::WAYPOINT_REACHED:
      what = "REACHED";
      break;
    case S::WAYPOINT_UNREACHABLE:
      what = "UNREACHABLE";
      break;
    case S::WAYPOINT_BLOCKED:
      what = "BLOCKED";
      break;
    default:
      break;
  }
  char text[160];
  std::snprintf(text, sizeof(text), "outcome %lld %s %s  closest %.4f m",
                static_cast<long long>(s.ended_id[arm]), name.c_str(), what, s.ended_distance[arm]);
  std::string line = text;
  if (!s.ended_pair[arm].empty()) line += "  blocked by " + s.ended_pair[arm];
  return line;
}

OutcomeListener::OutcomeListener(lcm::LCM& lcm, const std::string& channel,
                                 std::vector<std::string> arms)
    : lcm_(lcm), arms_(std::move(arms)), ended_(arms_.size(), 0) {
  subscription_ = lcm_.subscribeFunction(channel, &OutcomeListener::on_status, this);
}

OutcomeListener::~OutcomeListener() {
  if (subscription_ != nullptr) lcm_.unsubscribe(subscription_);
}

void OutcomeListener::on_status(const lcm::ReceiveBuffer* rbuf, const std::string&,
                                OutcomeListener* self) {
  ikinqp::status_t s;
  if (s.decode(rbuf->data, 0, static_cast<int>(rbuf->data_size)) < 0) return;
  if (s.num_arms != static_cast<int>(self->arms_.size())) return;  // another scenario's daemon
  for (std::size_t i = 0; i < self->arms_.size(); ++i) {
    const std::int64_t ended = s.waypoint_ends[i];
    if (ended == self->ended_[i]) continue;
    self->ended_[i] = ended;
    if (self->first_) continue;
    self->ids_.insert(s.ended_id[i]);
    std::printf("%s\n", format_outcome(s, i, self->arms_[i]).c_str());
    std::fflush(stdout);
  }
  self->first_ = false;
}

}  // namespace ikinqp::tools
