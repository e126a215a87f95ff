// What a message may say: one set of ranges and tolerances for every process (daemon, sim, tools),
// so that they accept exactly the same inputs. Values outside them are refused, not clamped.
#pragma once

namespace ikinqp::protocol {

// | |q| - 1 | above this: not a unit quaternion. Accepted ones are normalised on decoding, so
// every receiver uses the same rotation.
inline constexpr double kUnitQuaternionTolerance = 1e-3;

inline constexpr double kWorkspaceRadius = 20.0;     // |position| of a pose in the world [m]
inline constexpr double kMaxObstacleSize = 5.0;      // radius, half length, half extent [m]
inline constexpr double kMaxObstacleSpeed = 10.0;    // |velocity| [m/s]
inline constexpr double kMaxWaypointDuration = 1e6;  // [s]

// STATE as measured: joints at most this far outside their limits [rad], speeds at most this
// many times their limit; anything beyond is a broken sensor or packet, not a state to follow.
inline constexpr double kStateLimitMargin = 0.5;  // [rad]
inline constexpr double kStateSpeedFactor = 10.0;
inline constexpr double kMaxTorque = 1e4;            // |tau| [N m]
inline constexpr double kMaxContactDistance = 10.0;  // |contact distance| [m]

// COMMAND: the reference must lie within the joint limits and the velocity limits, to rounding.
inline constexpr double kCommandLimitTolerance = 1e-6;  // [rad], [rad/s] and relative
inline constexpr double kMaxCommandAcceleration = 1e4;  // |qdd_ref| [rad/s^2]

}  // namespace ikinqp::protocol
