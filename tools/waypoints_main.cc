// ikinqp-waypoints: random waypoints on the scenario's sphere, a file of waypoints, or one pose.
#include <signal.h>
#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <fstream>
#include <ikinqp/waypoint_t.hpp>
#include <memory>
#include <sstream>
#include <thread>

#include "ikinqp_common/scenario.h"
#include "ikinqp_protocol/decoder.h"
#include "outcome_listener.h"
#include "sphere_waypoints.h"
#include "state_clock.h"
#include "tool_options.h"

namespace {

using ikinqp::tools::FileWaypoint;

std::atomic<bool> g_stop{false};
void on_signal(int) {
  g_stop = true;
}

constexpr double kFirstStateTimeout = 5.0;  // [s] wall
constexpr double kOutcomeGrace = 2.0;  // --outcomes: wait this beyond the last segment's end [s]
constexpr auto kBurstGap = std::chrono::milliseconds(2);  // between --append-all messages, wall

// One arm's waypoints: a fixed list, or drawn from the sphere without end (count 0).
struct Stream {
  std::string arm;
  std::deque<FileWaypoint> pending;
  std::unique_ptr<ikinqp::tools::SphereSampler> sampler;
  std::int64_t remaining = 0;  // sampler draws left; < 0 = unlimited
  double duration = 0.0;
  double send_at = 0.0;  // [s] of STATE time since the start
  double finish = 0.0;   // when the last sent segment is due to finish, if started at once [s]
  bool first = true;

  bool next(FileWaypoint& w) {
    if (!pending.empty()) {
      w = pending.front();
      pending.pop_front();
      return true;
    }
    if (!sampler || remaining == 0) return false;
    if (remaining > 0) --remaining;
    const ikinqp::tools::Pose p = sampler->next();
    w.arm = arm;
    w.position = {p.position.x(), p.position.y(), p.position.z()};
    w.orientation = {p.orientation.w(), p.orientation.x(), p.orientation.y(), p.orientation.z()};
    w.duration = duration;
    w.replace = false;
    return true;
  }
};

// Until every waypoint 0 .. sent - 1 has its outcome, or kOutcomeGrace past `finish` [us].
void wait_for_outcomes(ikinqp::tools::StateClock& clock,
                       const ikinqp::tools::OutcomeListener& outcomes, std::int64_t sent,
                       std::int64_t finish) {
  const std::int64_t deadline = finish + std::llround(1e6 * kOutcomeGrace);
  std::int64_t next = 0;  // first id without an outcome yet
  while (!g_stop && next < sent) {
    if (outcomes.seen(next)) {
      ++next;
      continue;
    }
    if (clock.now() >= deadline) {
      std::fprintf(stderr,
                   "ikinqp-waypoints: no outcome for waypoint %lld by %.1f s after the "
                   "last segment's end\n",
                   static_cast<long long>(next), kOutcomeGrace);
      return;
    }
    if (!clock.wait_until(std::min(deadline, clock.now() + 50000))) return;
  }
}

// One stream a scenario arm, or just --arm's; each sends `duration` [s] segments.
std::vector<Stream> make_streams(const ikinqp::config::Scenario& sc, const std::string& arm,
                                 double duration) {
  std::vector<Stream> streams;
  for (const auto& a : sc.arms) {
    if (!arm.empty() && a.name != arm) continue;
    Stream s;
    s.arm = a.name;
    s.duration = duration;
    streams.push_back(std::move(s));
  }
  return streams;
}

// --file: each waypoint to its arm's stream (an arm left out by --arm: dropped).
void queue_file_waypoints(const ikinqp::config::Scenario& sc, const std::string& file,
                          std::vector<Stream>& streams) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file + ": cannot read");
  std::stringstream text;
  text << in.rdbuf();
  for (const FileWaypoint& w : ikinqp::tools::parse_waypoint_file(text.str(), file)) {
    const auto s = std::find_if(streams.begin(), streams.end(),
                                [&](const Stream& x) { return x.arm == w.arm; });
    if (sc.arm_index(w.arm) < 0)
      throw std::runtime_error(file + ": no arm '" + w.arm + "' in the scenario");
    if (s != streams.end()) s->pending.push_back(w);
  }
}

// The waypoints to send: --pose, --file, or the scenario's sphere (--count of them, or no end).
std::vector<Stream> plan_streams(const ikinqp::tools::WaypointOptions& o,
                                 const ikinqp::config::Scenario& sc) {
  const double duration = o.duration.value_or(sc.waypoints.duration);
  if (!o.arm.empty() && sc.arm_index(o.arm) < 0) {
    throw std::runtime_error("--arm: no arm '" + o.arm + "' in " + o.config);
  }
  std::vector<Stream> streams = make_streams(sc, o.arm, duration);
  if (o.pose) {
    if (o.arm.empty() && streams.size() != 1) throw std::runtime_error("--pose needs --arm");
    const auto& p = *o.pose;
    streams.front().pending.push_back(
        {streams.front().arm, {p[0], p[1], p[2]}, {p[3], p[4], p[5], p[6]}, duration, o.replace});
  } else if (!o.file.empty()) {
    queue_file_waypoints(sc, o.file, streams);
  } else {
    const std::uint64_t seed = o.seed.value_or(sc.waypoints.seed);
    for (Stream& s : streams) {
      s.sampler =
          std::make_unique<ikinqp::tools::SphereSampler>(sc.waypoints, seed, sc.arm_index(s.arm));
      s.remaining = o.count > 0 ? o.count : -1;
    }
  }
  if (o.append_all && std::any_of(streams.begin(), streams.end(),
                                  [](const Stream& s) { return s.remaining < 0; })) {
    throw std::runtime_error("--append-all needs --count N (or --file / --pose)");
  }
  return streams;
}

// The WAYPOINT message for w, stamped `utime` [us].
ikinqp::waypoint_t to_message(const FileWaypoint& w, std::int64_t id, std::int64_t utime,
                              bool replace) {
  ikinqp::waypoint_t msg;
  msg.utime = utime;
  msg.id = id;
  msg.arm = w.arm;
  std::copy(w.position.begin(), w.position.end(), msg.position);
  std::copy(w.orientation.begin(), w.orientation.end(), msg.orientation);
  msg.duration = w.duration;
  msg.mode = replace ? ikinqp::waypoint_t::REPLACE : ikinqp::waypoint_t::APPEND;
  return msg;
}

// The stdout line of a waypoint sent.
void print_sent(const ikinqp::waypoint_t& msg, bool replace) {
  std::printf("waypoint %lld %s  p %.4f %.4f %.4f  q %.4f %.4f %.4f %.4f  T %.3f s%s\n",
              static_cast<long long>(msg.id), msg.arm.c_str(), msg.position[0], msg.position[1],
              msg.position[2], msg.orientation[0], msg.orientation[1], msg.orientation[2],
              msg.orientation[3], msg.duration, replace ? " replace" : "");
  std::fflush(stdout);
}

struct Sent {
  std::int64_t ids = 0;      // waypoint ids used (the refused ones too)
  double last_finish = 0.0;  // [s] of STATE time since the start
};

// Sends the streams' waypoints in turn, each when due in STATE time since `start` [us].
Sent send_waypoints(const ikinqp::tools::WaypointOptions& o, const ikinqp::config::Scenario& sc,
                    const ikinqp::protocol::Decoder& rules, lcm::LCM& lcm,
                    ikinqp::tools::StateClock& clock, std::int64_t start,
                    std::vector<Stream>& streams) {
  Sent sent;
  while (!g_stop) {
    // The stream whose next waypoint is due first; send it, then schedule its successor for when
    // this segment is due to finish (a little early, so the daemon has it queued in time).
    auto due =
        std::min_element(streams.begin(), streams.end(),
                         [](const Stream& a, const Stream& b) { return a.send_at < b.send_at; });
    if (due == streams.end()) break;
    FileWaypoint w;
    if (!due->next(w)) {
      streams.erase(due);
      continue;
    }
    if (!o.append_all && !clock.wait_until(start + std::llround(1e6 * due->send_at))) break;
    const bool replace = w.replace || (o.replace && due->first);
    const ikinqp::waypoint_t msg = to_message(w, sent.ids++, clock.utime(), replace);
    due->first = false;
    ikinqp::protocol::WaypointInput checked;
    ikinqp::protocol::Rejection why;
    if (!rules.check_waypoint(msg, checked, why)) {  // the daemon's own check: it would refuse it
      std::fprintf(stderr, "ikinqp-waypoints: not sent: %s\n", why.text.data());
      continue;
    }
    if (lcm.publish(sc.lcm.waypoint_channel, &msg) != 0)
      throw std::runtime_error("LCM publish failed");
    print_sent(msg, replace);
    // A burst paced, so every receiver's socket buffer (lcm-logger's too) keeps up.
    if (o.append_all) std::this_thread::sleep_for(kBurstGap);
    due->finish = (replace ? due->send_at : due->finish) + w.duration;
    sent.last_finish = std::max(sent.last_finish, due->finish);
    due->send_at = std::max(0.0, due->finish - std::min(0.1, 0.5 * w.duration));
  }
  return sent;
}

int run(const ikinqp::tools::WaypointOptions& o) {
  const ikinqp::config::Scenario sc = ikinqp::config::load_scenario(o.config);
  std::vector<Stream> streams = plan_streams(o, sc);

  const ikinqp::protocol::Decoder rules(ikinqp::protocol::arm_infos(sc));
  const std::string url = ikinqp::config::lcm_url(sc, o.lcm_url);
  lcm::LCM lcm(url);
  if (!lcm.good()) throw std::runtime_error("cannot start LCM on '" + url + "'");

  // Paced and stamped in STATE time, as the daemon runs the segments.
  ikinqp::tools::StateClock clock(lcm, sc.lcm.state_channel, g_stop, "ikinqp-waypoints",
                                  o.wall_clock);
  std::vector<std::string> arm_names;
  for (const auto& a : sc.arms) arm_names.push_back(a.name);
  const ikinqp::tools::OutcomeListener outcomes(lcm, sc.lcm.status_channel, arm_names);
  if (!clock.start(kFirstStateTimeout)) return 1;
  const std::int64_t start = clock.now();  // [us]
  const Sent sent = send_waypoints(o, sc, rules, lcm, clock, start, streams);
  if (o.outcomes) {
    wait_for_outcomes(clock, outcomes, sent.ids, start + std::llround(1e6 * sent.last_finish));
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string error;
  const auto options = ikinqp::tools::parse_waypoint_options(argc, argv, error);
  if (!options) {
    if (error.empty()) return std::fputs(ikinqp::tools::waypoint_usage(), stdout), 0;
    std::fprintf(stderr, "ikinqp-waypoints: %s\n%s", error.c_str(),
                 ikinqp::tools::waypoint_usage());
    return 2;
  }
  signal(SIGINT, on_signal);
  signal(SIGTERM, on_signal);
  try {
    return run(*options);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ikinqp-waypoints: %s\n", e.what());
    return 2;
  }
}
