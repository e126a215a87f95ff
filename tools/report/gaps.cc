// What an lcm-logger log lacks, by channel: counters that step by one per message (STATUS.updates,
// COMMAND.cycle, STATE.step per sender) and the inputs the daemon says it received.
#include <algorithm>
#include <map>
#include <sstream>

#include "report.h"

namespace ikinqp::report {

namespace {

// A counter that steps by 1 (repeats allowed: resent messages): the values it skipped.
struct Stepper {
  std::int64_t last = 0;  // 0: counters start at 1
  void see(std::int64_t v, std::int64_t& missing, std::int64_t& gaps) {
    if (v > last + 1) {
      missing += v - last - 1;
      ++gaps;
    }
    last = std::max(last, v);
  }
};

}  // namespace

Gaps find_gaps(const Log& log) {
  Gaps g;
  Stepper updates, cycles;
  std::int64_t state_seq = 0, waypoint_seq = 0, obstacle_seq = 0;
  for (const ikinqp::status_t& s : log.statuses) {
    updates.see(s.updates, g.status_missing, g.status_gaps);
    state_seq = std::max(state_seq, s.state_seq);
    waypoint_seq = std::max(waypoint_seq, s.waypoint_seq);
    obstacle_seq = std::max(obstacle_seq, s.obstacle_seq);
  }
  for (const ikinqp::command_t& c : log.commands)
    cycles.see(c.cycle, g.command_missing, g.command_gaps);
  std::map<std::int64_t, std::int64_t> steps;  // last step by sender
  for (const ikinqp::state_t& st : log.states) {
    const auto it = steps.find(st.sender);
    if (it != steps.end() && st.step > it->second + 1) {
      g.state_missing += st.step - it->second - 1;
      ++g.state_gaps;
    }
    steps[st.sender] = it == steps.end() ? st.step : std::max(it->second, st.step);
  }
  const auto beyond = [](std::int64_t seq, std::size_t logged) {
    return std::max<std::int64_t>(0, seq - static_cast<std::int64_t>(logged));
  };
  if (log.states.empty()) return g;  // a replay's output: its inputs are in the original log
  g.state_unlogged = beyond(state_seq, log.states.size());
  g.waypoint_unlogged = beyond(waypoint_seq, static_cast<std::size_t>(log.waypoints));
  g.obstacle_unlogged = beyond(obstacle_seq, static_cast<std::size_t>(log.obstacles));
  return g;
}

std::string describe_gaps(const Gaps& g) {
  std::ostringstream o;
  if (g.complete()) {
    o << "log complete: no gap in STATUS updates, COMMAND cycles or STATE steps, and every STATE, "
         "WAYPOINT and OBSTACLE the daemon received is logged\n";
    return o.str();
  }
  o << "LOG INCOMPLETE (the logger lost messages; figures below cover what was logged):";
  const auto item = [&](const char* what, std::int64_t n, std::int64_t gaps) {
    if (n == 0) return;
    o << " " << what << " " << n;
    if (gaps >= 0) o << " in " << gaps << " gaps";
    o << ";";
  };
  item("STATUS updates missing", g.status_missing, g.status_gaps);
  item("COMMAND cycles missing", g.command_missing, g.command_gaps);
  item("STATE steps missing", g.state_missing, g.state_gaps);
  item("STATE received by the daemon but not logged", g.state_unlogged, -1);
  item("WAYPOINT received by the daemon but not logged", g.waypoint_unlogged, -1);
  item("OBSTACLE received by the daemon but not logged", g.obstacle_unlogged, -1);
  o << "\n";
  return o.str();
}

}  // namespace ikinqp::report
