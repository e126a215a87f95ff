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

int run(const ikinqp::tools::WaypointOptions& o) {
  const ikinqp::config::Scenario sc = ikinqp::config::load_scenario(o.config);
  const double duration = o.duration.value_or(sc.waypoints.duration);
  if (!o.arm.empty() && sc.arm_index(o.arm) < 0) {
    throw std::runtime_error("--arm: no arm '" + o.arm + "' in " + o.config);
  }
  std::vector<Stream> streams;
  for (std::size_t k = 0; k < sc.arms.size(); ++k) {
    if (!o.arm.empty() && sc.arms[k].name != o.arm) continue;
    Stream s;
    s.arm = sc.arms[k].name;
    s.duration = duration;
    streams.push_back(std::move(s));
  }
  if (o.pose) {
    if (o.arm.empty() && streams.size() != 1) throw std::runtime_error("--pose needs --arm");
    const auto& p = *o.pose;
    streams.front().pending.push_back(
        {streams.front().arm, {p[0], p[1], p[2]}, {p[3], p[4], p[5], p[6]}, duration, o.replace});
  } else if (!o.file.empty()) {
    std::ifstream in(o.file);
    if (!in) throw std::runtime_error(o.file + ": cannot read");
    std::stringstream text;
    text << in.rdbuf();
    for (const FileWaypoint& w : ikinqp::tools::parse_waypoint_file(text.str(), o.file)) {
      const auto s = std::find_if(streams.begin(), streams.end(),
                                  [&](const Stream& x) { return x.arm == w.arm; });
      if (sc.arm_index(w.arm) < 0)
        throw std::runtime_error(o.file + ": no arm '" + w.arm + "' in the scenario");
      if (s != streams.end()) s->pending.push_back(w);
    }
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
  std::int64_t id = 0;
  double last_finish = 0.0;                // [s] of STATE time since the start
  const std::int64_t start = clock.now();  // [us]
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
    ikinqp::waypoint_t msg;
    msg.utime = clock.utime();
    msg.id = id++;
    msg.arm = w.arm;
    std::copy(w.position.begin(), w.position.end(), msg.position);
    std::copy(w.orientation.begin(), w.orientation.end(), msg.orientation);
    msg.duration = w.duration;
    const bool replace = w.replace || (o.replace && due->first);
    msg.mode = replace ? ikinqp::waypoint_t::REPLACE : ikinqp::waypoint_t::APPEND;
    due->first = false;
    ikinqp::protocol::WaypointInput checked;
    ikinqp::protocol::Rejection why;
    if (!rules.check_waypoint(msg, checked, why)) {  // the daemon's own check: it would refuse it
      std::fprintf(stderr, "ikinqp-waypoints: not sent: %s\n", why.text.data());
      continue;
    }
    if (lcm.publish(sc.lcm.waypoint_channel, &msg) != 0)
      throw std::runtime_error("LCM publish failed");
    std::printf("waypoint %lld %s  p %.4f %.4f %.4f  q %.4f %.4f %.4f %.4f  T %.3f s%s\n",
                static_cast<long long>(msg.id), msg.arm.c_str(), msg.position[0], msg.position[1],
                msg.position[2], msg.orientation[0], msg.orientation[1], msg.orientation[2],
                msg.orientation[3], msg.duration, replace ? " replace" : "");
    std::fflush(stdout);
    // A burst paced, so every receiver's socket buffer (lcm-logger's too) keeps up.
    if (o.append_all) std::this_thread::sleep_for(kBurstGap);
    due->finish = (replace ? due->send_at : due->finish) + w.duration;
    last_finish = std::max(last_finish, due->finish);
    due->send_at = std::max(0.0, due->finish - std::min(0.1, 0.5 * w.duration));
  }
  if (o.outcomes) wait_for_outcomes(clock, outcomes, id, start + std::llround(1e6 * last_finish));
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
