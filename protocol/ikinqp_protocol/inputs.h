// The core's typed inputs as the protocol decodes them from messages: fixed-size, so they cross
// threads by value (SpscRing) without allocating. Arms are in the scenario's order.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "ikinqp/shape.h"
#include "ikinqp/trajectory.h"
#include "ikinqp_protocol/limits.h"

namespace ikinqp::protocol {

// What a receiver knows of each arm: from the arm's URDF chain (see arm_infos()).
struct ArmInfo {
  std::string name;
  int dof = 0;
  std::vector<std::string> links;    // link names of the arm model (ATTACH targets)
  std::vector<double> q_min, q_max;  // joint position limits [rad] (+-inf: continuous)
  std::vector<double> v_max;         // joint velocity limits [rad/s] (+inf: none)
};

using JointArray = std::array<std::array<double, kMaxArmDof>, kMaxArms>;

struct StateInput {
  std::int64_t utime = 0;   // sender's time of the measurement [us]
  std::int64_t sender = 0;  // publisher id (state_t.sender)
  std::int64_t step = 0;    // publisher's step counter
  std::int64_t command_cycle = -1;
  std::int64_t received_ns = 0;  // receiver's CLOCK_MONOTONIC at reception [ns]
  JointArray q{};                // [rad]
  JointArray qd{};               // [rad/s]
};

struct CommandInput {
  std::int64_t utime = 0;  // [us]
  std::int64_t cycle = 0;
  std::int64_t state_step = -1;
  JointArray q_ref{};    // [rad]
  JointArray qd_ref{};   // [rad/s]
  JointArray qdd_ref{};  // [rad/s^2]
};

struct WaypointInput {
  int arm = -1;
  Waypoint waypoint;  // orientation normalised
};

// obstacle_t actions; the wire map is in wire_values.h.
enum class ObstacleAction : std::uint8_t { kAdd, kMove, kRemove, kAttach, kDetach, kClear, kSet };

struct ObstacleInput {
  std::int64_t utime = 0;  // the time the pose holds at, STATE clock [us]
  std::int32_t id = 0;     // the sender's id (>= 0; names the obstacle everywhere); SET: the set
  ObstacleAction action = ObstacleAction::kAdd;
  Shape shape;  // ADD: in the obstacle frame (centred at its origin, axis local z)
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // ADD, MOVE: world [m], unit rotation
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();      // ADD, MOVE, SET: world [m/s]
  int arm = -1;                                            // ATTACH: arm index
  int link = -1;                                           // ATTACH: index into ArmInfo::links
  // SET: primitives in the set (0 empties it). They are not in this struct (up to
  // kMaxObstacleSetSize of them): Decoder::set_shapes() holds them after the decode.
  int set_size = 0;
};

}  // namespace ikinqp::protocol
