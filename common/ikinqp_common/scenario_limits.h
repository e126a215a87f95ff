// The ranges the scenario loader accepts beyond the protocol's sizes (ikinqp_protocol/limits.h):
// what the machine, the sim and the controller can do, so that a typo is refused at load rather
// than found as a busy loop, a wrap-around or a diverging loop at run time. Ranges that depend on
// other keys (xi < rate, physics_rate >= rate, ...) are stated where they are checked.
#pragma once

#include <cstdint>

namespace ikinqp::config::limits {

// Files: larger ones are not scenarios, URDFs or collision models [bytes].
inline constexpr std::uintmax_t kMaxFileSize = 16u << 20;

// Control rate [Hz]. 10 kHz is a 100 us cycle, about the p99 of a four-arm cycle on a 2-core
// machine (README, Performance).
// At least 10 Hz: slower is no real-time arm control, and two periods (the shortest timeout) stay
// below kMaxTimeout.
inline constexpr double kMinRate = 10.0;
inline constexpr double kMaxRate = 1e4;
// Sim physics rate [Hz]: at least the control rate (real time: no COMMAND is skipped; lockstep
// takes one step per cycle), at most 20 kHz (a 50 us MuJoCo step of several arms).
inline constexpr double kMaxPhysicsRate = 2e4;

// Every position, size and distance of the world, the collision models and the waypoints [m].
inline constexpr double kWorkspaceBound = 100.0;
// |roll|, |pitch|, |yaw| of a pose [rad].
inline constexpr double kMaxAngle = 6.283185307179586;
// |q| of a continuous joint at the start or in the posture (16 turns) [rad].
inline constexpr double kMaxContinuousAngle = 100.0;
// Shapes of the environment, and of one arm's collision model.
inline constexpr int kMaxEnvironmentShapes = 64;
inline constexpr int kMaxArmShapes = 64;

// Controller. Weights of the cost: beyond 1e6 they only make H ill-conditioned.
inline constexpr double kMaxWeight = 1e6;
inline constexpr double kMaxSlackWeight = 1e12;
// acceleration_limit [rad/s^2] and collision_deceleration [m/s^2]: far beyond any arm; larger
// ones lose the braking curves (a (sqrt(dt^2/4 + 2 gap/a) - dt/2)) to rounding.
inline constexpr double kMaxAcceleration = 1e4;
// jerk_limit [rad/s^3]: a step of kMaxAcceleration in 10 us.
inline constexpr double kMaxJerk = 1e9;
// finite_difference_step [rad]: below, rounding swamps the difference; above, it is no gradient.
inline constexpr double kMinDifferenceStep = 1e-9;
inline constexpr double kMaxDifferenceStep = 1e-2;
inline constexpr long kMaxQpIterations = 1000000;
inline constexpr double kMinQpTime = 1e-6;  // [s]; at most one control period
// escape_speed [m/s]: beyond any arm's Cartesian speed. goal_search_budget: iterations per cycle.
inline constexpr double kMaxEscapeSpeed = 10.0;
inline constexpr long kMaxGoalSearchBudget = 100000;

// Timeouts [s]: at least two control periods (a STATE or COMMAND may be a cycle late), at most
// 1 s (longer, a dead peer's last message keeps driving the arm).
inline constexpr double kMinTimeoutPeriods = 2.0;
inline constexpr double kMaxTimeout = 1.0;
// daemon.sender_handover [s]: from state_timeout to a minute (a restart takes seconds).
inline constexpr double kMaxSenderHandover = 60.0;

// Sim joint servo: no stiffer than MuJoCo Menagerie's Gen3 servos (the real arm's), per joint.
// The damping is integrated implicitly, so any inertia is stable when stiffness x time step <=
// damping (the error then decays by at most that fraction per step, never overshooting).
inline constexpr double kMaxServoStiffness = 2000.0;  // [N m/rad]
inline constexpr double kMaxServoDamping = 100.0;     // [N m s/rad]
inline constexpr int kMaxServoJoints = 16;            // values per list (protocol's joints)
inline constexpr double kMinMassScale = 0.1;
inline constexpr double kMaxMassScale = 10.0;
// Model mismatch terms, beyond the torque of any arm joint the sim stands in for.
inline constexpr double kMaxJointFriction = 100.0;  // [N m]
inline constexpr double kMaxJointDamping = 100.0;   // [N m s/rad]

// Waypoint segments [s]: at least one control period, at most an hour.
inline constexpr double kMaxSegmentDuration = 3600.0;

}  // namespace ikinqp::config::limits
