// wire_values.h: every core enum value maps to the status_t / obstacle_t constant that
// lcmtypes/*.lcm documents for it. The expected numbers are written out here from the .lcm files,
// so a changed constant or a changed map fails.
#include "ikinqp_protocol/wire_values.h"

#include <gtest/gtest.h>

#include <set>

namespace ikinqp::protocol {
namespace {

TEST(WireValues, EveryQpStatusMapsToItsDocumentedConstant) {
  using S = ikinqp::status_t;
  const std::pair<QpStatus, int> documented[] = {
      {QpStatus::kOptimal, 0},   {QpStatus::kInfeasible, 1},       {QpStatus::kIterationLimit, 2},
      {QpStatus::kTimeLimit, 3}, {QpStatus::kNumericalFailure, 4}, {QpStatus::kInvalidInput, 5}};
  for (const auto& [s, value] : documented) EXPECT_EQ(wire(s), value) << int(s);
  EXPECT_EQ(wire(QpStatus::kOptimal), +S::QP_OPTIMAL);
  EXPECT_EQ(wire(QpStatus::kInfeasible), +S::QP_INFEASIBLE);
  EXPECT_EQ(wire(QpStatus::kIterationLimit), +S::QP_ITERATION_LIMIT);
  EXPECT_EQ(wire(QpStatus::kTimeLimit), +S::QP_TIME_LIMIT);
  EXPECT_EQ(wire(QpStatus::kNumericalFailure), +S::QP_NUMERICAL_FAILURE);
  EXPECT_EQ(wire(QpStatus::kInvalidInput), +S::QP_INVALID_INPUT);
  // The enum has exactly these values: the one after the last is not one of them.
  EXPECT_EQ(static_cast<int>(QpStatus::kInvalidInput), 5);
  EXPECT_EQ(wire(static_cast<QpStatus>(6)), +S::QP_INVALID_INPUT);  // no value: invalid input
}

TEST(WireValues, EveryCycleOutcomeMapsToItsDocumentedConstant) {
  using S = ikinqp::status_t;
  const std::pair<CycleOutcome, int> documented[] = {{CycleOutcome::kOk, 0},
                                                     {CycleOutcome::kSoftened, 1},
                                                     {CycleOutcome::kHeld, 2},
                                                     {CycleOutcome::kAccelerationRelaxed, 5},
                                                     {CycleOutcome::kTrackingFault, 6}};
  for (const auto& [o, value] : documented) EXPECT_EQ(wire(o), value) << int(o);
  EXPECT_EQ(wire(CycleOutcome::kOk), +S::OK);
  EXPECT_EQ(wire(CycleOutcome::kSoftened), +S::SOFTENED);
  EXPECT_EQ(wire(CycleOutcome::kHeld), +S::HELD);
  EXPECT_EQ(wire(CycleOutcome::kAccelerationRelaxed), +S::ACCELERATION_RELAXED);
  EXPECT_EQ(wire(CycleOutcome::kTrackingFault), +S::TRACKING_FAULT);
  // None maps onto the daemon's own outcomes (no controller cycle ran).
  for (const auto& [o, value] : documented) {
    EXPECT_NE(wire(o), +S::STALE_STATE) << int(o);
    EXPECT_NE(wire(o), +S::NO_STATE) << int(o);
  }
  EXPECT_EQ(static_cast<int>(CycleOutcome::kTrackingFault), 4);  // the last value
  EXPECT_EQ(wire(static_cast<CycleOutcome>(5)), +S::HELD);       // no value: held
}

// joint_leg: giving way first (a hold is a leg too), then a via leg, then any leg.
TEST(WireValues, EveryLegStateMapsToItsDocumentedConstant) {
  using S = ikinqp::status_t;
  EXPECT_EQ(+S::LEG_NONE, 0);
  EXPECT_EQ(+S::LEG_JOINT, 1);
  EXPECT_EQ(+S::LEG_GIVING_WAY, 2);
  EXPECT_EQ(+S::LEG_VIA, 3);
  WaypointProgress p;
  EXPECT_EQ(leg_wire(p), 0);
  p.via_leg = true;  // chosen, not yet on it
  EXPECT_EQ(leg_wire(p), 0);
  p.joint_leg = true;
  EXPECT_EQ(leg_wire(p), 3);
  p.via_leg = false;
  EXPECT_EQ(leg_wire(p), 1);
  p.giving_way = true;
  EXPECT_EQ(leg_wire(p), 2);
  p.via_leg = true;
  EXPECT_EQ(leg_wire(p), 2);
}

TEST(WireValues, WaypointOutcomesAndGoalSearchesMapToTheirDocumentedConstants) {
  using S = ikinqp::status_t;
  const std::pair<WaypointOutcome, int> outcomes[] = {{WaypointOutcome::kNone, 0},
                                                      {WaypointOutcome::kReached, 1},
                                                      {WaypointOutcome::kUnreachable, 2},
                                                      {WaypointOutcome::kBlocked, 3}};
  for (const auto& [o, value] : outcomes) EXPECT_EQ(wire(o), value) << int(o);
  EXPECT_EQ(wire(WaypointOutcome::kReached), +S::WAYPOINT_REACHED);
  EXPECT_EQ(wire(WaypointOutcome::kUnreachable), +S::WAYPOINT_UNREACHABLE);
  EXPECT_EQ(wire(WaypointOutcome::kBlocked), +S::WAYPOINT_BLOCKED);
  const std::pair<GoalSearch, int> goals[] = {{GoalSearch::kNone, 0},
                                              {GoalSearch::kSearching, 1},
                                              {GoalSearch::kFound, 2},
                                              {GoalSearch::kNotFound, 3}};
  for (const auto& [g, value] : goals) EXPECT_EQ(wire(g), value) << int(g);
  EXPECT_EQ(wire(GoalSearch::kFound), +S::GOAL_FOUND);
  EXPECT_EQ(wire(GoalSearch::kNotFound), +S::GOAL_NOT_FOUND);
}

TEST(WireValues, ObstacleActionsAreExactlyTheSevenDocumented) {
  const std::pair<int, ObstacleAction> documented[] = {
      {0, ObstacleAction::kAdd},    {1, ObstacleAction::kMove},   {2, ObstacleAction::kRemove},
      {3, ObstacleAction::kAttach}, {4, ObstacleAction::kDetach}, {5, ObstacleAction::kClear},
      {6, ObstacleAction::kSet}};
  for (int v = -128; v < 128; ++v) {
    ObstacleAction a = ObstacleAction::kMove;
    const bool known = obstacle_action(static_cast<std::int8_t>(v), a);
    EXPECT_EQ(known, v >= 0 && v <= 6) << v;
    if (known) {
      EXPECT_EQ(a, documented[v].second) << v;
    }
  }
  EXPECT_EQ(+ikinqp::obstacle_t::ATTACH, 3);
  EXPECT_EQ(+ikinqp::obstacle_t::CLEAR, 5);
  EXPECT_EQ(+ikinqp::obstacle_t::SET, 6);
}

TEST(WireValues, ObstacleShapesAreExactlyTheFourDocumented) {
  const ShapeType documented[] = {ShapeType::kSphere, ShapeType::kCapsule, ShapeType::kBox,
                                  ShapeType::kCylinder};
  for (int v = -128; v < 128; ++v) {
    ShapeType t = ShapeType::kHalfSpace;
    const bool known = obstacle_shape(static_cast<std::int8_t>(v), t);
    EXPECT_EQ(known, v >= 0 && v <= 3) << v;
    if (known) {
      EXPECT_EQ(t, documented[v]) << v;
    }
  }
  EXPECT_EQ(+ikinqp::obstacle_t::BOX, 2);
}

}  // namespace
}  // namespace ikinqp::protocol
