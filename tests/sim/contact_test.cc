// MuJoCo's own contacts as ground truth: none at home, some when a link is driven into an
// obstacle; runtime obstacles add, move, attach and clear.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "ikinqp_protocol/limits.h"
#include "sim_test_util.h"

namespace ikinqp::sim {
namespace {

using testing::hold_command;
using testing::initial_q;
using testing::scenario;

bool has_pair(const SimState& s, const std::string& a_prefix, const std::string& b) {
  return std::any_of(s.contacts.begin(), s.contacts.end(), [&](const Contact& c) {
    return c.geom_a.rfind(a_prefix, 0) == 0 && c.geom_b == b && c.distance <= 0.0;
  });
}

class HomeIsFree : public ::testing::TestWithParam<const char*> {};

TEST_P(HomeIsFree, NoContactsHoldingAtHome) {
  const config::Scenario sc = scenario(GetParam());
  Simulator sim(sc);
  for (int i = 0; i < 2000; ++i) {
    ASSERT_EQ(sim.apply(hold_command(sim, initial_q(sc), i)), "");
    sim.step();
  }
  EXPECT_TRUE(sim.state().contacts.empty())
      << sim.state().contacts.front().geom_a << " / " << sim.state().contacts.front().geom_b;
  EXPECT_EQ(sim.state().contact_steps, 0);
}

INSTANTIATE_TEST_SUITE_P(Scenarios, HomeIsFree,
                         ::testing::Values("scenario1_floor", "scenario2_sphere",
                                           "scenario3_two_arms"));

// Scenario 2's ball at (-0.25, 0.2, 0.5): turning joint 1 towards it sweeps the forearm through.
TEST(Contacts, DrivingTheArmIntoTheBallIsReported) {
  const config::Scenario sc = scenario("scenario2_sphere");
  Simulator sim(sc);
  std::vector<std::vector<double>> q = initial_q(sc);
  bool touched = false;
  std::string pair;
  for (int i = 0; i < 6000 && !touched; ++i) {
    q[0][0] = std::min(1.0 * i * sim.timestep(), 2.0 * M_PI);  // 1 rad/s about the base
    ASSERT_EQ(sim.apply(hold_command(sim, q, i)), "");
    sim.step();
    touched = has_pair(sim.state(), "arm/", "world/ball");
    if (touched) pair = sim.state().contacts.front().geom_a;
  }
  EXPECT_TRUE(touched);
  EXPECT_GT(sim.state().contact_steps, 0);
  std::printf("[ contact ] scenario 2: '%s' touched world/ball at q1 = %.3f rad, t = %.3f s\n",
              pair.c_str(), sim.state().arms[0].q[0], sim.state().time);
}

TEST(Contacts, RuntimeObstacleOnTheFlangeIsReportedAndClears) {
  const config::Scenario sc = scenario("scenario1_floor");
  Simulator sim(sc);
  const int bracelet = mj_name2id(&sim.model(), mjOBJ_BODY, "arm/Bracelet_Link");
  const Eigen::Vector3d flange(sim.data().xpos[3 * bracelet], sim.data().xpos[3 * bracelet + 1],
                               sim.data().xpos[3 * bracelet + 2]);
  ObstacleSpec box;
  box.type = ShapeType::kBox;
  box.size = Eigen::Vector3d(0.05, 0.05, 0.05);
  box.position = flange + Eigen::Vector3d(0.0, 0.0, 0.5);  // above the flange, moving down
  box.velocity = Eigen::Vector3d(0.0, 0.0, -0.5);
  ASSERT_EQ(sim.obstacles().add(7, box), "");
  EXPECT_EQ(sim.obstacles().active(), 1);
  bool touched = false;
  for (int i = 0; i < 2000 && !touched; ++i) {
    ASSERT_EQ(sim.apply(hold_command(sim, initial_q(sc), i)), "");
    sim.step();
    touched = has_pair(sim.state(), "arm/", "obstacle/7");
  }
  EXPECT_TRUE(touched);
  sim.obstacles().clear();
  EXPECT_EQ(sim.obstacles().active(), 0);
  for (int i = 0; i < 3000; ++i) {
    ASSERT_EQ(sim.apply(hold_command(sim, initial_q(sc), 2000 + i)), "");
    sim.step();
  }
  EXPECT_TRUE(sim.state().contacts.empty());
}

TEST(Contacts, AttachedPayloadMovesWithItsLinkAndSparesItsArm) {
  const config::Scenario sc = scenario("scenario3_two_arms");
  Simulator sim(sc);
  const int bracelet = mj_name2id(&sim.model(), mjOBJ_BODY, "left/Bracelet_Link");
  const Eigen::Vector3d flange(sim.data().xpos[3 * bracelet], sim.data().xpos[3 * bracelet + 1],
                               sim.data().xpos[3 * bracelet + 2]);
  ObstacleSpec ball;
  ball.size = Eigen::Vector3d(0.06, 0, 0);
  ball.position = flange;  // overlapping its own carrier on purpose
  ASSERT_EQ(sim.obstacles().add(1, ball), "");
  ASSERT_EQ(sim.obstacles().attach(1, "left", "Bracelet_Link"), "");
  EXPECT_NE(sim.obstacles().attach(1, "nobody", "Bracelet_Link"), "");
  std::vector<std::vector<double>> q = initial_q(sc);
  q[0][0] = 0.3;
  for (int i = 0; i < 3000; ++i) {
    ASSERT_EQ(sim.apply(hold_command(sim, q, i)), "");
    sim.step();
    ASSERT_FALSE(has_pair(sim.state(), "left/", "obstacle/1"));
  }
  const int slot = mj_name2id(&sim.model(), mjOBJ_BODY, "obstacle_slot/0");
  const Eigen::Vector3d moved(sim.data().xpos[3 * bracelet], sim.data().xpos[3 * bracelet + 1],
                              sim.data().xpos[3 * bracelet + 2]);
  const int mocap = sim.model().body_mocapid[slot];
  const Eigen::Vector3d carried(sim.data().mocap_pos[3 * mocap],
                                sim.data().mocap_pos[3 * mocap + 1],
                                sim.data().mocap_pos[3 * mocap + 2]);
  EXPECT_GT((moved - flange).norm(), 0.05);
  EXPECT_LT((carried - moved).norm(), 2e-3);         // one step behind its link at most
  EXPECT_NEAR(sim.state().arms[0].q[0], 0.3, 2e-3);  // no phantom push from the payload
  ASSERT_EQ(sim.obstacles().detach(1), "");
  EXPECT_NE(sim.obstacles().move(2, carried, Eigen::Quaterniond::Identity(), {}), "");
}

TEST(Obstacles, PoolRefusesBadInputAndOverflow) {
  const config::Scenario sc = scenario("scenario1_floor");
  Simulator sim(sc, 2);
  ObstacleSpec s;
  s.size = Eigen::Vector3d(0.1, 0, 0);
  s.position = Eigen::Vector3d(2, 0, 0);
  EXPECT_EQ(sim.obstacles().add(1, s), "");
  EXPECT_EQ(sim.obstacles().add(2, s), "");
  EXPECT_EQ(sim.obstacles().add(2, s), "");  // replaces
  EXPECT_NE(sim.obstacles().add(3, s), "");  // full
  EXPECT_NE(sim.obstacles().add(-1, s), "");
  ObstacleSpec bad = s;
  bad.size.x() = -0.1;
  EXPECT_NE(sim.obstacles().add(1, bad), "");
  bad = s;
  bad.orientation = Eigen::Quaterniond(2, 0, 0, 0);
  EXPECT_NE(sim.obstacles().add(1, bad), "");
  EXPECT_EQ(sim.obstacles().remove(1), "");
  EXPECT_NE(sim.obstacles().remove(1), "");
  EXPECT_EQ(sim.obstacles().active(), 1);
}

// An obstacle set on its own pool of mocap bodies: set whole, a refused one changes nothing, a
// primitive dropped on the flange is a contact named as the daemon names it, and CLEAR (like an
// empty set) parks every primitive.
TEST(Contacts, ObstacleSetPrimitivesAreSetWholeAndTheirContactsNamed) {
  config::Scenario sc = scenario("scenario1_floor");
  sc.controller.obstacle_sets = 2;
  sc.controller.obstacle_set_capacity = 40;
  Simulator sim(sc);
  ObstaclePool& pool = sim.obstacles();
  ASSERT_EQ(pool.num_sets(), 2);
  const int bracelet = mj_name2id(&sim.model(), mjOBJ_BODY, "arm/Bracelet_Link");
  const Eigen::Vector3d flange(sim.data().xpos[3 * bracelet], sim.data().xpos[3 * bracelet + 1],
                               sim.data().xpos[3 * bracelet + 2]);
  // 40 spheres 2 m away, the last one 0.3 m above the flange; all falling at 0.5 m/s.
  std::vector<Shape> cloud;
  for (int i = 0; i < 39; ++i)
    cloud.push_back(Shape::sphere(Eigen::Vector3d(2, 0.05 * i, 1), 0.02));
  cloud.push_back(Shape::sphere(flange + Eigen::Vector3d(0, 0, 0.3), 0.03));
  const Eigen::Vector3d down(0, 0, -0.5);
  ASSERT_EQ(pool.set(1, cloud, down), "");
  EXPECT_EQ(pool.set_size(1), 40);
  EXPECT_EQ(pool.set_size(0), 0);
  // More than the pool holds, or one bad primitive: refused, the set as it was.
  std::vector<Shape> bad = cloud;
  bad[5].radius = 0.0;
  EXPECT_NE(pool.set(1, bad, down), "");
  bad.assign(41, cloud.front());
  EXPECT_NE(pool.set(1, bad, down), "");
  EXPECT_NE(pool.set(2, cloud, down), "");
  EXPECT_EQ(pool.set_size(1), 40);
  bool touched = false;
  for (int i = 0; i < 2000 && !touched; ++i) {
    ASSERT_EQ(sim.apply(hold_command(sim, initial_q(sc), i)), "");
    sim.step();
    touched = has_pair(sim.state(), "arm/", "obstacle_set/1#39");
  }
  EXPECT_TRUE(touched);
  // Replaced by fewer: the rest are parked, away from the arm.
  ASSERT_EQ(pool.set(1, std::span<const Shape>(cloud).first(3), Eigen::Vector3d::Zero()), "");
  EXPECT_EQ(pool.set_size(1), 3);
  for (int i = 0; i < 50; ++i) {
    ASSERT_EQ(sim.apply(hold_command(sim, initial_q(sc), 2000 + i)), "");
    sim.step();
  }
  EXPECT_FALSE(has_pair(sim.state(), "arm/", "obstacle_set/1#39"));
  pool.clear();
  EXPECT_EQ(pool.set_size(1), 0);
}

// The largest pool the protocol allows (16 sets of 1024) builds, takes a full set and steps.
TEST(Contacts, TheLargestObstacleSetPoolBuildsAndSteps) {
  config::Scenario sc = scenario("scenario1_floor");
  sc.controller.obstacle_sets = protocol::kMaxObstacleSets;
  sc.controller.obstacle_set_capacity = protocol::kMaxObstacleSetSize;
  Simulator sim(sc);
  ASSERT_EQ(sim.obstacles().num_sets(), protocol::kMaxObstacleSets);
  std::vector<Shape> cloud;
  for (int i = 0; i < protocol::kMaxObstacleSetSize; ++i) {
    cloud.push_back(Shape::sphere(Eigen::Vector3d(3.0 + 0.01 * i, 0, 1), 0.01));
  }
  ASSERT_EQ(sim.obstacles().set(protocol::kMaxObstacleSets - 1, cloud, Eigen::Vector3d::Zero()),
            "");
  for (int i = 0; i < 10; ++i) {
    ASSERT_EQ(sim.apply(hold_command(sim, initial_q(sc), i)), "");
    sim.step();
  }
  EXPECT_EQ(sim.obstacles().set_size(protocol::kMaxObstacleSets - 1),
            protocol::kMaxObstacleSetSize);
  EXPECT_TRUE(sim.state().contacts.empty());
}

}  // namespace
}  // namespace ikinqp::sim
