// Process tests of how the daemon follows its STATE stream when processes die, come back, or a
// second publisher appears. Run inside netns-run (one private network namespace); the driver
// starts, kills (-9) and restarts ikinqp-sim and ikinqp-daemon itself and checks what any LCM
// listener sees: STATE, COMMAND and STATUS.
//
//   restart_driver sim_kill    SIM DAEMON WAYPOINTS CONFIG URL   real time; the sim is killed
//       mid-motion and restarted at once from a scenario copy whose q_init is 0.6+ rad away
//   restart_driver daemon_kill SIM DAEMON WAYPOINTS CONFIG URL   real time; the daemon is killed
//       mid-motion, the sim must hold, a new daemon must start from the measured joints
//   restart_driver other_lockstep SIM DAEMON WAYPOINTS CONFIG URL  lockstep; a second process
//       publishes a far-away STATE at 1 kHz: refused, no jump, no extra cycles
//   restart_driver other_realtime SIM DAEMON WAYPOINTS CONFIG URL  real time; the same, also
//       while the sim is down (never adopted) and after a restart of the sim (that one is)
//   restart_driver fake CONFIG URL SENDER                        the second publisher itself
// Exit 0 when every check passed, 1 with one line per failed check.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "restart_support.h"

namespace {

using restart::Child;
using restart::Clock;
using restart::Monitor;
using restart::Stream;
using S = ikinqp::status_t;

constexpr double kSameQ = 1e-3;  // [rad] q_ref equal to the measured q (the resync's)
// Measured joint speed over the URDF limit allowed. The daemon's qd_ref never exceeds the limit
// and the sim's applied reference never moves faster, but STATE.qd is what the computed-torque
// servo makes of it (joint PD + feed-forward, 5 % heavier plant, friction, the URDF effort
// limits, no velocity limiter). Lockstep runs here peak at 1.048. In real time most runs peak at
// 1.003-1.02; but where the reference asks more torque than joint 4's 39 N m (the right arm near
// step 2550 of restart_sim_kill), the servo falls 25-30 mrad behind and overshoots when it
// catches up: 1.101-1.103 in 5 of 23 runs on 2026-12-21. (Before the sim followed late commands,
// its applied reference itself lagged up to 0.1 rad behind and the peak was 1.073.) With two
// arms on follow_jerk 95, real-time runs under the sanitizers peaked at 1.155 (restart_daemon_kill)
// and 1.312 (restart_other_realtime, joint 10, 7 mrad behind) on 2026-12-24, their COMMANDs within
// the limit; the normal suite's passed at 1.15. A jump of the reference (a resync's is 2000x a
// cycle's move) shows far above this.
constexpr double kSpeedMargin = 1.5;
constexpr std::int64_t kFakeFirstStep = 1'000'000'000;  // never a step of the real sim
constexpr int kWaypoints = 4;                           // per arm
constexpr double kSegment = 2.0;                        // [s] per waypoint

std::string trace_dir;  // RESTART_DRIVER_TRACE: CSV traces of what the monitor saw

struct Setup {
  std::string sim, daemon, waypoints, config, url, self;
  ikinqp::config::Scenario sc;
  std::vector<double> v_max;
};

// Failed checks, printed at the end; the run goes on so that one run shows them all.
class Checks {
 public:
  void expect(bool ok, const std::string& what) {
    if (!ok) failures_.push_back(what);
  }
  int result(const char* mode) const {
    for (const std::string& f : failures_)
      std::fprintf(stderr, "restart_driver: FAIL: %s\n", f.c_str());
    if (failures_.empty()) std::printf("restart_driver: %s: all checks passed\n", mode);
    return failures_.empty() ? 0 : 1;
  }

 private:
  std::vector<std::string> failures_;
};

std::string num(double x) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.4g", x);
  return text;
}

// The monitor's socket gets a large buffer: it must not miss the STATE a COMMAND names.
std::string monitor_url(const std::string& url) {
  return url + (url.find('?') == std::string::npos ? "?" : "&") + "recv_buf_size=4194304";
}

std::unique_ptr<Child> start_sim(const Setup& s, const std::string& config, bool lockstep) {
  std::printf("restart_driver: starting the sim (%s)\n", config.c_str());
  return std::make_unique<Child>(
      "ikinqp-sim",
      std::vector<std::string>{s.sim, "--config", config, lockstep ? "--lockstep" : "--realtime",
                               "--lcm-url", s.url});
}

std::unique_ptr<Child> start_daemon(const Setup& s, bool lockstep) {
  std::vector<std::string> args{s.daemon, "--config", s.config, "--lcm-url", s.url};
  if (lockstep) args.push_back("--lockstep");
  std::printf("restart_driver: starting the daemon\n");
  return std::make_unique<Child>("ikinqp-daemon", args);
}

std::unique_ptr<Child> start_fake(const Setup& s, std::int64_t sender) {
  return std::make_unique<Child>(
      "fake STATE",
      std::vector<std::string>{s.self, "fake", s.config, s.url, std::to_string(sender)});
}

// True once STATE arrived and the daemon runs OK on it.
bool wait_running(Monitor& m) {
  return m.spin(30.0, [&] {
    return m.state && m.status && m.status->outcome == S::OK && m.status->state_sender != 0;
  });
}

// Queues kWaypoints per arm at once (--append-all); the monitor keeps listening meanwhile.
bool send_waypoints(const Setup& s, Monitor& m, int count) {
  Child tool("ikinqp-waypoints",
             {s.waypoints, "--config", s.config, "--lcm-url", s.url, "--append-all", "--count",
              std::to_string(count), "--duration", std::to_string(kSegment)});
  m.spin(20.0, [&] { return tool.exited(); });
  std::string why;
  return tool.stop(why);
}

int min_queued(const Monitor& m) {
  const auto& q = m.status->waypoints_queued;
  return q.empty() ? 0 : *std::min_element(q.begin(), q.end());
}
int max_queued(const Monitor& m) {
  const auto& q = m.status->waypoints_queued;
  return q.empty() ? 0 : *std::max_element(q.begin(), q.end());
}

// Waits until every arm finished its first segment, then into the middle of the second.
bool wait_mid_motion(Monitor& m, int count) {
  if (!m.spin(20.0, [&] { return max_queued(m) == count; })) return false;
  if (!m.spin(30.0, [&] { return max_queued(m) <= count - 1; })) return false;
  m.spin(0.5 * kSegment);
  return true;
}

// The first sender heard that is none of `known`, 0 when none.
std::int64_t newcomer(const Monitor& m, std::int64_t a, std::int64_t b = 0) {
  for (const auto& [sender, s] : m.streams) {
    if (sender != a && sender != b && s.states > 0) return sender;
  }
  return 0;
}

// q of the STATE `step` names, or of the nearest earlier one within 5 steps should the monitor
// have missed it (only used where the arm is at rest: a sim just started, a sim holding).
const double* q_near(const Stream& s, std::int64_t step) {
  for (std::int64_t k = step; k >= step - 5; --k) {
    if (const double* q = s.q_at(k)) return q;
  }
  return nullptr;
}

double max_diff(const std::vector<double>& a, const double* b) {
  double d = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}

std::int64_t other_refusals(const Monitor& m) {
  return m.status->refusals.size() > S::REFUSED_OTHER_SENDER
             ? m.status->refusals[S::REFUSED_OTHER_SENDER]
             : -1;
}

// STATE speeds within the URDF limits and no contact, for every stream the sim published.
void check_streams(const Monitor& m, Checks& c) {
  for (const auto& [sender, s] : m.streams) {
    std::printf(
        "restart_driver: STATE sender %lld: %lld STATE, steps %lld..%lld, max |qd|/v_max %.4f "
        "(joint %d, step %lld: |q_ref - q| %.4f rad, %lld STATUS after an "
        "ACCELERATION_RELAXED one), contact steps %lld\n",
        static_cast<long long>(sender), static_cast<long long>(s.states),
        static_cast<long long>(s.first_step), static_cast<long long>(s.last_step), s.worst_speed,
        s.worst_joint + 1, static_cast<long long>(s.worst_step), s.worst_lag,
        static_cast<long long>(s.worst_relaxed), static_cast<long long>(s.contact_steps));
    c.expect(s.worst_speed <= kSpeedMargin, "a STATE joint speed is " + num(s.worst_speed) +
                                                " x its URDF limit (allowed " + num(kSpeedMargin) +
                                                ")");
    c.expect(s.contact_steps == 0 && s.max_contacts == 0, "the sim saw contacts");
  }
}

// Every COMMAND's q_ref within v_max dt (1 %) of the previous one, but at a resync.
void check_jumps(Monitor& m, Checks& c) {
  const std::vector<restart::Jump> jumps = m.unexplained_jumps();
  double worst = 0.0;
  for (const restart::Jump& j : jumps) worst = std::max(worst, j.ratio);
  std::printf(
      "restart_driver: %lld COMMAND, largest |dq_ref| / (v_max dt cycles) %.4f (resyncs "
      "included), %zu jumps beyond 1.01 not at a resync (largest %.3f); max |qd_ref|/v_max "
      "%.4f\n",
      static_cast<long long>(m.commands), m.worst_step_ratio(), jumps.size(), worst,
      m.worst_qd_ref());
  for (std::size_t k = 0; k < jumps.size() && k < 5; ++k) {
    std::printf("restart_driver: jump at cycle %lld, joint %d: %.3f x v_max dt\n",
                static_cast<long long>(jumps[k].cycle), jumps[k].joint + 1, jumps[k].ratio);
  }
  c.expect(jumps.empty(), "q_ref jumped between COMMANDs without a resync");
  // A resync jumps to the measured joints of the STATE its COMMAND names (when the monitor has it).
  double off = 0.0;
  std::int64_t unknown = 0;
  for (const restart::Jump& j : m.resync_jumps()) {
    if (std::isnan(j.to_measured)) ++unknown;
    off = std::max(off, std::isnan(j.to_measured) ? 0.0 : j.to_measured);
  }
  std::printf(
      "restart_driver: %zu joint jumps at resyncs, max |q_ref - q(STATE named)| %.2e rad (%lld "
      "with that STATE missed)\n",
      m.resync_jumps().size(), off, static_cast<long long>(unknown));
  c.expect(off <= kSameQ, "a resync put q_ref " + num(off) + " rad from the STATE it names");
}

// Outcome counts; and no COMMAND from a stale cycle (one could reach a restarted sim).
void check_outcomes(const Monitor& m, Checks& c) {
  std::printf("restart_driver: STATUS outcomes:");
  for (int k = 0; k < 7; ++k) std::printf(" %d:%lld", k, static_cast<long long>(m.outcomes[k]));
  std::printf(
      " (0 OK, 1 SOFTENED, 2 HELD, 3 STALE_STATE, 4 NO_STATE, 5 ACC_RELAXED, 6 TRACKING); %lld "
      "COMMAND of STALE_STATE cycles\n",
      static_cast<long long>(m.stale_commands));
  c.expect(m.stale_commands == 0, "the daemon sent COMMAND while STATE was stale");
}

// A copy of the scenario for the restarted sim: joints 6 and 7 of every arm moved 0.6, 0.7 rad.
std::string restart_scenario(const Setup& s, const restart::TempDir& dir) {
  std::vector<std::vector<double>> q;
  for (const ikinqp::config::ArmConfig& a : s.sc.arms) {
    std::vector<double> v = a.q_init;
    if (v.size() >= 7) v[5] -= 0.6, v[6] += 0.7;
    q.push_back(v);
  }
  return restart::write_scenario_copy(s.config, dir.path(), q);
}

// The restarted sim's q_init as the copy says it, all arms.
std::vector<double> q_init_of(const std::string& config) {
  const ikinqp::config::Scenario sc = ikinqp::config::load_scenario(config);
  std::vector<double> q;
  for (const ikinqp::config::ArmConfig& a : sc.arms)
    q.insert(q.end(), a.q_init.begin(), a.q_init.end());
  return q;
}

void stop_all(std::vector<Child*> children, Checks& c) {
  for (Child* child : children) {
    std::string why;
    c.expect(child->stop(why), why);
  }
}

// ---- 1. the sim killed and restarted elsewhere

struct Restart {
  std::int64_t old_sender = 0, new_sender = 0;
  std::int64_t stale_step = -1;  // the STATE step the daemon held on while the sim was down
  std::optional<ikinqp::command_t> first_after;  // first COMMAND after the new sender's STATE
  std::optional<ikinqp::command_t> first_new;    // first COMMAND computed from the new stream
  std::int64_t stale_commands_to_new = 0;        // COMMANDs between the two (the old reference)
  double stale_gap = 0.0;                        // largest |q_ref - new q_init| among them [rad]
};

// Records, from now on, the first COMMANDs once the new sender is heard.
void watch_restart(Monitor& m, Restart& r, std::int64_t fake = 0) {
  m.on_command = [&m, &r, fake](const ikinqp::command_t& c) {
    if (r.first_new) return;
    const std::int64_t fresh = newcomer(m, r.old_sender, fake);
    if (fresh == 0) return;
    r.new_sender = fresh;
    if (!r.first_after) r.first_after = c;
    if (c.state_step == r.stale_step) {
      ++r.stale_commands_to_new;
      r.stale_gap = std::max(r.stale_gap, max_diff(m.flat(c), m.stream(fresh)->first_q.data()));
      return;
    }
    r.first_new = c;
  };
}

// The measured speed over `steps` of a stream around a kill or restart (kSpeedMargin as above).
void check_speed_around(const Stream& s, std::int64_t from, std::int64_t to, const char* what,
                        Checks& c) {
  const double worst = s.worst_speed_in(from, to);
  std::printf("restart_driver: %s: steps %lld..%lld, max |qd|/v_max %.4f\n", what,
              static_cast<long long>(from), static_cast<long long>(to), worst);
  c.expect(worst <= kSpeedMargin,
           std::string(what) + ": a joint moved at " + num(worst) + " x its URDF limit");
}

// The resync's COMMANDs against the new stream's STATE.
void check_resync(const Monitor& m, const Restart& r, Checks& c) {
  const Stream* fresh = m.stream(r.new_sender);
  c.expect(fresh != nullptr, "no STATE from the restarted sim");
  c.expect(r.first_new.has_value(), "no COMMAND computed from the restarted sim's STATE");
  if (fresh == nullptr || !r.first_new || !r.first_after) return;
  const double* named = q_near(*fresh, r.first_new->state_step);
  c.expect(named != nullptr, "the monitor missed the STATE the first new COMMAND names");
  const double d_named = named ? max_diff(m.flat(*r.first_new), named) : std::nan("");
  const double d_first = max_diff(m.flat(*r.first_after), fresh->first_q.data());
  std::printf(
      "restart_driver: first COMMAND from the new stream: cycle %lld, state_step %lld, "
      "max |q_ref - q(that STATE)| %.2e rad; first COMMAND after the new sender's first STATE: "
      "cycle %lld, state_step %lld, max |q_ref - q(first STATE)| %.4f rad; %lld COMMAND(s) "
      "of the old reference in between (up to %.4f rad from the new q)\n",
      static_cast<long long>(r.first_new->cycle), static_cast<long long>(r.first_new->state_step),
      d_named, static_cast<long long>(r.first_after->cycle),
      static_cast<long long>(r.first_after->state_step), d_first,
      static_cast<long long>(r.stale_commands_to_new), r.stale_gap);
  c.expect(d_named <= kSameQ,
           "the first new COMMAND is " + num(d_named) + " rad from the STATE it names");
  c.expect(d_first <= kSameQ, "the first COMMAND after the restarted sim's first STATE is " +
                                  num(d_first) + " rad from it (" +
                                  std::to_string(r.stale_commands_to_new) +
                                  " COMMANDs of the old reference reached the new sim)");
}

// From the new sim's start through the resync and 0.2 s after it (the restart's own effect; the
// whole run is checked by check_streams).
void check_restart_speed(const Monitor& m, const Restart& r, Checks& c) {
  const Stream* fresh = m.stream(r.new_sender);
  if (fresh == nullptr || !r.first_new) return;
  check_speed_around(*fresh, 0, r.first_new->state_step + 200, "restarted sim", c);
}

int sim_kill(const Setup& s) {
  Checks c;
  lcm::LCM lcm(monitor_url(s.url));
  Monitor m(lcm, s.sc, s.v_max);
  if (!trace_dir.empty()) m.trace_to(trace_dir);
  auto sim = start_sim(s, s.config, false);
  auto daemon = start_daemon(s, false);
  if (!wait_running(m))
    return c.expect(false, "sim and daemon not running within 30 s"), c.result("sim_kill");
  Restart r;
  r.old_sender = m.status->state_sender;
  c.expect(send_waypoints(s, m, kWaypoints), "ikinqp-waypoints failed");
  c.expect(wait_mid_motion(m, kWaypoints), "the waypoints did not start");
  const double speed = m.stream(r.old_sender)->max_speed;
  const std::int64_t resyncs0 = m.status->resyncs;
  const std::vector<std::int32_t> queued0 = m.status->waypoints_queued;
  const std::vector<double> q_kill(m.stream(r.old_sender)->q.end() - m.dof(),
                                   m.stream(r.old_sender)->q.end());
  const restart::TempDir dir;
  const std::string copy = restart_scenario(s, dir);
  const std::vector<double> q_new = q_init_of(copy);
  double gap = 0.0;
  for (int i = 0; i < m.dof(); ++i) gap = std::max(gap, std::abs(q_new[i] - q_kill[i]));
  std::printf(
      "restart_driver: kill -9 of the sim at step %lld, max |qd| %.3f rad/s, queued %d; "
      "the new sim starts %.3f rad away\n",
      static_cast<long long>(m.stream(r.old_sender)->last_step), speed, max_queued(m), gap);
  c.expect(speed > 0.05, "the arms were not moving when the sim was killed");
  c.expect(gap >= 0.5, "the restart configuration is not 0.5 rad away");
  sim->kill9();
  const bool stale = m.spin(5.0, [&] { return m.status->outcome == S::STALE_STATE; });
  c.expect(stale, "no STALE_STATE while the sim was down");
  r.stale_step = m.command->state_step;
  watch_restart(m, r);
  sim = start_sim(s, copy, false);
  const bool adopted = m.spin(20.0, [&] {
    return r.new_sender != 0 && m.status->state_sender == r.new_sender && r.first_new &&
           m.status->resyncs > resyncs0;
  });
  c.expect(adopted, "the daemon did not follow the restarted sim and resync within 20 s");
  std::printf("restart_driver: resyncs %lld -> %lld, refusals of other senders %lld\n",
              static_cast<long long>(resyncs0), static_cast<long long>(m.status->resyncs),
              static_cast<long long>(other_refusals(m)));
  check_resync(m, r, c);
  // The queue goes on: every arm finishes a waypoint it had when the sim died.
  const bool on = m.spin(30.0, [&] {
    for (std::size_t k = 0; k < queued0.size(); ++k) {
      if (m.status->waypoints_queued[k] >= queued0[k]) return false;
    }
    return true;
  });
  c.expect(on, "the queued waypoints did not go on after the restart");
  const Stream* fresh = m.stream(r.new_sender);
  const double moved =
      fresh ? max_diff(fresh->first_q, fresh->q.data() + fresh->q.size() - m.dof()) : 0.0;
  std::printf(
      "restart_driver: after the restart: queued %d..%d, the new sim moved up to %.3f rad\n",
      min_queued(m), max_queued(m), moved);
  c.expect(moved > 0.05, "the arms did not move on after the restart");
  check_restart_speed(m, r, c);
  check_streams(m, c);
  check_jumps(m, c);
  check_outcomes(m, c);
  stop_all({daemon.get(), sim.get()}, c);
  return c.result("sim_kill");
}

// ---- 2. the daemon killed and restarted

constexpr double kRestSpeed = 0.02;  // max |qd| / v_max at rest

int daemon_kill(const Setup& s) {
  Checks c;
  lcm::LCM lcm(monitor_url(s.url));
  Monitor m(lcm, s.sc, s.v_max);
  if (!trace_dir.empty()) m.trace_to(trace_dir);
  auto sim = start_sim(s, s.config, false);
  auto daemon = start_daemon(s, false);
  if (!wait_running(m))
    return c.expect(false, "sim and daemon not running within 30 s"), c.result("daemon_kill");
  const std::int64_t sender = m.status->state_sender;
  c.expect(send_waypoints(s, m, kWaypoints), "ikinqp-waypoints failed");
  c.expect(wait_mid_motion(m, kWaypoints), "the waypoints did not start");
  Stream& st = m.streams[sender];
  // A loaded machine can starve the daemon past command_timeout: kill it while the sim follows.
  c.expect(m.spin(5.0, [&] { return !st.holding; }), "the sim holds before the kill");
  std::printf("restart_driver: kill -9 of the daemon at sim step %lld, max |qd| %.3f rad/s\n",
              static_cast<long long>(st.last_step), st.max_speed);
  c.expect(st.max_speed > 0.05, "the arms were not moving when the daemon was killed");
  st.hold_step = -1;
  const std::int64_t kill_step = st.last_step;
  daemon->kill9();
  const Clock::time_point killed = Clock::now();
  const bool held = m.spin(5.0, [&] { return st.holding; });
  const double wall = std::chrono::duration<double>(Clock::now() - killed).count();
  // In sim time: from the step that applied the last COMMAND to the first holding STATE.
  const double lag = static_cast<double>(st.hold_step - st.command_step) / s.sc.sim.physics_rate;
  std::printf(
      "restart_driver: the sim holds from step %lld, %.3f s of sim time after the last "
      "COMMAND (command_timeout %.3f s); the monitor saw it %.3f s of wall time after the kill\n",
      static_cast<long long>(st.hold_step), lag, s.sc.sim.command_timeout, wall);
  c.expect(held, "the sim did not hold within 5 s of wall time");
  c.expect(held && lag <= s.sc.sim.command_timeout + 0.005,
           "the sim held " + num(lag) + " s after the last COMMAND (timeout " +
               num(s.sc.sim.command_timeout) + " s + 5 ms)");
  // At rest from 0.5 s into the hold, in sim time (a loaded machine slows the sim), over a window
  // of 0.1 s (one STATE could be an oscillation's turning point).
  const auto rate = static_cast<std::int64_t>(s.sc.sim.physics_rate);
  const std::int64_t rest_from = st.hold_step + rate / 2, rest_to = rest_from + rate / 10;
  m.spin(10.0, [&] { return st.last_step >= rest_to; });
  const double rest = st.worst_speed_in(rest_from, rest_to);
  std::int64_t heard = 0;
  for (std::int64_t k = rest_from; k <= rest_to && k < std::ssize(st.heard); ++k)
    heard += st.heard[k];
  c.expect(heard > (rest_to - rest_from) / 2, "the monitor missed most STATEs of the rest window");
  std::printf("restart_driver: 0.5-0.6 s of sim time into the hold: max |qd|/v_max %.4f\n", rest);
  c.expect(held && rest < kRestSpeed, "the arms did not come to rest 0.5 s into the hold");

  const int epoch = m.daemon_epochs();
  std::optional<ikinqp::command_t> first;
  m.on_command = [&](const ikinqp::command_t& cmd) {
    if (!first && m.daemon_epochs() > epoch) first = cmd;
  };
  daemon = start_daemon(s, false);
  c.expect(m.spin(20.0, [&] { return first.has_value(); }), "no COMMAND from the new daemon");
  if (first) {
    const double* q = q_near(st, first->state_step);
    c.expect(q != nullptr, "the monitor missed the STATE the new daemon's first COMMAND names");
    const double d = q ? max_diff(m.flat(*first), q) : std::nan("");
    std::printf(
        "restart_driver: the new daemon's first COMMAND: cycle %lld, state_step %lld, "
        "max |q_ref - q(that STATE)| %.2e rad\n",
        static_cast<long long>(first->cycle), static_cast<long long>(first->state_step), d);
    c.expect(d <= kSameQ, "the new daemon's first q_ref is " + num(d) + " rad from the STATE");
  }
  c.expect(m.spin(5.0, [&] { return !st.holding; }), "the sim did not follow the new daemon");
  m.spin(5.0, [&] { return m.status->cycle > 0; });  // a STATUS of the new daemon's cycles
  c.expect(m.status->state_sender == sender, "the new daemon follows sender " +
                                                 std::to_string(m.status->state_sender) +
                                                 ", not the sim's " + std::to_string(sender));
  // The new daemon drives: a new queue goes on.
  c.expect(send_waypoints(s, m, 2), "ikinqp-waypoints failed");
  c.expect(m.spin(10.0, [&] { return max_queued(m) == 2; }), "the new daemon queued no waypoints");
  c.expect(m.spin(30.0, [&] { return max_queued(m) < 2; }),
           "the new daemon's waypoints did not go on");
  // From the kill through the hold, the new daemon's start and 0.2 s after it.
  if (first) check_speed_around(st, kill_step, first->state_step + 200, "kill to new daemon", c);
  check_streams(m, c);
  check_jumps(m, c);
  check_outcomes(m, c);
  stop_all({daemon.get(), sim.get()}, c);
  return c.result("daemon_kill");
}

// ---- 3. a second STATE publisher

std::int64_t random_sender() {
  std::random_device entropy;
  return std::uniform_int_distribution<std::int64_t>(1, INT64_MAX)(entropy);
}

// Watches every COMMAND and STATUS against the followed sender `*sender` while armed.
struct SecondSender {
  const std::int64_t* sender = nullptr;
  std::int64_t commands = 0;
  std::int64_t min_step = INT64_MAX, max_step = INT64_MIN;  // COMMAND.state_step
  std::int64_t wrong_follows = 0;                           // STATUS following another sender
  double max_deviation = 0.0;                               // STATUS.tracking_deviation [rad]

  void arm(Monitor& m) {
    m.on_command = [this](const ikinqp::command_t& c) {
      ++commands;
      min_step = std::min(min_step, c.state_step);
      max_step = std::max(max_step, c.state_step);
    };
    m.on_status = [this](const ikinqp::status_t& st) {
      if (st.state_sender != *sender) ++wrong_follows;
      max_deviation = std::max(max_deviation, st.tracking_deviation);
    };
  }
  // The sim publishes every step from its first to its newest: a COMMAND's state_step within
  // them names a STATE of the sim (the second publisher's steps start at kFakeFirstStep).
  void check(Monitor& m, Checks& c, const char* when) {
    m.on_command = nullptr;
    m.on_status = nullptr;
    m.spin(0.2);  // the STATE after the last COMMAND checked, should the monitor miss a few
    const Stream* s = m.stream(*sender);
    const bool published =
        s != nullptr && commands > 0 && min_step >= s->first_step && max_step <= s->last_step;
    std::printf(
        "restart_driver: %s: %lld COMMAND name steps %lld..%lld, the sim published %lld..%lld; "
        "%lld STATUS following another sender, max tracking_deviation %.4f rad\n",
        when, static_cast<long long>(commands), static_cast<long long>(min_step),
        static_cast<long long>(max_step), static_cast<long long>(s ? s->first_step : -1),
        static_cast<long long>(s ? s->last_step : -1), static_cast<long long>(wrong_follows),
        max_deviation);
    c.expect(published, std::string(when) + ": a COMMAND named a step the sim did not publish");
    c.expect(wrong_follows == 0, std::string(when) + ": STATUS followed another sender");
    // The second sender is 1+ rad away: a cycle run on its STATE would show about that.
    c.expect(max_deviation < 0.5, std::string(when) + ": tracking_deviation reached " +
                                      std::to_string(max_deviation) + " rad");
  }
};

void check_refused(const Monitor& m, std::int64_t fake, std::int64_t before, Checks& c,
                   const char* when) {
  const std::int64_t n = other_refusals(m) - before;
  const bool named =
      m.status->last_rejection.find("sender " + std::to_string(fake)) != std::string::npos;
  std::printf("restart_driver: %s: %lld STATE refused as another sender; last_rejection \"%s\"\n",
              when, static_cast<long long>(n), m.status->last_rejection.c_str());
  c.expect(n > 100, std::string(when) + ": the second sender's STATE were not refused");
  c.expect(named, std::string(when) + ": last_rejection does not name the second sender");
}

// Starts the fake and waits until the monitor hears it.
std::unique_ptr<Child> start_second(const Setup& s, Monitor& m, Checks& c) {
  m.fake_sender = random_sender();
  std::printf("restart_driver: second STATE publisher, sender %lld, 1+ rad away, 1 kHz\n",
              static_cast<long long>(m.fake_sender));
  auto fake = start_fake(s, m.fake_sender);
  c.expect(m.spin(10.0, [&] { return m.fake_states > 0; }), "the second publisher is not heard");
  return fake;
}

int other_lockstep(const Setup& s) {
  Checks c;
  lcm::LCM lcm(monitor_url(s.url));
  Monitor m(lcm, s.sc, s.v_max);
  if (!trace_dir.empty()) m.trace_to(trace_dir);
  auto sim = start_sim(s, s.config, true);
  auto daemon = start_daemon(s, true);
  if (!wait_running(m))
    return c.expect(false, "sim and daemon not running within 30 s"), c.result("other_lockstep");
  const std::int64_t sender = m.status->state_sender;
  c.expect(send_waypoints(s, m, 2), "ikinqp-waypoints failed");
  m.spin(0.5);
  auto fake = start_second(s, m, c);
  const Stream& st = *m.stream(sender);
  SecondSender watch{&sender};
  watch.arm(m);
  const std::int64_t refused0 = other_refusals(m), fake0 = m.fake_states;
  const std::int64_t states0 = st.states, steps0 = st.last_step, commands0 = m.commands;
  const std::int64_t cycles0 = m.status->cycle;
  m.spin(4.0);
  const std::int64_t states = st.states - states0, steps = st.last_step - steps0;
  const std::int64_t commands = m.commands - commands0, cycles = m.status->cycle - cycles0;
  std::printf(
      "restart_driver: lockstep window: sim %lld steps, %lld STATE; daemon %lld cycles, "
      "%lld COMMAND; second publisher %lld STATE\n",
      static_cast<long long>(steps), static_cast<long long>(states), static_cast<long long>(cycles),
      static_cast<long long>(commands), static_cast<long long>(m.fake_states - fake0));
  c.expect(steps > 500, "the lockstep loop hardly ran");
  c.expect(std::abs(cycles - steps) <= 2, "daemon cycles differ from the sim's steps");
  c.expect(std::abs(commands - states) <= 5 + states / 50,
           "COMMANDs are not one per sim STATE (extra COMMANDs for the second sender's STATE)");
  watch.check(m, c, "lockstep");
  check_refused(m, m.fake_sender, refused0, c, "lockstep");
  check_streams(m, c);
  check_jumps(m, c);
  check_outcomes(m, c);
  stop_all({fake.get(), daemon.get(), sim.get()}, c);
  return c.result("other_lockstep");
}

int other_realtime(const Setup& s) {
  Checks c;
  lcm::LCM lcm(monitor_url(s.url));
  Monitor m(lcm, s.sc, s.v_max);
  if (!trace_dir.empty()) m.trace_to(trace_dir);
  auto sim = start_sim(s, s.config, false);
  auto daemon = start_daemon(s, false);
  if (!wait_running(m))
    return c.expect(false, "sim and daemon not running within 30 s"), c.result("other_realtime");
  std::int64_t sender = m.status->state_sender;
  c.expect(send_waypoints(s, m, kWaypoints), "ikinqp-waypoints failed");
  m.spin(0.5);
  auto fake = start_second(s, m, c);
  SecondSender alive{&sender};
  alive.arm(m);
  const std::int64_t refused0 = other_refusals(m);
  m.spin(2.0);
  alive.check(m, c, "sim alive");
  check_refused(m, m.fake_sender, refused0, c, "sim alive");

  // The sim dies; the second publisher goes on, longer than the handover.
  Restart r;
  r.old_sender = sender;
  sim->kill9();
  const std::int64_t refused1 = other_refusals(m);
  bool stale = m.spin(5.0, [&] { return m.status->outcome == S::STALE_STATE; });
  r.stale_step = m.command->state_step;
  std::int64_t not_stale = 0, moved = 0;
  const std::vector<double> held = m.flat(*m.command);
  m.on_status = [&](const ikinqp::status_t& st) {
    if (st.outcome != S::STALE_STATE) ++not_stale;
    if (st.state_sender != sender) ++alive.wrong_follows;
  };
  m.on_command = [&](const ikinqp::command_t& cmd) {
    if (cmd.state_step != r.stale_step || max_diff(held, m.flat(cmd).data()) > 0.0) ++moved;
  };
  const double down = s.sc.daemon.sender_handover + 1.5;
  m.spin(down);
  std::printf(
      "restart_driver: sim down %.1f s: %lld STATUS not STALE_STATE, %lld COMMAND off the "
      "held reference\n",
      down, static_cast<long long>(not_stale), static_cast<long long>(moved));
  c.expect(stale && not_stale == 0,
           "the daemon was not STALE_STATE throughout while the sim was down");
  c.expect(moved == 0, "the reference moved while the sim was down");
  c.expect(alive.wrong_follows == 0,
           "the daemon followed the second publisher while the sim was down");
  check_refused(m, m.fake_sender, refused1, c, "sim down");

  // The sim comes back: a new stream, adopted; the second publisher still refused.
  const std::int64_t resyncs0 = m.status->resyncs;
  watch_restart(m, r, m.fake_sender);
  m.on_status = nullptr;
  sim = start_sim(s, s.config, false);
  const bool adopted = m.spin(20.0, [&] {
    return r.new_sender != 0 && m.status->state_sender == r.new_sender && r.first_new &&
           m.status->resyncs > resyncs0;
  });
  c.expect(adopted, "the daemon did not follow the restarted sim within 20 s");
  check_resync(m, r, c);
  sender = r.new_sender;
  SecondSender back{&sender};
  back.arm(m);
  const std::int64_t refused2 = other_refusals(m);
  m.spin(2.0);
  back.check(m, c, "sim restarted");
  check_refused(m, m.fake_sender, refused2, c, "sim restarted");
  check_restart_speed(m, r, c);
  check_streams(m, c);
  check_jumps(m, c);
  check_outcomes(m, c);
  stop_all({fake.get(), daemon.get(), sim.get()}, c);
  return c.result("other_realtime");
}

std::string self_path() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (n <= 0) throw std::runtime_error("cannot read /proc/self/exe");
  return std::string(buf, static_cast<std::size_t>(n));
}

int run_mode(const std::string& mode, const Setup& s) {
  if (mode == "sim_kill") return sim_kill(s);
  if (mode == "daemon_kill") return daemon_kill(s);
  if (mode == "other_lockstep") return other_lockstep(s);
  if (mode == "other_realtime") return other_realtime(s);
  std::fprintf(stderr, "restart_driver: unknown mode '%s'\n", mode.c_str());
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  try {
    const std::string mode = argc > 1 ? argv[1] : "";
    if (mode == "fake" && argc == 5) {
      const ikinqp::config::Scenario sc = ikinqp::config::load_scenario(argv[2]);
      // Joints 1, 2 and 7 one radian off: far from anything the sim measures.
      return restart::run_fake_state(sc, argv[3], std::stoll(argv[4]), {1.0, 1.0, 0, 0, 0, 0, 1.0},
                                     1000.0, kFakeFirstStep);
    }
    if (argc != 7) {
      std::fprintf(stderr,
                   "usage: restart_driver sim_kill|daemon_kill|other_lockstep|other_realtime SIM "
                   "DAEMON WAYPOINTS CONFIG URL\n       restart_driver fake CONFIG URL SENDER\n");
      return 2;
    }
    if (const char* dir = std::getenv("RESTART_DRIVER_TRACE")) trace_dir = dir;
    Setup s{argv[2], argv[3], argv[4], argv[5], argv[6], self_path(), {}, {}};
    s.sc = ikinqp::config::load_scenario(s.config);
    s.v_max = restart::urdf_velocity_limits(s.sc);
    return run_mode(mode, s);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "restart_driver: %s\n", e.what());
    return 1;
  }
}
