// The Decoder (decoder.cc) and its checks (checks.cc): each message type decoded from its bytes
// through the whole path (scan, lcm-gen, check) against the ranges of rules.h, at both sides of
// every boundary; every refusal code a decoder can give is reached, with its name.
#include "ikinqp_protocol/decoder.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <functional>
#include <set>
#include <stdexcept>

#include "allocation_counter.h"
#include "ikinqp_common/scenario.h"
#include "ikinqp_protocol/rules.h"
#include "protocol_test_util.h"

namespace ikinqp::protocol {
namespace {

using namespace testing;  // NOLINT(google-build-using-namespace)

constexpr double kEps = 1e-9;  // beyond rounding of every bound here, far inside the tolerances

// Each decodes `m` from its bytes with a fresh path through `d` and returns the refusal code
// (kNone when accepted); the input goes to `out`.
Refusal decode(Decoder& d, const ikinqp::state_t& m, StateInput& out) {
  const Bytes b = encode(m);
  Rejection why;
  return d.decode_state(b.data(), size_of(b), out, why) ? Refusal::kNone : why.code;
}
Refusal decode(Decoder& d, const ikinqp::command_t& m, CommandInput& out) {
  const Bytes b = encode(m);
  Rejection why;
  return d.decode_command(b.data(), size_of(b), out, why) ? Refusal::kNone : why.code;
}
Refusal decode(Decoder& d, const ikinqp::waypoint_t& m, WaypointInput& out) {
  const Bytes b = encode(m);
  Rejection why;
  return d.decode_waypoint(b.data(), size_of(b), out, why) ? Refusal::kNone : why.code;
}
Refusal decode(Decoder& d, const ikinqp::obstacle_t& m, ObstacleInput& out) {
  const Bytes b = encode(m);
  Rejection why;
  return d.decode_obstacle(b.data(), size_of(b), out, why) ? Refusal::kNone : why.code;
}
template <typename Message>
Refusal decode(Decoder& d, const Message& m) {
  if constexpr (std::is_same_v<Message, ikinqp::state_t>) {
    StateInput out;
    return decode(d, m, out);
  } else if constexpr (std::is_same_v<Message, ikinqp::command_t>) {
    CommandInput out;
    return decode(d, m, out);
  } else if constexpr (std::is_same_v<Message, ikinqp::waypoint_t>) {
    WaypointInput out;
    return decode(d, m, out);
  } else {
    ObstacleInput out;
    return decode(d, m, out);
  }
}

class DecoderTest : public ::testing::Test {
 protected:
  Decoder d{toy_arms()};
  const std::vector<ArmInfo> arms = toy_arms();
};

// --- Set-up ----------------------------------------------------------------------------------

TEST(ArmInfos, ComeFromEachArmsUrdfChain) {
  const config::Scenario sc =
      config::load_scenario(std::string(IKINQP_SOURCE_DIR) + "/config/scenario3_two_arms.yaml");
  const std::vector<ArmInfo> infos = arm_infos(sc);
  ASSERT_EQ(infos.size(), 2u);
  EXPECT_EQ(infos[0].name, "left");
  EXPECT_EQ(infos[1].name, "right");
  for (const ArmInfo& a : infos) {
    EXPECT_EQ(a.dof, 7);
    ASSERT_EQ(a.q_min.size(), 7u);
    ASSERT_EQ(a.v_max.size(), 7u);
    // gen3.urdf: Actuator1 continuous, Actuator2 revolute +-2.41, both 1.3963 rad/s.
    EXPECT_EQ(a.q_min[0], -kInf);
    EXPECT_EQ(a.q_max[0], kInf);
    EXPECT_DOUBLE_EQ(a.q_min[1], -2.41);
    EXPECT_DOUBLE_EQ(a.q_max[1], 2.41);
    EXPECT_DOUBLE_EQ(a.v_max[0], 1.3963);
    EXPECT_DOUBLE_EQ(a.v_max[6], 1.2218);
    for (const char* link : {"base_link", "Shoulder_Link", "Bracelet_Link"}) {
      EXPECT_NE(std::find(a.links.begin(), a.links.end(), link), a.links.end()) << link;
    }
  }
}

TEST(ArmInfos, ABrokenChainNamesTheArm) {
  config::Scenario sc =
      config::load_scenario(std::string(IKINQP_SOURCE_DIR) + "/config/scenario3_two_arms.yaml");
  sc.arms[1].tip_link = "no_such_link";
  try {
    arm_infos(sc);
    FAIL() << "no ConfigError";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("'right'"), std::string::npos) << e.what();
  }
}

TEST(DecoderSetup, RefusesMoreArmsOrJointsThanTheFixedInputsHold) {
  std::vector<ArmInfo> many(kMaxArms + 1, toy_arms()[0]);
  EXPECT_THROW(Decoder{many}, std::invalid_argument);
  many.resize(kMaxArms);
  EXPECT_NO_THROW(Decoder{many});
  ArmInfo big = toy_arms()[0];
  big.dof = kMaxArmDof + 1;
  EXPECT_THROW(Decoder{{big}}, std::invalid_argument);
}

TEST_F(DecoderTest, ArmIndexByName) {
  EXPECT_EQ(d.arm_index("left"), 0);
  EXPECT_EQ(d.arm_index("right"), 1);
  EXPECT_EQ(d.arm_index("Left"), -1);
  EXPECT_EQ(d.arm_index(""), -1);
}

// --- STATE -----------------------------------------------------------------------------------

TEST_F(DecoderTest, StateArmsAreMappedByNameIntoScenarioOrder) {
  StateInput s;
  ASSERT_EQ(decode(d, valid_state(arms), s), Refusal::kNone);
  EXPECT_EQ(s.utime, 1000);
  EXPECT_EQ(s.sender, 77);
  EXPECT_EQ(s.step, 5);
  EXPECT_EQ(s.command_cycle, 4);
  EXPECT_EQ(s.q[0][1], 0.2);      // left, joint 1
  EXPECT_EQ(s.q[1][2], 0.1 * 3);  // right, joint 2
  EXPECT_EQ(s.qd[1][0], -0.05);   // right, joint 0
}

TEST_F(DecoderTest, StateArmsUnknownTwiceOrWithTheWrongJointCount) {
  ikinqp::state_t m = valid_state(arms);
  m.arms[0].name = "middle";
  EXPECT_EQ(decode(d, m), Refusal::kUnknownArm);
  m = valid_state(arms);
  m.arms[0] = m.arms[1];
  EXPECT_EQ(decode(d, m), Refusal::kArmCount);
  m = valid_state(arms);
  m.arms[0].dof = 2;  // "right" has 3
  m.arms[0].q.pop_back(), m.arms[0].qd.pop_back(), m.arms[0].tau.pop_back();
  EXPECT_EQ(decode(d, m), Refusal::kWrongDof);
}

TEST_F(DecoderTest, StateMissingAnArmIsAnArmCountRefusal) {
  ikinqp::state_t m = valid_state(arms);
  m.arms.pop_back();
  m.num_arms = 1;
  StateInput s;
  Rejection why;
  EXPECT_FALSE(d.check_state(m, s, why));
  EXPECT_EQ(why.code, Refusal::kArmCount) << why.view();
  // The same well-formed packet from the wire: one arm missing, not a packet too large.
  EXPECT_EQ(decode(d, m), Refusal::kArmCount);
  m.arms.clear();
  m.num_arms = 0;
  EXPECT_EQ(decode(d, m), Refusal::kArmCount);
}

TEST_F(DecoderTest, StateNonFiniteJointValues) {
  for (double bad : {kNaN, kInf, -kInf}) {
    for (int field = 0; field < 3; ++field) {
      ikinqp::state_t m = valid_state(arms);
      std::vector<double>& v = field == 0 ? m.arms[1].q : field == 1 ? m.arms[1].qd : m.arms[1].tau;
      v[1] = bad;
      EXPECT_EQ(decode(d, m), Refusal::kNonFinite) << "field " << field << " = " << bad;
    }
  }
}

// m.arms[0] is "right" (toy_arms()[1]); m.arms[1] is "left".
TEST_F(DecoderTest, StateJointsWithinTheirLimitsPlusTheMargin) {
  const ArmInfo& right = arms[1];
  for (int j = 0; j < right.dof; ++j) {
    const double hi = right.q_max[j] + kStateLimitMargin;
    const double lo = right.q_min[j] - kStateLimitMargin;
    for (const auto& [q, want] : {std::pair{hi, Refusal::kNone},
                                  {hi - kEps, Refusal::kNone},
                                  {hi + kEps, Refusal::kOutOfRange},
                                  {lo, Refusal::kNone},
                                  {lo + kEps, Refusal::kNone},
                                  {lo - kEps, Refusal::kOutOfRange}}) {
      ikinqp::state_t m = valid_state(arms);
      m.arms[0].q[j] = q;
      EXPECT_EQ(decode(d, m), want) << "joint " << j << " q " << q;
    }
  }
  // Joint 1 of "left" is continuous: any finite position.
  ikinqp::state_t m = valid_state(arms);
  m.arms[1].q[1] = -1e300;
  EXPECT_EQ(decode(d, m), Refusal::kNone);
}

TEST_F(DecoderTest, StateSpeedsWithinTheFactorOfTheirLimits) {
  const ArmInfo& right = arms[1];
  for (int j = 0; j < right.dof; ++j) {
    const double top = kStateSpeedFactor * right.v_max[j];
    for (const auto& [qd, want] : {std::pair{top, Refusal::kNone},
                                   {-top, Refusal::kNone},
                                   {top + kEps, Refusal::kOutOfRange},
                                   {-top - kEps, Refusal::kOutOfRange}}) {
      ikinqp::state_t m = valid_state(arms);
      m.arms[0].qd[j] = qd;
      EXPECT_EQ(decode(d, m), want) << "joint " << j << " qd " << qd;
    }
  }
  ikinqp::state_t m = valid_state(arms);
  m.arms[1].qd[1] = 1e300;  // no speed limit
  EXPECT_EQ(decode(d, m), Refusal::kNone);
}

TEST_F(DecoderTest, StateTorquesUpToTheBound) {
  for (const auto& [tau, want] : {std::pair{kMaxTorque, Refusal::kNone},
                                  {-kMaxTorque, Refusal::kNone},
                                  {kMaxTorque + kEps, Refusal::kOutOfRange},
                                  {-kMaxTorque - kEps, Refusal::kOutOfRange}}) {
    ikinqp::state_t m = valid_state(arms);
    m.arms[1].tau[0] = tau;
    EXPECT_EQ(decode(d, m), want) << tau;
  }
}

TEST_F(DecoderTest, StateContactsWithinTheirBounds) {
  const double r = kWorkspaceRadius;
  for (const auto& [dist, x, want] : {std::tuple{kMaxContactDistance, r, Refusal::kNone},
                                      {-kMaxContactDistance, -r, Refusal::kNone},
                                      {kMaxContactDistance + kEps, 0.0, Refusal::kOutOfRange},
                                      {-kMaxContactDistance - kEps, 0.0, Refusal::kOutOfRange},
                                      {0.0, r + kEps, Refusal::kOutOfRange},
                                      {0.0, 1e308, Refusal::kOutOfRange}}) {
    ikinqp::state_t m = valid_state(arms, 2);
    m.contacts[1].distance = dist;
    m.contacts[1].position[0] = x;
    m.contacts[1].position[1] = m.contacts[1].position[2] = 0.0;
    EXPECT_EQ(decode(d, m), want) << "distance " << dist << " x " << x;
  }
}

TEST_F(DecoderTest, StateContactsWithNaNOrInfAreNonFinite) {
  for (double bad : {kNaN, kInf, -kInf}) {
    ikinqp::state_t m = valid_state(arms, 2);
    m.contacts[1].distance = bad;
    EXPECT_EQ(decode(d, m), Refusal::kNonFinite) << "distance " << bad;
    m = valid_state(arms, 2);
    m.contacts[0].position[2] = bad;
    EXPECT_EQ(decode(d, m), Refusal::kNonFinite) << "position " << bad;
  }
}

// --- COMMAND ---------------------------------------------------------------------------------

TEST_F(DecoderTest, CommandArmsAreMappedByName) {
  ikinqp::command_t m = valid_command(arms);
  std::swap(m.arms[0], m.arms[1]);
  m.arms[0].q_ref = {0.5, 0.4, 0.3};  // right
  CommandInput c;
  ASSERT_EQ(decode(d, m, c), Refusal::kNone);
  EXPECT_EQ(c.q_ref[1][2], 0.3);
  EXPECT_EQ(c.q_ref[0][1], 0.2);
  EXPECT_EQ(c.qdd_ref[0][0], 3.0);
  EXPECT_EQ(c.cycle, 9);
  EXPECT_EQ(c.state_step, 5);
  m.arms[1].name = "nobody";
  EXPECT_EQ(decode(d, m), Refusal::kUnknownArm);
  m.arms[1] = m.arms[0];
  EXPECT_EQ(decode(d, m), Refusal::kArmCount);
  m = valid_command(arms);
  m.arms[1].dof = 2;
  EXPECT_EQ(decode(d, m), Refusal::kWrongDof);
}

TEST_F(DecoderTest, CommandNonFinite) {
  for (double bad : {kNaN, kInf, -kInf}) {
    for (int field = 0; field < 3; ++field) {
      ikinqp::command_t m = valid_command(arms);
      auto& a = m.arms[1];
      (field == 0 ? a.q_ref : field == 1 ? a.qd_ref : a.qdd_ref)[2] = bad;
      EXPECT_EQ(decode(d, m), Refusal::kNonFinite) << "field " << field << " = " << bad;
    }
  }
}

TEST_F(DecoderTest, CommandBeyondTheJointLimitsByMoreThanRounding) {
  const double tol = kCommandLimitTolerance;
  const ArmInfo& right = arms[1];
  for (int j = 0; j < right.dof; ++j) {
    const double hi = right.q_max[j];
    const double lo = right.q_min[j];
    for (const auto& [q, want] : {std::pair{hi, Refusal::kNone},
                                  {hi + tol - kEps, Refusal::kNone},
                                  {hi + tol + kEps, Refusal::kJointLimit},
                                  {lo, Refusal::kNone},
                                  {lo - tol + kEps, Refusal::kNone},
                                  {lo - tol - kEps, Refusal::kJointLimit},
                                  {hi + 1.0, Refusal::kJointLimit}}) {
      ikinqp::command_t m = valid_command(arms);
      m.arms[1].q_ref[j] = q;
      EXPECT_EQ(decode(d, m), want) << "joint " << j << " q_ref " << q;
    }
  }
  ikinqp::command_t m = valid_command(arms);
  m.arms[0].q_ref[1] = 1e300;  // left joint 1: continuous
  EXPECT_EQ(decode(d, m), Refusal::kNone);
}

TEST_F(DecoderTest, CommandBeyondTheVelocityLimitsByMoreThanRounding) {
  const double tol = kCommandLimitTolerance;
  const ArmInfo& right = arms[1];
  for (int j = 0; j < right.dof; ++j) {
    const double v = right.v_max[j];
    const double edge = v * (1.0 + tol) + tol;  // relative and absolute rounding allowed
    for (const auto& [qd, want] : {std::pair{v, Refusal::kNone},
                                   {-v, Refusal::kNone},
                                   {edge - kEps, Refusal::kNone},
                                   {-edge + kEps, Refusal::kNone},
                                   {edge + kEps, Refusal::kVelocityLimit},
                                   {-edge - kEps, Refusal::kVelocityLimit},
                                   {2 * v, Refusal::kVelocityLimit}}) {
      ikinqp::command_t m = valid_command(arms);
      m.arms[1].qd_ref[j] = qd;
      EXPECT_EQ(decode(d, m), want) << "joint " << j << " qd_ref " << qd;
    }
  }
  ikinqp::command_t m = valid_command(arms);
  m.arms[0].qd_ref[1] = 1e300;  // left joint 1: no velocity limit
  EXPECT_EQ(decode(d, m), Refusal::kNone);
}

TEST_F(DecoderTest, CommandAccelerationUpToTheBound) {
  const double a = kMaxCommandAcceleration;
  for (const auto& [qdd, want] : {std::pair{a, Refusal::kNone},
                                  {-a, Refusal::kNone},
                                  {a + kEps, Refusal::kOutOfRange},
                                  {-a - kEps, Refusal::kOutOfRange}}) {
    ikinqp::command_t m = valid_command(arms);
    m.arms[0].qdd_ref[0] = qdd;
    EXPECT_EQ(decode(d, m), want) << qdd;
  }
}

// --- WAYPOINT --------------------------------------------------------------------------------

// (w, x, y, z) of unit quaternion (0.5, 0.5, -0.5, 0.5) scaled by s.
void scale_quaternion(double q[4], double s) {
  const double unit[4] = {0.5, 0.5, -0.5, 0.5};
  for (int i = 0; i < 4; ++i) q[i] = s * unit[i];
}

TEST_F(DecoderTest, WaypointDecodes) {
  ikinqp::waypoint_t m = valid_waypoint();
  m.mode = ikinqp::waypoint_t::REPLACE;
  WaypointInput w;
  ASSERT_EQ(decode(d, m, w), Refusal::kNone);
  EXPECT_EQ(w.arm, 1);
  EXPECT_EQ(w.waypoint.position, Eigen::Vector3d(0.5, -0.1, 0.4));
  EXPECT_EQ(w.waypoint.duration, 2.0);
  EXPECT_EQ(w.waypoint.id, 12);
  EXPECT_TRUE(w.waypoint.replace);
  m.mode = ikinqp::waypoint_t::APPEND;
  ASSERT_EQ(decode(d, m, w), Refusal::kNone);
  EXPECT_FALSE(w.waypoint.replace);
}

TEST_F(DecoderTest, WaypointRefusals) {
  const auto with = [&](const std::function<void(ikinqp::waypoint_t&)>& edit) {
    ikinqp::waypoint_t m = valid_waypoint();
    edit(m);
    return decode(d, m);
  };
  EXPECT_EQ(with([](auto& m) { m.arm = "nobody"; }), Refusal::kUnknownArm);
  EXPECT_EQ(with([](auto& m) { m.arm = ""; }), Refusal::kUnknownArm);
  for (double bad : {kNaN, kInf, -kInf}) {
    EXPECT_EQ(with([&](auto& m) { m.position[2] = bad; }), Refusal::kNonFinite) << bad;
    EXPECT_EQ(with([&](auto& m) { m.orientation[3] = bad; }), Refusal::kNonFinite) << bad;
    EXPECT_EQ(with([&](auto& m) { m.duration = bad; }), Refusal::kNonFinite) << bad;
  }
  EXPECT_EQ(with([](auto& m) { m.position[0] = 1e308; }), Refusal::kOutOfRange);
  EXPECT_EQ(with([](auto& m) { m.orientation[0] = 1e308; }), Refusal::kNonUnitQuaternion);
  EXPECT_EQ(with([](auto& m) { scale_quaternion(m.orientation, 0.0); }),
            Refusal::kNonUnitQuaternion);
  for (double t : {0.0, -0.0, -1.0, -1e-300, kMaxWaypointDuration + kEps, 1e308}) {
    EXPECT_EQ(with([&](auto& m) { m.duration = t; }), Refusal::kBadDuration) << t;
  }
  for (double t : {1e-300, 1e-3, kMaxWaypointDuration - kEps, kMaxWaypointDuration}) {
    EXPECT_EQ(with([&](auto& m) { m.duration = t; }), Refusal::kNone) << t;
  }
  for (int mode : {2, -1, 127, -128}) {
    EXPECT_EQ(with([&](auto& m) { m.mode = static_cast<std::int8_t>(mode); }),
              Refusal::kUnknownEnum)
        << mode;
  }
}

// Positions at the workspace radius in several directions: on it accepted, beyond refused.
TEST_F(DecoderTest, WaypointPositionUpToTheWorkspaceRadius) {
  const Eigen::Vector3d dirs[] = {Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitZ(),
                                  Eigen::Vector3d(1, -2, 2) / 3.0};
  for (const Eigen::Vector3d& u : dirs) {
    for (const auto& [r, want] : {std::pair{kWorkspaceRadius - kEps, Refusal::kNone},
                                  {kWorkspaceRadius + kEps, Refusal::kOutOfRange}}) {
      ikinqp::waypoint_t m = valid_waypoint();
      for (int i = 0; i < 3; ++i) m.position[i] = r * u[i];
      EXPECT_EQ(decode(d, m), want) << u.transpose() << " r " << r;
    }
  }
  ikinqp::waypoint_t m = valid_waypoint();
  m.position[0] = kWorkspaceRadius, m.position[1] = m.position[2] = 0.0;
  EXPECT_EQ(decode(d, m), Refusal::kNone);
}

TEST_F(DecoderTest, WaypointQuaternionWithinTheToleranceIsNormalised) {
  const double tol = kUnitQuaternionTolerance;
  for (const auto& [s, want] : {std::pair{1.0 + tol - kEps, Refusal::kNone},
                                {1.0 - tol + kEps, Refusal::kNone},
                                {1.0 + tol + kEps, Refusal::kNonUnitQuaternion},
                                {1.0 - tol - kEps, Refusal::kNonUnitQuaternion},
                                {-1.0, Refusal::kNone}}) {
    ikinqp::waypoint_t m = valid_waypoint();
    scale_quaternion(m.orientation, s);
    WaypointInput w;
    ASSERT_EQ(decode(d, m, w), want) << "scale " << s;
    if (want != Refusal::kNone) continue;
    const Eigen::Quaterniond& q = w.waypoint.orientation;
    EXPECT_NEAR(q.norm(), 1.0, 1e-15) << s;
    const double sign = s < 0 ? -1.0 : 1.0;
    EXPECT_NEAR(q.w(), sign * 0.5, 1e-15);
    EXPECT_NEAR(q.x(), sign * 0.5, 1e-15);
    EXPECT_NEAR(q.y(), sign * -0.5, 1e-15);
    EXPECT_NEAR(q.z(), sign * 0.5, 1e-15);
  }
}

// --- OBSTACLE --------------------------------------------------------------------------------

ikinqp::obstacle_t obstacle(std::int8_t action, std::int8_t shape = ikinqp::obstacle_t::SPHERE) {
  ikinqp::obstacle_t o = valid_obstacle();
  o.action = action;
  o.shape = shape;
  return o;
}

TEST_F(DecoderTest, ObstacleShapesAreBuiltInTheirOwnFrame) {
  using O = ikinqp::obstacle_t;
  ObstacleInput in;
  ikinqp::obstacle_t m = obstacle(O::ADD, O::SPHERE);
  m.size[1] = m.size[2] = kNaN;  // unused by a sphere
  ASSERT_EQ(decode(d, m, in), Refusal::kNone);
  EXPECT_EQ(in.action, ObstacleAction::kAdd);
  EXPECT_EQ(in.shape.type, ShapeType::kSphere);
  EXPECT_EQ(in.shape.radius, 0.1);
  EXPECT_TRUE(in.shape.pose.isApprox(Eigen::Isometry3d::Identity(), 0.0));
  EXPECT_EQ(in.id, 3);
  EXPECT_EQ(in.utime, 4000);
  EXPECT_EQ(in.pose.translation(), Eigen::Vector3d(-0.25, 0.2, 0.5));
  EXPECT_EQ(in.velocity, Eigen::Vector3d(0.1, 0.0, 0.0));

  m = obstacle(O::ADD, O::CAPSULE);
  m.size[2] = kNaN;
  ASSERT_EQ(decode(d, m, in), Refusal::kNone);
  EXPECT_EQ(in.shape.type, ShapeType::kCapsule);
  EXPECT_EQ(in.shape.radius, 0.1);
  EXPECT_DOUBLE_EQ(in.shape.half_length, 0.2);
  // The segment lies along the local z axis about the origin.
  const Eigen::Vector3d tip = in.shape.pose * Eigen::Vector3d(0, 0, in.shape.half_length);
  EXPECT_TRUE(tip.isApprox(Eigen::Vector3d(0, 0, 0.2), 1e-15)) << tip.transpose();
  EXPECT_LT(in.shape.pose.translation().norm(), 1e-15);

  m = obstacle(O::ADD, O::BOX);
  ASSERT_EQ(decode(d, m, in), Refusal::kNone);
  EXPECT_EQ(in.shape.type, ShapeType::kBox);
  EXPECT_EQ(in.shape.half_extents, Eigen::Vector3d(0.1, 0.2, 0.3));

  m = obstacle(O::ADD, O::CYLINDER);
  ASSERT_EQ(decode(d, m, in), Refusal::kNone);
  EXPECT_EQ(in.shape.type, ShapeType::kCylinder);
  EXPECT_EQ(in.shape.radius, 0.1);
  EXPECT_EQ(in.shape.half_length, 0.2);
}

TEST_F(DecoderTest, ObstacleSizesWithinZeroAndTheMaximum) {
  using O = ikinqp::obstacle_t;
  const double big = kMaxObstacleSize;
  struct Case {
    std::int8_t shape;
    int used;  // sizes the shape uses
  };
  for (const Case c : {Case{O::SPHERE, 1}, {O::CAPSULE, 2}, {O::BOX, 3}, {O::CYLINDER, 2}}) {
    for (int i = 0; i < c.used; ++i) {
      const bool zero_ok = c.shape == O::CAPSULE && i == 1;  // a capsule of no length: a sphere
      for (const auto& [s, want] : {std::pair{big, Refusal::kNone},
                                    {big - kEps, Refusal::kNone},
                                    {big + kEps, Refusal::kOutOfRange},
                                    {1e308, Refusal::kOutOfRange},
                                    {1e-300, Refusal::kNone},
                                    {0.0, zero_ok ? Refusal::kNone : Refusal::kBadSize},
                                    {-0.0, zero_ok ? Refusal::kNone : Refusal::kBadSize},
                                    {-1e-300, Refusal::kBadSize},
                                    {-1.0, Refusal::kBadSize},
                                    {kNaN, Refusal::kNonFinite},
                                    {kInf, Refusal::kNonFinite},
                                    {-kInf, Refusal::kNonFinite}}) {
        ikinqp::obstacle_t m = obstacle(O::ADD, c.shape);
        m.size[i] = s;
        EXPECT_EQ(decode(d, m), want) << "shape " << int{c.shape} << " size[" << i << "] " << s;
      }
    }
  }
}

TEST_F(DecoderTest, ObstaclePoseAndSpeedWithinTheirBounds) {
  using O = ikinqp::obstacle_t;
  for (std::int8_t action : {O::ADD, O::MOVE}) {
    const auto with = [&](const std::function<void(ikinqp::obstacle_t&)>& edit) {
      ikinqp::obstacle_t m = obstacle(action);
      edit(m);
      return decode(d, m);
    };
    const double r = kWorkspaceRadius;
    const double v = kMaxObstacleSpeed;
    const auto at = [](double x, double y, double z) {
      return
          [=](ikinqp::obstacle_t& m) { m.position[0] = x, m.position[1] = y, m.position[2] = z; };
    };
    const auto moving = [](double x, double y, double z) {
      return
          [=](ikinqp::obstacle_t& m) { m.velocity[0] = x, m.velocity[1] = y, m.velocity[2] = z; };
    };
    EXPECT_EQ(with(at(r, 0, 0)), Refusal::kNone);
    EXPECT_EQ(with(at(0, 0, -r + kEps)), Refusal::kNone);
    EXPECT_EQ(with(at(0, r + kEps, 0)), Refusal::kOutOfRange);
    EXPECT_EQ(with(at(0.6 * r, 0.8 * r + kEps, 0)), Refusal::kOutOfRange);
    EXPECT_EQ(with(at(1e308, 1e308, 0)), Refusal::kOutOfRange);
    EXPECT_EQ(with(moving(0, 0, v)), Refusal::kNone);
    EXPECT_EQ(with(moving(-v + kEps, 0, 0)), Refusal::kNone);
    EXPECT_EQ(with(moving(0, -v - kEps, 0)), Refusal::kOutOfRange);
    EXPECT_EQ(with(moving(0.6 * v, 0, 0.8 * v + kEps)), Refusal::kOutOfRange);
    for (double bad : {kNaN, kInf}) {
      EXPECT_EQ(with(at(0, bad, 0)), Refusal::kNonFinite);
      EXPECT_EQ(with(moving(bad, 0, 0)), Refusal::kNonFinite);
      EXPECT_EQ(with([&](auto& m) { m.orientation[1] = bad; }), Refusal::kNonFinite);
    }
  }
}

TEST_F(DecoderTest, ObstacleQuaternionWithinTheToleranceIsNormalised) {
  using O = ikinqp::obstacle_t;
  const double tol = kUnitQuaternionTolerance;
  for (std::int8_t action : {O::ADD, O::MOVE}) {
    for (const auto& [s, want] : {std::pair{1.0 + tol - kEps, Refusal::kNone},
                                  {1.0 - tol + kEps, Refusal::kNone},
                                  {1.0 + tol + kEps, Refusal::kNonUnitQuaternion},
                                  {1.0 - tol - kEps, Refusal::kNonUnitQuaternion}}) {
      ikinqp::obstacle_t m = obstacle(action);
      scale_quaternion(m.orientation, s);
      ObstacleInput in;
      ASSERT_EQ(decode(d, m, in), want) << "scale " << s;
      if (want != Refusal::kNone) continue;
      const Eigen::Matrix3d r = in.pose.linear();
      EXPECT_LT((r * r.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-15) << s;
      EXPECT_NEAR(r.determinant(), 1.0, 1e-15);
      const Eigen::Matrix3d want_r = Eigen::Quaterniond(0.5, 0.5, -0.5, 0.5).toRotationMatrix();
      EXPECT_LT((r - want_r).norm(), 1e-15) << s;
    }
  }
}

TEST_F(DecoderTest, ObstacleActionsIdsAndAttachTargets) {
  using O = ikinqp::obstacle_t;
  ObstacleInput in;
  for (int a : {7, -1, 127, -128}) {
    EXPECT_EQ(decode(d, obstacle(static_cast<std::int8_t>(a))), Refusal::kUnknownEnum) << a;
  }
  for (int s : {4, -1, 127}) {
    EXPECT_EQ(decode(d, obstacle(O::ADD, static_cast<std::int8_t>(s))), Refusal::kUnknownEnum) << s;
  }
  // Only ADD reads the shape.
  EXPECT_EQ(decode(d, obstacle(O::MOVE, 99)), Refusal::kNone);
  for (std::int8_t a : {O::ADD, O::MOVE, O::REMOVE, O::ATTACH, O::DETACH}) {
    ikinqp::obstacle_t m = obstacle(a);
    m.id = -1;
    EXPECT_EQ(decode(d, m), Refusal::kUnknownId) << int{a};
  }
  ikinqp::obstacle_t clear = obstacle(O::CLEAR);
  clear.id = -7;
  EXPECT_EQ(decode(d, clear, in), Refusal::kNone);
  EXPECT_EQ(in.action, ObstacleAction::kClear);
  // REMOVE, DETACH, CLEAR and ATTACH do not read the pose: garbage there is fine.
  for (std::int8_t a : {O::REMOVE, O::ATTACH, O::DETACH, O::CLEAR}) {
    ikinqp::obstacle_t m = obstacle(a);
    m.position[0] = kNaN, m.orientation[0] = 7.0, m.velocity[2] = 1e308, m.size[0] = -1.0;
    EXPECT_EQ(decode(d, m), Refusal::kNone) << int{a};
  }
  ikinqp::obstacle_t m = obstacle(O::ATTACH);
  m.arm = "right", m.link = "hand";
  ASSERT_EQ(decode(d, m, in), Refusal::kNone);
  EXPECT_EQ(in.action, ObstacleAction::kAttach);
  EXPECT_EQ(in.arm, 1);
  EXPECT_EQ(in.link, 2);
  m.arm = "nobody";
  EXPECT_EQ(decode(d, m), Refusal::kUnknownArm);
  m.arm = "right", m.link = "upper";  // a link of "left"
  EXPECT_EQ(decode(d, m), Refusal::kUnknownLink);
  m.link = "";
  EXPECT_EQ(decode(d, m), Refusal::kUnknownLink);
}

TEST_F(DecoderTest, ObstacleInputIsResetByEveryCheck) {
  using O = ikinqp::obstacle_t;
  ObstacleInput in;
  ikinqp::obstacle_t m = obstacle(O::ATTACH);
  m.arm = "right", m.link = "hand";
  ASSERT_EQ(decode(d, m, in), Refusal::kNone);
  ASSERT_EQ(decode(d, obstacle(O::REMOVE), in), Refusal::kNone);
  EXPECT_EQ(in.arm, -1);
  EXPECT_EQ(in.link, -1);
  EXPECT_TRUE(in.pose.isApprox(Eigen::Isometry3d::Identity(), 0.0));
}

// --- Every code ------------------------------------------------------------------------------

// Codes only a receiver gives, from its own state (queues, pools, the STATE sender it follows).
const std::set<Refusal> kReceiverCodes = {Refusal::kFull, Refusal::kOtherSender,
                                          Refusal::kAttachment};

TEST_F(DecoderTest, EveryRefusalCodeIsReachedByADecoderOrGivenByAReceiver) {
  using O = ikinqp::obstacle_t;
  const Bytes w = encode(valid_waypoint());
  Bytes cut(w.begin(), w.end() - 1);
  Bytes huge = encode(valid_waypoint());
  put_i32(huge, kWaypointArm, 1 << 30);
  const auto waypoint = [](const std::function<void(ikinqp::waypoint_t&)>& edit) {
    ikinqp::waypoint_t m = valid_waypoint();
    edit(m);
    return encode(m);
  };
  const auto obstacle_bytes = [](const std::function<void(ikinqp::obstacle_t&)>& edit) {
    ikinqp::obstacle_t m = valid_obstacle();
    edit(m);
    return encode(m);
  };
  ikinqp::state_t missing = valid_state(arms);
  missing.arms.pop_back();
  missing.num_arms = 1;
  ikinqp::state_t wrong_dof = valid_state(arms);
  wrong_dof.arms[1].dof = 1;
  ikinqp::command_t beyond_q = valid_command(arms);
  beyond_q.arms[1].q_ref[0] = 3.0;
  ikinqp::command_t beyond_v = valid_command(arms);
  beyond_v.arms[1].qd_ref[0] = 1.5;
  struct Case {
    Refusal want;
    int channel;  // 0 STATE, 1 COMMAND, 2 WAYPOINT, 3 OBSTACLE
    Bytes bytes;
  };
  const std::vector<Case> cases = {
      {Refusal::kUndecodable, 2, cut},
      {Refusal::kTooLarge, 2, huge},
      {Refusal::kUnknownArm, 2, waypoint([](auto& m) { m.arm = "x"; })},
      {Refusal::kArmCount, 0, encode(missing)},
      {Refusal::kWrongDof, 0, encode(wrong_dof)},
      {Refusal::kNonFinite, 2, waypoint([](auto& m) { m.duration = kNaN; })},
      {Refusal::kOutOfRange, 2, waypoint([](auto& m) { m.position[1] = 21.0; })},
      {Refusal::kNonUnitQuaternion, 2, waypoint([](auto& m) { m.orientation[0] = 2.0; })},
      {Refusal::kBadSize, 3, obstacle_bytes([](auto& m) { m.size[2] = 0.0; })},
      {Refusal::kBadDuration, 2, waypoint([](auto& m) { m.duration = -1.0; })},
      {Refusal::kUnknownEnum, 3, obstacle_bytes([](auto& m) { m.action = 9; })},
      {Refusal::kUnknownLink, 3,
       obstacle_bytes([](auto& m) { m.action = O::ATTACH, m.link = "?"; })},
      {Refusal::kUnknownId, 3, obstacle_bytes([](auto& m) { m.id = -2; })},
      {Refusal::kJointLimit, 1, encode(beyond_q)},
      {Refusal::kVelocityLimit, 1, encode(beyond_v)},
  };
  std::set<Refusal> reached;
  for (const Case& c : cases) {
    Rejection why;
    StateInput s;
    CommandInput cmd;
    WaypointInput wp;
    ObstacleInput ob;
    const void* p = c.bytes.data();
    const int n = size_of(c.bytes);
    const bool ok = c.channel == 0   ? d.decode_state(p, n, s, why)
                    : c.channel == 1 ? d.decode_command(p, n, cmd, why)
                    : c.channel == 2 ? d.decode_waypoint(p, n, wp, why)
                                     : d.decode_obstacle(p, n, ob, why);
    EXPECT_FALSE(ok) << refusal_name(c.want);
    EXPECT_EQ(why.code, c.want) << refusal_name(c.want) << " got " << refusal_name(why.code) << ": "
                                << why.view();
    EXPECT_FALSE(why.view().empty()) << refusal_name(c.want);
    reached.insert(why.code);
  }
  for (int code = 1; code < kNumRefusals; ++code) {
    const auto r = static_cast<Refusal>(code);
    EXPECT_TRUE(reached.count(r) + kReceiverCodes.count(r) == 1)
        << "code " << code << " (" << refusal_name(r) << ")";
    EXPECT_STRNE(refusal_name(r), "?") << code;
  }
}

// --- Steady state ----------------------------------------------------------------------------

bool counter_is_live() {
  ikinqp::testing::AllocationScope scope;
  void* p = std::malloc(16);
  std::free(p);
  return scope.count() > 0;
}

// decoder.h: the message objects are reused, so after the first messages nothing allocates.
TEST_F(DecoderTest, DecodingAgainAllocatesNothing) {
  if (!counter_is_live()) GTEST_SKIP() << "allocations are not counted in this build";
  ikinqp::waypoint_t unknown = valid_waypoint();
  unknown.arm = "rigth";  // refused by the check, after decoding: same length as "right"
  const Bytes packets[] = {encode(valid_state(arms, 4)), encode(valid_command(arms)),
                           encode(valid_waypoint()), encode(valid_obstacle()), encode(unknown)};
  const auto decode_all = [&] {
    StateInput s;
    CommandInput c;
    WaypointInput w;
    ObstacleInput o;
    Rejection why;
    int ok = 0;
    ok += d.decode_state(packets[0].data(), size_of(packets[0]), s, why);
    ok += d.decode_command(packets[1].data(), size_of(packets[1]), c, why);
    ok += d.decode_waypoint(packets[2].data(), size_of(packets[2]), w, why);
    ok += d.decode_obstacle(packets[3].data(), size_of(packets[3]), o, why);
    ok += d.decode_waypoint(packets[4].data(), size_of(packets[4]), w, why);
    return ok;
  };
  ASSERT_EQ(decode_all(), 4);
  long allocations = 0;
  int ok = 0;
  {
    ikinqp::testing::AllocationScope scope;
    for (int i = 0; i < 100; ++i) ok += decode_all();
    allocations = scope.count();
  }
  EXPECT_EQ(ok, 400);
  EXPECT_EQ(allocations, 0);
}

// --- Obstacle sets ---------------------------------------------------------------------------

// Two sets of at most 8 primitives: the scenario's sizes, checked before anything decodes.
class ObstacleSetTest : public ::testing::Test {
 protected:
  static constexpr int kSets = 2;
  static constexpr int kCapacity = 8;
  Decoder d{toy_arms(), kSets, kCapacity};

  Refusal decode_set(const ikinqp::obstacle_t& m, ObstacleInput& out) { return decode(d, m, out); }
};

TEST_F(ObstacleSetTest, EveryShapeIsPlacedInTheWorldFrame) {
  using O = ikinqp::obstacle_t;
  ikinqp::obstacle_t m = sphere_set(1, 0);
  const double h = std::sqrt(0.5);  // 90 degrees about x: local z becomes world -y
  add_primitive(m, O::SPHERE, {0.1, 0, 0}, {1, 2, 3});
  add_primitive(m, O::CAPSULE, {0.05, 0.2, 0}, {0, 0, 1}, {h, h, 0, 0});
  add_primitive(m, O::BOX, {0.1, 0.2, 0.3}, {-1, 0, 0.5});
  add_primitive(m, O::CYLINDER, {0.05, 0.1, 0}, {0.5, 0.5, 0.5}, {1.0005, 0, 0, 0});
  ObstacleInput in;
  ASSERT_EQ(decode_set(m, in), Refusal::kNone);
  EXPECT_EQ(in.action, ObstacleAction::kSet);
  EXPECT_EQ(in.id, 1);
  ASSERT_EQ(in.set_size, 4);
  EXPECT_TRUE(in.velocity.isApprox(Eigen::Vector3d(0, 0.1, 0)));
  const std::span<const Shape> s = d.set_shapes(4);
  EXPECT_EQ(s[0].type, ShapeType::kSphere);
  EXPECT_DOUBLE_EQ(s[0].radius, 0.1);
  EXPECT_TRUE(s[0].pose.translation().isApprox(Eigen::Vector3d(1, 2, 3)));
  EXPECT_EQ(s[1].type, ShapeType::kCapsule);
  EXPECT_DOUBLE_EQ(s[1].radius, 0.05);
  // The capsule's end at local +half length lies at world (0, -0.2, 1).
  EXPECT_TRUE((s[1].pose * Eigen::Vector3d(0, 0, s[1].half_length))
                  .isApprox(Eigen::Vector3d(0, -0.2, 1), kEps));
  EXPECT_EQ(s[2].type, ShapeType::kBox);
  EXPECT_TRUE(s[2].half_extents.isApprox(Eigen::Vector3d(0.1, 0.2, 0.3)));
  EXPECT_TRUE(s[2].pose.translation().isApprox(Eigen::Vector3d(-1, 0, 0.5)));
  EXPECT_EQ(s[3].type, ShapeType::kCylinder);
  EXPECT_DOUBLE_EQ(s[3].half_length, 0.1);
  // Within the tolerance: normalised, as for single obstacles.
  EXPECT_NEAR((s[3].pose.linear() - Eigen::Matrix3d::Identity()).norm(), 0.0, kEps);
}

TEST_F(ObstacleSetTest, AnEmptySetEmptiesAndAFullOneFits) {
  ObstacleInput in;
  ASSERT_EQ(decode_set(sphere_set(0, 0), in), Refusal::kNone);
  EXPECT_EQ(in.set_size, 0);
  ASSERT_EQ(decode_set(sphere_set(0, kCapacity), in), Refusal::kNone);
  EXPECT_EQ(in.set_size, kCapacity);
  EXPECT_TRUE(d.set_shapes(kCapacity)[kCapacity - 1].pose.translation().isApprox(
      Eigen::Vector3d(0.05 * (kCapacity - 1), 0, 0.5)));
}

TEST_F(ObstacleSetTest, MoreThanTheScenarioCapacityIsRefusedByTheScan) {
  Rejection why;
  const Bytes b = encode(sphere_set(0, kCapacity + 1));
  EXPECT_FALSE(scan_obstacle(b.data(), size_of(b), d.limits(), why));
  EXPECT_EQ(why.code, Refusal::kTooLarge);
  EXPECT_NE(why.view().find("num_primitives"), std::string_view::npos) << why.view();
  // A decoder without sets takes none.
  Decoder none(toy_arms());
  ObstacleInput in;
  EXPECT_EQ(decode(none, sphere_set(0, 1), in), Refusal::kTooLarge);
  EXPECT_EQ(decode(none, sphere_set(0, 0), in), Refusal::kUnknownId);
}

TEST_F(ObstacleSetTest, MalformedCountsAreRefusedBeforeDecoding) {
  const ikinqp::obstacle_t m = sphere_set(0, 2);
  const Bytes good = encode(m);
  // The counts' offsets from the end: sizes (6 doubles) and its count, orientations (8) and its
  // count, positions (6) and its count, shapes (2 bytes), num_primitives.
  const std::size_t end = good.size();
  const std::size_t sizes_count = end - 6 * 8 - 4;
  const std::size_t orientations_count = sizes_count - 8 * 8 - 4;
  const std::size_t positions_count = orientations_count - 6 * 8 - 4;
  const std::size_t primitives_count = positions_count - 2 - 4;
  const auto refusal = [&](std::size_t at, std::int32_t value) {
    Bytes b = good;
    put_i32(b, at, value);
    Rejection why;
    ObstacleInput in;
    return d.decode_obstacle(b.data(), size_of(b), in, why) ? Refusal::kNone : why.code;
  };
  EXPECT_EQ(refusal(primitives_count, 2), Refusal::kNone);  // the offsets are right
  EXPECT_EQ(refusal(primitives_count, -1), Refusal::kTooLarge);
  EXPECT_EQ(refusal(primitives_count, 1 << 30), Refusal::kTooLarge);
  EXPECT_EQ(refusal(primitives_count, 1), Refusal::kUndecodable);  // the arrays disagree
  EXPECT_EQ(refusal(positions_count, 5), Refusal::kUndecodable);
  EXPECT_EQ(refusal(positions_count, 1 << 30), Refusal::kUndecodable);
  EXPECT_EQ(refusal(orientations_count, 4), Refusal::kUndecodable);
  EXPECT_EQ(refusal(sizes_count, -6), Refusal::kUndecodable);
  for (std::size_t cut : {1, 8, 60}) {
    const Bytes b(good.begin(), good.end() - static_cast<std::ptrdiff_t>(cut));
    Rejection why;
    ObstacleInput in;
    EXPECT_FALSE(d.decode_obstacle(b.data(), size_of(b), in, why)) << cut;
    EXPECT_EQ(why.code, Refusal::kUndecodable) << cut;
  }
}

TEST_F(ObstacleSetTest, EveryPrimitiveIsCheckedByTheSingleObstacleRules) {
  using O = ikinqp::obstacle_t;
  const auto with = [&](const std::function<void(ikinqp::obstacle_t&)>& edit) {
    ikinqp::obstacle_t m = sphere_set(0, 5);
    edit(m);
    return decode(d, m);
  };
  // The last primitive broken: each is checked, not only the first.
  EXPECT_EQ(with([](O& m) { m.positions[13] = kNaN; }), Refusal::kNonFinite);
  EXPECT_EQ(with([](O& m) { m.orientations[16] = kNaN; }), Refusal::kNonFinite);
  EXPECT_EQ(with([](O& m) { m.orientations[16] = 1.0 + 2 * kUnitQuaternionTolerance; }),
            Refusal::kNonUnitQuaternion);
  EXPECT_EQ(with([](O& m) { m.orientations[16] = 1.0 + 0.5 * kUnitQuaternionTolerance; }),
            Refusal::kNone);
  const auto at_radius = [](double r) {
    return [r](O& m) { m.positions[12] = 0.0, m.positions[13] = r, m.positions[14] = 0.0; };
  };
  EXPECT_EQ(with(at_radius(kWorkspaceRadius + kEps)), Refusal::kOutOfRange);
  EXPECT_EQ(with(at_radius(kWorkspaceRadius - kEps)), Refusal::kNone);
  EXPECT_EQ(with([](O& m) { m.sizes[12] = 0.0; }), Refusal::kBadSize);
  EXPECT_EQ(with([](O& m) { m.sizes[12] = kMaxObstacleSize + kEps; }), Refusal::kOutOfRange);
  EXPECT_EQ(with([](O& m) { m.sizes[12] = kNaN; }), Refusal::kNonFinite);
  EXPECT_EQ(with([](O& m) { m.shapes[4] = 4; }), Refusal::kUnknownEnum);
  EXPECT_EQ(with([](O& m) { m.shapes[4] = O::BOX; }), Refusal::kBadSize);  // half extents 0
  // The set's own fields.
  EXPECT_EQ(with([](O& m) { m.velocity[0] = kMaxObstacleSpeed + kEps; }), Refusal::kOutOfRange);
  EXPECT_EQ(with([](O& m) { m.velocity[0] = kNaN; }), Refusal::kNonFinite);
  EXPECT_EQ(with([](O& m) { m.id = kSets; }), Refusal::kUnknownId);
  EXPECT_EQ(with([](O& m) { m.id = -1; }), Refusal::kUnknownId);
  // Primitives belong to a SET only.
  EXPECT_EQ(with([](O& m) { m.action = O::ADD; }), Refusal::kTooLarge);
  EXPECT_EQ(with([](O& m) { m.action = O::CLEAR; }), Refusal::kTooLarge);
}

TEST_F(ObstacleSetTest, DecodingSetsOfAnySizeDoesNotAllocate) {
  if (IKINQP_TEST_ASAN) GTEST_SKIP() << "allocations are not counted under ASan";
  std::vector<Bytes> packets;
  for (int n : {kCapacity, 0, 3, kCapacity, 1}) packets.push_back(encode(sphere_set(1, n)));
  ObstacleInput in;
  Rejection why;
  ikinqp::testing::AllocationScope scope;
  for (const Bytes& b : packets) {
    ASSERT_TRUE(d.decode_obstacle(b.data(), size_of(b), in, why)) << why.view();
  }
  EXPECT_EQ(scope.count(), 0);
}

}  // namespace
}  // namespace ikinqp::protocol
