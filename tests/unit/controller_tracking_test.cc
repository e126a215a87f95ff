// The controller's measured-state input: tracking policy (resync or hold) and resync itself.
#include <gtest/gtest.h>

#include "controller_fixture.h"

namespace ikinqp {
namespace {

using testing::controller;
using testing::scenario;

CycleInput measured(const Eigen::VectorXd& q) {
  CycleInput in;
  new (&in.q_measured) Eigen::Map<const Eigen::VectorXd>(q.data(), q.size());
  return in;
}

// A controller with three waypoints queued and a few hundred cycles into the first.
std::unique_ptr<Controller> moving(config::Scenario sc) {
  auto c = controller(sc);
  testing::SphereWaypoints waypoints(sc.waypoints, 7);
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(c->add_waypoint(0, waypoints.next(2.0)), WaypointError::kNone);
  for (int i = 0; i < 300; ++i) c->update();
  return c;
}

TEST(ControllerTracking, WithinToleranceIsOkAndReportsTheDeviation) {
  auto c = moving(scenario("scenario1_floor"));
  Eigen::VectorXd q = c->q();
  q[2] += 0.1;
  EXPECT_EQ(c->update(measured(q)), CycleOutcome::kOk);
  EXPECT_NEAR(c->stats().tracking_deviation, 0.1, 1e-12);
}

TEST(ControllerTracking, ResyncStartsFromTheMeasuredStateAndKeepsTheWaypoints) {
  const config::Scenario sc = scenario("scenario1_floor");
  auto c = moving(sc);
  const int queued = c->waypoints_queued(0);
  Eigen::VectorXd q = c->q();
  q[1] += 0.6;  // beyond the 0.25 rad tolerance
  ASSERT_EQ(c->update(measured(q)), CycleOutcome::kTrackingFault);
  EXPECT_EQ(c->waypoints_queued(0), queued);
  // One cycle from rest: within a_max dt of zero velocity, so q_ref is the measured q to a_max
  // dt^2.
  const double a_max = sc.controller.acceleration_limit;
  const double dt = c->dt();
  EXPECT_LE(c->v().cwiseAbs().maxCoeff(), a_max * dt + 1e-9);
  EXPECT_LE((c->q() - q).cwiseAbs().maxCoeff(), a_max * dt * dt + 1e-9);
  // From there the acceleration bound holds and the waypoints go on.
  Eigen::VectorXd v_prev = c->v();
  int relaxed = 0;
  for (int i = 0; i < 8000 && c->waypoints_queued(0) == queued; ++i) {
    const CycleOutcome o = c->update(measured(c->q()));
    relaxed += o == CycleOutcome::kAccelerationRelaxed ? 1 : 0;
    if (o == CycleOutcome::kOk) {
      EXPECT_LE((c->v() - v_prev).cwiseAbs().maxCoeff(), a_max * dt * (1 + 1e-6) + 1e-9) << i;
    }
    v_prev = c->v();
  }
  EXPECT_LT(c->waypoints_queued(0), queued);
  EXPECT_LT(relaxed, 50);
}

TEST(ControllerTracking, ResyncClampsIntoTheJointLimits) {
  auto c = moving(scenario("scenario1_floor"));
  const ArmModel& arm = c->arm_model(0);
  Eigen::VectorXd q = c->q();
  q[1] = arm.q_max()[1] + 0.01;  // a measurement just past a limit
  c->resync(q);
  EXPECT_EQ(c->q()[1], arm.q_max()[1]);
  EXPECT_EQ(c->v().norm(), 0.0);
}

TEST(ControllerTracking, HoldFreezesTheReferenceUntilTheJointsAreBack) {
  config::Scenario sc = scenario("scenario1_floor");
  sc.controller.tracking_policy = TrackingPolicy::kHold;
  auto c = moving(sc);
  const Eigen::VectorXd held = c->q();
  Eigen::VectorXd q = held;
  q[3] -= 0.4;
  for (int i = 0; i < 5; ++i) {
    ASSERT_EQ(c->update(measured(q)), CycleOutcome::kTrackingFault);
    EXPECT_EQ(c->q(), held);
    EXPECT_EQ(c->v().norm(), 0.0);
  }
  EXPECT_EQ(c->update(measured(held)), CycleOutcome::kOk);
}

}  // namespace
}  // namespace ikinqp
