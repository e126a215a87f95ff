// ikinqp-obstacles: add, move, remove, attach, detach or clear runtime obstacles; sweep a
// sphere through the workspace; set an obstacle set, or stream one like a perception pipeline.
#include <signal.h>
#include <lcm/lcm-cpp.hpp>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <vector>

#include "ikinqp_common/scenario.h"
#include "ikinqp_protocol/decoder.h"
#include "obstacle_set.h"
#include "state_clock.h"
#include "sweep_plan.h"
#include "tool_options.h"

namespace {

using ikinqp::obstacle_t;
using ikinqp::tools::StateClock;

constexpr double kFirstStateTimeout = 5.0;  // [s] wall

std::atomic<bool> g_stop{false};
void on_signal(int) {
  g_stop = true;
}

// The receivers' own check (ikinqp_protocol): what the daemon or the sim would refuse is not sent.
const ikinqp::protocol::Decoder* g_rules = nullptr;
std::vector<ikinqp::Shape> g_set_shapes;  // the check's output for a SET (the scenario's capacity)

// Stamped with the newest STATE time: the pose holds at it, receivers move it on from there.
void send(lcm::LCM& lcm, const std::string& channel, const StateClock& clock, obstacle_t& msg) {
  ikinqp::protocol::ObstacleInput checked;
  ikinqp::protocol::Rejection why;
  if (g_rules != nullptr && !g_rules->check_obstacle(msg, checked, why, g_set_shapes)) {
    throw std::runtime_error(std::string("not sent: ") + why.text.data());
  }
  msg.utime = clock.utime();
  if (lcm.publish(channel, &msg) != 0) throw std::runtime_error("LCM publish failed");
}

void set_pose(obstacle_t& msg, const ikinqp::tools::SweepPoint& p) {
  for (std::size_t k = 0; k < 3; ++k) {
    msg.position[k] = p.position[k];
    msg.velocity[k] = p.velocity[k];
  }
}

// ADD at `from`, then MOVE along the path, one per 1/rate of STATE time and one at each turn,
// each with the pose at the STATE time it is stamped with and the velocity receivers carry it on
// by, so the next update finds it where they put it. Ends at rest; a restarted STATE clock (a new
// sim, which knows no obstacle) gets the ADD again.
void sweep(lcm::LCM& lcm, const std::string& channel, StateClock& clock, obstacle_t msg,
           const ikinqp::tools::Sweep& s) {
  const ikinqp::tools::SweepPlan plan(s);
  const std::int64_t origin = clock.now();  // [us]
  std::int64_t t = 0;                       // [us] since origin
  int restarts = clock.restarts();
  for (bool add = true;; add = false) {
    const ikinqp::tools::SweepPoint p = plan.at(t);
    set_pose(msg, p);
    msg.action = add || clock.restarts() != restarts ? obstacle_t::ADD : obstacle_t::MOVE;
    restarts = clock.restarts();
    send(lcm, channel, clock, msg);
    if (p.done) return;
    const bool in_time = clock.wait_until(origin + plan.next(t));
    t = clock.now() - origin;
    if (!in_time) break;
  }
  // Stopped: leave it at rest where it is now rather than flying on.
  set_pose(msg, ikinqp::tools::SweepPoint{plan.at(t).position, {}, true});
  msg.action = obstacle_t::MOVE;
  send(lcm, channel, clock, msg);
}

std::vector<ikinqp::tools::Primitive> set_primitives(const ikinqp::tools::SetSource& src) {
  if (src.file.empty()) return ikinqp::tools::random_spheres(src);
  std::ifstream in(src.file);
  if (!in) throw std::runtime_error(src.file + ": cannot read");
  std::ostringstream text;
  text << in.rdbuf();
  return ikinqp::tools::parse_primitive_file(text.str(), src.file);
}

// The set at rate frames per second of STATE time, each frame the cloud where its drift has
// taken it, with the drift's velocity (receivers carry it on by that until the next frame).
void stream(lcm::LCM& lcm, const std::string& channel, StateClock& clock, obstacle_t msg,
            const std::vector<ikinqp::tools::Primitive>& cloud, const ikinqp::tools::SetStream& s) {
  const std::int64_t origin = clock.now();  // [us]
  const double period_us = 1e6 / s.rate;
  ikinqp::tools::Drift d;
  for (std::int64_t frame = 0; s.frames == 0 || frame < s.frames; ++frame) {
    const auto due =
        origin + static_cast<std::int64_t>(std::llround(static_cast<double>(frame) * period_us));
    if (!clock.wait_until(due)) break;
    d = ikinqp::tools::drift_at(s, 1e-6 * static_cast<double>(clock.now() - origin));
    ikinqp::tools::fill_set(msg, cloud, d.offset);
    for (std::size_t k = 0; k < 3; ++k) msg.velocity[k] = d.velocity[k];
    send(lcm, channel, clock, msg);
  }
  // Done or stopped: the cloud left at rest where it is, rather than drifting on.
  d = ikinqp::tools::drift_at(s, 1e-6 * static_cast<double>(clock.now() - origin));
  ikinqp::tools::fill_set(msg, cloud, d.offset);
  for (double& v : msg.velocity) v = 0.0;
  send(lcm, channel, clock, msg);
}

}  // namespace

int main(int argc, char** argv) {
  std::string error;
  auto options = ikinqp::tools::parse_obstacle_options(argc, argv, error);
  if (!options) {
    if (error.empty()) return std::fputs(ikinqp::tools::obstacle_usage(), stdout), 0;
    std::fprintf(stderr, "ikinqp-obstacles: %s\n%s", error.c_str(),
                 ikinqp::tools::obstacle_usage());
    return 2;
  }
  signal(SIGINT, on_signal);
  signal(SIGTERM, on_signal);
  try {
    const ikinqp::config::Scenario sc = ikinqp::config::load_scenario(options->config);
    if (options->message.action == ikinqp::obstacle_t::ATTACH &&
        sc.arm_index(options->message.arm) < 0) {
      throw std::runtime_error("attach: no arm '" + options->message.arm + "' in " +
                               options->config);
    }
    const ikinqp::protocol::Decoder rules(sc);
    g_rules = &rules;
    g_set_shapes.resize(static_cast<std::size_t>(sc.controller.obstacle_set_capacity));
    std::vector<ikinqp::tools::Primitive> cloud;
    if (options->set) cloud = set_primitives(*options->set);
    const std::string url = ikinqp::config::lcm_url(sc, options->lcm_url);
    lcm::LCM lcm(url);
    if (!lcm.good()) throw std::runtime_error("cannot start LCM on '" + url + "'");
    StateClock clock(lcm, sc.lcm.state_channel, g_stop, "ikinqp-obstacles", options->wall_clock);
    if (!clock.start(kFirstStateTimeout)) return 1;
    if (options->sweep) {
      sweep(lcm, sc.lcm.obstacle_channel, clock, options->message, *options->sweep);
    } else if (options->stream) {
      stream(lcm, sc.lcm.obstacle_channel, clock, options->message, cloud, *options->stream);
    } else {
      if (options->set) ikinqp::tools::fill_set(options->message, cloud);
      send(lcm, sc.lcm.obstacle_channel, clock, options->message);
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ikinqp-obstacles: %s\n", e.what());
    return 2;
  }
}
