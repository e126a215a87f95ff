// Round trip of every message type between two processes over real LCM (UDP multicast inside
// the private namespace of netns-run):
//   lcm_roundtrip send URL     publishes one sample of each type every 20 ms until killed
//   lcm_roundtrip receive URL  exits 0 once it has received each sample intact (1 on timeout)
#include <lcm/lcm-cpp.hpp>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "ikinqp/command_t.hpp"
#include "ikinqp/obstacle_t.hpp"
#include "ikinqp/state_t.hpp"
#include "ikinqp/status_t.hpp"
#include "ikinqp/waypoint_t.hpp"

namespace {

// Distinct, non-trivial values: an array or field copied wrongly shows up.
double value(int i) {
  return 0.125 * i - 3.0 + 1e-9 * i * i;
}

ikinqp::state_t sample_state() {
  ikinqp::state_t m{};  // zeroed: a field the sample misses is still the same in both processes
  m.utime = 1234567890123;
  m.step = 42;
  m.command_cycle = 41;
  m.num_arms = 2;
  for (int a = 0; a < 2; ++a) {
    ikinqp::arm_state_t arm;
    arm.name = a == 0 ? "left" : "right";
    arm.dof = 7;
    for (int j = 0; j < 7; ++j) {
      arm.q.push_back(value(10 * a + j));
      arm.qd.push_back(value(20 * a + j));
      arm.tau.push_back(value(30 * a + j));
    }
    m.arms.push_back(arm);
  }
  m.num_contacts = 1;
  ikinqp::contact_t c;
  c.geom_a = "left/ForeArm_Link";
  c.geom_b = "world/ball";
  c.distance = -0.001;
  for (int k = 0; k < 3; ++k) c.position[k] = value(k);
  m.contacts.push_back(c);
  m.contact_steps = 7;
  m.holding = true;
  m.sender = 5;
  m.num_refusal_codes = 3;
  m.refusals = {0, 4, 9};
  return m;
}

ikinqp::command_t sample_command() {
  ikinqp::command_t m{};  // zeroed: a field the sample misses is still the same in both processes
  m.utime = 99;
  m.cycle = 1000;
  m.state_step = 999;
  m.num_arms = 1;
  ikinqp::arm_command_t arm;
  arm.name = "arm";
  arm.dof = 7;
  for (int j = 0; j < 7; ++j) {
    arm.q_ref.push_back(value(j));
    arm.qd_ref.push_back(value(j + 7));
    arm.qdd_ref.push_back(value(j + 14));
  }
  m.arms.push_back(arm);
  return m;
}

ikinqp::waypoint_t sample_waypoint() {
  ikinqp::waypoint_t m{};  // zeroed: a field the sample misses is still the same in both processes
  m.utime = 5;
  m.id = 17;
  m.arm = "left";
  for (int k = 0; k < 3; ++k) m.position[k] = value(k + 1);
  const double q[4] = {0.5, 0.5, -0.5, 0.5};
  std::memcpy(m.orientation, q, sizeof q);
  m.duration = 5.0;
  m.mode = ikinqp::waypoint_t::REPLACE;
  return m;
}

ikinqp::obstacle_t sample_obstacle() {
  ikinqp::obstacle_t m{};
  m.utime = 6;
  m.id = 3;
  m.action = ikinqp::obstacle_t::ATTACH;
  m.shape = ikinqp::obstacle_t::CAPSULE;
  for (int k = 0; k < 3; ++k) {
    m.position[k] = value(k + 2);
    m.velocity[k] = value(k + 5);
    m.size[k] = 0.1 * (k + 1);
  }
  const double q[4] = {1, 0, 0, 0};
  std::memcpy(m.orientation, q, sizeof q);
  m.arm = "right";
  m.link = "Bracelet_Link";
  return m;
}

ikinqp::status_t sample_status() {
  ikinqp::status_t m{};  // zeroed: a field the sample misses is still the same in both processes
  m.utime = 7;
  m.cycle = 12;
  m.outcome = ikinqp::status_t::SOFTENED;
  m.reason = "QP infeasible: pair left/ForeArm_Link|world/ball below d_buff";
  m.qp_status = 1;
  m.profile = ikinqp::status_t::QUINTIC;
  m.build_time = 3e-6;
  m.solve_time = 2e-6;
  m.cycle_time = 6e-6;
  m.nwsr = 4;
  m.nac = 2;
  m.pairs_checked = 12;
  m.collision_rows = 3;
  m.min_distance = 0.021;
  m.min_pair = "left/ForeArm_Link|world/ball";
  m.deadline_misses = 1;
  m.rejected_inputs = 2;
  m.last_rejection = "waypoint 3: non-unit quaternion";
  m.state_age = 0.001;
  m.num_arms = 2;
  m.tracking_position_error = {0.001, 0.002};
  m.tracking_orientation_error = {0.01, 0.02};
  m.waypoints_queued = {1, 0};
  m.num_refusal_codes = 2;
  m.refusals = {0, 3};
  m.state_sender = 77;
  m.tracking_deviation = 0.004;
  m.resyncs = 1;
  m.obstacle_jumps = 2;
  m.last_obstacle_jump = "left/ForeArm_Link|obstacle/3";
  m.updates = 13;
  m.state_seq = 14;
  m.state_hash = -5;
  m.state_step = 15;
  m.waypoint_seq = 3;
  m.waypoint_hash = 6;
  m.obstacle_seq = 2;
  m.obstacle_hash = 7;
  m.num_time_caps = 2;
  m.time_cap_solve = {0, 10};
  m.time_cap_step = {17, 3};
  m.waypoint_id = {12, 40};
  m.waypoint_progress = {0.25, 1.0};
  m.goal_search = {ikinqp::status_t::GOAL_FOUND, ikinqp::status_t::GOAL_NOT_FOUND};
  m.joint_leg = {1, 0};
  m.inside_buffer = {0, 1};
  m.waypoint_ends = {11, 39};
  m.ended_id = {11, 39};
  m.waypoint_outcome = {ikinqp::status_t::WAYPOINT_BLOCKED, ikinqp::status_t::WAYPOINT_REACHED};
  m.ended_distance = {0.031, 0.0004};
  m.ended_pair = {"left/ForeArm_Link|right/SphericalWrist2_Link", ""};
  m.pairs_inside_buffer = 1;
  m.pairs_dropped = 5;
  return m;
}

template <typename Msg>
std::vector<std::uint8_t> encode(const Msg& m) {
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
  return bytes;
}

const std::map<std::string, std::vector<std::uint8_t>>& samples() {
  static const std::map<std::string, std::vector<std::uint8_t>> all = {
      {"RT_STATE", encode(sample_state())},
      {"RT_COMMAND", encode(sample_command())},
      {"RT_WAYPOINT", encode(sample_waypoint())},
      {"RT_OBSTACLE", encode(sample_obstacle())},
      {"RT_STATUS", encode(sample_status())}};
  return all;
}

// Decodes as Msg and re-encodes: equal bytes mean every field survived.
template <typename Msg>
bool intact(const lcm::ReceiveBuffer* rbuf, const std::vector<std::uint8_t>& expected) {
  Msg m;
  if (m.decode(rbuf->data, 0, static_cast<int>(rbuf->data_size)) < 0) return false;
  return encode(m) == expected;
}

int send(lcm::LCM& lcm) {
  const auto state = sample_state();
  const auto command = sample_command();
  const auto waypoint = sample_waypoint();
  const auto obstacle = sample_obstacle();
  const auto status = sample_status();
  for (;;) {
    lcm.publish("RT_STATE", &state);
    lcm.publish("RT_COMMAND", &command);
    lcm.publish("RT_WAYPOINT", &waypoint);
    lcm.publish("RT_OBSTACLE", &obstacle);
    lcm.publish("RT_STATUS", &status);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

class Receiver {
 public:
  void on(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
    const auto& expected = samples().at(channel);
    bool ok = false;
    if (channel == "RT_STATE") ok = intact<ikinqp::state_t>(rbuf, expected);
    if (channel == "RT_COMMAND") ok = intact<ikinqp::command_t>(rbuf, expected);
    if (channel == "RT_WAYPOINT") ok = intact<ikinqp::waypoint_t>(rbuf, expected);
    if (channel == "RT_OBSTACLE") ok = intact<ikinqp::obstacle_t>(rbuf, expected);
    if (channel == "RT_STATUS") ok = intact<ikinqp::status_t>(rbuf, expected);
    if (ok && !received[channel]) std::printf("received %s intact\n", channel.c_str());
    if (!ok) std::printf("received %s CHANGED\n", channel.c_str());
    received[channel] = received[channel] || ok;
  }
  std::map<std::string, bool> received;
};

int receive(lcm::LCM& lcm) {
  Receiver r;
  for (const auto& [channel, bytes] : samples()) lcm.subscribe(channel, &Receiver::on, &r);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (std::chrono::steady_clock::now() < deadline) {
    lcm.handleTimeout(100);
    std::size_t done = 0;
    for (const auto& [channel, ok] : r.received) done += ok ? 1 : 0;
    if (done == samples().size()) return 0;
  }
  std::printf("timed out: not every message type arrived intact\n");
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s send|receive LCM_URL\n", argv[0]);
    return 2;
  }
  lcm::LCM lcm(argv[2]);
  if (!lcm.good()) {
    std::fprintf(stderr, "cannot open LCM at %s\n", argv[2]);
    return 2;
  }
  const std::string mode = argv[1];
  if (mode == "send") return send(lcm);
  if (mode == "receive") return receive(lcm);
  std::fprintf(stderr, "unknown mode '%s'\n", argv[1]);
  return 2;
}
