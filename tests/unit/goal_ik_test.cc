#include "ikinqp/goal_ik.h"

#include <gtest/gtest.h>

#include "controller_fixture.h"
#include "ikinqp/so3.h"

namespace ikinqp {
namespace {

Eigen::Isometry3d tip_at(const ArmModel& model, const Eigen::VectorXd& q) {
  ArmData data(model);
  forward_kinematics(model, q, data);
  return tip_pose(model, data);
}

// A pose made by forward kinematics at a configuration far from the start is found, within the
// limits and the tolerances (checked here by forward kinematics, not by the search's own test).
TEST(GoalIk, FindsAPoseOfAnotherConfiguration) {
  const config::Scenario sc = testing::scenario("scenario1_floor");
  const auto c = testing::controller(sc);
  const ArmModel& m = c->arm_model(0);
  const Eigen::VectorXd start = c->q();
  Eigen::VectorXd other = start;
  other << 1.2, -0.6, 2.0, -1.4, 0.7, 1.1, -0.4;
  const Eigen::Isometry3d goal = tip_at(m, other);
  GoalIk ik(m, GoalIkSettings{});
  ik.start(goal, start, start);
  int budget = 1000000;
  ASSERT_EQ(ik.step(budget), GoalIkEvent::kCandidate);
  const Eigen::VectorXd& q = ik.candidate();
  for (int j = 0; j < m.dof(); ++j) {
    EXPECT_GE(q[j], m.q_min()[j]);
    EXPECT_LE(q[j], m.q_max()[j]);
  }
  const Eigen::Isometry3d at = tip_at(m, q);
  EXPECT_LT((at.translation() - goal.translation()).norm(), 1e-5);
  EXPECT_LT(so3_log(goal.linear() * at.linear().transpose()).norm(), 1e-4);
  EXPECT_LT(ik.closest_position(), 1e-5);
}

// Every candidate's continuous joints lie within pi of the start's, also when the start is whole
// turns away from the seeds' range: the same pose, without turns the arm does not need.
TEST(GoalIk, CandidatesTurnContinuousJointsTheShortWay) {
  const config::Scenario sc = testing::scenario("scenario1_floor");
  const auto c = testing::controller(sc);
  const ArmModel& m = c->arm_model(0);
  Eigen::VectorXd other(7);
  other << 1.2, -0.6, 2.0, -1.4, 0.7, 1.1, -0.4;
  const Eigen::Isometry3d goal = tip_at(m, other);
  Eigen::VectorXd start = c->q();
  int continuous = 0;
  for (int j = 0; j < m.dof(); ++j) {
    if (m.joint(j).continuous) start[j] += 2.0 * M_PI * (++continuous % 2 == 0 ? -3.0 : 2.0);
  }
  ASSERT_GT(continuous, 0);
  GoalIk ik(m, GoalIkSettings{});
  ik.start(goal, start, start);
  int candidates = 0;
  for (int budget = 1000000; ik.step(budget) == GoalIkEvent::kCandidate;) {
    ++candidates;
    const Eigen::Isometry3d at = tip_at(m, ik.candidate());
    EXPECT_LT((at.translation() - goal.translation()).norm(), 1e-5);
    for (int j = 0; j < m.dof(); ++j) {
      if (m.joint(j).continuous) {
        EXPECT_LE(std::abs(ik.candidate()[j] - start[j]), M_PI) << j;
      }
    }
  }
  EXPECT_GT(candidates, 1);
}

// Out of reach: every seed is tried and none converges; the closest approach is what the arm's
// length allows. The budget is honoured: the same search in slices of 7 gives the same result.
TEST(GoalIk, ExhaustsItsSeedsOutOfReachAndSlicesDoNotChangeIt) {
  const config::Scenario sc = testing::scenario("scenario1_floor");
  const auto c = testing::controller(sc);
  const ArmModel& m = c->arm_model(0);
  Eigen::Isometry3d goal = Eigen::Isometry3d::Identity();
  goal.translation() = Eigen::Vector3d(2.5, 0.0, 0.3);  // [m]: the Gen3 reaches about 1.2 m
  const GoalIkSettings settings;
  GoalIk whole(m, settings), sliced(m, settings);
  whole.start(goal, c->q(), c->q());
  sliced.start(goal, c->q(), c->q());
  int budget = 1000000;
  EXPECT_EQ(whole.step(budget), GoalIkEvent::kExhausted);
  EXPECT_EQ(1000000 - budget, settings.seeds * settings.iterations_per_seed);
  int slices = 0;
  for (;;) {
    int slice = 7;
    const GoalIkEvent e = sliced.step(slice);
    ++slices;
    if (e == GoalIkEvent::kExhausted) break;
    ASSERT_EQ(e, GoalIkEvent::kWorking);
    ASSERT_EQ(slice, 0);
  }
  EXPECT_GE(slices, settings.seeds * settings.iterations_per_seed / 7);
  EXPECT_EQ(whole.closest_position(), sliced.closest_position());
  EXPECT_GT(whole.closest_position(), 2.5 - 1.3);
  EXPECT_TRUE(whole.exhausted());
}

}  // namespace
}  // namespace ikinqp
