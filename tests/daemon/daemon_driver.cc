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
// Exit 0 on success, 1 with a message on failure or timeout.
#include <lcm/lcm-cpp.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ikinqp/state_t.hpp>
#include <ikinqp/status_t.hpp>
#include <ikinqp/waypoint_t.hpp>
#include <optional>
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

int reach(const ikinqp::config::Scenario& sc, const std::string& url, const std::string& tool) {
  lcm::LCM lcm(url);
  Watch w;
  lcm.subscribe(sc.lcm.state_channel, &Watch::on_state, &w);
  lcm.subscribe(sc.lcm.status_channel, &Watch::on_status, &w);
  if (!spin(lcm, 20.0, [&] { return w.state && w.status && w.status->outcome == 0; })) {
    return fail("no STATE and OK STATUS within 20 s (daemon or sim not running)");
  }
  const ikinqp::config::ArmConfig& arm = sc.arms.front();
  const ikinqp::ArmModel model =
      ikinqp::ArmModel::from_urdf(arm.urdf_xml, arm.root_link, arm.tip_link, arm.base);
  ikinqp::ArmData data(model);
  const auto measured = [&] {
    for (const auto& a : w.state->arms) {
      if (a.name == arm.name) {
        ikinqp::forward_kinematics(model, Eigen::Map<const Eigen::VectorXd>(a.q.data(), a.dof),
                                   data);
      }
    }
    return ikinqp::tip_pose(model, data);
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
  if (!seen("WAYPOINT: does not decode")) return fail("no reason for the truncated packet");
  if (!seen("STATE: does not decode")) return fail("no reason for the wrong fingerprint");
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

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr,
                 "usage: daemon_driver reach CONFIG URL WAYPOINTS_TOOL | reject CONFIG URL\n");
    return 2;
  }
  try {
    const std::string mode = argv[1];
    const ikinqp::config::Scenario sc = ikinqp::config::load_scenario(argv[2]);
    if (mode == "reach" && argc == 5) return reach(sc, argv[3], argv[4]);
    if (mode == "reject") return reject(sc, argv[3]);
    std::fprintf(stderr, "daemon_driver: bad arguments\n");
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "daemon_driver: %s\n", e.what());
    return 1;
  }
}
