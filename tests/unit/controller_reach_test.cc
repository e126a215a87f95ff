// Waypoint outcomes and reach: each outcome from a waypoint made for it, a goal that needs
// another arm configuration, and an arm that starts inside the buffer.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <optional>
#include <vector>

#include "controller_fixture.h"
#include "ikinqp/controller.h"
#include "ikinqp/so3.h"

namespace ikinqp {
namespace {

using testing::controller;
using testing::pose_waypoint;
using testing::scenario;

Eigen::Isometry3d tip_at(const ArmModel& model, const Eigen::VectorXd& q) {
  ArmData data(model);
  forward_kinematics(model, q, data);
  return tip_pose(model, data);
}

// Runs one waypoint's segment to its end; returns the progress of that last cycle. Every cycle
// keeps the joint limits and d_buff - 1 mm.
WaypointProgress run_segment(Controller& c, int arm, const Waypoint& w, bool* leg = nullptr) {
  EXPECT_EQ(c.add_waypoint(arm, w), WaypointError::kNone);
  const int cycles = static_cast<int>(std::lround(w.duration / c.dt()));
  for (int k = 0; k < cycles; ++k) {
    c.update();
    EXPECT_GE(c.stats().min_distance, c.settings().d_buff - 1e-3) << "cycle " << k;
    if (leg != nullptr && c.waypoint_progress(arm).joint_leg) *leg = true;
    for (int a = 0; a < c.num_arms(); ++a) {
      const ArmModel& m = c.arm_model(a);
      for (int j = 0; j < m.dof(); ++j) {
        const double q = c.q()[c.arm_offset(a) + j];
        EXPECT_TRUE(q >= m.q_min()[j] - 1e-9 && q <= m.q_max()[j] + 1e-9) << "cycle " << k;
      }
    }
  }
  const WaypointProgress p = c.waypoint_progress(arm);
  EXPECT_TRUE(p.ended);
  EXPECT_EQ(p.outcome_id, w.id);
  return p;
}

TEST(Reach, OutsideTheWorkspaceIsUnreachable) {
  auto c = controller(scenario("scenario1_floor"));
  const Waypoint w = pose_waypoint({2.0, 0.0, 0.5}, c->tip_pose(0).linear(), 3.0, 7);
  const WaypointProgress p = run_segment(*c, 0, w);
  EXPECT_EQ(p.outcome, WaypointOutcome::kUnreachable) << to_string(p.outcome);
  EXPECT_EQ(p.goal, GoalSearch::kNotFound);
  // The Gen3 reaches about 1.2 m from its base: 2 m away stays at least 0.7 m short.
  EXPECT_GT(p.outcome_distance, 0.7);
  EXPECT_LT(p.outcome_distance, 2.0);
}

// The ball's centre: the kinematics alone reach it (GoalIk finds a configuration), the collision
// check refuses every one.
TEST(Reach, InsideAnObstacleIsUnreachable) {
  const config::Scenario sc = scenario("scenario2_sphere");
  auto c = controller(sc);
  const Eigen::Vector3d centre(-0.25, 0.2, 0.5);  // config/scenario2_sphere.yaml, ball
  const Waypoint w = pose_waypoint(centre, c->tip_pose(0).linear(), 3.0, 8);
  GoalIk ik(c->arm_model(0), GoalIkSettings{});
  Eigen::Isometry3d goal = Eigen::Isometry3d::Identity();
  goal.translation() = centre;
  goal.linear() = c->tip_pose(0).linear();
  ik.start(goal, c->q(), c->q());
  int budget = 1000000;
  ASSERT_EQ(ik.step(budget), GoalIkEvent::kCandidate) << "the pose is within kinematic reach";
  const WaypointProgress p = run_segment(*c, 0, w);
  EXPECT_EQ(p.outcome, WaypointOutcome::kUnreachable) << to_string(p.outcome);
  EXPECT_GT(p.outcome_distance, 0.1 - 0.02);  // kept out of the ball (radius 0.1 m)
}

// Left arm's waypoint beyond the right arm (0.5 m across, 0.1 m down from its own tip, the same
// orientation) in 2 s: configurations exist, the right arm is in the way. (In 3 s a leg round it
// gets there since the search has 32 seeds.)
TEST(Reach, BehindTheOtherArmIsBlockedByIt) {
  auto c = controller(scenario("scenario3_two_arms"));
  const Eigen::Isometry3d left = c->tip_pose(0);
  const Waypoint w =
      pose_waypoint(left.translation() + Eigen::Vector3d(0.0, -0.5, -0.1), left.linear(), 2.0, 9);
  const WaypointProgress p = run_segment(*c, 0, w);
  EXPECT_EQ(p.outcome, WaypointOutcome::kBlocked) << to_string(p.outcome);
  EXPECT_EQ(p.goal, GoalSearch::kFound);
  ASSERT_TRUE(p.blocked_by_pair);
  const std::string pair = c->body_name(p.blocking_a) + "|" + c->body_name(p.blocking_b);
  EXPECT_NE(pair.find("left/"), std::string::npos) << pair;
  EXPECT_NE(pair.find("right/"), std::string::npos) << pair;
}

// The left arm's waypoint is 2 m out, away from the right arm (no goal configuration); the
// right arm's is 0.15 m below its tip. While the right arm is on its way to its goal the left
// one gives way, holding still; once the right arm is there, the left one goes as close as it
// can, and the search it ran again on the right arm's goal is still empty.
TEST(Reach, AnArmWithNoGoalGivesWayToOneOnItsWay) {
  auto c = controller(scenario("scenario3_two_arms"));
  const Eigen::Isometry3d left = c->tip_pose(0);
  const Eigen::Isometry3d right = c->tip_pose(1);
  const Waypoint out =
      pose_waypoint(left.translation() + Eigen::Vector3d(0.0, 2.0, 0.0), left.linear(), 6.0, 20);
  const Waypoint below = pose_waypoint(right.translation() + Eigen::Vector3d(0.0, 0.0, -0.15),
                                       right.linear(), 6.0, 21);
  ASSERT_EQ(c->add_waypoint(0, out), WaypointError::kNone);
  ASSERT_EQ(c->add_waypoint(1, below), WaypointError::kNone);
  const int cycles = static_cast<int>(std::lround(out.duration / c->dt()));
  int held = 0;
  int holds = 0;  // times it began to hold
  bool holding = false;
  int first_held = -1;
  Eigen::VectorXd q_hold;
  double moved_while_held = 0.0;   // [rad]
  double distance_released = 0.0;  // of the left tip to its waypoint when it set off [m]
  for (int k = 0; k < cycles; ++k) {
    c->update();
    const WaypointProgress& p = c->waypoint_progress(0);
    const Eigen::VectorXd q = c->q().segment(c->arm_offset(0), c->arm_dof(0));
    holds += p.giving_way && !holding ? 1 : 0;
    holding = p.giving_way;
    if (p.giving_way) {
      EXPECT_EQ(c->waypoint_progress(1).goal, GoalSearch::kFound) << "cycle " << k;
      if (first_held < 0) {
        first_held = k;
        q_hold = q;
      }
      ++held;
      moved_while_held = std::fmax(moved_while_held, (q - q_hold).lpNorm<Eigen::Infinity>());
      distance_released = (c->tip_pose(0).translation() - out.position).norm();
    }
  }
  const WaypointProgress p0 = c->waypoint_progress(0);
  const WaypointProgress p1 = c->waypoint_progress(1);
  EXPECT_EQ(p1.outcome, WaypointOutcome::kReached) << to_string(p1.outcome);
  EXPECT_EQ(p0.outcome, WaypointOutcome::kUnreachable) << to_string(p0.outcome);
  EXPECT_GT(held, 0);
  EXPECT_EQ(holds, 1);
  EXPECT_EQ(p0.goal, GoalSearch::kNotFound);
  // It stops from the speed of its search's first cycles: a few centiradians at most.
  EXPECT_LT(moved_while_held, 0.05);
  EXPECT_LT(p0.outcome_distance, distance_released - 0.05);
  std::printf(
      "held %d cycles from cycle %d, moved %.4f rad; %.3f m from its waypoint then, "
      "%.3f m at the end\n",
      held, first_held, moved_while_held, distance_released, p0.outcome_distance);
}

// A pair of the two arms is within d_infl (it has a row in the QP).
bool arms_near(const Controller& c) {
  const CollisionWorld& world = c.collision_world();
  for (int i = 0; i < world.num_pairs(); ++i) {
    const PairState& p = world.pair(i);
    if (p.within_influence && p.body_a.kind == BodyKind::kArmLink &&
        p.body_b.kind == BodyKind::kArmLink && p.body_a.arm != p.body_b.arm)
      return true;
  }
  return false;
}

// The left arm's waypoint is the right arm's tip (no goal configuration clear of it) in 6 s, the
// right arm's 0.1 m below its tip in 2 s. The right arm gets there and stays there: the left arm
// holds from the first cycle it is within d_infl of it (a pair of the two arms has a row in the
// QP) to the end of its segment, rather than moving on and pushing it.
TEST(Reach, AnArmWithNoGoalDoesNotPushOneAtItsGoal) {
  auto c = controller(scenario("scenario3_two_arms"));
  const Eigen::Isometry3d left = c->tip_pose(0);
  const Eigen::Isometry3d right = c->tip_pose(1);
  const Waypoint onto = pose_waypoint(right.translation(), left.linear(), 6.0, 22);
  const Waypoint below =
      pose_waypoint(right.translation() + Eigen::Vector3d(0.0, 0.0, -0.1), right.linear(), 2.0, 23);
  ASSERT_EQ(c->add_waypoint(0, onto), WaypointError::kNone);
  ASSERT_EQ(c->add_waypoint(1, below), WaypointError::kNone);
  const int cycles = static_cast<int>(std::lround(onto.duration / c->dt()));
  const int arrived = static_cast<int>(std::lround(2.5 / c->dt()));  // the right arm is there
  int held = 0;
  int near = 0;  // cycles after `arrived` with a pair of the two arms within d_infl
  int first_near = -1;
  int released = 0;  // cycles after that, in its segment, that it did not hold
  for (int k = 0; k < cycles; ++k) {
    c->update();
    EXPECT_GE(c->stats().min_distance, c->settings().d_buff - 1e-3) << "cycle " << k;
    const bool giving_way = c->waypoint_progress(0).giving_way;
    held += giving_way ? 1 : 0;
    if (first_near >= 0 && !giving_way && c->waypoint_progress(0).active) ++released;
    const bool within = arms_near(*c);
    if (k >= arrived && within && c->waypoint_progress(0).active) {
      ++near;
      if (first_near < 0) first_near = k;
      EXPECT_TRUE(giving_way) << "cycle " << k;
    }
  }
  const WaypointProgress p0 = c->waypoint_progress(0);
  EXPECT_GT(near, 0);
  EXPECT_EQ(released, 0);  // once near, it holds on: moving off, it would come back at speed
  EXPECT_EQ(p0.outcome, WaypointOutcome::kUnreachable) << to_string(p0.outcome);
  EXPECT_EQ(c->waypoint_progress(1).outcome, WaypointOutcome::kReached);
  const double right_error = (c->tip_pose(1).translation() - below.position).norm();
  EXPECT_LT(right_error, 1e-3);
  EXPECT_GT(held, 0);
  std::printf(
      "left held %d of %d cycles (%d near the right arm at its goal, from cycle %d), %.3f m "
      "from its waypoint at the end; right tip %.5f m from its own\n",
      held, cycles, near, first_near, p0.outcome_distance, right_error);
}

// Ten segments of random waypoints for two arms: in every cycle that an arm is on its joint leg,
// its block of H weighs the leg kLegPriority (100) times joint_leg_weight while the other arm has
// no goal configuration, else once: the QP shares a collision row's motion by the arms' costs, so
// an arm without a goal does not push one on its leg off it.
TEST(Reach, ALegOutweighsAnArmWithoutAGoal) {
  const config::Scenario sc = scenario("scenario3_two_arms");
  auto c = controller(sc);
  std::vector<testing::SphereWaypoints> streams =
      testing::arm_waypoint_streams(sc.waypoints, 59, 2);
  const double diag = sc.controller.damping + sc.controller.smoothing + sc.controller.posture;
  int weighed[2] = {0, 0};  // cycles on a leg with the other arm without / with a goal
  for (int i = 0; i < 10; ++i) {
    for (int a = 0; a < 2; ++a)
      ASSERT_EQ(c->add_waypoint(a, streams[static_cast<std::size_t>(a)].next(5.0)),
                WaypointError::kNone);
    for (int k = 0; k < 5000; ++k) {
      c->update();
      for (int a = 0; a < 2; ++a) {
        if (!c->waypoint_progress(a).joint_leg) continue;
        const bool other_has_goal = c->waypoint_progress(1 - a).goal == GoalSearch::kFound ||
                                    !c->waypoint_progress(1 - a).active;
        const double w = sc.controller.joint_leg_weight * (other_has_goal ? 1.0 : 100.0);
        const int o = c->arm_offset(a);
        for (int j = 0; j < 7; ++j) ASSERT_NEAR(c->qp().H()(o + j, o + j), w + diag, 1e-9) << k;
        ++weighed[other_has_goal ? 1 : 0];
      }
    }
  }
  EXPECT_GT(weighed[0], 0);
  EXPECT_GT(weighed[1], 0);
  std::printf("cycles on a leg: %d with the other arm without a goal, %d with one\n", weighed[0],
              weighed[1]);
}

// Forty segments of random waypoints for two arms (seed 127, T = 5 s): an arm without a goal that
// gave way within d_infl of the other arm, that arm having its goal, gives way in every later
// cycle of its segment while that lasts (it has no goal, the other arm has one). Left to hold only
// while near, it set off whenever the rows let go and came back at speed.
TEST(Reach, AnArmThatHeldNearOneAtItsGoalHoldsOn) {
  const config::Scenario sc = scenario("scenario3_two_arms");
  auto c = controller(sc);
  std::vector<testing::SphereWaypoints> streams =
      testing::arm_waypoint_streams(sc.waypoints, 127, 2);
  bool latched[2] = {false, false};
  int latched_cycles = 0;
  int released = 0;
  for (int i = 0; i < 40; ++i) {
    for (int a = 0; a < 2; ++a) {
      ASSERT_EQ(c->add_waypoint(a, streams[static_cast<std::size_t>(a)].next(5.0)),
                WaypointError::kNone);
      latched[a] = false;
    }
    for (int k = 0; k < 5000; ++k) {
      c->update();
      const bool near = arms_near(*c);
      for (int a = 0; a < 2; ++a) {
        const WaypointProgress& p = c->waypoint_progress(a);
        const bool other_has_goal = c->waypoint_progress(1 - a).goal == GoalSearch::kFound;
        if (!p.active || p.goal == GoalSearch::kFound || !other_has_goal) latched[a] = false;
        if (latched[a]) {
          ++latched_cycles;
          released += p.giving_way ? 0 : 1;
        }
        if (p.active && p.giving_way && near && other_has_goal && p.goal != GoalSearch::kFound)
          latched[a] = true;
      }
    }
  }
  EXPECT_GT(latched_cycles, 0);
  EXPECT_EQ(released, 0);
  std::printf("cycles after holding near an arm at its goal: %d, of them not holding: %d\n",
              latched_cycles, released);
}

// The right arm reaches across toward the left one in 3 s, the left arm holding its pose.
void reach_across(Controller& c) {
  const Eigen::Isometry3d left = c.tip_pose(0);
  const Eigen::Isometry3d right = c.tip_pose(1);
  ASSERT_EQ(c.add_waypoint(0, pose_waypoint(left.translation(), left.linear(), 3.0, 30)),
            WaypointError::kNone);
  const Waypoint across = pose_waypoint(right.translation() + Eigen::Vector3d(0.1, 0.25, -0.1),
                                        right.linear(), 3.0, 31);
  EXPECT_EQ(run_segment(c, 1, across).outcome, WaypointOutcome::kReached);
}

// The largest joint angle of `arm` from q, continuous joints the short way [rad].
double joints_from(const Controller& c, int arm, const Eigen::VectorXd& q) {
  double d = 0.0;
  for (int j = 0; j < c.arm_dof(arm); ++j) {
    d = std::fmax(
        d, std::abs(joint_move(c.arm_model(arm).joint(j), c.q()[c.arm_offset(arm) + j], q[j])));
  }
  return d;
}

struct MakingRoom {
  GoalSearch left_goal_first = GoalSearch::kNone;  // when the right arm began to give way
  int gave_way = 0;                                // cycles
  double closest = 0.0;  // the right arm to its posture while giving way [rad]
  WaypointProgress left;
  WaypointProgress right;
};

// After reach_across: the left arm's waypoint is `target` (none: where the right tip is then) and
// the right arm's 2 m out (no goal configuration at all), both in 6 s.
MakingRoom run_making_room(const config::Scenario& sc,
                           const std::optional<Eigen::Vector3d>& target) {
  auto c = controller(sc);
  reach_across(*c);
  MakingRoom r;
  const Eigen::VectorXd posture = config::initial_configuration(sc).segment(7, 7);
  r.closest = joints_from(*c, 1, posture);
  const Waypoint onto = pose_waypoint(target.value_or(c->tip_pose(1).translation()),
                                      c->tip_pose(0).linear(), 6.0, 32);
  const Waypoint out = pose_waypoint(c->tip_pose(1).translation() + Eigen::Vector3d(0, -2.0, 0),
                                     c->tip_pose(1).linear(), 6.0, 33);
  EXPECT_EQ(c->add_waypoint(1, out), WaypointError::kNone);
  EXPECT_EQ(c->add_waypoint(0, onto), WaypointError::kNone);
  const int cycles = static_cast<int>(std::lround(onto.duration / c->dt()));
  for (int k = 0; k < cycles; ++k) {
    c->update();
    EXPECT_GE(c->stats().min_distance, c->settings().d_buff - 1e-3) << "cycle " << k;
    if (!c->waypoint_progress(1).giving_way) continue;
    if (r.gave_way++ == 0) r.left_goal_first = c->waypoint_progress(0).goal;
    r.closest = std::fmin(r.closest, joints_from(*c, 1, posture));
  }
  r.left = c->waypoint_progress(0);
  r.right = c->waypoint_progress(1);
  EXPECT_EQ(r.right.outcome, WaypointOutcome::kUnreachable) << to_string(r.right.outcome);
  std::printf(
      "left arm %s, %.4f m from its waypoint; right arm giving way %d of %d cycles, %.4f rad "
      "from its posture at the closest\n",
      to_string(r.left.outcome), r.left.outcome_distance, r.gave_way, cycles, r.closest);
  return r;
}

// Then the left arm's waypoint is where the right tip is: no goal configuration clear of the
// right arm. Neither arm has a goal; the right arm, the later one, goes back to its posture, and
// the left arm, searching again once it is there, finds a goal and reaches its waypoint. (With
// the rule turned off the right arm stays where it is, 0.65 rad from its posture, and the left
// arm's search finds no goal.)
TEST(Reach, OfTwoArmsWithoutAGoalTheLaterMakesRoom) {
  const MakingRoom r = run_making_room(scenario("scenario3_two_arms"), std::nullopt);
  EXPECT_NE(r.left_goal_first, GoalSearch::kFound);
  EXPECT_LT(r.closest, 0.01);
  EXPECT_EQ(r.left.goal, GoalSearch::kFound);
  EXPECT_EQ(r.left.outcome, WaypointOutcome::kReached) << to_string(r.left.outcome);
}

// Then the left arm's waypoint is low in front of the right arm's base, under its forearm: the
// left arm finds a goal configuration, but only the fallback, its straight path through the
// right arm. The right arm, with no goal, goes back to its posture rather than holding in that
// path, and the left arm gets there. (With the rule turned off the right arm holds 0.63 rad from
// its posture and the left arm's outcome is BLOCKED.)
TEST(Reach, AnArmInTheWayOfABlockedLegGoesBackToItsPosture) {
  const MakingRoom r =
      run_making_room(scenario("scenario3_two_arms"), Eigen::Vector3d(0.45, -0.35, 0.05));
  EXPECT_EQ(r.left_goal_first, GoalSearch::kFound);
  EXPECT_LT(r.closest, 0.01);
  EXPECT_EQ(r.left.outcome, WaypointOutcome::kReached) << to_string(r.left.outcome);
}

// A pose of a configuration far from the start in joint space (elbow and wrist turned over):
// the Cartesian segment alone does not get there, the goal search and its joint leg do.
TEST(Reach, AnotherArmConfigurationIsReachedByItsLeg) {
  config::Scenario sc = scenario("scenario1_floor");
  auto c = controller(sc);
  Eigen::VectorXd flipped(7);
  flipped << -0.87, 0.95, 1.81, -0.29, 2.92, 0.05, -0.09;
  const Eigen::Isometry3d goal = tip_at(c->arm_model(0), flipped);
  const Waypoint w = pose_waypoint(goal.translation(), goal.linear(), 6.0, 10);
  bool leg = false;
  const WaypointProgress p = run_segment(*c, 0, w, &leg);
  EXPECT_EQ(p.outcome, WaypointOutcome::kReached)
      << to_string(p.outcome) << " " << p.outcome_distance;
  EXPECT_TRUE(leg);
  sc.controller.goal_search_budget = 0;  // no search: the Cartesian segment alone
  auto alone = controller(sc);
  const WaypointProgress q = run_segment(*alone, 0, w);
  EXPECT_NE(q.outcome, WaypointOutcome::kReached) << q.outcome_distance;
  std::printf("with the goal search: %.5f m; the Cartesian segment alone: %.5f m\n",
              p.outcome_distance, q.outcome_distance);
}

// The same pose from a start whose continuous joints have turned whole turns away (a base
// wound up by earlier motion): the goal and its leg take them the short way, so the leg fits in
// the segment and no joint turns by more than pi (a goal at the search's seed angles would ask a
// 4 pi turn, which no 6 s leg fits).
TEST(Reach, ALegTurnsContinuousJointsTheShortWay) {
  const config::Scenario sc = scenario("scenario1_floor");
  auto c = controller(sc);
  const ArmModel& m = c->arm_model(0);
  Eigen::VectorXd flipped(7);
  flipped << -0.87, 0.95, 1.81, -0.29, 2.92, 0.05, -0.09;
  const Eigen::Isometry3d goal = tip_at(m, flipped);
  Eigen::VectorXd start = c->q();
  start[0] += 4.0 * M_PI;
  start[2] -= 2.0 * M_PI;
  ASSERT_TRUE(m.joint(0).continuous && m.joint(2).continuous);
  c->reset(start);
  bool leg = false;
  const WaypointProgress p =
      run_segment(*c, 0, pose_waypoint(goal.translation(), goal.linear(), 6.0, 11), &leg);
  EXPECT_EQ(p.outcome, WaypointOutcome::kReached)
      << to_string(p.outcome) << " " << p.outcome_distance;
  EXPECT_TRUE(leg);
  for (int j = 0; j < m.dof(); ++j) {
    if (m.joint(j).continuous) {
      EXPECT_LT(std::abs(c->q()[j] - start[j]), M_PI) << j;
    }
  }
}

// A sphere 5 mm from the forearm (d_buff 20 mm): the arm climbs out at escape_speed at most,
// reports it, and is out within a second, every cycle solved (no softening, no hold).
TEST(Reach, AnArmInsideTheBufferClimbsOutAtTheEscapeSpeed) {
  const config::Scenario sc = scenario("scenario1_floor");
  auto c = controller(sc);
  const ArmModel& m = c->arm_model(0);
  ArmData data(m);
  forward_kinematics(m, c->q(), data);
  const Eigen::Isometry3d& forearm =
      data.link_pose[static_cast<std::size_t>(m.link_index("ForeArm_Link"))];
  // On the forearm's axis (overlapping), then moved out along the pair's normal to 5 mm.
  int id = -1;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = forearm * Eigen::Vector3d(0, -0.1, 0);
  ASSERT_EQ(c->collision_world().add_obstacle(Shape::sphere({0, 0, 0}, 0.05), pose,
                                              Eigen::Vector3d::Zero(), id),
            ObstacleStatus::kOk);
  const CollisionWorld& world = c->collision_world();
  const auto nearest_obstacle_pair = [&] {
    int best = -1;
    for (int k = 0; k < world.num_pairs(); ++k) {
      const PairState& p = world.pair(k);
      if (!p.within_influence || p.body_b.kind != BodyKind::kObstacle) continue;
      if (best < 0 || p.distance < world.pair(best).distance) best = k;
    }
    return best;
  };
  double d = 0.0;
  int pair = -1;
  for (int step = 0; step < 20; ++step) {  // the normal changes as the sphere moves: iterate
    c->build();
    pair = nearest_obstacle_pair();
    ASSERT_GE(pair, 0);
    d = world.pair(pair).distance;
    if (std::abs(d - 0.005) < 1e-4) break;
    pose.translation() -= world.pair(pair).normal * (0.005 - d);  // normal: from B to A
    ASSERT_EQ(c->collision_world().move_obstacle(id, pose, Eigen::Vector3d::Zero()),
              ObstacleStatus::kOk);
  }
  ASSERT_NEAR(d, 0.005, 1e-4);
  ASSERT_NE(c->pair_name(pair).find("obstacle"), std::string::npos);
  c->update();
  EXPECT_TRUE(c->waypoint_progress(0).inside_buffer);
  EXPECT_GE(c->stats().pairs_inside_buffer, 1);
  int out_at = -1;
  for (int k = 0; k < 1000; ++k) {
    c->update();
    ASSERT_TRUE(c->stats().outcome == CycleOutcome::kOk ||
                c->stats().outcome == CycleOutcome::kAccelerationRelaxed)
        << "cycle " << k << ": " << c->stats().reason;
    const double now = c->collision_world().pair(pair).distance;
    // Up to escape_speed, and a little more: the damper's xi (d_buff - d) is the other bound,
    // and the linearised distance is not the true one to rounding.
    EXPECT_LE(now - d, c->settings().escape_speed * c->dt() * 1.05 + 1e-7) << "cycle " << k;
    if (d < sc.controller.d_buff) {  // inside: only out
      EXPECT_GE(now, d - 1e-7) << "cycle " << k;
    }
    d = now;
    if (out_at < 0 && !c->waypoint_progress(0).inside_buffer) out_at = k;
  }
  EXPECT_GE(d, sc.controller.d_buff - 1e-3);
  EXPECT_GE(out_at, 0);
  std::printf("out of the buffer after %d cycles (escape_speed %.3f m/s): %.4f m\n", out_at,
              c->settings().escape_speed, d);
}

}  // namespace
}  // namespace ikinqp
