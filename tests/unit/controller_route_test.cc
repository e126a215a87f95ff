// The route to a lone arm's goal: a segment whose path runs through the ball takes a leg at once,
// one whose path is clear keeps its Cartesian line, and a leg whose straight path is blocked goes
// by a via configuration.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "allocation_counter.h"
#include "controller_fixture.h"
#include "ikinqp/controller.h"

namespace ikinqp {
namespace {

using testing::controller;
using testing::pose_waypoint;
using testing::scenario;

const Eigen::Vector3d kBall(-0.25, 0.2, 0.5);  // config/scenario2_sphere.yaml
constexpr double kBallRadius = 0.1;

// Distance from c to the segment a-b [m].
double segment_distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                        const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a;
  const double s = std::clamp((c - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (a + s * ab - c).norm();
}

struct SegmentRun {
  WaypointProgress end;  // the progress of the segment's last cycle
  int first_leg_cycle = -1;
  double max_path_error = 0.0;  // the tip from the segment's straight line [m]
  Eigen::VectorXd first_goal;   // the first goal configuration found (empty: none) [rad]
  bool searched_again = false;  // the search ran again after that goal
};

// One waypoint's segment; every cycle keeps d_buff - 1 mm.
SegmentRun run(Controller& c, const Waypoint& w) {
  SegmentRun r;
  const Eigen::Vector3d start = c.tip_pose(0).translation();
  EXPECT_EQ(c.add_waypoint(0, w), WaypointError::kNone);
  const int cycles = static_cast<int>(std::lround(w.duration / c.dt()));
  for (int k = 0; k < cycles; ++k) {
    c.update();
    EXPECT_GE(c.stats().min_distance, c.settings().d_buff - 1e-3) << "cycle " << k;
    if (r.first_leg_cycle < 0 && c.waypoint_progress(0).joint_leg) r.first_leg_cycle = k;
    r.max_path_error = std::fmax(r.max_path_error,
                                 segment_distance(start, w.position, c.tip_pose(0).translation()));
    const GoalSearch goal = c.waypoint_progress(0).goal;
    if (goal == GoalSearch::kFound && r.first_goal.size() == 0)
      r.first_goal = c.goal_configuration(0);
    r.searched_again =
        r.searched_again || (r.first_goal.size() > 0 && goal == GoalSearch::kSearching);
  }
  r.end = c.waypoint_progress(0);
  return r;
}

// A waypoint of the paper's kind (on the 0.9 m sphere, the tool facing out) whose straight line
// from the start passes 7 mm from the ball's centre, in 5 s: the route check finds the segment's
// path and the straight leg blocked, so a leg by a via configuration starts within its cycles
// (under 0.1 s) and reaches the waypoint, the tip leaving the line by more than the ball's
// radius. The Cartesian segment alone (no goal search) does not get there. A short move away
// from the ball keeps its Cartesian line: no leg, the tip on the line.
TEST(Route, ASegmentThroughTheBallGoesRoundIt) {
  config::Scenario sc = scenario("scenario2_sphere");
  auto c = controller(sc);
  const Eigen::Isometry3d start = c->tip_pose(0);
  const Eigen::Vector3d direction = kBall + 0.6 * (kBall - start.translation());
  const Waypoint w = sphere_waypoint(sc.waypoints.centre, sc.waypoints.radius, direction, 5.0);
  ASSERT_LT(segment_distance(start.translation(), w.position, kBall), 0.01);
  const SegmentRun through = run(*c, w);
  EXPECT_EQ(through.end.outcome, WaypointOutcome::kReached)
      << to_string(through.end.outcome) << " " << through.end.outcome_distance;
  EXPECT_TRUE(through.end.via_leg);
  EXPECT_GE(through.first_leg_cycle, 0);
  EXPECT_LT(through.first_leg_cycle, 100);
  EXPECT_GT(through.max_path_error, kBallRadius);

  auto short_move = controller(sc);
  const Waypoint aside =
      pose_waypoint(start.translation() + Eigen::Vector3d(0.0, -0.3, 0.0), start.linear(), 5.0, 1);
  ASSERT_GT(segment_distance(start.translation(), aside.position, kBall), 5.0 * kBallRadius);
  const SegmentRun clear = run(*short_move, aside);
  EXPECT_EQ(clear.end.outcome, WaypointOutcome::kReached)
      << to_string(clear.end.outcome) << " " << clear.end.outcome_distance;
  EXPECT_EQ(clear.first_leg_cycle, -1);
  EXPECT_LT(clear.max_path_error, 1e-3);

  sc.controller.goal_search_budget = 0;
  auto alone = controller(sc);
  const SegmentRun cartesian = run(*alone, w);
  EXPECT_NE(cartesian.end.outcome, WaypointOutcome::kReached) << cartesian.end.outcome_distance;
  std::printf(
      "through the ball: a leg from cycle %d, the tip up to %.3f m off the line, "
      "reached; the Cartesian segment alone ends %.3f m short; the short move: %.2g m off "
      "its line\n",
      through.first_leg_cycle, through.max_path_error, cartesian.end.outcome_distance,
      clear.max_path_error);
}

// The route's checks, its via leg and the hand-over at the via allocate nothing: the through-
// the-ball waypoint's whole segment counted (the positive control shows the counter counts).
TEST(Route, ChecksAndViaLegsAllocateNothing) {
  IKINQP_SKIP_IF_ALLOCATIONS_UNCOUNTED();
  const config::Scenario sc = scenario("scenario2_sphere");
  auto c = controller(sc);
  const Eigen::Vector3d direction = kBall + 0.6 * (kBall - c->tip_pose(0).translation());
  const Waypoint w = sphere_waypoint(sc.waypoints.centre, sc.waypoints.radius, direction, 5.0);
  ASSERT_EQ(c->add_waypoint(0, w), WaypointError::kNone);
  c->update();  // warm-up
  {
    testing::AllocationScope scope;
    const Eigen::VectorXd positive_control = Eigen::VectorXd::Zero(64);
    EXPECT_GE(scope.count(), 1) << "the counter does not count";
  }
  long allocations = 0;
  bool via = false;
  {
    testing::AllocationScope scope;
    for (int k = 1; k < 5000; ++k) {
      c->update();
      via = via || c->waypoint_progress(0).via_leg;
    }
    allocations = scope.count();
  }
  EXPECT_TRUE(via);
  EXPECT_EQ(c->waypoint_progress(0).outcome, WaypointOutcome::kReached);
  EXPECT_EQ(allocations, 0);
}

// The arm somewhere on the straight joint path from `from` to `to` (the short way, 20 points)
// is within d_buff of the ball: an independent check of what the controller's route found.
bool straight_leg_blocked(Controller& c, const Eigen::VectorXd& from, const Eigen::VectorXd& to) {
  const ArmModel& m = c.arm_model(0);
  std::vector<ArmData> data{ArmData(m)};
  Eigen::VectorXd q(m.dof());
  for (int k = 1; k <= 20; ++k) {
    for (int j = 0; j < m.dof(); ++j)
      q[j] = from[j] + k / 20.0 * joint_move(m.joint(j), from[j], to[j]);
    forward_kinematics(m, q, data[0]);
    CollisionWorld& world = c.collision_world();
    world.probe(data);
    for (int p = 0; p < world.num_pairs(); ++p) {
      if (world.pair(p).within_influence && world.pair(p).distance < c.settings().d_buff)
        return true;
    }
  }
  return false;
}

// Scenario 2's waypoints (seed 31, T = 5 s): a segment whose leg goes by a via configuration had
// its straight leg blocked (checked here on its own), and most such legs arrive.
TEST(Route, ABlockedLegGoesByAViaConfiguration) {
  const config::Scenario sc = scenario("scenario2_sphere");
  auto c = controller(sc);
  auto streams = testing::arm_waypoint_streams(sc.waypoints, 31, 1);
  int via = 0;
  int reached = 0;
  for (int i = 0; i < 60; ++i) {
    const Eigen::VectorXd q_start = c->q();
    Waypoint w = streams[0].next(5.0);
    w.id = i;
    const SegmentRun r = run(*c, w);
    if (!r.end.via_leg) continue;
    ++via;
    EXPECT_EQ(r.end.goal, GoalSearch::kFound);
    EXPECT_GE(r.first_leg_cycle, 0);
    EXPECT_LT(r.first_leg_cycle, 300) << "segment " << i;
    EXPECT_TRUE(straight_leg_blocked(*c, q_start, c->goal_configuration(0))) << "segment " << i;
    if (r.end.outcome == WaypointOutcome::kReached) ++reached;
  }
  std::printf("%d of 60 segments went by a via configuration, %d of them reached\n", via, reached);
  EXPECT_GE(via, 3);
  EXPECT_GE(reached, via - 1);
}

// Scenario 2's waypoints (five seeds, T = 5 s, each stream 100 segments): when no route to the
// first goal found is clear (its straight leg blocked, checked here on its own, and no via
// fitting), the search goes on and takes another goal configuration, and those segments arrive
// (before the search went on, all five ended 0.01-0.19 m short on the first goal's leg).
TEST(Route, ABlockedRouteSearchesOnForAnotherConfiguration) {
  const config::Scenario sc = scenario("scenario2_sphere");
  int searched_on = 0;
  int reached = 0;
  for (const std::uint64_t seed : {31, 47, 71, 97, 101}) {
    auto c = controller(sc);
    auto streams = testing::arm_waypoint_streams(sc.waypoints, seed, 1);
    for (int i = 0; i < 100; ++i) {
      const Eigen::VectorXd q_start = c->q();
      Waypoint w = streams[0].next(5.0);
      w.id = i;
      const SegmentRun r = run(*c, w);
      if (!r.searched_again) continue;
      ++searched_on;
      EXPECT_TRUE(straight_leg_blocked(*c, q_start, r.first_goal))
          << "seed " << seed << " segment " << i;
      EXPECT_EQ(r.end.goal, GoalSearch::kFound);
      EXPECT_GT((c->goal_configuration(0) - r.first_goal).norm(), 0.1);
      if (r.end.outcome == WaypointOutcome::kReached) ++reached;
    }
  }
  std::printf("%d of 500 segments searched on past a goal without a clear route, %d reached\n",
              searched_on, reached);
  EXPECT_GE(searched_on, 3);
  EXPECT_GE(reached, searched_on - 1);
}

}  // namespace
}  // namespace ikinqp
