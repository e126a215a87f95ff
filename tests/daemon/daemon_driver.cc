// Drives and checks ikinqp-daemon in process tests (run inside netns-run, next to the daemon and
// ikinqp-sim started as services):
//   daemon_driver reach  CONFIG URL WAYPOINTS_TOOL   one arm moves its tip 5 cm by a waypoint sent
//                                                    with ikinqp-waypoints; passes when the
//                                                    measured pose (forward kinematics of STATE)
//                                                    reaches it and STATUS says OK throughout
//   daemon_driver reject CONFIG URL                  sends a NaN waypoint, an unknown arm, a
//                                                    truncated packet and a wrong fingerprint;
//                                                    passes when STATUS counts all four with their
//                                                    reasons and the cycles keep coming
//   daemon_driver obstacle CONFIG URL                a 5 cm sphere flies at 0.4 m/s at the wrist
//                                                    for 2 s of sim time (MOVE every 20 steps),
//                                                    then is removed; passes when STATUS keeps
//                                                    d_buff (1 mm slack), the sphere came within
//                                                    0.1 m, nothing was HELD, the sim saw no
//                                                    contact and the cycles go on after REMOVE
//   daemon_driver faults CONFIG URL                  real time (no lockstep), services sim then
//                                                    daemon: stops the daemon for 0.3 s (SIGSTOP),
//                                                    then the sim; passes when the sim held
//                                                    position for want of COMMAND, STATUS counted
//                                                    the overrun, said STALE_STATE while the sim
//                                                    was stopped, and both went back to OK
// Exit 0 on success, 1 with a message on failure or timeout.
#include <signal.h>
#include <sys/types.h>
#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ikinqp/obstacle_t.hpp>
#include <ikinqp/state_t.hpp>
#include <ikinqp/status_t.hpp>
#include <ikinqp/waypoint_t.hpp>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "ikinqp/kinematics.h"
#include "ikinqp/so3.h"
#include "ikinqp_common/scenario.h"

namespace {

using Clock = std::chrono::steady_clock;

struct Watch {
  std::optional<ikinqp::state_t> state;
  std::optional<ikinqp::status_t> status;
  std::int64_t statuses = 0;
  std::int64_t not_ok = 0;  // STATUS after the first STATE with an outcome other than OK
  std::string first_not_ok;
  std::vector<std::string> reasons;  // distinct successive STATUS.last_rejection

  void on_state(const lcm::ReceiveBuffer*, const std::string&, const ikinqp::state_t* m) {
    state = *m;
  }
  void on_status(const lcm::ReceiveBuffer*, const std::string&, const ikinqp::status_t* m) {
    status = *m;
    ++statuses;
    if (!m->last_rejection.empty() && (reasons.empty() || reasons.back() != m->last_rejection)) {
      reasons.push_back(m->last_rejection);
    }
    if (m->outcome != ikinqp::status_t::OK && m->outcome != ikinqp::status_t::NO_STATE) {
      if (not_ok++ == 0) first_not_ok = std::to_string(m->outcome) + " " + m->reason;
    }
  }
};

int fail(const char* what) {
  std::fprintf(stderr, "daemon_driver: FAIL: %s\n", what);
  return 1;
}

// Handles LCM until `done` holds or `seconds` pass.
template <typename Done>
bool spin(lcm::LCM& lcm, double seconds, Done done) {
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  while (Clock::now() < end) {
    lcm.handleTimeout(20);
    if (done()) return true;
  }
  return false;
}

// One arm's kinematics at the joint positions a STATE measured.
struct MeasuredArm {
  explicit MeasuredArm(const ikinqp::config::ArmConfig& arm)
      : name(arm.name),
        model(ikinqp::ArmModel::from_urdf(arm.urdf_xml, arm.root_link, arm.tip_link, arm.base)),
        data(model) {}
  void update(const ikinqp::state_t& state) {
    for (const auto& a : state.arms) {
      if (a.name == name) {
        ikinqp::forward_kinematics(model, Eigen::Map<const Eigen::VectorXd>(a.q.data(), a.dof),
                                   data);
      }
    }
  }
  std::string name;
  ikinqp::ArmModel model;
  ikinqp::ArmData data;
};

// Subscribes `w` to STATE and STATUS; true once both arrived and STATUS says OK (20 s at most).
bool watch_until_running(lcm::LCM& lcm, const ikinqp::config::Scenario& sc, Watch& w) {
  lcm.subscribe(sc.lcm.state_channel, &Watch::on_state, &w);
  lcm.subscribe(sc.lcm.status_channel, &Watch::on_status, &w);
  return spin(lcm, 20.0, [&] { return w.state && w.status && w.status->outcome == 0; });
}

int reach(const ikinqp::config::Scenario& sc, const std::string& url, const std::string& tool) {
  lcm::LCM lcm(url);
  Watch w;
  if (!watch_until_running(lcm, sc, w)) {
    return fail("no STATE and OK STATUS within 20 s (daemon or sim not running)");
  }
  const ikinqp::config::ArmConfig& arm = sc.arms.front();
  MeasuredArm measured_arm(arm);
  const auto measured = [&] {
    measured_arm.update(*w.state);
    return ikinqp::tip_pose(measured_arm.model, measured_arm.data);
  };
  const Eigen::Isometry3d start = measured();
  const Eigen::Vector3d goal = start.translation() + Eigen::Vector3d(0.05, -0.03, 0.04);
  const Eigen::Quaterniond q(start.linear());
  char command[1024];
  std::snprintf(command, sizeof(command),
                "%s --config %s --lcm-url '%s' --arm %s --duration 1.5 --pose %.9f %.9f %.9f %.9f "
                "%.9f %.9f %.9f",
                tool.c_str(), sc.path.c_str(), url.c_str(), arm.name.c_str(), goal.x(), goal.y(),
                goal.z(), q.w(), q.x(), q.y(), q.z());
  std::printf("daemon_driver: %s\n", command);
  if (std::system(command) != 0) return fail("ikinqp-waypoints failed");

  double position_error = 1e9, angle_error = 1e9;
  const bool reached = spin(lcm, 60.0, [&] {
    const Eigen::Isometry3d now = measured();
    position_error = (now.translation() - goal).norm();
    angle_error = ikinqp::so3_log(now.linear() * start.linear().transpose()).norm();
    // Reached: the segment is over (nothing queued), the measured tip is at the goal.
    return w.status->waypoints_queued[0] == 0 && w.status->cycle > 1500 && position_error < 5e-3 &&
           angle_error < 0.02;
  });
  std::printf(
      "daemon_driver: tip %.2f mm, %.4f rad from the goal; cycle %lld; "
      "tracking %.3g m; %lld STATUS not OK\n",
      1e3 * position_error, angle_error, static_cast<long long>(w.status->cycle),
      w.status->tracking_position_error[0], static_cast<long long>(w.not_ok));
  if (!reached) return fail("the arm did not reach the waypoint within 60 s");
  if (w.not_ok > 0) return fail(("a STATUS was not OK: " + w.first_not_ok).c_str());
  if (w.status->rejected_inputs != 0) return fail("inputs were rejected");
  if (!(w.status->cycle_time > 0.0) || w.status->nwsr < 0) return fail("no timings in STATUS");
  return 0;
}

int reject(const ikinqp::config::Scenario& sc, const std::string& url) {
  lcm::LCM lcm(url);
  Watch w;
  lcm.subscribe(sc.lcm.status_channel, &Watch::on_status, &w);
  if (!spin(lcm, 20.0, [&] { return w.status && w.status->outcome == 0; })) {
    return fail("no OK STATUS within 20 s");
  }
  ikinqp::waypoint_t good;
  good.utime = 0;
  good.id = 100;
  good.arm = sc.arms.front().name;
  good.position[0] = 0.4, good.position[1] = 0.0, good.position[2] = 0.5;
  good.orientation[0] = 1.0, good.orientation[1] = good.orientation[2] = good.orientation[3] = 0;
  good.duration = 1.0;
  good.mode = ikinqp::waypoint_t::APPEND;

  ikinqp::waypoint_t nan = good;
  nan.id = 101;
  nan.position[1] = std::nan("");
  ikinqp::waypoint_t unknown = good;
  unknown.id = 102;
  unknown.arm = "no_such_arm";
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(good.getEncodedSize()));
  good.encode(bytes.data(), 0, static_cast<int>(bytes.size()));

  const std::int64_t before = w.status->rejected_inputs;
  const std::int64_t cycle_before = w.status->cycle;
  lcm.publish(sc.lcm.waypoint_channel, &nan);
  spin(lcm, 0.2, [] { return false; });
  lcm.publish(sc.lcm.waypoint_channel, &unknown);
  spin(lcm, 0.2, [] { return false; });
  lcm.publish(sc.lcm.waypoint_channel, bytes.data(), static_cast<unsigned>(bytes.size() / 2));
  spin(lcm, 0.2, [] { return false; });
  lcm.publish(sc.lcm.state_channel, bytes.data(), static_cast<unsigned>(bytes.size()));

  const bool counted = spin(lcm, 20.0, [&] { return w.status->rejected_inputs - before >= 4; });
  const std::vector<std::string>& reasons = w.reasons;
  for (const std::string& r : reasons)
    std::printf("daemon_driver: last_rejection: %s\n", r.c_str());
  if (!counted) return fail("STATUS did not count the four rejected inputs");
  const auto seen = [&](const char* text) {
    for (const std::string& r : reasons) {
      if (r.find(text) != std::string::npos) return true;
    }
    return false;
  };
  if (!seen("WAYPOINT 101: non-finite")) return fail("no reason for the NaN waypoint");
  if (!seen("WAYPOINT 102: unknown arm 'no_such_arm'"))
    return fail("no reason for the unknown arm");
  if (!seen("WAYPOINT: truncated")) return fail("no reason for the truncated packet");
  if (!seen("STATE: wrong fingerprint")) return fail("no reason for the wrong fingerprint");
  // Counted by reason code, as the .lcm file numbers them.
  const auto count = [&](int code) {
    return w.status->refusals.at(static_cast<std::size_t>(code));
  };
  using S = ikinqp::status_t;
  if (w.status->num_refusal_codes != S::NUM_REFUSAL_CODES || count(S::REFUSED_UNDECODABLE) < 2 ||
      count(S::REFUSED_NON_FINITE) < 1 || count(S::REFUSED_UNKNOWN_ARM) < 1) {
    return fail("STATUS.refusals does not count the rejections by reason");
  }
  // The loop keeps running, and OK.
  const std::int64_t cycle_after = w.status->cycle;
  if (!spin(lcm, 20.0, [&] { return w.status->cycle > cycle_after + 500; })) {
    return fail("the daemon stopped cycling after the rejected inputs");
  }
  if (w.status->outcome != ikinqp::status_t::OK) return fail("STATUS is not OK");
  if (w.status->rejected_inputs - before != 4) return fail("more rejections than sent");
  std::printf("daemon_driver: cycles %lld -> %lld, %lld rejected\n",
              static_cast<long long>(cycle_before), static_cast<long long>(w.status->cycle),
              static_cast<long long>(w.status->rejected_inputs - before));
  return 0;
}

// Smallest distance between segment [a, b] and point p [m].
double segment_point_distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                              const Eigen::Vector3d& p) {
  const Eigen::Vector3d ab = b - a;
  const double l2 = ab.squaredNorm();
  const double t = l2 > 0.0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

int obstacle(const ikinqp::config::Scenario& sc, const std::string& url) {
  constexpr int kId = 7;
  constexpr double kRadius = 0.05;       // [m]
  constexpr double kSpeed = 0.4;         // [m/s]
  constexpr double kGap = 0.25;          // initial surface gap to the wrist capsules [m]
  constexpr std::int64_t kSteps = 2000;  // steps the sphere flies (2 s at 1 kHz)
  constexpr std::int64_t kMoveEvery = 20;
  lcm::LCM lcm(url);
  Watch w;
  if (!watch_until_running(lcm, sc, w)) {
    return fail("no STATE and OK STATUS within 20 s (daemon or sim not running)");
  }
  const ikinqp::config::ArmConfig& arm = sc.arms.front();
  MeasuredArm measured_arm(arm);
  const ikinqp::ArmModel& model = measured_arm.model;
  const ikinqp::ArmData& data = measured_arm.data;
  // The capsules of the arm as the sim's STATE places them, for an independent clearance.
  struct Capsule {
    int link;
    Eigen::Vector3d a, b;
    double radius;
  };
  std::vector<Capsule> capsules;
  for (const ikinqp::config::LinkShape& s : arm.collision.shapes) {
    if (s.shape.type != ikinqp::ShapeType::kCapsule) continue;
    const Eigen::Vector3d h(0, 0, s.shape.half_length);
    capsules.push_back(
        {model.link_index(s.link), s.shape.pose * (-h), s.shape.pose * h, s.shape.radius});
  }
  const auto measured_gap = [&](const Eigen::Vector3d& centre) {
    measured_arm.update(*w.state);
    double gap = std::numeric_limits<double>::infinity();
    for (const Capsule& c : capsules) {
      const Eigen::Isometry3d& t = data.link_pose[static_cast<std::size_t>(c.link)];
      gap = std::min(gap, segment_point_distance(t * c.a, t * c.b, centre) - c.radius - kRadius);
    }
    return gap;
  };

  // Aim at the wrist joint (forearm end) horizontally and across the base axis, so that joint 1
  // can carry the arm out of the way rather than the floor or a joint limit stopping it.
  measured_gap(Eigen::Vector3d::Zero());
  const int wrist_link = model.link_index("SphericalWrist1_Link");
  if (wrist_link < 0) return fail("the arm has no SphericalWrist1_Link");
  const Eigen::Vector3d target = data.link_pose[static_cast<std::size_t>(wrist_link)].translation();
  Eigen::Vector3d across = Eigen::Vector3d::UnitZ().cross(target - arm.base.translation());
  across.z() = 0.0;
  if (across.norm() < 1e-6) return fail("the wrist is over the base axis: no across direction");
  across.normalize();
  // Start where the sphere's surface is kGap from the nearest capsule along that line.
  double offset = kGap + kRadius;
  for (int k = 0; k < 20; ++k) offset += kGap - measured_gap(target + offset * across);
  const Eigen::Vector3d start = target + offset * across;
  const Eigen::Vector3d velocity = -kSpeed * across;
  const double dt = 1.0 / sc.sim.physics_rate;

  ikinqp::obstacle_t msg{};
  msg.id = kId;
  msg.action = ikinqp::obstacle_t::ADD;
  msg.shape = ikinqp::obstacle_t::SPHERE;
  msg.orientation[0] = 1.0;
  msg.size[0] = kRadius;
  for (int k = 0; k < 3; ++k) {
    msg.position[k] = start[k];
    msg.velocity[k] = velocity[k];
  }
  const std::int64_t rejected_before = w.status->rejected_inputs;
  const std::int64_t step0 = w.state->step;
  msg.utime = w.state->utime;  // the pose holds at this STATE's time
  std::printf(
      "daemon_driver: wrist at (%.3f %.3f %.3f); sphere r %.2f m at (%.3f %.3f %.3f), gap %.3f m, "
      "velocity (%.3f %.3f %.3f) m/s, from step %lld\n",
      target.x(), target.y(), target.z(), kRadius, start.x(), start.y(), start.z(),
      measured_gap(start), velocity.x(), velocity.y(), velocity.z(), static_cast<long long>(step0));
  lcm.publish(sc.lcm.obstacle_channel, &msg);

  // Every STATUS from the ADD until after the REMOVE is checked.
  const double floor_distance = sc.controller.d_buff - 1e-3;
  double min_all = std::numeric_limits<double>::infinity();
  double min_obstacle = std::numeric_limits<double>::infinity();
  double min_measured = std::numeric_limits<double>::infinity();
  std::string min_all_pair;
  // Largest one-cycle fall of the obstacle distance: the sphere closes 0.4 mm per cycle, more is a
  // MOVE that put it ahead of where the daemon had it.
  double max_drop = 0.0, last_obstacle_distance = std::nan("");
  std::int64_t held = 0, softened = 0, relaxed = 0, obstacle_statuses = 0, last_cycle = -1;
  const auto check = [&] {
    const ikinqp::status_t& s = *w.status;
    if (s.cycle == last_cycle) return;
    last_cycle = s.cycle;
    if (s.outcome == ikinqp::status_t::HELD) ++held;
    if (s.outcome == ikinqp::status_t::SOFTENED) ++softened;
    if (s.outcome == ikinqp::status_t::ACCELERATION_RELAXED) ++relaxed;
    if (s.min_distance < min_all) min_all = s.min_distance, min_all_pair = s.min_pair;
    if (s.min_pair.find("obstacle") != std::string::npos) {
      ++obstacle_statuses;
      min_obstacle = std::min(min_obstacle, s.min_distance);
      max_drop = std::max(max_drop, last_obstacle_distance - s.min_distance);
      last_obstacle_distance = s.min_distance;
    } else {
      last_obstacle_distance = std::nan("");
    }
  };
  std::int64_t moved_at = step0;
  const bool flown = spin(lcm, 120.0, [&] {
    check();
    const std::int64_t step = w.state->step;
    const Eigen::Vector3d now = start + static_cast<double>(step - step0) * dt * velocity;
    min_measured = std::min(min_measured, measured_gap(now));
    if (step - moved_at >= kMoveEvery && step - step0 < kSteps) {
      msg.action = ikinqp::obstacle_t::MOVE;
      msg.utime = w.state->utime;  // the pose holds at this STATE's time
      for (int k = 0; k < 3; ++k) msg.position[k] = now[k];
      lcm.publish(sc.lcm.obstacle_channel, &msg);
      moved_at = step;
    }
    return step - step0 >= kSteps;
  });
  if (!flown) return fail("the sim did not advance 2000 steps within 120 s");
  msg.action = ikinqp::obstacle_t::REMOVE;
  lcm.publish(sc.lcm.obstacle_channel, &msg);
  const std::int64_t removed_cycle = w.status->cycle;
  // Give the REMOVE time to arrive, then the loop must go on without the obstacle.
  std::int64_t obstacle_after = 0;
  const bool ran = spin(lcm, 60.0, [&] {
    check();
    if (w.status->cycle > removed_cycle + 50 &&
        w.status->min_pair.find("obstacle") != std::string::npos) {
      ++obstacle_after;
    }
    return w.status->cycle > removed_cycle + 1000;
  });
  const ikinqp::state_t& st = *w.state;
  std::printf(
      "daemon_driver: STATUS min distance %.4f m (%s); with the obstacle %.4f m over %lld "
      "cycles, largest one-cycle fall %.2f mm; measured gap (STATE, nominal sphere) %.4f m; %lld "
      "held, %lld softened, %lld "
      "acceleration-relaxed; contact steps %lld; cycles %lld -> %lld\n",
      min_all, min_all_pair.c_str(), min_obstacle, static_cast<long long>(obstacle_statuses),
      1e3 * max_drop, min_measured, static_cast<long long>(held), static_cast<long long>(softened),
      static_cast<long long>(relaxed), static_cast<long long>(st.contact_steps),
      static_cast<long long>(removed_cycle), static_cast<long long>(w.status->cycle));
  if (!ran) return fail("the daemon stopped cycling after the REMOVE");
  if (obstacle_statuses == 0 || !(min_obstacle < 0.1)) {
    return fail("the sphere never came within 0.1 m of the arm (vacuous run)");
  }
  if (min_obstacle < floor_distance) return fail("the sphere came closer than d_buff - 1 mm");
  if (min_all < floor_distance) return fail("a pair came closer than d_buff - 1 mm");
  if (held > 0) return fail("a cycle was HELD");
  if (st.contact_steps != 0 || st.num_contacts != 0) return fail("the sim saw contacts");
  if (!(min_measured > 0.0)) return fail("the measured arm went into the nominal sphere");
  if (obstacle_after > 0) return fail("STATUS still names the obstacle after the REMOVE");
  if (w.status->outcome != ikinqp::status_t::OK) return fail("STATUS is not OK after the REMOVE");
  if (w.status->rejected_inputs != rejected_before) return fail("an OBSTACLE message was rejected");
  return 0;
}

// Stops `pid` for `seconds` of wall time while handling LCM and calling `watch` on the way;
// the process is always continued.
template <typename Watch>
void stall(lcm::LCM& lcm, pid_t pid, double seconds, Watch watch) {
  kill(pid, SIGSTOP);
  spin(lcm, seconds, [&] {
    watch();
    return false;
  });
  kill(pid, SIGCONT);
}

int faults(const ikinqp::config::Scenario& sc, const std::string& url) {
  const char* pids = std::getenv("NETNS_RUN_PIDS");
  std::istringstream in(pids != nullptr ? pids : "");
  pid_t sim = 0;
  pid_t daemon = 0;
  if (!(in >> sim >> daemon)) return fail("NETNS_RUN_PIDS does not name the sim and the daemon");
  lcm::LCM lcm(url);
  Watch w;
  if (!watch_until_running(lcm, sc, w)) {
    return fail("no STATE and OK STATUS within 20 s (daemon or sim not running)");
  }
  spin(lcm, 0.5, [] { return false; });
  constexpr double kStall = 0.3;  // [s], longer than both timeouts
  if (!(sc.sim.command_timeout < kStall && sc.daemon.state_timeout < kStall)) {
    return fail("the scenario's timeouts are not below the 0.3 s stall");
  }

  // The daemon stalls: its cycle overruns, and the sim holds position for want of COMMAND.
  const std::int64_t misses_before = w.status->deadline_misses;
  bool sim_held = false;
  stall(lcm, daemon, kStall, [&] { sim_held = sim_held || w.state->holding; });
  const std::int64_t resumed_at = w.status->cycle;
  const bool daemon_back = spin(lcm, 10.0, [&] {
    return w.status->cycle > resumed_at + 500 && !w.state->holding && w.status->outcome == 0;
  });
  const std::int64_t misses = w.status->deadline_misses - misses_before;

  // The sim stalls: STATE goes stale, the daemon holds the reference and says so.
  bool stale_seen = false;
  stall(lcm, sim, kStall,
        [&] { stale_seen = stale_seen || w.status->outcome == ikinqp::status_t::STALE_STATE; });
  // STATUS published during the stall may still be queued.
  spin(lcm, 0.2, [&] {
    stale_seen = stale_seen || w.status->outcome == ikinqp::status_t::STALE_STATE;
    return false;
  });
  const std::int64_t sim_back_at = w.status->cycle;
  const bool sim_back = spin(lcm, 10.0, [&] {
    return w.status->cycle > sim_back_at + 500 && w.status->outcome == 0 && !w.state->holding;
  });
  std::printf(
      "daemon_driver: daemon stall: sim held %s, %lld deadline miss(es) counted, back to OK %s; "
      "sim stall: STALE_STATE seen %s, back to OK %s; cycle %lld, contact steps %lld\n",
      sim_held ? "yes" : "no", static_cast<long long>(misses), daemon_back ? "yes" : "no",
      stale_seen ? "yes" : "no", sim_back ? "yes" : "no", static_cast<long long>(w.status->cycle),
      static_cast<long long>(w.state->contact_steps));
  if (!sim_held) return fail("the sim did not hold position while the daemon was stopped");
  if (misses < 1) return fail("STATUS did not count the stopped cycle as a deadline miss");
  if (!daemon_back) return fail("the daemon did not go back to OK cycles after the stop");
  if (!stale_seen) return fail("STATUS never said STALE_STATE while the sim was stopped");
  if (!sim_back) return fail("the loop did not go back to OK after the sim's stop");
  if (w.state->contact_steps != 0) return fail("the sim saw contacts");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr,
                 "usage: daemon_driver reach CONFIG URL WAYPOINTS_TOOL | reject CONFIG URL | "
                 "obstacle CONFIG URL | faults CONFIG URL\n");
    return 2;
  }
  try {
    const std::string mode = argv[1];
    const ikinqp::config::Scenario sc = ikinqp::config::load_scenario(argv[2]);
    if (mode == "reach" && argc == 5) return reach(sc, argv[3], argv[4]);
    if (mode == "reject") return reject(sc, argv[3]);
    if (mode == "obstacle") return obstacle(sc, argv[3]);
    if (mode == "faults") return faults(sc, argv[3]);
    std::fprintf(stderr, "daemon_driver: bad arguments\n");
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "daemon_driver: %s\n", e.what());
    return 1;
  }
}
