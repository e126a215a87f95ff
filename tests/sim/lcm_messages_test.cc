// STATE/COMMAND/OBSTACLE conversions (the transport is covered by the process test).
#include <gtest/gtest.h>

#include <ikinqp/command_t.hpp>
#include <ikinqp/obstacle_t.hpp>

#include "ikinqp_protocol/decoder.h"
#include "lcm_messages.h"
#include "sim_test_util.h"

namespace ikinqp::sim {
namespace {

using testing::scenario;

ikinqp::command_t hold_message(const config::Scenario& sc, std::int64_t cycle) {
  ikinqp::command_t c{};
  c.cycle = cycle;
  c.state_step = -1;
  c.num_arms = static_cast<std::int32_t>(sc.arms.size());
  for (const config::ArmConfig& a : sc.arms) {
    ikinqp::arm_command_t ac{};
    ac.name = a.name;
    ac.dof = 7;
    ac.q_ref = a.q_init;
    ac.qd_ref.assign(7, 0.0);
    ac.qdd_ref.assign(7, 0.0);
    c.arms.push_back(ac);
  }
  return c;
}

// The sim's path for a COMMAND: the protocol's check, then to_command.
bool command_from(const ikinqp::command_t& msg, const protocol::Decoder& decoder,
                  const Simulator& sim, Command& out) {
  protocol::CommandInput in;
  protocol::Rejection why;
  if (!decoder.check_command(msg, in, why)) return false;
  out = to_command(in, sim.arms());
  return true;
}

TEST(Messages, CommandByArmNameAndStateBack) {
  const config::Scenario sc = scenario("scenario3_two_arms");
  Simulator sim(sc);
  const protocol::Decoder decoder(protocol::arm_infos(sc));
  ikinqp::command_t msg = hold_message(sc, 42);
  std::swap(msg.arms[0], msg.arms[1]);  // order does not matter, names do
  Command c;
  ASSERT_TRUE(command_from(msg, decoder, sim, c));
  EXPECT_EQ(c.arms[1].arm, 1);
  EXPECT_EQ(c.arms[1].q, sc.arms[1].q_init);
  ASSERT_EQ(sim.apply(c), "");
  sim.step();
  const ikinqp::state_t s = to_message(sim.state(), 77);
  EXPECT_EQ(s.sender, 77);
  EXPECT_EQ(s.step, 1);
  EXPECT_EQ(s.command_cycle, 42);
  EXPECT_EQ(s.utime, 1000);
  ASSERT_EQ(s.num_arms, 2);
  EXPECT_EQ(s.arms[1].name, "right");
  EXPECT_EQ(s.arms[1].dof, 7);
  EXPECT_FALSE(s.holding);
  msg.arms[0].name = "nobody";
  EXPECT_FALSE(command_from(msg, decoder, sim, c));
  msg = hold_message(sc, 1);
  msg.arms[0].dof = 6;
  EXPECT_FALSE(command_from(msg, decoder, sim, c));
  msg = hold_message(sc, 1);
  msg.arms[0].q_ref[1] = 3.0;  // beyond joint 2's limits (2.41 rad): refused, not applied
  EXPECT_FALSE(command_from(msg, decoder, sim, c));
  msg = hold_message(sc, 1);
  msg.arms[0].qd_ref[0] = 2.0;  // beyond the 1.3963 rad/s limit
  EXPECT_FALSE(command_from(msg, decoder, sim, c));
}

// After a hold the reference moves to a far command at the URDF velocity limit, not at once.
TEST(Messages, FarCommandIsFollowedWithinTheVelocityLimits) {
  const config::Scenario sc = scenario("scenario1_floor");
  Simulator sim(sc);
  const protocol::Decoder decoder(protocol::arm_infos(sc));
  ikinqp::command_t msg = hold_message(sc, 1);
  msg.arms[0].q_ref[0] = sc.arms[0].q_init[0] + 1.0;
  Command c;
  ASSERT_TRUE(command_from(msg, decoder, sim, c));
  double fastest = 0.0;
  for (int i = 0; i < 3000; ++i) {
    ASSERT_EQ(sim.apply(c), "");  // as a sender would, every cycle (or the sim holds)
    sim.step();
    fastest = std::max(fastest, std::abs(sim.state().arms[0].qd[0]));
  }
  EXPECT_NEAR(sim.state().arms[0].q[0], msg.arms[0].q_ref[0], 0.01);
  EXPECT_LE(fastest, 1.3963 * 1.05);  // computed torque follows the ramp, within 5 %
  EXPECT_GT(fastest, 1.0);
}

TEST(Messages, ObstacleActions) {
  const config::Scenario sc = scenario("scenario1_floor");
  Simulator sim(sc);
  const protocol::Decoder decoder(protocol::arm_infos(sc));
  const auto apply = [&](const ikinqp::obstacle_t& m) {
    protocol::ObstacleInput in;
    protocol::Rejection why;
    if (!decoder.check_obstacle(m, in, why)) return std::string(why.view());
    return apply_obstacle(in, decoder.arms(), sim.obstacles());
  };
  ikinqp::obstacle_t o{};
  o.id = 3;
  o.action = ikinqp::obstacle_t::ADD;
  o.shape = ikinqp::obstacle_t::CYLINDER;
  o.orientation[0] = 1.0;
  o.position[0] = 1.5;
  o.size[0] = 0.1;
  o.size[1] = 0.2;
  EXPECT_EQ(apply(o), "");
  EXPECT_EQ(sim.obstacles().active(), 1);
  o.shape = 9;
  EXPECT_NE(apply(o), "");
  o.action = ikinqp::obstacle_t::CLEAR;
  EXPECT_EQ(apply(o), "");
  EXPECT_EQ(sim.obstacles().active(), 0);
}

}  // namespace
}  // namespace ikinqp::sim
