// The controller's weights, limits and modes: a plain struct with in-class defaults.
#pragma once

#include <cstdint>
#include <limits>
#include <string>

#include "ikinqp/collision.h"  // GradientMode
#include "ikinqp/trajectory.h"

namespace ikinqp {

// What a cycle does when the reference and the measured joints disagree by more than
// tracking_tolerance (a restart, an e-stop, hand-guiding, a servo fault).
enum class TrackingPolicy : std::uint8_t {
  kResync,  // the reference restarts from the measured joints at rest; the waypoints go on
  kHold,    // the reference holds (v = 0) until the joints are back within the tolerance
};

inline constexpr double kNoSolveTimeCap = 1e9;  // [s] qp_max_time without a deadline

struct ControllerSettings {
  double d_buff = 0.02;                   // clearance kept between any pair [m]
  double d_infl = 0.15;                   // pairs farther apart get no row [m]
  double xi = 20.0;                       // velocity-damper gain [1/s]; < 1/dt
  double twist_weight_position = 1.0;     // weight of |J_p v - pd_dot|^2 [1/(m/s)^2]
  double twist_weight_orientation = 0.3;  // weight of |J_w v - w_d|^2 [1/(rad/s)^2]
  double pose_gain_position = 10.0;       // K = gamma dt: position error feedback [1/s]
  double pose_gain_orientation = 10.0;    // orientation error feedback [1/s]
  double damping = 1e-3;                  // lambda: weight of |v|^2 [1/(rad/s)^2]
  double smoothing = 1e-2;                // mu: weight of |v - v_prev|^2 [1/(rad/s)^2]
  double posture = 1e-4;                  // nu: weight of |v - k_post (q_post - q)|^2
  double posture_gain = 1.0;              // k_post [1/s]
  double acceleration_limit = 0.0;        // [rad/s^2]; 0 = no acceleration bounds. When set,
                                          // joints also approach position limits at a speed
                                          // they can brake from: |v| <= about sqrt(2 a_max gap)
                                          // (the discrete form, at 8/9 of a_max)
  double collision_deceleration = 0.0;    // [m/s^2]; 0 = off. When set, pairs approach d_buff at
                                          // most at about sqrt(2 a (d - d_buff)) (the discrete
                                          // form) as well as the damper
  double slack_weight = 1e6;              // penalty on collision-row slack in the fallback
  double finite_difference_step = 1e-6;   // delta_q of the paper's gradient [rad]
  GradientMode gradient = GradientMode::kAnalytic;
  bool broad_phase = true;  // false: every candidate pair is checked every cycle
  bool warm_start = true;   // start each QP from the previous working set
  Profile profile = Profile::kQuintic;
  int qp_max_iterations = 500;  // working-set changes per solve
  // Per solve [s]: a real-time deadline, so the one input of a cycle a log cannot hold (the
  // machine's speed). Without a deadline (lockstep, replay) it is kNoSolveTimeCap.
  double qp_max_time = 5e-4;
  int obstacle_capacity = 16;     // runtime obstacle slots
  int obstacle_sets = 0;          // obstacle sets (perception frames)
  int obstacle_set_capacity = 0;  // primitives per set
  // Pairs evaluated, and so collision rows, per cycle at most; 0: every pair that can exist.
  // When more are near, the nearest (by distance bound) are kept and the cycle says so.
  int pair_capacity = 256;
  double tracking_tolerance = 0.25;  // max |q_ref - q_measured| before a tracking fault [rad]
  TrackingPolicy tracking_policy = TrackingPolicy::kResync;
  std::string dump_qp;  // adapters append every QP to this file; empty = off

  // Smooth reference (issue 13): velocity and position limits are approached on
  // braking profiles of this jerk (the next state can always still stop), so the reference
  // acceleration does not jump when one engages; its change per cycle is also capped at 20 times
  // jerk_limit dt. Cycles where this cannot hold with the hard constraints are solved with wider
  // profiles, or without them, and flagged kAccelerationRelaxed. 0 = off.
  double jerk_limit = 0.0;  // [rad/s^3] per joint; needs acceleration_limit > 0
  // With jerk_limit: a pair's closing speed is kept where it can still stop before d_buff on a
  // profile of this jerk and collision_deceleration, so a collision row engages with its
  // acceleration ramping too. 0 = off (the row's bound then steps, within the cap).
  double collision_jerk = 0.0;  // [m/s^3]; used with jerk_limit > 0 and collision_deceleration > 0
  // With jerk_limit: the reference follows the optimum within the hard constraints (no
  // acceleration bounds or profiles) per joint on a profile of this jerk, inside the jerk-limited
  // windows, rows and cap; so an active-set change of the QP no longer steps the acceleration.
  // Lower is smoother but lags: README, "Tracking, smoothness". 0 = off (the QP's optimum
  // within the cap).
  double follow_jerk = 0.0;  // [rad/s^3]; used with jerk_limit > 0
  // Reach and waypoint outcomes. Every accepted waypoint gets a goal configuration searched
  // (GoalIk) within the cycles, goal_search_budget iterations per cycle and at most one collision
  // check; a segment that stalls, or whose only goal configurations are away from its start one,
  // follows a joint-space leg to it.
  double escape_speed = 0.05;       // a pair below d_buff separates at up to this [m/s]
  int goal_search_budget = 20;      // goal-IK iterations per cycle; 0 = no search, no legs
  double goal_clearance = 0.01;     // goal configurations keep d_buff + this from all [m]
  double stall_position = 0.02;     // tracking error that hands a segment to its leg [m]
  double stall_orientation = 0.1;   // [rad]
  double joint_leg_weight = 1.0;    // of |v - (q_leg' + K (q_leg - q))|^2 [1/(rad/s)^2]
  double reach_position = 1e-3;     // a waypoint is reached within this [m]
  double reach_orientation = 1e-2;  // and this rotation angle [rad]
  // A segment's Cartesian motion ends this long before its time (at most a tenth of it) and its
  // goal pose holds for the rest, so the lagging arm settles onto it by then [s].
  double segment_settle = 0.3;

  // The paper's configuration: a row for every pair (no influence distance), finite-difference
  // gradients, no broad phase, cold starts, no acceleration or braking terms.
  static ControllerSettings paper_mode(ControllerSettings s) {
    s.d_infl = std::numeric_limits<double>::infinity();
    s.acceleration_limit = 0.0;
    s.collision_deceleration = 0.0;
    s.jerk_limit = 0.0;
    s.collision_jerk = 0.0;
    s.follow_jerk = 0.0;
    s.gradient = GradientMode::kFiniteDifference;
    s.broad_phase = false;
    s.pair_capacity = 0;
    s.warm_start = false;
    return s;
  }
};

}  // namespace ikinqp
