// STATE/COMMAND/OBSTACLE conversions (the transport is covered by the process test).
#include <gtest/gtest.h>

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

TEST(Messages, CommandByArmNameAndStateBack) {
  const config::Scenario sc = scenario("scenario3_two_arms");
  Simulator sim(sc);
  ikinqp::command_t msg = hold_message(sc, 42);
  std::swap(msg.arms[0], msg.arms[1]);  // order does not matter, names do
  Command c;
  ASSERT_EQ(from_message(msg, sim.arms(), c), "");
  EXPECT_EQ(c.arms[0].arm, 1);
  ASSERT_EQ(sim.apply(c), "");
  sim.step();
  const ikinqp::state_t s = to_message(sim.state());
  EXPECT_EQ(s.step, 1);
  EXPECT_EQ(s.command_cycle, 42);
  EXPECT_EQ(s.utime, 1000);
  ASSERT_EQ(s.num_arms, 2);
  EXPECT_EQ(s.arms[1].name, "right");
  EXPECT_EQ(s.arms[1].dof, 7);
  EXPECT_FALSE(s.holding);
  msg.arms[0].name = "nobody";
  EXPECT_NE(from_message(msg, sim.arms(), c), "");
  msg = hold_message(sc, 1);
  msg.arms[0].dof = 6;
  EXPECT_NE(from_message(msg, sim.arms(), c), "");
}

TEST(Messages, ObstacleActions) {
  const config::Scenario sc = scenario("scenario1_floor");
  Simulator sim(sc);
  ikinqp::obstacle_t o{};
  o.id = 3;
  o.action = ikinqp::obstacle_t::ADD;
  o.shape = ikinqp::obstacle_t::CYLINDER;
  o.orientation[0] = 1.0;
  o.position[0] = 1.5;
  o.size[0] = 0.1;
  o.size[1] = 0.2;
  EXPECT_EQ(apply_obstacle(o, sim.obstacles()), "");
  EXPECT_EQ(sim.obstacles().active(), 1);
  o.shape = 9;
  EXPECT_NE(apply_obstacle(o, sim.obstacles()), "");
  o.action = ikinqp::obstacle_t::CLEAR;
  EXPECT_EQ(apply_obstacle(o, sim.obstacles()), "");
  EXPECT_EQ(sim.obstacles().active(), 0);
}

}  // namespace
}  // namespace ikinqp::sim
