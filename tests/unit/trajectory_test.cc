#include "ikinqp/trajectory.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "ikinqp/so3.h"

namespace ikinqp {
namespace {

Eigen::Isometry3d pose(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = p;
  t.linear() = q.toRotationMatrix();
  return t;
}

Waypoint waypoint(const Eigen::Vector3d& p, const Eigen::Quaterniond& q, double duration,
                  bool replace = false) {
  Waypoint w;
  w.position = p;
  w.orientation = q;
  w.duration = duration;
  w.replace = replace;
  return w;
}

Eigen::Isometry3d as_pose(const PoseSample& s) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = s.position;
  t.linear() = s.rotation;
  return t;
}

TEST(So3, LogInvertsExpUpToPi) {
  for (double angle : {0.0, 1e-9, 1e-4, 0.5, 2.0, 3.1, 3.14159}) {
    const Eigen::Vector3d w = angle * Eigen::Vector3d(1, -2, 0.5).normalized();
    EXPECT_LT((so3_log(so3_exp(w)) - w).norm(), 1e-9) << angle;
  }
  // exp against Eigen's AngleAxis: an independent construction
  const Eigen::Vector3d w(0.3, -0.2, 0.9);
  EXPECT_TRUE(
      so3_exp(w).isApprox(Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix(), 1e-12));
}

TEST(TimeScaling, EndsAndDerivative) {
  for (Profile profile : {Profile::kVersine, Profile::kQuintic}) {
    double s = 0, ds = 0;
    time_scaling(profile, 0.0, s, ds);
    EXPECT_DOUBLE_EQ(s, 0.0);
    EXPECT_NEAR(ds, 0.0, 1e-15);
    time_scaling(profile, 1.0, s, ds);
    EXPECT_NEAR(s, 1.0, 1e-15);
    EXPECT_NEAR(ds, 0.0, 1e-12);
    for (double tau = 0.05; tau < 1.0; tau += 0.1) {  // ds against a central difference of s
      double sp = 0, sm = 0, unused = 0;
      time_scaling(profile, tau + 1e-6, sp, unused);
      time_scaling(profile, tau - 1e-6, sm, unused);
      time_scaling(profile, tau, s, ds);
      EXPECT_NEAR(ds, (sp - sm) / 2e-6, 1e-7);
    }
  }
}

// Second derivative at the ends: the versine's is pi^2/2, the quintic's zero.
TEST(TimeScaling, EndAccelerationOnlyForVersine) {
  auto dds = [](Profile profile, double tau) {
    double a = 0, b = 0, unused = 0;
    time_scaling(profile, tau, unused, a);
    time_scaling(profile, tau + 1e-6, unused, b);
    return (b - a) / 1e-6;
  };
  EXPECT_NEAR(dds(Profile::kVersine, 0.0), M_PI * M_PI / 2, 1e-4);
  EXPECT_NEAR(dds(Profile::kQuintic, 0.0), 0.0, 1e-4);
  EXPECT_NEAR(dds(Profile::kQuintic, 1.0 - 1e-6), 0.0, 1e-4);
}

// The cruise profile: its ends, ds against a central difference of s, and its stated peaks of
// speed, acceleration and jerk, found by sampling (differences of ds).
TEST(CruiseScaling, EndsDerivativeAndPeaks) {
  for (const double ramp : {0.02, 0.1, 0.3, 0.5}) {
    double s = 0, ds = 0;
    cruise_scaling(ramp, 0.0, s, ds);
    EXPECT_DOUBLE_EQ(s, 0.0);
    EXPECT_DOUBLE_EQ(ds, 0.0);
    cruise_scaling(ramp, 1.0, s, ds);
    EXPECT_NEAR(s, 1.0, 1e-15);
    EXPECT_NEAR(ds, 0.0, 1e-15);
    const double h = 1e-5;
    double speed = 0.0, acceleration = 0.0, jerk = 0.0, dds_before = 0.0;
    for (double tau = 0.5 * h; tau < 1.0; tau += h) {
      double sp = 0, sm = 0, dsp = 0, dsm = 0;
      cruise_scaling(ramp, tau + 0.5 * h, sp, dsp);
      cruise_scaling(ramp, tau - 0.5 * h, sm, dsm);
      cruise_scaling(ramp, tau, s, ds);
      ASSERT_NEAR(ds, (sp - sm) / h, 1e-6) << ramp << " " << tau;
      const double dds = (dsp - dsm) / h;
      speed = std::max(speed, ds);
      acceleration = std::max(acceleration, std::abs(dds));
      if (tau > h) jerk = std::max(jerk, std::abs(dds - dds_before) / h);
      dds_before = dds;
    }
    EXPECT_NEAR(speed, 1.0 / (1.0 - ramp), 1e-9);
    EXPECT_NEAR(acceleration, 1.5 / (ramp * (1.0 - ramp)), 1e-3 * acceleration);
    EXPECT_NEAR(jerk, 6.0 / (ramp * ramp * (1.0 - ramp)), 1e-2 * jerk);
  }
}

TEST(Validate, RejectsBadWaypoints) {
  const Eigen::Quaterniond unit = Eigen::Quaterniond::Identity();
  EXPECT_EQ(validate(waypoint({0.1, 0, 0.5}, unit, 2.0)), WaypointError::kNone);
  EXPECT_EQ(validate(waypoint({NAN, 0, 0.5}, unit, 2.0)), WaypointError::kNonFinite);
  EXPECT_EQ(validate(waypoint({0, 0, 0}, Eigen::Quaterniond(NAN, 0, 0, 0), 2.0)),
            WaypointError::kNonFinite);
  EXPECT_EQ(validate(waypoint({0, 0, 0}, unit, std::numeric_limits<double>::infinity())),
            WaypointError::kNonFinite);
  EXPECT_EQ(validate(waypoint({0, 0, 0}, Eigen::Quaterniond(1, 0.1, 0, 0), 2.0)),
            WaypointError::kNonUnitQuaternion);
  EXPECT_EQ(validate(waypoint({0, 0, 0}, unit, -1.0)), WaypointError::kBadDuration);
  EXPECT_EQ(validate(waypoint({0, 0, 0}, unit, 0.0)), WaypointError::kBadDuration);
}

class Segment : public ::testing::TestWithParam<Profile> {};

// The samples follow the straight line / fixed-axis rotation, their velocities are the time
// derivatives of their poses, and the goal is met with zero velocity at T.
TEST_P(Segment, ReachesGoalWithConsistentTwist) {
  const double dt = 1e-3;
  const Eigen::Isometry3d start =
      pose({0.4, 0.1, 0.3}, Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX())));
  const Eigen::Quaterniond goal_q(
      Eigen::AngleAxisd(2.5, Eigen::Vector3d(0.2, 1, -0.4).normalized()));
  const Eigen::Vector3d goal_p(-0.2, 0.5, 0.6);
  PoseTrajectory traj(GetParam());
  traj.reset(start);
  ASSERT_EQ(traj.push(waypoint(goal_p, goal_q, 2.0)), WaypointError::kNone);
  PoseSample prev, now;
  traj.step(dt, start, prev);
  double max_lin_err = 0, max_ang_err = 0;
  for (int k = 1; k < 2000; ++k) {
    traj.step(dt, as_pose(prev), now);
    // Backward difference vs the mean of the two analytic rates (second order in dt).
    const Eigen::Vector3d v_fd = (now.position - prev.position) / dt;
    const Eigen::Vector3d w_fd = so3_log(now.rotation * prev.rotation.transpose()) / dt;
    max_lin_err =
        std::max(max_lin_err, (v_fd - 0.5 * (now.linear_velocity + prev.linear_velocity)).norm());
    max_ang_err =
        std::max(max_ang_err, (w_fd - 0.5 * (now.angular_velocity + prev.angular_velocity)).norm());
    prev = now;
  }
  EXPECT_LT(max_lin_err, 1e-5);
  EXPECT_LT(max_ang_err, 1e-5);
  EXPECT_LT((now.position - goal_p).norm(), 1e-12);
  EXPECT_LT(so3_log(now.rotation * goal_q.toRotationMatrix().transpose()).norm(), 1e-9);
  EXPECT_EQ(now.linear_velocity.norm(), 0.0);
  EXPECT_EQ(now.angular_velocity.norm(), 0.0);
  EXPECT_EQ(traj.queued(), 0);
  traj.step(dt, as_pose(now), now);  // then it holds
  EXPECT_LT((now.position - goal_p).norm(), 1e-12);
}

INSTANTIATE_TEST_SUITE_P(Profiles, Segment,
                         ::testing::Values(Profile::kVersine, Profile::kQuintic));

// With a settling time the motion ends min(settle, T / 10) before T: from there to T the
// desired pose is the goal at rest; before it, the twist is still the poses' derivative (the
// profile is compressed, not cut) and moves.
TEST(PoseTrajectory, SettleEndsTheMotionEarlyAndHoldsTheGoal) {
  const double dt = 1e-3;
  const Eigen::Isometry3d start = pose({0.4, 0.1, 0.3}, Eigen::Quaterniond::Identity());
  const Eigen::Quaterniond goal_q(Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitZ()));
  const Eigen::Vector3d goal_p(-0.2, 0.5, 0.6);
  for (const auto& [duration, held] : {std::pair{5.0, 0.3}, std::pair{1.0, 0.1}}) {
    PoseTrajectory traj(Profile::kQuintic, 0.3);
    traj.reset(start);
    ASSERT_EQ(traj.push(waypoint(goal_p, goal_q, duration)), WaypointError::kNone);
    const int cycles = static_cast<int>(std::lround(duration / dt));
    const int motion = static_cast<int>(std::lround((duration - held) / dt));
    PoseSample prev, now;
    traj.step(dt, start, prev);
    double max_lin_err = 0.0;
    for (int k = 2; k <= cycles; ++k) {
      traj.step(dt, as_pose(prev), now);
      const Eigen::Vector3d v_fd = (now.position - prev.position) / dt;
      max_lin_err =
          std::max(max_lin_err, (v_fd - 0.5 * (now.linear_velocity + prev.linear_velocity)).norm());
      if (k == motion - 10) {
        EXPECT_GT(now.linear_velocity.norm(), 0.0) << duration;
      }
      if (k >= motion) {
        EXPECT_LT((now.position - goal_p).norm(), 1e-12) << duration << " " << k;
        EXPECT_EQ(now.linear_velocity.norm(), 0.0) << duration << " " << k;
        EXPECT_EQ(now.angular_velocity.norm(), 0.0) << duration << " " << k;
      }
      prev = now;
    }
    EXPECT_LT(max_lin_err, 1e-5) << duration;
    EXPECT_TRUE(traj.ended());
  }
}

TEST(PoseTrajectory, AppendStartsFromWhereTheArmIsWhenItBegins) {
  const double dt = 1e-3;
  PoseTrajectory traj(Profile::kQuintic);
  const Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  traj.reset(pose({0, 0, 0}, q));
  traj.push(waypoint({1, 0, 0}, q, 0.5));
  traj.push(waypoint({1, 1, 0}, q, 0.5));
  EXPECT_EQ(traj.queued(), 2);
  PoseSample s;
  for (int k = 0; k < 500; ++k) traj.step(dt, pose({0, 0, 0}, q), s);
  EXPECT_EQ(traj.queued(), 1);
  // The arm got stuck at (0.5, 0, 0): the second segment starts there, not at (1, 0, 0).
  traj.step(dt, pose({0.5, 0, 0}, q), s);
  EXPECT_NEAR(s.position.x(), 0.5, 1e-6);
  EXPECT_GT(s.position.y(), 0.0);
}

// path_pose(s) is the segment's path: its start at 0, the waypoint at 1, and at every step the
// desired pose is the path's at s(t) of the profile.
TEST(PoseTrajectory, PathPoseIsTheSegmentsPath) {
  const double dt = 1e-3;
  const Eigen::Quaterniond q0(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()));
  const Eigen::Quaterniond q1(Eigen::AngleAxisd(-1.1, Eigen::Vector3d(0, 1, -1).normalized()));
  PoseTrajectory traj(Profile::kQuintic);
  traj.reset(pose({0.1, 0.2, 0.3}, q0));
  traj.push(waypoint({0.5, -0.2, 0.7}, q1, 0.5));
  PoseSample x;
  for (int k = 0; k < 499; ++k) {
    traj.step(dt, pose({0.1, 0.2, 0.3}, q0), x);
    double s = 0.0;
    double ds = 0.0;
    time_scaling(Profile::kQuintic, traj.segment_time() / 0.5, s, ds);
    const Eigen::Isometry3d on_path = traj.path_pose(s);
    ASSERT_LT((on_path.translation() - x.position).norm(), 1e-12) << k;
    ASSERT_LT((on_path.linear() - x.rotation).norm(), 1e-12) << k;
  }
  EXPECT_LT((traj.path_pose(0.0).translation() - Eigen::Vector3d(0.1, 0.2, 0.3)).norm(), 1e-15);
  EXPECT_LT((traj.path_pose(0.0).linear() - q0.toRotationMatrix()).norm(), 1e-12);
  EXPECT_LT((traj.path_pose(1.0).translation() - Eigen::Vector3d(0.5, -0.2, 0.7)).norm(), 1e-15);
  EXPECT_LT((traj.path_pose(1.0).linear() - q1.toRotationMatrix()).norm(), 1e-12);
}

TEST(PoseTrajectory, ReplaceDropsTheQueue) {
  const double dt = 1e-3;
  const Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  PoseTrajectory traj;
  traj.reset(pose({0, 0, 0}, q));
  traj.push(waypoint({1, 0, 0}, q, 1.0));
  traj.push(waypoint({2, 0, 0}, q, 1.0));
  PoseSample s;
  for (int k = 0; k < 300; ++k) traj.step(dt, as_pose(s), s);
  ASSERT_EQ(traj.push(waypoint({0, 0, 1}, q, 1.0, true)), WaypointError::kNone);
  EXPECT_EQ(traj.queued(), 1);
  const Eigen::Vector3d here = s.position;
  traj.step(dt, as_pose(s), s);
  EXPECT_LT((s.position - here).norm(), 1e-6);  // continues from the current pose
  for (int k = 0; k < 1000; ++k) traj.step(dt, as_pose(s), s);
  EXPECT_LT((s.position - Eigen::Vector3d(0, 0, 1)).norm(), 1e-12);
  EXPECT_EQ(traj.queued(), 0);
}

TEST(PoseTrajectory, RejectionLeavesMotionUnchanged) {
  const Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  PoseTrajectory traj;
  traj.reset(pose({0, 0, 0}, q));
  traj.push(waypoint({1, 0, 0}, q, 1.0));
  EXPECT_EQ(traj.push(waypoint({NAN, 0, 0}, q, 1.0, true)), WaypointError::kNonFinite);
  EXPECT_EQ(traj.push(waypoint({0, 0, 0}, q, -2.0, true)), WaypointError::kBadDuration);
  EXPECT_EQ(traj.queued(), 1);
  PoseSample s;
  for (int k = 0; k < 1000; ++k) traj.step(1e-3, as_pose(s), s);
  EXPECT_LT((s.position - Eigen::Vector3d(1, 0, 0)).norm(), 1e-12);
}

TEST(PoseTrajectory, QueueFull) {
  const Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  PoseTrajectory traj;
  traj.reset(pose({0, 0, 0}, q));
  for (int k = 0; k < PoseTrajectory::kCapacity; ++k) {
    ASSERT_EQ(traj.push(waypoint({0.01 * k, 0, 0}, q, 1.0)), WaypointError::kNone);
  }
  EXPECT_EQ(traj.push(waypoint({0, 0, 0}, q, 1.0)), WaypointError::kQueueFull);
  EXPECT_EQ(traj.push(waypoint({0, 0, 0}, q, 1.0, true)), WaypointError::kNone);
  EXPECT_EQ(traj.queued(), 1);
}

}  // namespace
}  // namespace ikinqp

namespace ikinqp {
namespace {

TEST(SphereWaypoint, OnTheSphereFacingOutward) {
  const Eigen::Vector3d centre(0.1, -0.2, 0.3);
  for (const Eigen::Vector3d& dir : {Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(0, 0, 1),
                                     Eigen::Vector3d(0, 0, -2), Eigen::Vector3d(-1, 0, 0.01)}) {
    const Waypoint w = sphere_waypoint(centre, 0.9, dir, 5.0);
    EXPECT_NEAR((w.position - centre).norm(), 0.9, 1e-12);
    const Eigen::Matrix3d r = w.orientation.toRotationMatrix();
    EXPECT_LT((r.col(2) - dir.normalized()).norm(), 1e-12);
    EXPECT_NEAR(w.orientation.norm(), 1.0, 1e-12);
    EXPECT_EQ(validate(w), WaypointError::kNone);
  }
}

}  // namespace
}  // namespace ikinqp
