// Waypoint outcomes as STATUS reports them (STATUS.waypoint_ends[arm] steps at each end of a
// segment): ikinqp-waypoints prints one line per end as it arrives.
#pragma once

#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <ikinqp/status_t.hpp>
#include <set>
#include <string>
#include <vector>

namespace ikinqp::tools {

// "outcome ID ARM REACHED|UNREACHABLE|BLOCKED  closest D m[  blocked by PAIR]" for arm `arm` of s.
std::string format_outcome(const ikinqp::status_t& s, std::size_t arm, const std::string& name);

class OutcomeListener {
 public:
  // arms: the scenario's arm names, in STATUS order.
  OutcomeListener(lcm::LCM& lcm, const std::string& channel, std::vector<std::string> arms);
  ~OutcomeListener();
  OutcomeListener(const OutcomeListener&) = delete;
  OutcomeListener& operator=(const OutcomeListener&) = delete;

  bool seen(std::int64_t id) const { return ids_.count(id) > 0; }  // an outcome for this id

 private:
  static void on_status(const lcm::ReceiveBuffer* rbuf, const std::string& channel,
                        OutcomeListener* self);

  lcm::LCM& lcm_;
  lcm::Subscription* subscription_ = nullptr;
  std::vector<std::string> arms_;
  std::vector<std::int64_t> ended_;  // per arm: STATUS.waypoint_ends last seen
  bool first_ = true;                // ends before the first STATUS are not this run's
  std::set<std::int64_t> ids_;
};

}  // namespace ikinqp::tools
