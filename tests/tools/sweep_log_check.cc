// Reads an lcm-logger log of a lockstep run with `ikinqp-obstacles sweep` and checks that the
// sweep lives in the clock of STATE (no timing assertions: every figure is in STATE time):
//   - every OBSTACLE of the sweep is stamped with a STATE time that occurred;
//   - each pose is the sweep's path at its stamp (from the ADD's stamp, at SPEED m/s of STATE
//     time, turning every |TO - FROM| / SPEED), and it ends at rest at its end;
//   - within a pass, each update is where the previous one, carried on by its velocity as the
//     daemon and the sim carry it, has got to (no set-back);
//   - at most one MOVE per 1/RATE of STATE time, plus one at each turn.
// usage: sweep_log_check LOG CONFIG ID FX FY FZ TX TY TZ SPEED PASSES RATE
#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ikinqp/obstacle_t.hpp>
#include <ikinqp/state_t.hpp>
#include <ikinqp/status_t.hpp>
#include <string>
#include <utility>
#include <vector>

#include "ikinqp_common/scenario.h"
#include "log_event.h"

namespace {

using Vec = std::array<double, 3>;
constexpr double kTolerance = 1e-6;  // [m] rounding only

struct Args {
  std::string log, config;
  int id = 0;
  Vec from{}, to{};
  double speed = 0.0;  // [m/s]
  int passes = 0;
  double rate = 0.0;  // [Hz]
};

struct Recorded {
  std::vector<std::pair<std::int64_t, std::int64_t>> states;  // (utime [us], step)
  std::vector<ikinqp::obstacle_t> obstacles;                  // of the sweep's id
  std::int64_t rejected = 0;                                  // last STATUS rejected_inputs
};

using ikinqp::testing::decode;

Recorded read(const Args& a, const ikinqp::config::Scenario& sc) {
  lcm::LogFile file(a.log, "r");
  if (!file.good()) throw std::runtime_error("cannot open " + a.log);
  Recorded r;
  while (const lcm::LogEvent* e = file.readNextEvent()) {
    ikinqp::state_t state;
    ikinqp::obstacle_t obstacle;
    ikinqp::status_t status;
    if (e->channel == sc.lcm.state_channel && decode(*e, state)) {
      r.states.emplace_back(state.utime, state.step);
    } else if (e->channel == sc.lcm.obstacle_channel && decode(*e, obstacle) &&
               obstacle.id == a.id) {
      r.obstacles.push_back(obstacle);
    } else if (e->channel == sc.lcm.status_channel && decode(*e, status)) {
      r.rejected = status.rejected_inputs;
    }
  }
  std::sort(r.states.begin(), r.states.end());
  return r;
}

// A STATE time: logged, or inside a gap of the logged steps (a packet the logger lost).
bool occurred(const Recorded& r, std::int64_t utime) {
  const auto it =
      std::lower_bound(r.states.begin(), r.states.end(), std::make_pair(utime, std::int64_t{-1}));
  if (it != r.states.end() && it->first == utime) return true;
  return it != r.states.begin() && it != r.states.end() && it->second - (it - 1)->second > 1;
}

// The sweep's path, independently of the tool: the pass is a whole number of microseconds.
struct Expected {
  Vec position{}, velocity{};
  bool done = false;
};
Expected path(const Args& a, std::int64_t t) {
  Vec d{};
  double length = 0.0;
  for (std::size_t k = 0; k < 3; ++k) d[k] = a.to[k] - a.from[k], length += d[k] * d[k];
  length = std::sqrt(length);
  const std::int64_t pass = std::llround(1e6 * length / a.speed);  // [us]
  Expected x;
  if (t >= pass * a.passes) {
    x.position = a.passes % 2 == 1 ? a.to : a.from;
    x.done = true;
    return x;
  }
  const std::int64_t n = t / pass;
  const double sign = n % 2 == 0 ? 1.0 : -1.0;
  const double along = a.speed * 1e-6 * static_cast<double>(t - n * pass);  // [m]
  for (std::size_t k = 0; k < 3; ++k) {
    const double u = d[k] / length;
    x.position[k] = (n % 2 == 0 ? a.from[k] : a.to[k]) + sign * along * u;
    x.velocity[k] = sign * a.speed * u;
  }
  return x;
}

double distance(const double* p, const Vec& q) {
  return std::hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]);
}

int fail(const std::string& why) {
  std::fprintf(stderr, "sweep_log_check: FAIL: %s\n", why.c_str());
  return 1;
}

std::string at(std::size_t i, const ikinqp::obstacle_t& m) {
  return "update " + std::to_string(i) + " (utime " + std::to_string(m.utime) + ")";
}

int check_stamps_and_path(const Args& a, const Recorded& r) {
  const std::vector<ikinqp::obstacle_t>& m = r.obstacles;
  if (m.front().action != ikinqp::obstacle_t::ADD) return fail("the first update is not an ADD");
  for (std::size_t i = 0; i < m.size(); ++i) {
    if (i > 0 && m[i].action != ikinqp::obstacle_t::MOVE) return fail(at(i, m[i]) + ": not MOVE");
    if (!occurred(r, m[i].utime)) return fail(at(i, m[i]) + ": not a STATE time");
    if (i > 0 && m[i].utime <= m[i - 1].utime) return fail(at(i, m[i]) + ": stamp not after");
    const Expected x = path(a, m[i].utime - m.front().utime);
    if (distance(m[i].position, x.position) > kTolerance ||
        distance(m[i].velocity, x.velocity) > kTolerance) {
      char why[256];
      std::snprintf(why, sizeof(why),
                    ": at %.4f %.4f %.4f, the path at this STATE time is at %.4f %.4f %.4f",
                    m[i].position[0], m[i].position[1], m[i].position[2], x.position[0],
                    x.position[1], x.position[2]);
      return fail(at(i, m[i]) + why);
    }
  }
  if (!path(a, m.back().utime - m.front().utime).done) return fail("the sweep did not finish");
  return 0;
}

// Each update against the previous one carried on by its velocity, as the receivers carry it.
int check_no_set_back(const Recorded& r) {
  const std::vector<ikinqp::obstacle_t>& m = r.obstacles;
  double within = 0.0, turns = 0.0;  // [m] largest gaps within a pass, at turns and the end
  for (std::size_t i = 1; i < m.size(); ++i) {
    const double dt = 1e-6 * static_cast<double>(m[i].utime - m[i - 1].utime);  // [s]
    Vec carried{};
    for (std::size_t k = 0; k < 3; ++k)
      carried[k] = m[i - 1].position[k] + m[i - 1].velocity[k] * dt;
    const Vec v{m[i].velocity[0], m[i].velocity[1], m[i].velocity[2]};
    const bool same_pass = distance(m[i - 1].velocity, v) < kTolerance;
    double& gap = same_pass ? within : turns;
    gap = std::max(gap, distance(m[i].position, carried));
  }
  std::printf(
      "sweep_log_check: largest gap to the carried-on pose: %.3g m within passes, "
      "%.3g m at turns and the end\n",
      within, turns);
  return within > kTolerance ? fail("an update set the obstacle back within a pass") : 0;
}

int check_rate(const Args& a, const Recorded& r) {
  const std::vector<ikinqp::obstacle_t>& m = r.obstacles;
  const double span = 1e-6 * static_cast<double>(m.back().utime - m.front().utime);  // [s]
  const auto moves = static_cast<double>(m.size() - 1);
  std::printf("sweep_log_check: %zu updates over %.3f s of STATE time (%.1f per s, rate %g)\n",
              m.size(), span, moves / span, a.rate);
  if (moves > std::ceil(span * a.rate) + a.passes) return fail("more than one MOVE per 1/rate");
  if (moves < 2.0 * a.passes) return fail("too few MOVEs to say anything");
  return 0;
}

bool parse(int argc, char** argv, Args& a) {
  if (argc != 13) return false;
  a.log = argv[1];
  a.config = argv[2];
  a.id = std::atoi(argv[3]);
  for (std::size_t k = 0; k < 3; ++k) {
    a.from[k] = std::strtod(argv[4 + k], nullptr);
    a.to[k] = std::strtod(argv[7 + k], nullptr);
  }
  a.speed = std::strtod(argv[10], nullptr);
  a.passes = std::atoi(argv[11]);
  a.rate = std::strtod(argv[12], nullptr);
  return a.speed > 0.0 && a.passes > 0 && a.rate > 0.0;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  if (!parse(argc, argv, a)) {
    std::fputs("usage: sweep_log_check LOG CONFIG ID FX FY FZ TX TY TZ SPEED PASSES RATE\n",
               stderr);
    return 2;
  }
  try {
    const ikinqp::config::Scenario sc = ikinqp::config::load_scenario(a.config);
    const Recorded r = read(a, sc);
    std::printf("sweep_log_check: %zu STATE, %zu OBSTACLE of id %d\n", r.states.size(),
                r.obstacles.size(), a.id);
    if (r.states.empty() || r.obstacles.empty()) return fail("no STATE or no OBSTACLE logged");
    if (r.rejected != 0) return fail("the daemon rejected inputs");
    if (const int rc = check_stamps_and_path(a, r); rc != 0) return rc;
    if (const int rc = check_no_set_back(r); rc != 0) return rc;
    return check_rate(a, r);
  } catch (const std::exception& e) {
    return fail(e.what());
  }
}
