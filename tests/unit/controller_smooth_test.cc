// The smooth reference (ControllerSettings::jerk_limit): a joint limit engages without a jump of
// the reference acceleration (its braking profile has jerk jerk_limit), a collision row too with
// collision_jerk (the pair's braking profile), else with the acceleration's change per cycle
// within the cap (20 jerk_limit dt), except in cycles flagged relaxed, and the hard constraints
// still hold.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>

#include "controller_fixture.h"
#include "ikinqp/controller.h"

namespace ikinqp {
namespace {

using testing::controller;
using testing::scenario;

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Motion {
  double peak_jerk = 0.0;  // max |a_k - a_{k-1}| / dt over cycles not flagged relaxed, from
                           // cycle `from` on [rad/s^3]
  int relaxed = 0;         // cycles flagged relaxed
  int cycles = 0;
  // The same peak over the cycles before any pair first comes within 1 mm of d_buff (while rows
  // engage and brake, before the arm slides along the obstacle).
  double peak_jerk_approach = 0.0;
  double closest_to_limit = kInf;  // of joint 4 to its lower limit [rad]
  double min_distance = kInf;      // over checked pairs [m]
  bool limits_held = true;         // position and velocity limits at every cycle
};

// Runs `cycles` updates, calling `before(k)` ahead of each; the jerk of cycle k is the change of
// the reference acceleration it made, known from a() alone (the oracle needs no internals).
template <typename Before>
Motion run(Controller& c, int cycles, int from, Before before) {
  Motion r;
  bool arrived = false;
  Eigen::VectorXd a_prev = c.a();
  for (int k = 0; k < cycles; ++k) {
    before(k);
    c.update();
    const CycleStats& s = c.stats();
    const double jerk = ((c.a() - a_prev) / c.dt()).cwiseAbs().maxCoeff();
    a_prev = c.a();
    ++r.cycles;
    if (s.outcome == CycleOutcome::kAccelerationRelaxed) {
      EXPECT_TRUE(s.jerk_relaxed || s.acceleration_scale > 1.0) << "cycle " << k;
      ++r.relaxed;
    } else {
      EXPECT_FALSE(s.jerk_relaxed) << "cycle " << k;
      EXPECT_EQ(s.outcome, CycleOutcome::kOk) << "cycle " << k << ": " << s.reason;
      if (k >= from) r.peak_jerk = std::max(r.peak_jerk, jerk);
    }
    arrived = arrived || s.min_distance < c.settings().d_buff + 1e-3;
    if (!arrived && s.outcome == CycleOutcome::kOk && k >= from) {
      r.peak_jerk_approach = std::max(r.peak_jerk_approach, jerk);
    }
    r.min_distance = std::min(r.min_distance, s.min_distance);
    const ArmModel& m = c.arm_model(0);
    r.closest_to_limit = std::min(r.closest_to_limit, c.q()[3] - m.q_min()[3]);
    for (int j = 0; j < m.dof(); ++j) {
      if (c.q()[j] < m.q_min()[j] - 1e-9 || c.q()[j] > m.q_max()[j] + 1e-9 ||
          std::abs(c.v()[j]) > m.velocity_limit()[j] + 1e-9) {
        r.limits_held = false;
      }
    }
  }
  return r;
}

// Joint 4 pulled by a strong posture term toward -3 rad, beyond its -2.66 rad limit, at full
// speed.
config::Scenario joint_into_limit(double jerk_limit, double follow_jerk = 0.0) {
  config::Scenario sc = scenario("scenario1_floor");
  sc.controller.jerk_limit = jerk_limit;
  sc.controller.follow_jerk = follow_jerk;
  sc.controller.posture = 10.0;
  sc.controller.posture_gain = 5.0;
  sc.arms[0].q_posture = sc.arms[0].q_init;
  sc.arms[0].q_posture[3] = -3.0;
  // No collision geometry: the self-collision rows would stop the elbow first.
  sc.arms[0].collision.shapes.clear();
  sc.environment.clear();
  return sc;
}

// The pull starts as a step of the cost at cycle 0 (capped, not a constraint): measured from
// cycle 10 on, when the joint runs at its velocity limit and then brakes for its position limit.
TEST(ControllerSmooth, JointDrivenIntoItsLimitRampsItsAcceleration) {
  const config::Scenario sc = joint_into_limit(100.0);
  auto c = controller(sc);
  const Motion r = run(*c, 4000, 10, [](int) {});
  std::printf(
      "joint into limit, jerk_limit 100: peak |jerk| %.2f rad/s^3, %d of %d relaxed, "
      "closest %.4f rad\n",
      r.peak_jerk, r.relaxed, r.cycles, r.closest_to_limit);
  EXPECT_TRUE(r.limits_held);
  EXPECT_LT(r.closest_to_limit, 0.01);  // it did reach the limit: the test is not vacuous
  EXPECT_LE(r.peak_jerk, 100.0 * (1.0 + 1e-6));
  EXPECT_LE(r.relaxed, r.cycles / 100);
}

// With follow_jerk the reference follows the optimum within the hard bounds, which has a kink
// where the braking curve takes over: the follower's profile keeps the jerk within follow_jerk.
TEST(ControllerSmooth, TheFollowerKeepsItsJerkIntoALimit) {
  auto c = controller(joint_into_limit(100.0, 80.0));
  const Motion r = run(*c, 4000, 10, [](int) {});
  std::printf("joint into limit, follow_jerk 80: peak |jerk| %.2f rad/s^3, %d relaxed\n",
              r.peak_jerk, r.relaxed);
  EXPECT_TRUE(r.limits_held);
  EXPECT_LT(r.closest_to_limit, 0.01);
  EXPECT_LE(r.peak_jerk, 80.0 * (1.0 + 1e-6));
  EXPECT_EQ(r.relaxed, 0);
}

// The same motion without the jerk bound: the braking curve engages with a jump (what the bound
// removes; shows the check above can fail).
TEST(ControllerSmooth, WithoutTheBoundTheLimitEngagesWithAJump) {
  auto c = controller(joint_into_limit(0.0));
  const Motion r = run(*c, 4000, 10, [](int) {});
  std::printf("joint into limit, no jerk limit: peak |jerk| %.1f rad/s^3\n", r.peak_jerk);
  EXPECT_TRUE(r.limits_held);
  EXPECT_GT(r.peak_jerk, 1000.0);
}

// A static sphere in the tip's path to a waypoint: the pair's row engages within the cap.
Motion approach_obstacle(double jerk_limit, double collision_jerk, double* closest_obstacle) {
  config::Scenario sc = scenario("scenario1_floor");
  sc.controller.jerk_limit = jerk_limit;
  sc.controller.collision_jerk = collision_jerk;
  sc.controller.follow_jerk = 0.0;     // the rows' own profile
  sc.controller.segment_settle = 0.0;  // the motion over the whole 2 s this approach was set on
  auto c = controller(sc);
  const Eigen::Vector3d start = c->tip_pose(0).translation();
  Waypoint w;
  w.position = start + Eigen::Vector3d(0.0, 0.4, 0.0);
  w.orientation = Eigen::Quaterniond(c->tip_pose(0).linear());
  w.duration = 2.0;
  EXPECT_EQ(c->add_waypoint(0, w), WaypointError::kNone);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = start + Eigen::Vector3d(0.0, 0.25, 0.0);
  int id = -1;
  EXPECT_EQ(c->collision_world().add_obstacle(Shape::sphere({0, 0, 0}, 0.05), pose,
                                              Eigen::Vector3d::Zero(), id),
            ObstacleStatus::kOk);
  *closest_obstacle = kInf;
  return run(*c, 4000, 0, [&](int) {
    for (int p = 0; p < c->collision_world().num_pairs(); ++p) {
      const PairState& ps = c->collision_world().pair(p);
      if (ps.within_influence && ps.body_b.kind == BodyKind::kObstacle) {
        *closest_obstacle = std::min(*closest_obstacle, ps.distance);
      }
    }
  });
}

TEST(ControllerSmooth, ObstacleApproachedWithTheJerkBound) {
  double closest = kInf;
  const Motion r = approach_obstacle(100.0, 10.0, &closest);
  std::printf(
      "obstacle approach: peak |jerk| %.2f rad/s^3 (%.2f until within 1 mm of d_buff), %d of %d "
      "relaxed, closest %.4f m\n",
      r.peak_jerk, r.peak_jerk_approach, r.relaxed, r.cycles, closest);
  EXPECT_TRUE(r.limits_held);
  EXPECT_GE(r.min_distance, 0.02 - 1e-3);
  EXPECT_LT(closest, 0.03);                             // the row did engage
  EXPECT_LE(r.peak_jerk, 20.0 * 100.0 * (1.0 + 1e-6));  // the cap
  // The rows engage and brake the tip on their profile: the jerk stays within jerk_limit until
  // the pair is at d_buff (then the arm slides along the sphere; the cap bounds that).
  EXPECT_LE(r.peak_jerk_approach, 100.0 * (1.0 + 1e-6));
  EXPECT_LE(r.relaxed, r.cycles / 100);
}

// Without collision_jerk the rows' bound steps when it engages (the braking curve at 0.065 m, the
// damper at d_buff): the check above can fail.
TEST(ControllerSmooth, WithoutTheRowProfileTheRowEngagesWithAJump) {
  double closest = kInf;
  const Motion r = approach_obstacle(100.0, 0.0, &closest);
  std::printf(
      "obstacle approach, no collision_jerk: peak |jerk| %.1f until within 1 mm of d_buff\n",
      r.peak_jerk_approach);
  EXPECT_GE(r.min_distance, 0.02 - 1e-3);
  EXPECT_GT(r.peak_jerk_approach, 1000.0);
}

TEST(ControllerSmooth, WithoutTheBoundTheObstacleRowEngagesWithAJump) {
  double closest = kInf;
  const Motion r = approach_obstacle(0.0, 0.0, &closest);
  std::printf("obstacle approach, no jerk limit: peak |jerk| %.1f rad/s^3, closest %.4f m\n",
              r.peak_jerk, closest);
  EXPECT_GE(r.min_distance, 0.02 - 1e-3);
  EXPECT_LT(closest, 0.03);
  EXPECT_GT(r.peak_jerk, 2000.0);
}

TEST(ControllerSmooth, SettingsAreChecked) {
  config::Scenario sc = scenario("scenario1_floor");
  sc.controller.acceleration_limit = 0.0;
  sc.controller.jerk_limit = 100.0;
  EXPECT_THROW(config::make_controller(sc), std::invalid_argument);
  sc.controller.acceleration_limit = 10.0;
  sc.controller.jerk_limit = -1.0;
  EXPECT_THROW(config::make_controller(sc), std::invalid_argument);
  sc.controller.jerk_limit = 100.0;
  sc.controller.collision_jerk = -1.0;
  EXPECT_THROW(config::make_controller(sc), std::invalid_argument);
}

}  // namespace
}  // namespace ikinqp
