#include "messages.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "lcm_io.h"

namespace ikinqp::daemon {
namespace {

std::vector<ArmInfo> two_arms() {
  return {{"left", 7, {"base_link", "Shoulder_Link", "EndEffector_Link"}},
          {"right", 7, {"base_link", "EndEffector_Link"}}};
}

template <typename Message>
std::vector<std::uint8_t> encode(const Message& msg) {
  std::vector<std::uint8_t> buf(static_cast<std::size_t>(msg.getEncodedSize()));
  EXPECT_EQ(msg.encode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
  return buf;
}

ikinqp::arm_state_t arm_state(const std::string& name, int dof, double base) {
  ikinqp::arm_state_t a;
  a.name = name;
  a.dof = dof;
  for (int j = 0; j < dof; ++j) {
    a.q.push_back(base + j);
    a.qd.push_back(-base - j);
    a.tau.push_back(0.0);
  }
  return a;
}

ikinqp::state_t state() {
  ikinqp::state_t s;
  s.utime = 123;
  s.step = 42;
  s.command_cycle = 41;
  // The sender's arm order differs from the daemon's: it is mapped by name.
  s.arms = {arm_state("right", 7, 20.0), arm_state("left", 7, 10.0)};
  s.num_arms = 2;
  s.num_contacts = 0;
  s.contact_steps = 0;
  s.holding = false;
  return s;
}

ikinqp::waypoint_t waypoint() {
  ikinqp::waypoint_t w;
  w.utime = 1;
  w.id = 7;
  w.arm = "right";
  w.position[0] = 0.5, w.position[1] = 0.1, w.position[2] = 0.4;
  w.orientation[0] = 1.0, w.orientation[1] = w.orientation[2] = w.orientation[3] = 0.0;
  w.duration = 2.0;
  w.mode = ikinqp::waypoint_t::REPLACE;
  return w;
}

ikinqp::obstacle_t obstacle() {
  ikinqp::obstacle_t o;
  o.utime = 1;
  o.id = 3;
  o.action = ikinqp::obstacle_t::ADD;
  o.shape = ikinqp::obstacle_t::SPHERE;
  o.position[0] = -0.25, o.position[1] = 0.2, o.position[2] = 0.5;
  o.orientation[0] = 1.0, o.orientation[1] = o.orientation[2] = o.orientation[3] = 0.0;
  for (double& v : o.velocity) v = 0.0;
  o.size[0] = 0.1, o.size[1] = o.size[2] = 0.0;
  return o;
}

TEST(Decoder, StateMappedByArmName) {
  Decoder d(two_arms());
  const auto buf = encode(state());
  StateInput s;
  Rejection why;
  ASSERT_TRUE(d.decode_state(buf.data(), static_cast<int>(buf.size()), s, why)) << why.view();
  EXPECT_EQ(s.step, 42);
  EXPECT_EQ(s.command_cycle, 41);
  EXPECT_EQ(s.q[0][0], 10.0);  // left
  EXPECT_EQ(s.q[1][6], 26.0);  // right
  EXPECT_EQ(s.qd[1][1], -21.0);
}

TEST(Decoder, TruncatedPacketsAreRefused) {
  Decoder d(two_arms());
  StateInput s;
  WaypointInput w;
  ObstacleInput o;
  Rejection why;
  const auto sb = encode(state());
  const auto wb = encode(waypoint());
  const auto ob = encode(obstacle());
  for (int cut : {0, 1, 8, 12, static_cast<int>(sb.size()) - 1}) {
    EXPECT_FALSE(d.decode_state(sb.data(), cut, s, why)) << cut;
    EXPECT_NE(why.view().find("does not decode"), std::string_view::npos);
  }
  EXPECT_FALSE(d.decode_waypoint(wb.data(), static_cast<int>(wb.size()) - 3, w, why));
  EXPECT_FALSE(d.decode_obstacle(ob.data(), static_cast<int>(ob.size()) / 2, o, why));
  // A good packet after the bad ones still decodes: nothing is left in a broken state.
  EXPECT_TRUE(d.decode_state(sb.data(), static_cast<int>(sb.size()), s, why));
}

TEST(Decoder, WrongFingerprintIsRefused) {
  Decoder d(two_arms());
  StateInput s;
  WaypointInput w;
  Rejection why;
  const auto wb = encode(waypoint());
  EXPECT_FALSE(d.decode_state(wb.data(), static_cast<int>(wb.size()), s, why));
  EXPECT_NE(why.view().find("STATE"), std::string_view::npos);
  auto corrupted = wb;
  corrupted[3] ^= 0x5a;  // inside the 8-byte fingerprint
  EXPECT_FALSE(d.decode_waypoint(corrupted.data(), static_cast<int>(corrupted.size()), w, why));
}

TEST(Decoder, StateArmsMustMatchTheScenario) {
  Decoder d(two_arms());
  StateInput s;
  Rejection why;
  auto m = state();
  m.arms[0].name = "middle";
  EXPECT_FALSE(d.check_state(m, s, why));
  EXPECT_NE(why.view().find("unknown arm 'middle'"), std::string_view::npos) << why.view();

  m = state();
  m.arms[1] = arm_state("left", 6, 0.0);
  EXPECT_FALSE(d.check_state(m, s, why));
  EXPECT_NE(why.view().find("6 joints, expected 7"), std::string_view::npos) << why.view();

  m = state();
  m.arms.pop_back();
  m.num_arms = 1;
  EXPECT_FALSE(d.check_state(m, s, why));
  EXPECT_NE(why.view().find("'left' missing"), std::string_view::npos) << why.view();

  m = state();
  m.arms[0].qd[3] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(d.check_state(m, s, why));
  EXPECT_NE(why.view().find("non-finite"), std::string_view::npos);
}

TEST(Decoder, WaypointChecks) {
  Decoder d(two_arms());
  WaypointInput w;
  Rejection why;
  ASSERT_TRUE(d.check_waypoint(waypoint(), w, why)) << why.view();
  EXPECT_EQ(w.arm, 1);
  EXPECT_EQ(w.id, 7);
  EXPECT_TRUE(w.replace);
  EXPECT_EQ(w.position[2], 0.4);

  auto m = waypoint();
  m.position[1] = std::nan("");
  EXPECT_FALSE(d.check_waypoint(m, w, why));
  EXPECT_NE(why.view().find("non-finite"), std::string_view::npos);
  m = waypoint();
  m.orientation[0] = 0.9;
  EXPECT_FALSE(d.check_waypoint(m, w, why));
  EXPECT_NE(why.view().find("unit quaternion"), std::string_view::npos);
  m = waypoint();
  m.duration = 0.0;
  EXPECT_FALSE(d.check_waypoint(m, w, why));
  m.duration = -1.0;
  EXPECT_FALSE(d.check_waypoint(m, w, why));
  EXPECT_NE(why.view().find("duration"), std::string_view::npos);
  m = waypoint();
  m.arm = "nobody";
  EXPECT_FALSE(d.check_waypoint(m, w, why));
  EXPECT_NE(why.view().find("unknown arm 'nobody'"), std::string_view::npos);
  m = waypoint();
  m.mode = 5;
  EXPECT_FALSE(d.check_waypoint(m, w, why));
  EXPECT_NE(why.view().find("mode"), std::string_view::npos);
}

TEST(Decoder, ObstacleChecks) {
  using O = ikinqp::obstacle_t;
  Decoder d(two_arms());
  ObstacleInput o;
  Rejection why;
  ASSERT_TRUE(d.check_obstacle(obstacle(), o, why)) << why.view();
  EXPECT_EQ(o.id, 3);
  EXPECT_EQ(o.size[0], 0.1);

  auto m = obstacle();
  m.shape = 9;
  EXPECT_FALSE(d.check_obstacle(m, o, why));
  EXPECT_NE(why.view().find("unknown shape"), std::string_view::npos);
  m = obstacle();
  m.action = 6;
  EXPECT_FALSE(d.check_obstacle(m, o, why));
  EXPECT_NE(why.view().find("unknown action"), std::string_view::npos);
  m = obstacle();
  m.size[0] = -0.1;
  EXPECT_FALSE(d.check_obstacle(m, o, why));
  EXPECT_NE(why.view().find("size[0]"), std::string_view::npos);
  m = obstacle();
  m.shape = O::BOX;
  m.size[1] = 0.1;  // size[2] stays 0
  EXPECT_FALSE(d.check_obstacle(m, o, why));
  m = obstacle();
  m.shape = O::CAPSULE;  // zero half length: allowed
  EXPECT_TRUE(d.check_obstacle(m, o, why)) << why.view();
  m = obstacle();
  m.velocity[2] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(d.check_obstacle(m, o, why));

  m = obstacle();
  m.action = O::ATTACH;
  m.arm = "left";
  m.link = "Shoulder_Link";
  ASSERT_TRUE(d.check_obstacle(m, o, why)) << why.view();
  EXPECT_EQ(o.arm, 0);
  EXPECT_EQ(o.link, 1);
  m.link = "Elbow";
  EXPECT_FALSE(d.check_obstacle(m, o, why));
  EXPECT_NE(why.view().find("unknown link"), std::string_view::npos);
  m.arm = "up";
  EXPECT_FALSE(d.check_obstacle(m, o, why));

  m = obstacle();
  m.action = O::CLEAR;
  m.id = -1;  // CLEAR needs no id
  EXPECT_TRUE(d.check_obstacle(m, o, why));
  m.action = O::REMOVE;
  EXPECT_FALSE(d.check_obstacle(m, o, why));
}

TEST(Decoder, RefusesMoreArmsOrJointsThanItHolds) {
  EXPECT_THROW(Decoder(std::vector<ArmInfo>(kMaxArms + 1, ArmInfo{"a", 7, {}})),
               std::invalid_argument);
  EXPECT_THROW(Decoder({{"a", kMaxArmDof + 1, {}}}), std::invalid_argument);
}

TEST(Rejection, TruncatesLongReasons) {
  Rejection r;
  set_reason(r, "%s", std::string(1000, 'x').c_str());
  EXPECT_EQ(r.view().size(), kReasonSize - 1);
}

// The receive path end to end (without the thread): good inputs reach the rings, bad ones are
// counted with their reason, and the lockstep semaphore fires once per accepted STATE.
TEST(LcmIo, ReceivePathSortsGoodFromBad) {
  LcmIo io("memq://", config::LcmConfig{}, two_arms());
  const auto sb = encode(state());
  const auto wb = encode(waypoint());
  auto nan = waypoint();
  nan.position[0] = std::nan("");
  const auto nb = encode(nan);
  io.on_packet(LcmIo::Channel::kState, sb.data(), static_cast<int>(sb.size()));
  io.on_packet(LcmIo::Channel::kWaypoint, wb.data(), static_cast<int>(wb.size()));
  io.on_packet(LcmIo::Channel::kWaypoint, nb.data(), static_cast<int>(nb.size()));
  io.on_packet(LcmIo::Channel::kState, sb.data(), 10);
  io.on_packet(LcmIo::Channel::kObstacle, wb.data(), static_cast<int>(wb.size()));

  EXPECT_TRUE(io.wait_state(0.0));
  EXPECT_FALSE(io.wait_state(0.01));
  StateInput s;
  WaypointInput w;
  ObstacleInput o;
  EXPECT_TRUE(io.pop_state(s));
  EXPECT_FALSE(io.pop_state(s));
  EXPECT_TRUE(io.pop_waypoint(w));
  EXPECT_FALSE(io.pop_waypoint(w));
  EXPECT_FALSE(io.pop_obstacle(o));
  Rejection r;
  std::vector<std::string> reasons;
  while (io.pop_rejection(r)) reasons.emplace_back(r.view());
  ASSERT_EQ(reasons.size(), 3u);
  EXPECT_NE(reasons[0].find("WAYPOINT 7: non-finite"), std::string::npos) << reasons[0];
  EXPECT_NE(reasons[1].find("STATE: does not decode"), std::string::npos) << reasons[1];
  EXPECT_NE(reasons[2].find("OBSTACLE: does not decode"), std::string::npos) << reasons[2];
  EXPECT_EQ(io.rejections_lost(), 0);
}

TEST(LcmIo, FullRingsCountEveryRejection) {
  LcmIo io("memq://", config::LcmConfig{}, two_arms());
  const auto wb = encode(waypoint());
  auto bad = waypoint();
  bad.arm = "x";
  const auto bb = encode(bad);
  for (int i = 0; i < 300; ++i) {
    io.on_packet(LcmIo::Channel::kWaypoint, wb.data(), static_cast<int>(wb.size()));
  }
  // 256 queued, 44 refused as "queue full"; the rejection ring holds 64 reasons.
  for (int i = 0; i < 30; ++i) {
    io.on_packet(LcmIo::Channel::kWaypoint, bb.data(), static_cast<int>(bb.size()));
  }
  int reasons = 0;
  Rejection r;
  while (io.pop_rejection(r)) ++reasons;
  EXPECT_EQ(reasons + io.rejections_lost(), 44 + 30);
}

}  // namespace
}  // namespace ikinqp::daemon
