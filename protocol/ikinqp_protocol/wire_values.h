// Explicit maps between the core's enums and the wire values of lcmtypes/*.lcm, checked at compile
// time: reordering a C++ enum cannot change what a log means.
#pragma once

#include <cstddef>
#include <cstdint>
#include <ikinqp/obstacle_t.hpp>
#include <ikinqp/status_t.hpp>

#include "ikinqp/controller.h"
#include "ikinqp/qp_solver.h"
#include "ikinqp_protocol/inputs.h"

namespace ikinqp::protocol {

constexpr std::int8_t wire(QpStatus s) noexcept {
  using S = ikinqp::status_t;
  switch (s) {
    case QpStatus::kOptimal:
      return S::QP_OPTIMAL;
    case QpStatus::kInfeasible:
      return S::QP_INFEASIBLE;
    case QpStatus::kIterationLimit:
      return S::QP_ITERATION_LIMIT;
    case QpStatus::kTimeLimit:
      return S::QP_TIME_LIMIT;
    case QpStatus::kNumericalFailure:
      return S::QP_NUMERICAL_FAILURE;
    case QpStatus::kInvalidInput:
      return S::QP_INVALID_INPUT;
  }
  return S::QP_INVALID_INPUT;
}

constexpr std::int8_t wire(CycleOutcome o) noexcept {
  using S = ikinqp::status_t;
  switch (o) {
    case CycleOutcome::kOk:
      return S::OK;
    case CycleOutcome::kAccelerationRelaxed:
      return S::ACCELERATION_RELAXED;
    case CycleOutcome::kSoftened:
      return S::SOFTENED;
    case CycleOutcome::kHeld:
      return S::HELD;
    case CycleOutcome::kTrackingFault:
      return S::TRACKING_FAULT;
  }
  return S::HELD;
}

constexpr std::int8_t wire(WaypointOutcome o) noexcept {
  using S = ikinqp::status_t;
  switch (o) {
    case WaypointOutcome::kNone:
      return S::WAYPOINT_NONE;
    case WaypointOutcome::kReached:
      return S::WAYPOINT_REACHED;
    case WaypointOutcome::kUnreachable:
      return S::WAYPOINT_UNREACHABLE;
    case WaypointOutcome::kBlocked:
      return S::WAYPOINT_BLOCKED;
  }
  return S::WAYPOINT_NONE;
}

// status_t.joint_leg of an arm.
constexpr std::int8_t leg_wire(const WaypointProgress& p) noexcept {
  using S = ikinqp::status_t;
  if (p.giving_way) return S::LEG_GIVING_WAY;
  if (!p.joint_leg) return S::LEG_NONE;
  return p.via_leg ? S::LEG_VIA : S::LEG_JOINT;
}

constexpr std::int8_t wire(GoalSearch g) noexcept {
  using S = ikinqp::status_t;
  switch (g) {
    case GoalSearch::kNone:
      return S::GOAL_NONE;
    case GoalSearch::kSearching:
      return S::GOAL_SEARCHING;
    case GoalSearch::kFound:
      return S::GOAL_FOUND;
    case GoalSearch::kNotFound:
      return S::GOAL_NOT_FOUND;
  }
  return S::GOAL_NONE;
}

// false when `value` is no obstacle_t action.
constexpr bool obstacle_action(std::int8_t value, ObstacleAction& out) noexcept {
  using O = ikinqp::obstacle_t;
  switch (value) {
    case O::ADD:
      return out = ObstacleAction::kAdd, true;
    case O::MOVE:
      return out = ObstacleAction::kMove, true;
    case O::REMOVE:
      return out = ObstacleAction::kRemove, true;
    case O::ATTACH:
      return out = ObstacleAction::kAttach, true;
    case O::DETACH:
      return out = ObstacleAction::kDetach, true;
    case O::CLEAR:
      return out = ObstacleAction::kClear, true;
    case O::SET:
      return out = ObstacleAction::kSet, true;
    default:
      return false;
  }
}

constexpr bool obstacle_shape(std::int8_t value, ShapeType& out) noexcept {
  using O = ikinqp::obstacle_t;
  switch (value) {
    case O::SPHERE:
      return out = ShapeType::kSphere, true;
    case O::CAPSULE:
      return out = ShapeType::kCapsule, true;
    case O::BOX:
      return out = ShapeType::kBox, true;
    case O::CYLINDER:
      return out = ShapeType::kCylinder, true;
    default:
      return false;
  }
}

// Every wire value distinct: a duplicated case above would map two states onto one.
namespace detail {
constexpr bool qp_values_distinct() {
  const QpStatus all[] = {QpStatus::kOptimal,          QpStatus::kInfeasible,
                          QpStatus::kIterationLimit,   QpStatus::kTimeLimit,
                          QpStatus::kNumericalFailure, QpStatus::kInvalidInput};
  for (QpStatus a : all) {
    for (QpStatus b : all) {
      if (a != b && wire(a) == wire(b)) return false;
    }
  }
  return true;
}
constexpr bool outcome_values_distinct() {
  const CycleOutcome all[] = {CycleOutcome::kOk, CycleOutcome::kAccelerationRelaxed,
                              CycleOutcome::kSoftened, CycleOutcome::kHeld,
                              CycleOutcome::kTrackingFault};
  for (CycleOutcome a : all) {
    for (CycleOutcome b : all) {
      if (a != b && wire(a) == wire(b)) return false;
    }
  }
  return true;
}
template <typename E, std::size_t N>
constexpr bool values_distinct(const E (&all)[N]) {
  for (E a : all) {
    for (E b : all) {
      if (a != b && wire(a) == wire(b)) return false;
    }
  }
  return true;
}
constexpr WaypointOutcome kWaypointOutcomes[] = {WaypointOutcome::kNone, WaypointOutcome::kReached,
                                                 WaypointOutcome::kUnreachable,
                                                 WaypointOutcome::kBlocked};
constexpr GoalSearch kGoalSearches[] = {GoalSearch::kNone, GoalSearch::kSearching,
                                        GoalSearch::kFound, GoalSearch::kNotFound};
}  // namespace detail
static_assert(detail::qp_values_distinct(), "two QpStatus values share a wire value");
static_assert(detail::outcome_values_distinct(), "two CycleOutcome values share a wire value");
static_assert(detail::values_distinct(detail::kWaypointOutcomes),
              "two WaypointOutcome values share a wire value");
static_assert(detail::values_distinct(detail::kGoalSearches),
              "two GoalSearch values share a wire value");

}  // namespace ikinqp::protocol
