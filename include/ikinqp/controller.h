// The iKinQP controller for N arms: owns the reference state (q, v) of every arm and, each cycle,
// builds one QP over all joint velocities (cost from the waypoint trajectories, bounds from the
// joint limits, one row per candidate collision pair), solves it, falls back safely when it is
// infeasible, and integrates q += v dt.
//
// Set-up (the constructor) allocates and may throw; everything after it is noexcept and
// allocation-free. The caller owns the loop: reset() once, then update() every cycle.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <chrono>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "ikinqp/collision.h"
#include "ikinqp/controller_settings.h"
#include "ikinqp/goal_ik.h"
#include "ikinqp/kinematics.h"
#include "ikinqp/qp_problem.h"
#include "ikinqp/qp_solver.h"
#include "ikinqp/shape.h"
#include "ikinqp/trajectory.h"

namespace ikinqp {

// One arm as the controller is given it at set-up.
struct ArmDescription {
  std::string name;
  std::string urdf_xml;
  std::string root_link = "base_link";
  std::string tip_link = "EndEffector_Link";
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();     // root link in the world [m]
  std::vector<std::pair<std::string, Shape>> shapes;          // (link, shape in the link frame)
  std::vector<std::pair<std::string, std::string>> excluded;  // never-colliding link pairs
  std::vector<double> q_posture;  // posture target [rad]; empty: the configuration of reset()
};

struct WorldShape {
  std::string name;
  Shape shape;  // world frame
};

// What a cycle did. Every outcome but kOk is a safe action, flagged with its reason.
enum class CycleOutcome : std::uint8_t {
  kOk,                   // the QP was solved
  kAccelerationRelaxed,  // infeasible with the acceleration bounds: solved with them widened
                         // (acceleration_scale times) or, last, without them
  kSoftened,       // infeasible: solved with slack on the collision rows (pairs below d_buff held)
  kHeld,           // the softened QP failed too: v = 0
  kTrackingFault,  // the measured joints were beyond tracking_tolerance of the reference: the
                   // tracking policy was applied (resync, or hold with v = 0)
};

// A solve that its time cap (qp_max_time) stopped: the one thing in a cycle that depends on the
// machine. A replay gives the live cycle's back (CycleInput::time_caps), and its solve stops at
// the same step.
struct SolveTimeCap {
  int solve = 0;  // which solve of the cycle (0: the first; at most kMaxSolvesPerCycle)
  int step = 0;   // the solver step it stopped before (QpResult::steps)
};
// The follower's three (target, follow within its jerk window, follow), the first solve, its
// jerk-relaxed and acceleration-relaxed repeats, the softened one.
inline constexpr int kMaxSolvesPerCycle = 14;

// What a cycle is given (ruckig-style: a plain struct the caller fills).
struct CycleInput {
  // Measured joint positions [rad], stacked as q(); size 0: no measurement this cycle.
  Eigen::Map<const Eigen::VectorXd> q_measured{nullptr, 0};
  // Replay only: the time caps the live cycle met, in place of the clock.
  std::span<const SolveTimeCap> time_caps{};
};

const char* to_string(CycleOutcome outcome) noexcept;

struct CycleStats {
  CycleOutcome outcome = CycleOutcome::kOk;
  const char* reason = "";                        // static text; empty when kOk
  QpStatus qp_status = QpStatus::kOptimal;        // of the first solve
  QpStatus fallback_status = QpStatus::kOptimal;  // of the softened solve, when one ran
  double build_time = 0.0;                        // kinematics, distances, rows [s]
  double solve_time = 0.0;                        // all solves [s]
  double cycle_time = 0.0;                        // the whole update [s]
  int nwsr = 0;                                   // working-set changes of the final solve
  int nac = 0;                                    // active rows and bounds at its optimum
  int pairs_checked = 0;      // narrow-phase distance queries (pairs the broad phase found)
  int pairs_dropped = 0;      // pairs near but beyond pair_capacity: left out this cycle
  int collision_rows = 0;     // collision rows (pairs within d_infl)
  double min_distance = 0.0;  // over checked pairs [m]; +inf when none
  int min_pair = -1;          // its index in collision_world().pair(), -1 when none
  double slack = 0.0;         // collision-row slack of a softened cycle [m/s]
  // Acceleration bounds of the final solve, in units of acceleration_limit (+inf: dropped).
  double acceleration_scale = 1.0;
  double tracking_deviation = 0.0;  // max |q_ref - q_measured| at the cycle's start [rad]
  std::int64_t cycle = 0;           // cycles since reset()
  // Smooth reference (jerk_limit): true when this cycle was solved without the jerk bound and
  // the jerk-limited braking profiles (the outcome is then kAccelerationRelaxed).
  bool jerk_relaxed = false;
  // The solves of this cycle stopped at qp_max_time, in order (a replay needs them back).
  std::array<SolveTimeCap, kMaxSolvesPerCycle> time_caps{};
  int num_time_caps = 0;
  int pairs_inside_buffer = 0;  // checked pairs over 1 um below d_buff: climbing out
  // follow_jerk: the follower's velocity broke a row and was replaced by the nearest one that
  // keeps them (its acceleration may step, within the cap).
  bool follow_projected = false;
};

// How a waypoint's segment ended.
enum class WaypointOutcome : std::uint8_t {
  kNone,         // no segment has ended yet
  kReached,      // within reach_position and reach_orientation at the segment's end
  kUnreachable,  // no goal configuration: none within the joint limits clear of every pair
  kBlocked,      // one exists but was not reached in time (blocking_pair: the nearest pair)
};

// The goal-configuration search of the active waypoint.
enum class GoalSearch : std::uint8_t { kNone, kSearching, kFound, kNotFound };

// The route check of a lone arm's goal configuration, in order: the segment's Cartesian path, the
// straight joint leg, legs through a via configuration.
enum class RouteCheck : std::uint8_t { kNone, kSegment, kLeg, kVia };

const char* to_string(WaypointOutcome outcome) noexcept;

// Per arm, after each update().
struct WaypointProgress {
  std::int64_t id = 0;    // the active waypoint's id (the last one's when none is active)
  bool active = false;    // a segment is running
  double progress = 0.0;  // time into the segment / its duration, in [0, 1]
  GoalSearch goal = GoalSearch::kNone;
  bool joint_leg = false;  // following the goal configuration in joint space
  // The segment's path and straight leg were not clear of the environment: its leg goes by a via
  // configuration (one arm).
  bool via_leg = false;
  // Out of other arms' way: no goal of its own (yet), holding still or going back to its posture,
  // or a leg that waits for theirs.
  bool giving_way = false;
  bool inside_buffer = false;  // a pair of this arm is over 1 um below d_buff: climbing out
  // The most recent segment end; `ended` is true in the cycle it happened.
  bool ended = false;
  std::int64_t outcomes = 0;  // segments ended since reset()
  std::int64_t outcome_id = 0;
  WaypointOutcome outcome = WaypointOutcome::kNone;
  double outcome_distance = 0.0;  // closest the tip came to that goal in its segment [m]
  // kBlocked: the arm's nearest pair then (bodies, as the pair list changes every update).
  bool blocked_by_pair = false;
  BodyRef blocking_a, blocking_b;
  // Closest the tip has come to the active waypoint's goal so far [m].
  double closest = std::numeric_limits<double>::infinity();
};

class Controller {
 public:
  // Throws std::invalid_argument / std::runtime_error naming the arm and what is wrong.
  Controller(const std::vector<ArmDescription>& arms, const std::vector<WorldShape>& environment,
             const ControllerSettings& settings, double dt);

  int num_arms() const noexcept { return static_cast<int>(arms_.size()); }
  int dof() const noexcept { return n_; }  // all arms
  int arm_dof(int arm) const noexcept;
  int arm_offset(int arm) const noexcept;                 // into the stacked joint vector
  int arm_index(const std::string& name) const noexcept;  // -1 when unknown
  const std::string& arm_name(int arm) const noexcept;
  const ArmModel& arm_model(int arm) const noexcept { return world_->arm(arm); }
  double dt() const noexcept { return dt_; }  // [s]
  const ControllerSettings& settings() const noexcept { return settings_; }

  // Starts from the stacked configuration q [rad] at rest; each arm holds its current pose.
  void reset(const Eigen::Ref<const Eigen::VectorXd>& q) noexcept;
  // Restarts the reference from q [rad] (clamped into the joint limits) at rest, keeping every
  // queued waypoint: the active segment starts again, from the pose at q.
  void resync(const Eigen::Ref<const Eigen::VectorXd>& q) noexcept;

  // Queues a waypoint for an arm; rejected ones change nothing.
  WaypointError add_waypoint(int arm, const Waypoint& waypoint) noexcept;

  // Runtime obstacles (see CollisionWorld): world-frame poses [m], velocities [m/s].
  CollisionWorld& collision_world() noexcept { return *world_; }
  const CollisionWorld& collision_world() const noexcept { return *world_; }

  // One cycle: the measured state checked against the reference (tracking policy), kinematics,
  // trajectories, QP, solve (with fallback), integration.
  CycleOutcome update(const CycleInput& input = CycleInput{}) noexcept;

  // Builds the QP of the current state and desired motion without solving it (for inspection:
  // update() does the same before its solve).
  void build() noexcept;
  const QpProblem& qp() const noexcept { return qp_; }  // row r is pair row_pair(r)
  int row_pair(int row) const noexcept { return row_pair_[static_cast<std::size_t>(row)]; }
  const QpSolver& solver() const noexcept { return solver_; }

  const Eigen::VectorXd& q() const noexcept { return q_; }  // reference position [rad]
  const Eigen::VectorXd& v() const noexcept { return v_; }  // reference velocity [rad/s]
  const Eigen::VectorXd& a() const noexcept { return a_; }  // reference acceleration [rad/s^2]
  const CycleStats& stats() const noexcept { return stats_; }

  // End-effector pose of the reference configuration, and the desired motion of this cycle.
  const Eigen::Isometry3d& tip_pose(int arm) const noexcept;
  const PoseSample& desired(int arm) const noexcept;
  int waypoints_queued(int arm) const noexcept;
  // Name of a body: "<arm>/<link>", "world/<name>", "obstacle/<slot>", "obstacle_set/<set>"
  // (set-up strings).
  const std::string& body_name(const BodyRef& body) const noexcept;
  // "<body>|<body>" of collision_world().pair(k), a set primitive with "#<element>" (allocates:
  // for reports and tests).
  std::string pair_name(int pair) const;
  const WaypointProgress& waypoint_progress(int arm) const noexcept;
  // The goal configuration of the arm's active waypoint [rad] (valid when progress.goal is
  // kFound).
  const Eigen::VectorXd& goal_configuration(int arm) const noexcept;

 private:
  struct Arm {
    std::string name;
    const ArmModel* model = nullptr;  // owned by the collision world
    int offset = 0;                   // into the stacked joint vector
    int dof = 0;
    std::vector<double> posture_given;
    Eigen::VectorXd q_posture;          // [rad]
    Eigen::MatrixXd jacobian;           // 6 x dof, end effector, world frame
    Eigen::MatrixXd weighted_jacobian;  // C J: scratch of the cost
    Eigen::Isometry3d tip = Eigen::Isometry3d::Identity();
    PoseTrajectory trajectory;
    PoseSample desired;
    // Reach: the goal search of the active segment and its joint-space leg.
    std::optional<GoalIk> goal_ik;
    std::int64_t segments_seen = 0;
    Eigen::VectorXd q_goal;      // [rad]
    Eigen::VectorXd q_leg_end;   // where the leg (or hold) goes: the goal, a via or a hold [rad]
    Eigen::VectorXd q_fallback;  // the first goal-clear candidate, its path not clear [rad]
    bool has_fallback = false;
    int path_sample = 0;  // of the candidate's path being checked; 0: none
    // The candidate's path is checked with the other arms at their goals: its leg waits for them.
    bool path_after = false;
    bool leg_after = false;    // the goal's leg waits until the others are at their goals
    bool leg_waiting = false;  // on that leg, holding its start
    bool yielding = false;     // no goal: holding q_leg_start while others go to theirs
    // The goal is the fallback: its straight path is not clear of where the others stand (a lone
    // arm: no route to it is clear). Its leg starts at once.
    bool goal_blocked = false;
    // Yielding on a leg back to the posture: out of a blocked leg's way, or making room for an
    // earlier arm without a goal (only while yielding).
    bool retreating = false;
    // Held within d_infl of an arm at its goal: holds on while others have goals.
    bool held_near = false;
    std::int64_t search_epoch = 0;    // goals_found_ when the search started
    bool others_were_moving = false;  // others on their way or retreating, last cycle
    // Route of a lone arm's goal (controller_route.cc): the segment's path checked against the
    // environment, then the straight leg, then legs through a via configuration.
    RouteCheck route = RouteCheck::kNone;
    bool leg_now = false;       // the segment's path is blocked, a leg is clear: at once
    bool via = false;           // that leg goes through q_via first (its first part)
    int route_sample = 0;       // the stage's check in progress
    int route_candidate = 0;    // via candidates tried
    double via_fraction = 0.5;  // of the leg's time to q_via
    std::uint64_t route_random = 0;
    std::optional<GoalIk> path_ik;  // the segment's poses, from the start seed only
    Eigen::VectorXd q_route;        // the segment's IK at the last sample [rad]
    Eigen::VectorXd q_route_start;  // where the arm was when the route check began [rad]
    Eigen::VectorXd q_via;          // [rad]
    Eigen::VectorXd q_leg_start;    // [rad]
    double leg_time = 0.0;          // into the leg [s]
    double leg_duration = 0.0;      // [s]
    double leg_ramp = 0.5;          // of cruise_scaling
    WaypointProgress progress;
  };

  // Set-up steps of the constructor, in order (they throw std::invalid_argument).
  void add_arm(const ArmDescription& d, CollisionWorldConfig& world_config);
  void build_world(const std::vector<WorldShape>& environment, CollisionWorldConfig world_config);
  void name_bodies(const std::vector<WorldShape>& environment);
  void allocate_workspace();

  void compute_kinematics() noexcept;
  // Tracking check of update(); true when the cycle is done (held).
  bool apply_tracking_policy(const CycleInput& input) noexcept;
  void solve_cycle(std::chrono::steady_clock::time_point start) noexcept;
  QpStatus solve_qp() noexcept;  // solver_ on qp_, through run_solver
  // Every solve of a cycle: numbered, timed, its time cap recorded or (replay) given back; after
  // a failed one, skipped when one row and the bounds prove its QP infeasible.
  QpStatus run_solver(QpSolver& solver, const QpProblem& qp) noexcept;
  // A solve of a QP proved infeasible: counted, the solver's warm start forgotten as after an
  // infeasible solve, kInfeasible.
  QpStatus skip_solve(QpSolver& solver) noexcept;
  QpStatus relax_jerk(QpStatus status, CycleOutcome entry) noexcept;
  QpStatus relax_acceleration(CycleOutcome entry) noexcept;
  void fill_qp() noexcept;
  void fill_cost() noexcept;
  void fill_bounds() noexcept;
  void apply_acceleration_bounds(double scale) noexcept;  // qp_ bounds from lb_free_, ub_free_
  // Widths tried, in units of acceleration_limit, when the bounds make the QP infeasible.
  static constexpr double kAccelerationScales[] = {2.0, 4.0, 8.0, 16.0,
                                                   std::numeric_limits<double>::infinity()};
  void fill_collision_rows() noexcept;
  // Smooth reference (jerk_limit): bounds of the jerk-limited layer, from the hard ones;
  // returns the joints whose window needed a jerk bound wider than jerk_limit (min_scale times
  // it at least) or was empty (they keep their hard one).
  int fill_smooth_bounds(double min_scale) noexcept;
  bool smooth_window(const Arm& arm, int j, double scale, double& lo, double& hi) const noexcept;
  // The same for the collision rows (collision_jerk); returns the rows that kept their hard bound
  // or needed a wider jerk.
  int fill_smooth_rows(double min_scale) noexcept;
  void fill_row_speeds() noexcept;  // row_speed_, row_guess_, row_reach_ for fill_smooth_rows
  // Jerk bounds tried, in units of jerk_limit, for a joint whose smooth window is empty.
  static constexpr double kJerkScales[] = {1.0, 4.0, 16.0, 64.0};
  void apply_hard_constraints() noexcept;  // qp_'s bounds and rows to the hard ones
  void use_hard_constraints() noexcept;    // the same, and smooth_active_ off
  // apply_hard_constraints(); true when one row and those bounds prove qp_ infeasible
  // (row_outside_bounds).
  bool hard_qp_proved_infeasible() noexcept;
  double proof_margin() const noexcept;  // row_outside_bounds' margin for the cycle's solves
  // Smooth reference (jerk_limit): v_follow_ follows the optimum within the hard constraints
  // (target_qp_) on a jerk-limited profile, kept within qp_'s constraints; false when a solve
  // fails (the cycle then solves qp_).
  bool follow_target() noexcept;
  bool project_follower() noexcept;     // v_follow_ onto qp_'s constraints (follow_qp_)
  bool set_follower_window() noexcept;  // follow_qp_'s bounds: the follower's jerk window
  bool rows_hold(const Eigen::VectorXd& v) noexcept;  // A v within [lbA, ubA]
  bool solve_softened() noexcept;
  void integrate(const Eigen::Ref<const Eigen::VectorXd>& v) noexcept;
  // Reach: spends the cycle's goal-search budget; before compute_kinematics (it uses the world).
  void search_goals() noexcept;
  // Every pair of `arm` (arms_only: with another arm) at least `clearance` apart with it at q
  // and the other arms at s of the way from where they are to their goals (s = 1: at their goals).
  bool configuration_clear(int arm, const Eigen::Ref<const Eigen::VectorXd>& q, double s,
                           double clearance, bool arms_only) noexcept;
  // out = the arm's joints at s of the way from `from` to goal [rad].
  static void partway(const Arm& arm, const Eigen::Ref<const Eigen::VectorXd>& from,
                      const Eigen::VectorXd& goal, double s,
                      Eigen::Ref<Eigen::VectorXd> out) noexcept;
  // Takes, rejects or goes on checking the path of arm's goal candidate (one world update).
  void check_candidate(Arm& arm, int index) noexcept;
  void take_goal(Arm& arm, const Eigen::VectorXd& q) noexcept;
  void track_segment(Arm& arm) noexcept;  // after the trajectory step
  struct LegPlan {
    double duration = 0.0;  // the least the joints' limits allow [s]
    double ramp = 0.5;      // of cruise_scaling
  };
  LegPlan plan_leg(const Arm& arm, const Eigen::Ref<const Eigen::VectorXd>& from,
                   const Eigen::VectorXd& to) const noexcept;
  // A leg ends this long before its segment, so the reference settles on the goal by then: three
  // time constants of the pose feedback at 10/s (0.1 s left the tip 2-20 mm short of a few) [s].
  static constexpr double kLegSettle = 0.3;
  void start_leg(Arm& arm, const Eigen::VectorXd& to, const LegPlan& plan) noexcept;
  void release_leg(Arm& arm, int index) noexcept;  // a waiting leg: sets off when it may
  // Reach between arms: who is going where, and an arm with no goal keeping out of the way.
  bool others_have_goals(int index) const noexcept;
  bool others_at_goals(int index) const noexcept;
  bool others_on_their_way(int index, bool blocked_only) const noexcept;
  bool others_retreating(int index) const noexcept;
  bool others_without_goals(int index) const noexcept;
  bool earlier_without_goal(int index, bool still) const noexcept;
  bool at_goal(const Arm& arm) const noexcept;
  void give_way(Arm& arm, int index) noexcept;
  void start_hold(Arm& arm, bool retreat) noexcept;
  bool near_other_arm(int index) const noexcept;
  void restart_search(Arm& arm) noexcept;  // the active waypoint's, from where the arms are now
  void end_segment(Arm& arm, int index) noexcept;
  void fill_leg_cost(Arm& arm) noexcept;
  // Route (controller_route.cc): one check a cycle, within search_goals' budget.
  void start_route(Arm& arm) noexcept;
  void check_route(Arm& arm, int index, int& budget) noexcept;
  void check_segment_path(Arm& arm, int index, int& budget) noexcept;
  void check_straight_leg(Arm& arm, int index) noexcept;
  void check_via(Arm& arm, int index) noexcept;
  bool next_via_candidate(Arm& arm) noexcept;
  void route_blocked(Arm& arm) noexcept;
  bool joint_path_clear(int index, const Eigen::VectorXd& from, const Eigen::VectorXd& to,
                        double s) noexcept;

  ControllerSettings settings_;
  double dt_;
  int n_ = 0;
  std::vector<Arm> arms_;
  std::unique_ptr<CollisionWorld> world_;  // owns the arm models
  std::vector<ArmData> data_;              // one per arm, contiguous for the world
  QpProblem qp_;
  QpProblem soft_qp_;
  QpSolver solver_;
  QpSolver soft_solver_;
  QpProblem target_qp_;  // qp_'s cost within the hard constraints only
  QpSolver target_solver_;
  QpProblem follow_qp_;  // min |v - v_follow_|^2 within the constraints of qp_
  QpSolver follow_solver_;
  Eigen::VectorXd q_, v_, v_prev_, a_;
  std::int64_t goals_found_ = 0;  // goal configurations found since set-up, all arms
  Eigen::VectorXd q_path_;        // scratch of configuration_clear: an arm's configuration [rad]
  Eigen::VectorXd v_follow_;      // the follower's velocity this cycle [rad/s]
  Eigen::VectorXd optimum_prev_;  // the previous cycle's target [rad/s]
  Eigen::VectorXd lb_free_, ub_free_;   // bounds without the acceleration terms [rad/s]
  Eigen::VectorXd row_distance_;        // d of each collision row's pair this cycle [m]
  Eigen::VectorXd row_hard_lb_;         // each row's bound without collision_jerk [m/s]
  Eigen::VectorXd row_obstacle_rate_;   // d_dot of each row from the obstacles' motion [m/s]
  Eigen::VectorXd row_product_;         // A v of rows_hold
  Eigen::VectorXd row_speed_;           // -A v_prev of fill_row_speeds [m/s]
  Eigen::VectorXd row_guess_;           // -A (v_prev + a dt) [m/s]
  Eigen::VectorXd row_reach_;           // max of -A v within the bounds [m/s]
  std::vector<int> row_pair_;           // collision row -> pair of the world's list
  std::vector<int> pair_row_;           // pair of this cycle -> row, -1: none
  std::vector<int> previous_pair_row_;  // the same for the previous cycle's pairs
  std::vector<int> row_remap_;          // previous row -> row (the solver's warm start)
  int previous_pairs_ = 0;
  int previous_rows_ = 0;
  std::vector<std::vector<std::string>> link_names_;  // per arm, per link
  std::vector<std::string> world_names_, slot_names_, set_names_;
  CycleStats stats_;
  // Smooth reference (jerk_limit): whether qp_ holds the smooth bounds, and how many joints
  // needed wider ones this cycle.
  bool smooth_active_ = false;
  int smooth_joints_relaxed_ = 0;
  int solves_ = 0;                                 // solves so far in this cycle
  bool solve_failed_ = false;                      // one of them ended other than kOptimal
  std::span<const SolveTimeCap> replayed_caps_{};  // CycleInput::time_caps of this cycle
  std::vector<ArmData> check_data_;                // kinematics of configuration_clear
  std::vector<char> arm_inside_;                   // per arm: a pair below d_buff this cycle
};

}  // namespace ikinqp
