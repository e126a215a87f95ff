// ikinqp-obstacles: add, move, remove, attach, detach or clear runtime obstacles; or sweep a
// sphere through the workspace.
#include <signal.h>
#include <time.h>
#include <lcm/lcm-cpp.hpp>

#include <atomic>
#include <cmath>
#include <cstdio>

#include "ikinqp_common/scenario.h"
#include "tool_options.h"

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) {
  g_stop = true;
}

std::int64_t utime_now() {
  timespec t{};
  clock_gettime(CLOCK_REALTIME, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1000000 + t.tv_nsec / 1000;
}

void send(lcm::LCM& lcm, const std::string& channel, ikinqp::obstacle_t& msg) {
  msg.utime = utime_now();
  if (lcm.publish(channel, &msg) != 0) throw std::runtime_error("LCM publish failed");
}

// ADD at `from`, then MOVE along the segment at the given speed, back and forth `passes` times,
// each MOVE carrying the velocity so receivers can extrapolate between messages; ends at rest.
void sweep(lcm::LCM& lcm, const std::string& channel, ikinqp::obstacle_t msg,
           const ikinqp::tools::Sweep& s) {
  send(lcm, channel, msg);
  msg.action = ikinqp::obstacle_t::MOVE;
  double d[3];
  double length = 0.0;
  for (int k = 0; k < 3; ++k) {
    d[k] = s.to[static_cast<std::size_t>(k)] - s.from[static_cast<std::size_t>(k)];
    length += d[k] * d[k];
  }
  length = std::sqrt(length);
  const double pass_time = length / s.speed;
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  const double period = 1.0 / s.rate;
  for (std::int64_t i = 1; !g_stop; ++i) {
    const double time = static_cast<double>(i) * period;
    const double progress = pass_time > 0.0 ? time / pass_time : static_cast<double>(s.passes);
    const bool done = progress >= s.passes;
    const double p = done ? s.passes : progress;
    const int pass = std::min(static_cast<int>(p), s.passes - 1);
    const bool back = pass % 2 == 1;
    const double f = back ? 1.0 - (p - pass) : p - pass;  // fraction along from -> to
    for (int k = 0; k < 3; ++k) {
      msg.position[k] = s.from[static_cast<std::size_t>(k)] + f * d[k];
      msg.velocity[k] = done || length == 0.0 ? 0.0 : (back ? -1.0 : 1.0) * s.speed * d[k] / length;
    }
    // Absolute sleep: the motion keeps its speed whatever publishing costs.
    timespec next = t;
    const double at = static_cast<double>(t.tv_nsec) * 1e-9 + time;
    next.tv_sec += static_cast<time_t>(at);
    next.tv_nsec = static_cast<long>((at - std::floor(at)) * 1e9);
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
    send(lcm, channel, msg);
    if (done) break;
  }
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
    const std::string url = options->lcm_url.empty() ? sc.lcm.url : options->lcm_url;
    lcm::LCM lcm(url);
    if (!lcm.good()) throw std::runtime_error("cannot start LCM on '" + url + "'");
    if (options->sweep) {
      sweep(lcm, sc.lcm.obstacle_channel, options->message, *options->sweep);
    } else {
      send(lcm, sc.lcm.obstacle_channel, options->message);
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ikinqp-obstacles: %s\n", e.what());
    return 2;
  }
}
