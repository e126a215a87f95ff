#include "ikinqp/controller.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "ikinqp/so3.h"

namespace ikinqp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double seconds_since(std::chrono::steady_clock::time_point start) noexcept {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Largest speed [m/s or rad/s] that braking by a dt per cycle takes to rest within gap: the
// discrete form of sqrt(2 a gap). With v = f(gap), v^2/(2a) + v dt/2 = gap, so from any speed on
// the curve a cycle at -a lands on or inside it again; the continuous curve would ask for more
// than a in the last cycles before the limit.
double braking_speed(double a, double gap, double dt) noexcept {
  if (!(gap > 0.0)) return 0.0;
  return a * (std::sqrt(0.25 * dt * dt + 2.0 * gap / a) - 0.5 * dt);
}

// Smooth reference: a time-optimal stop under a jerk and a deceleration bound.
struct Brake {
  double jerk;          // [rad/s^3] or [m/s^3]
  double deceleration;  // [rad/s^2] or [m/s^2]
};

// The discrete cycles brake a little later than the continuous profile: it uses this share of
// the jerk bound.
constexpr double kBrakeShare = 0.8;
constexpr int kRootSteps = 24;  // at most, in stoppable_speed
// The per-cycle change of acceleration is capped at this many times jerk_limit. Only a cap: the
// profiles keep the jerk near jerk_limit, and a tight box on every joint would make the reference
// a bang-bang of jerk about its optimum (the QP sees one cycle ahead).
constexpr double kJerkCap = 20.0;
// A pair deeper than this inside d_buff (a start inside it, an obstacle dropped onto an arm)
// climbs out on the rows' own terms: a lagging follower, pushed out by the rows' projection,
// overshot escape_speed by 10 %. Pairs at d_buff to rounding keep the follower. [m]
constexpr double kFollowerDepth = 1e-3;
// A pair counts as inside the buffer (climbing out, in the stats and STATUS) when deeper than
// this: one held at d_buff by its row rests a rounding below it (the experiment's scenario 2 at
// T = 15 s: 6407 of its 6782 cycles below d_buff within 1 nm of it, the deepest 15 nm) [m].
constexpr double kInsideDepth = 1e-6;
// A one-row proof of infeasibility (row_outside_bounds) must miss by this many times the solver's
// feasibility tolerance: a QP the solver could call solved is never skipped.
constexpr double kProofMargin = 100.0;

// Distance covered toward a limit from speed v and acceleration a (both positive toward it)
// until rest: jerk -j to the peak deceleration (at most b.deceleration, held if needed), then +j
// to zero acceleration as the speed reaches zero.
double stopping_distance(double v, double a, Brake b) noexcept {
  const double j = b.jerk;
  if (v <= 0.0) {
    if (a <= 0.0 || v + 0.5 * a * a / j <= 0.0) return 0.0;
    v += 0.5 * a * a / j;  // the speed it peaks at while a ramps down; the way there is ~0
    a = 0.0;
  }
  if (a < 0.0 && 0.5 * a * a / j >= v) {  // ramping a back up to 0 already stops it
    const double t = (-a - std::sqrt(std::fmax(a * a - 2.0 * j * v, 0.0))) / j;
    return v * t + 0.5 * a * t * t + j * t * t * t / 6.0;
  }
  double peak = std::sqrt(0.5 * a * a + j * v);
  double hold = 0.0;  // time at the peak deceleration [s]
  if (peak > b.deceleration) {
    peak = b.deceleration;
    a = std::fmax(a, -peak);
    hold = (v + (0.5 * a * a - peak * peak) / j) / peak;
  }
  const double phases[3][2] = {{-j, (a + peak) / j}, {0.0, std::fmax(hold, 0.0)}, {j, peak / j}};
  double x = 0.0;
  for (const auto& [jerk, t] : phases) {
    x += v * t + 0.5 * a * t * t + jerk * t * t * t / 6.0;
    v += a * t + 0.5 * jerk * t * t;
    a += jerk * t;
  }
  return x;
}

// Largest speed toward vmax after which the acceleration (v - v0) / dt can still ramp down to 0 by
// the jerk bound j before the speed passes vmax: v + max(a, 0)^2 / (2 j) <= vmax.
double ramp_speed(double v0, double vmax, double j, double dt) noexcept {
  if (!(v0 < vmax)) return vmax;
  const double h = j * dt * dt;
  return v0 + h * (std::sqrt(1.0 + 2.0 * (vmax - v0) / h) - 1.0);
}

// The stoppable speed is found to this share of the speed change a cycle of the profile's jerk
// makes (b.jerk dt^2): far below what the QP or a joint notices.
constexpr double kStoppableTolerance = 1e-3;

// Regula falsi with the Anderson-Bjorck step: the value of an endpoint kept twice is scaled by
// this factor, from the new value f and the one it replaces, f_replaced (same sign).
double scale_kept(double f, double f_replaced) noexcept {
  const double m = 1.0 - f / f_replaced;
  return m > 0.0 ? m : 0.5;
}

// Largest speed in [lo, hi] after which a stop within gap is still possible (the cycle moves
// v dt at acceleration (v - v0) / dt first); -inf when not even lo is. The excess distance grows
// with v. On a profile the speed sought lies within a jerk step of `guess` (the last speed carried
// on at the last acceleration), so the bracket is first cut to two steps about it; then regula
// falsi narrows it to kStoppableTolerance steps (a few evaluations where halving took 26), lo
// stoppable throughout.
double stoppable_speed(double lo, double hi, double v0, double guess, double gap, Brake b,
                       double dt) noexcept {
  const auto excess = [&](double v) {
    return v * dt + stopping_distance(v, (v - v0) / dt, b) - gap;
  };
  double f_hi = excess(hi);
  if (f_hi <= 0.0) return hi;
  const double step = b.jerk * dt * dt;
  double f_lo = kInf;  // not evaluated yet
  for (const double v : {guess - 2.0 * step, guess + 2.0 * step}) {
    if (!(v > lo && v < hi)) continue;
    const double f = excess(v);
    (f <= 0.0 ? lo : hi) = v;
    (f <= 0.0 ? f_lo : f_hi) = f;
  }
  if (f_lo == kInf) f_lo = excess(lo);
  if (f_lo > 0.0) return -kInf;
  const double width = kStoppableTolerance * step;
  int kept = 0;  // the endpoint the last step kept: 1 hi, -1 lo
  for (int k = 0; k < kRootSteps && hi - lo > width; ++k) {
    double v = hi - f_hi * (hi - lo) / (f_hi - f_lo);
    if (v - lo <= width) break;  // the secant puts the speed sought within a width of lo
    if (!(v < hi)) v = 0.5 * (lo + hi);
    const double f = excess(v);
    if (f <= 0.0) {
      if (kept == 1) f_hi *= scale_kept(f, f_lo);
      lo = v;
      f_lo = f;
      kept = 1;
    } else {
      if (kept == -1) f_lo *= scale_kept(f, f_hi);
      hi = v;
      f_hi = f;
      kept = -1;
    }
  }
  return lo;
}

// Acceleration [rad/s^2] of this cycle that follows a target velocity x0 ahead [rad/s], moving at
// a_target, with the change from a0 within j dt: the closing rate s = a - a_target is the one the
// discrete braking curve allows for the gap it leaves (s = j (sqrt(dt^2/4 + 2 g / j) - dt/2),
// g = x0 - a dt), so the target is met at its own acceleration, without overshoot.
double follow_acceleration(double x0, double a0, double a_target, double j, double dt) noexcept {
  const double g0 = x0 - a_target * dt;  // the gap left at s = 0
  const double s = std::copysign(
      0.5 * (std::sqrt(9.0 * j * j * dt * dt + 8.0 * j * std::abs(g0)) - 3.0 * j * dt), g0);
  return std::clamp(a_target + s, a0 - j * dt, a0 + j * dt);
}

}  // namespace

const char* to_string(CycleOutcome outcome) noexcept {
  switch (outcome) {
    case CycleOutcome::kOk:
      return "ok";
    case CycleOutcome::kAccelerationRelaxed:
      return "acceleration relaxed";
    case CycleOutcome::kSoftened:
      return "softened";
    case CycleOutcome::kHeld:
      return "held";
    case CycleOutcome::kTrackingFault:
      return "tracking fault";
  }
  return "unknown";
}

const char* to_string(WaypointOutcome outcome) noexcept {
  switch (outcome) {
    case WaypointOutcome::kNone:
      return "none";
    case WaypointOutcome::kReached:
      return "reached";
    case WaypointOutcome::kUnreachable:
      return "unreachable";
    case WaypointOutcome::kBlocked:
      return "blocked";
  }
  return "unknown";
}

namespace {

// Set-up: settings the cycle relies on (H positive definite, a stable xi, ordered distances).
void check_settings(const ControllerSettings& settings, double dt) {
  if (!(dt > 0.0) || !std::isfinite(dt)) throw std::invalid_argument("controller: dt must be > 0");
  if (!(settings.damping + settings.smoothing + settings.posture > 0.0)) {
    throw std::invalid_argument(
        "controller: damping + smoothing + posture must be > 0 (H positive definite)");
  }
  if (!(settings.xi > 0.0) || settings.xi * dt >= 1.0) {
    throw std::invalid_argument("controller: xi must be in (0, 1/dt)");
  }
  if (!(settings.d_infl > settings.d_buff) || settings.d_buff < 0.0) {
    throw std::invalid_argument("controller: need 0 <= d_buff < d_infl");
  }
  if (settings.jerk_limit < 0.0 ||
      (settings.jerk_limit > 0.0 && !(settings.acceleration_limit > 0.0))) {
    throw std::invalid_argument(
        "controller: jerk_limit must be 0 (off) or > 0 with acceleration_limit > 0");
  }
  if (!(settings.follow_jerk >= 0.0)) {
    throw std::invalid_argument("controller: follow_jerk must be >= 0 (0 = off)");
  }
  if (!(settings.collision_jerk >= 0.0)) {
    throw std::invalid_argument("controller: collision_jerk must be >= 0 (0 = off)");
  }
}

ArmModel model_of(const ArmDescription& d) {
  try {
    return ArmModel::from_urdf(d.urdf_xml, d.root_link, d.tip_link, d.base);
  } catch (const std::exception& e) {
    throw std::invalid_argument("arm '" + d.name + "': " + e.what());
  }
}

}  // namespace

Controller::Controller(const std::vector<ArmDescription>& arms,
                       const std::vector<WorldShape>& environment,
                       const ControllerSettings& settings, double dt)
    : settings_(settings),
      dt_(dt),
      qp_(1, 1),
      soft_qp_(1, 1),
      solver_(1, 1),
      soft_solver_(1, 1),
      target_qp_(1, 1),
      target_solver_(1, 1),
      follow_qp_(1, 1),
      follow_solver_(1, 1) {
  check_settings(settings, dt);
  if (arms.empty()) throw std::invalid_argument("controller: no arms");
  CollisionWorldConfig world_config;
  for (const ArmDescription& d : arms) add_arm(d, world_config);
  build_world(environment, std::move(world_config));
  name_bodies(environment);
  allocate_workspace();
  reset(q_);
}

void Controller::add_arm(const ArmDescription& d, CollisionWorldConfig& world_config) {
  for (const Arm& other : arms_) {
    if (other.name == d.name) {
      throw std::invalid_argument("controller: duplicate arm name '" + d.name + "'");
    }
  }
  ArmCollisionSpec spec{model_of(d), d.shapes, d.excluded};
  Arm arm;
  arm.name = d.name;
  arm.offset = n_;
  arm.dof = spec.model.dof();
  n_ += arm.dof;
  if (!d.q_posture.empty() && static_cast<int>(d.q_posture.size()) != arm.dof) {
    throw std::invalid_argument("arm '" + d.name + "': q_posture has " +
                                std::to_string(d.q_posture.size()) + " entries, the arm " +
                                std::to_string(arm.dof) + " joints");
  }
  arm.posture_given = d.q_posture;
  arm.q_posture = Eigen::VectorXd::Zero(arm.dof);
  arm.jacobian = Eigen::MatrixXd::Zero(6, arm.dof);
  arm.weighted_jacobian = Eigen::MatrixXd::Zero(6, arm.dof);
  arm.trajectory = PoseTrajectory(settings_.profile, settings_.segment_settle);
  arms_.push_back(std::move(arm));
  world_config.arms.push_back(std::move(spec));
}

// The collision world of the arms, the environment and the runtime capacities; then what each
// arm keeps of it (its model, kinematics data and goal search).
void Controller::build_world(const std::vector<WorldShape>& environment,
                             CollisionWorldConfig world_config) {
  for (const WorldShape& w : environment) world_config.environment.push_back(w.shape);
  world_config.obstacle_capacity = settings_.obstacle_capacity;
  world_config.obstacle_sets = settings_.obstacle_sets;
  world_config.obstacle_set_capacity = settings_.obstacle_set_capacity;
  world_config.pair_capacity = settings_.pair_capacity;
  world_config.influence_distance = settings_.d_infl;
  world_config.broad_phase = settings_.broad_phase;
  try {
    world_ = std::make_unique<CollisionWorld>(std::move(world_config));
  } catch (const std::exception& e) {
    throw std::invalid_argument(std::string("collision model: ") + e.what());
  }
  data_.reserve(arms_.size());
  for (std::size_t i = 0; i < arms_.size(); ++i) {
    Arm& arm = arms_[i];
    arm.model = &world_->arm(static_cast<int>(i));
    data_.emplace_back(*arm.model);
    check_data_.emplace_back(*arm.model);
    arm.goal_ik.emplace(*arm.model, GoalIkSettings{});
    GoalIkSettings path_settings;
    path_settings.seeds = 1;  // the segment's path from its last sample only
    arm.path_ik.emplace(*arm.model, path_settings);
    arm.q_goal = Eigen::VectorXd::Zero(arm.dof);
    arm.q_leg_end = arm.q_route = arm.q_route_start = arm.q_via = arm.q_goal;
    arm.q_fallback = Eigen::VectorXd::Zero(arm.dof);
    arm.q_leg_start = Eigen::VectorXd::Zero(arm.dof);
  }
  arm_inside_.assign(arms_.size(), 0);
}

void Controller::name_bodies(const std::vector<WorldShape>& environment) {
  for (const Arm& arm : arms_) {
    link_names_.emplace_back();
    for (int l = 0; l < arm.model->num_links(); ++l) {
      link_names_.back().push_back(arm.name + "/" + arm.model->link_name(l));
    }
  }
  for (const WorldShape& w : environment) world_names_.push_back("world/" + w.name);
  for (int s = 0; s < settings_.obstacle_capacity; ++s) {
    slot_names_.push_back("obstacle/" + std::to_string(s));
  }
  for (int s = 0; s < settings_.obstacle_sets; ++s) {
    set_names_.push_back("obstacle_set/" + std::to_string(s));
  }
}

// Every QP, solver and vector the cycle uses, at the world's pair capacity: the cycle never
// allocates.
void Controller::allocate_workspace() {
  const int m = world_->pair_capacity();
  qp_ = QpProblem(n_, m);
  soft_qp_ = QpProblem(n_ + 1, m);
  QpSettings qs;
  qs.max_iterations = settings_.qp_max_iterations;
  qs.max_time = settings_.qp_max_time;
  qs.warm_start = settings_.warm_start;
  solver_ = QpSolver(n_, m, qs);
  target_qp_ = QpProblem(n_, m);
  target_solver_ = QpSolver(n_, m, qs);
  follow_qp_ = QpProblem(n_, m);
  follow_solver_ = QpSolver(n_, m, qs);
  qs.warm_start = false;  // the softened problem is rare and unlike the last one
  soft_solver_ = QpSolver(n_ + 1, m, qs);
  q_ = Eigen::VectorXd::Zero(n_);
  v_ = Eigen::VectorXd::Zero(n_);
  v_prev_ = Eigen::VectorXd::Zero(n_);
  q_path_ = Eigen::VectorXd::Zero(n_);
  a_ = Eigen::VectorXd::Zero(n_);
  v_follow_ = Eigen::VectorXd::Zero(n_);
  optimum_prev_ = Eigen::VectorXd::Zero(n_);
  row_distance_ = Eigen::VectorXd::Constant(m, kInf);
  row_hard_lb_ = Eigen::VectorXd::Zero(m);
  row_obstacle_rate_ = Eigen::VectorXd::Zero(m);
  row_product_ = Eigen::VectorXd::Zero(m);
  row_speed_ = Eigen::VectorXd::Zero(m);
  row_guess_ = Eigen::VectorXd::Zero(m);
  row_reach_ = Eigen::VectorXd::Zero(m);
  row_pair_.assign(static_cast<std::size_t>(m), -1);
  pair_row_.assign(static_cast<std::size_t>(m), -1);
  previous_pair_row_.assign(static_cast<std::size_t>(m), -1);
  row_remap_.assign(static_cast<std::size_t>(m), -1);
  lb_free_ = Eigen::VectorXd::Zero(n_);
  ub_free_ = Eigen::VectorXd::Zero(n_);
  qp_.clear_bounds();
  qp_.A().setZero();
  qp_.resize(n_, 0);
}

int Controller::arm_dof(int arm) const noexcept {
  return arms_[static_cast<std::size_t>(arm)].dof;
}
int Controller::arm_offset(int arm) const noexcept {
  return arms_[static_cast<std::size_t>(arm)].offset;
}
int Controller::arm_index(const std::string& name) const noexcept {
  for (std::size_t i = 0; i < arms_.size(); ++i) {
    if (arms_[i].name == name) return static_cast<int>(i);
  }
  return -1;
}
const std::string& Controller::arm_name(int arm) const noexcept {
  return arms_[static_cast<std::size_t>(arm)].name;
}
const Eigen::Isometry3d& Controller::tip_pose(int arm) const noexcept {
  return arms_[static_cast<std::size_t>(arm)].tip;
}
const PoseSample& Controller::desired(int arm) const noexcept {
  return arms_[static_cast<std::size_t>(arm)].desired;
}
int Controller::waypoints_queued(int arm) const noexcept {
  return arms_[static_cast<std::size_t>(arm)].trajectory.queued();
}
const std::string& Controller::body_name(const BodyRef& b) const noexcept {
  switch (b.kind) {
    case BodyKind::kArmLink:
      return link_names_[static_cast<std::size_t>(b.arm)][static_cast<std::size_t>(b.link)];
    case BodyKind::kWorld:
      return world_names_[static_cast<std::size_t>(b.index)];
    case BodyKind::kObstacle:
      return slot_names_[static_cast<std::size_t>(b.index)];
    case BodyKind::kObstacleSet:
      break;
  }
  return set_names_[static_cast<std::size_t>(b.index)];
}

std::string Controller::pair_name(int pair) const {
  const PairState& p = world_->pair(pair);
  const auto name = [this](const BodyRef& b) {
    return b.kind == BodyKind::kObstacleSet ? body_name(b) + "#" + std::to_string(b.element)
                                            : body_name(b);
  };
  return name(p.body_a) + "|" + name(p.body_b);
}
const WaypointProgress& Controller::waypoint_progress(int arm) const noexcept {
  return arms_[static_cast<std::size_t>(arm)].progress;
}
const Eigen::VectorXd& Controller::goal_configuration(int arm) const noexcept {
  return arms_[static_cast<std::size_t>(arm)].q_goal;
}

void Controller::reset(const Eigen::Ref<const Eigen::VectorXd>& q) noexcept {
  q_ = q;
  v_.setZero();
  v_prev_.setZero();
  a_.setZero();
  optimum_prev_.setZero();
  solver_.reset_warm_start();
  target_solver_.reset_warm_start();
  follow_solver_.reset_warm_start();
  compute_kinematics();
  for (Arm& arm : arms_) {
    arm.trajectory.reset(arm.tip);
    arm.desired = arm.trajectory.last();
    arm.progress = WaypointProgress{};
    arm.segments_seen = arm.trajectory.segments_started();
    if (arm.posture_given.empty()) {
      arm.q_posture = q_.segment(arm.offset, arm.dof);
    } else {
      for (int j = 0; j < arm.dof; ++j)
        arm.q_posture[j] = arm.posture_given[static_cast<std::size_t>(j)];
    }
  }
  stats_ = CycleStats{};
}

void Controller::resync(const Eigen::Ref<const Eigen::VectorXd>& q) noexcept {
  for (const Arm& arm : arms_) {
    q_.segment(arm.offset, arm.dof) =
        q.segment(arm.offset, arm.dof).cwiseMax(arm.model->q_min()).cwiseMin(arm.model->q_max());
  }
  v_.setZero();
  v_prev_.setZero();
  a_.setZero();
  optimum_prev_.setZero();
  solver_.reset_warm_start();
  target_solver_.reset_warm_start();
  follow_solver_.reset_warm_start();
  compute_kinematics();
  for (Arm& arm : arms_) {
    arm.trajectory.restart(arm.tip);
    arm.desired = arm.trajectory.last();
    arm.progress.joint_leg = false;  // the segment starts again, and so does its search
  }
}

WaypointError Controller::add_waypoint(int arm, const Waypoint& waypoint) noexcept {
  if (arm < 0 || arm >= num_arms()) return WaypointError::kUnknownArm;
  return arms_[static_cast<std::size_t>(arm)].trajectory.push(waypoint);
}

void Controller::compute_kinematics() noexcept {
  for (std::size_t i = 0; i < arms_.size(); ++i) {
    Arm& arm = arms_[i];
    forward_kinematics(*arm.model, q_.segment(arm.offset, arm.dof), data_[i]);
    tip_jacobian(*arm.model, data_[i], arm.jacobian);
    arm.tip = ikinqp::tip_pose(*arm.model, data_[i]);
  }
  world_->update(data_);
}

// Per arm: H += J' C J + (lambda + mu + nu) I, g = -J' W (xd_dot + K e) - mu v_prev
// - nu k_post (q_post - q), with W the twist weights, K the pose gains and C = W (1 + K dt): the
// paper's |J v - xd_dot|^2 + gamma |dt J v - e|^2 with gamma = K / dt, per axis.
void Controller::fill_cost() noexcept {
  auto H = qp_.H();
  auto g = qp_.g();
  H.setZero();
  for (Arm& arm : arms_) {
    if (arm.progress.joint_leg || arm.yielding) {
      fill_leg_cost(arm);
      continue;
    }
    const int o = arm.offset;
    const int k = arm.dof;
    const PoseSample& d = arm.desired;
    // The posture steers the redundancy while the pose moves, not in a segment's settle: its
    // drift in the null space then kept the tip 1-2 mm off the goal at the end of a third of the
    // missed T = 5 s waypoints.
    const bool settling =
        arm.trajectory.active() && d.linear_velocity.isZero() && d.angular_velocity.isZero();
    const double posture = settling ? 0.0 : settings_.posture;
    const double diag = settings_.damping + settings_.smoothing + posture;
    Eigen::Matrix<double, 6, 1> w;
    Eigen::Matrix<double, 6, 1> c;
    Eigen::Matrix<double, 6, 1> target;
    const Eigen::Vector3d e_p = d.position - arm.tip.translation();
    const Eigen::Vector3d e_w = so3_log(d.rotation * arm.tip.linear().transpose());
    w.head<3>().setConstant(settings_.twist_weight_position);
    w.tail<3>().setConstant(settings_.twist_weight_orientation);
    c.head<3>().setConstant(settings_.twist_weight_position *
                            (1.0 + settings_.pose_gain_position * dt_));
    c.tail<3>().setConstant(settings_.twist_weight_orientation *
                            (1.0 + settings_.pose_gain_orientation * dt_));
    target.head<3>() = d.linear_velocity + settings_.pose_gain_position * e_p;
    target.tail<3>() = d.angular_velocity + settings_.pose_gain_orientation * e_w;
    arm.weighted_jacobian.noalias() = c.asDiagonal() * arm.jacobian;
    auto Hb = H.block(o, o, k, k);
    Hb.noalias() = arm.jacobian.transpose() * arm.weighted_jacobian;
    Hb.diagonal().array() += diag;
    auto gb = g.segment(o, k);
    const Eigen::Matrix<double, 6, 1> weighted_target = -w.cwiseProduct(target);
    gb.noalias() = arm.jacobian.transpose() * weighted_target;
    gb -= settings_.smoothing * v_prev_.segment(o, k);
    gb -= posture * settings_.posture_gain * (arm.q_posture - q_.segment(o, k));
  }
}

// lb = max(-qd_max, (q_min - q)/dt [, v_prev - a_max dt]), ub likewise. With an acceleration
// limit the position terms also keep |v| <= braking_speed(8/9 a_max, gap), a speed the joint can
// brake from before the limit (the paper's (q_max - q)/dt alone stops it within one cycle).
// Acceleration terms go first when they conflict; a joint already outside its range moves back.
void Controller::fill_bounds() noexcept {
  const double a_max = settings_.acceleration_limit;
  for (const Arm& arm : arms_) {
    for (int j = 0; j < arm.dof; ++j) {
      const int i = arm.offset + j;
      const double vmax = arm.model->velocity_limit()[j];
      double lo = -vmax;
      double hi = vmax;
      if (!arm.model->joint(j).continuous) {
        const double below = q_[i] - arm.model->q_min()[j];  // room to the lower limit
        const double above = arm.model->q_max()[j] - q_[i];
        lo = std::fmax(lo, -below / dt_);
        hi = std::fmin(hi, above / dt_);
        if (a_max > 0.0) {
          // On the curve a cycle brakes by a dt; the cycle that lands on the limit (gap / dt
          // binds) can need up to a dt / 8 more, so the curve uses 8/9 of the limit.
          const double a_curve = a_max * 8.0 / 9.0;
          lo = std::fmax(lo, -braking_speed(a_curve, below, dt_));
          hi = std::fmin(hi, braking_speed(a_curve, above, dt_));
        }
        if (lo > hi) {  // outside the range: the bound that points back wins
          if (below < 0.0) {
            lo = hi = std::fmin(vmax, -below / dt_);
          } else {
            lo = hi = std::fmax(-vmax, above / dt_);
          }
        }
      }
      lb_free_[i] = lo;
      ub_free_[i] = hi;
    }
  }
  apply_acceleration_bounds(1.0);
}

// lb = max(lb_free, v_prev - scale a_max dt), ub likewise; a joint whose window cannot be reached
// at that acceleration keeps its window (the position and velocity terms win).
void Controller::apply_acceleration_bounds(double scale) noexcept {
  auto lb = qp_.lb();
  auto ub = qp_.ub();
  const double dv = scale * settings_.acceleration_limit * dt_;
  for (int i = 0; i < n_; ++i) {
    double lo = lb_free_[i];
    double hi = ub_free_[i];
    if (dv > 0.0) {
      const double alo = std::fmax(lo, v_prev_[i] - dv);
      const double ahi = std::fmin(hi, v_prev_[i] + dv);
      if (alo <= ahi) {
        lo = alo;
        hi = ahi;
      }
    }
    lb[i] = lo;
    ub[i] = hi;
  }
}

// One row per pair within d_infl: grad_d v >= -xi (d - d_buff) - d_dot_obstacle. The rows are
// in the world's pair order; the solver's warm start follows each pair to its new row.
void Controller::fill_collision_rows() noexcept {
  qp_.resize(n_, qp_.max_m());
  auto A = qp_.A();
  auto lbA = qp_.lbA();
  auto ubA = qp_.ubA();
  int rows = 0;
  stats_.min_distance = kInf;
  stats_.min_pair = -1;
  for (int r = 0; r < previous_rows_; ++r) row_remap_[static_cast<std::size_t>(r)] = -1;
  stats_.pairs_inside_buffer = 0;
  for (char& inside : arm_inside_) inside = 0;
  for (int k = 0; k < world_->num_pairs(); ++k) {
    const PairState& p = world_->pair(k);
    pair_row_[static_cast<std::size_t>(k)] = -1;
    if (!p.within_influence) continue;
    const int r = rows++;
    pair_row_[static_cast<std::size_t>(k)] = r;
    row_pair_[static_cast<std::size_t>(r)] = k;
    if (p.previous >= 0 && p.previous < previous_pairs_) {
      const int old = previous_pair_row_[static_cast<std::size_t>(p.previous)];
      if (old >= 0) row_remap_[static_cast<std::size_t>(old)] = r;
    }
    row_distance_[r] = p.distance;
    if (p.distance < stats_.min_distance) {
      stats_.min_distance = p.distance;
      stats_.min_pair = k;
    }
    world_->gradient(k, data_, A.row(r), settings_.gradient, settings_.finite_difference_step);
    // The obstacles' own motion changes d by n'(v_A - v_B) whatever the joints do.
    const double d_dot_obstacle = p.normal.dot(p.velocity_a - p.velocity_b);
    const double gap = p.distance - settings_.d_buff;
    double approach = settings_.xi * gap;  // allowed closing speed [m/s]; < 0 pushes apart
    if (settings_.collision_deceleration > 0.0 && gap > 0.0) {
      approach = std::fmin(approach, braking_speed(settings_.collision_deceleration, gap, dt_));
    }
    if (gap < 0.0) {
      // Inside the buffer the damper asks xi (d_buff - d), beyond any joint speed for a deep
      // start: the pair climbs out at escape_speed at most, a rate the joints can give.
      approach = std::fmax(approach, -settings_.escape_speed);
    }
    if (gap < -kInsideDepth) {
      ++stats_.pairs_inside_buffer;
      for (const BodyRef* b : {&p.body_a, &p.body_b}) {
        if (b->arm >= 0) arm_inside_[static_cast<std::size_t>(b->arm)] = 1;
      }
    }
    lbA[r] = -approach - d_dot_obstacle;
    ubA[r] = kInf;
    row_hard_lb_[r] = lbA[r];
    row_obstacle_rate_[r] = d_dot_obstacle;
  }
  qp_.resize(n_, rows);
  const std::span<const int> remap(row_remap_.data(), static_cast<std::size_t>(previous_rows_));
  solver_.remap_rows(remap, rows);
  target_solver_.remap_rows(remap, rows);
  follow_solver_.remap_rows(remap, rows);
  previous_pairs_ = world_->num_pairs();
  previous_rows_ = rows;
  std::copy_n(pair_row_.begin(), previous_pairs_, previous_pair_row_.begin());
  stats_.collision_rows = rows;
  stats_.pairs_checked = world_->pairs_checked();
  stats_.pairs_dropped = world_->pairs_dropped();
}

// Per joint: within the hard window (qp_ holds it), after this cycle's step the acceleration can
// still ramp to zero before the velocity limit and the joint can still stop before its position
// limits, on profiles of jerk jerk_limit, so no limit is approached with an acceleration step;
// and the acceleration changes by at most kJerkCap jerk_limit dt. A joint whose window this
// empties (after a relaxed cycle, or a limit it cannot brake for in time) gets the window of a
// wider jerk bound, or its hard one; returns how many did (the cycle is then flagged relaxed).
int Controller::fill_smooth_bounds(double min_scale) noexcept {
  auto lb = qp_.lb();
  auto ub = qp_.ub();
  int relaxed = 0;
  for (const Arm& arm : arms_) {
    for (int j = 0; j < arm.dof; ++j) {
      const int i = arm.offset + j;
      double used = 0.0;  // the scale whose window is used; 0: the hard window
      for (const double scale : kJerkScales) {
        if (scale < min_scale) continue;
        double lo = lb[i];
        double hi = ub[i];
        if (smooth_window(arm, j, scale, lo, hi)) {
          lb[i] = lo;
          ub[i] = hi;
          used = scale;
          break;
        }
      }
      if (used != 1.0) ++relaxed;
    }
  }
  return relaxed + fill_smooth_rows(min_scale);
}

// The smooth window of joint j of `arm` inside [lo, hi], with the jerk bound `scale` times
// jerk_limit; false (lo, hi unchanged) when it is empty.
bool Controller::smooth_window(const Arm& arm, int j, double scale, double& lo,
                               double& hi) const noexcept {
  const int i = arm.offset + j;
  const double jerk = scale * settings_.jerk_limit;
  const double dj = kJerkCap * jerk * dt_ * dt_;
  const double j_brake = kBrakeShare * jerk;
  const double v0 = v_prev_[i];
  const double ext = v0 + a_[i] * dt_;
  const double vmax = arm.model->velocity_limit()[j];
  double l = std::fmax(std::fmax(lo, ext - dj), -ramp_speed(-v0, vmax, j_brake, dt_));
  double h = std::fmin(std::fmin(hi, ext + dj), ramp_speed(v0, vmax, j_brake, dt_));
  if (l <= h && !arm.model->joint(j).continuous) {
    const Brake brake{j_brake, settings_.acceleration_limit * 8.0 / 9.0};
    h = stoppable_speed(l, h, v0, ext, arm.model->q_max()[j] - q_[i], brake, dt_);
    l = -stoppable_speed(-h, -l, -v0, -ext, q_[i] - arm.model->q_min()[j], brake, dt_);
  }
  if (!(l <= h)) return false;
  lo = l;
  hi = h;
  return true;
}

// Per row of a pair outside the buffer: the closing speed c = -(grad_d v) - d_dot_obstacle
// after this cycle still lets the pair stop before d_buff on a profile of collision_jerk and 8/9
// collision_deceleration (the joints' stoppable_speed, along the normal; c0 from v_prev on this
// cycle's gradient), so a row engages with its acceleration ramping. A row that cannot (it came
// within d_infl too fast, or after a relaxed cycle) gets a wider jerk, or its hard bound.
int Controller::fill_smooth_rows(double min_scale) noexcept {
  auto lbA = qp_.lbA();
  lbA = row_hard_lb_.head(qp_.m());
  const double a_c = settings_.collision_deceleration;
  if (!(settings_.collision_jerk > 0.0 && a_c > 0.0)) return 0;
  int relaxed = 0;
  fill_row_speeds();
  for (int r = 0; r < qp_.m(); ++r) {
    const double gap = row_distance_[r] - settings_.d_buff;
    if (!(gap > 0.0)) continue;
    const double rate = row_obstacle_rate_[r];
    const double c0 = row_speed_[r] - rate;
    const double guess = row_guess_[r] - rate;
    // A profile that allows the most the joints' bounds let c reach cannot bind: the row keeps
    // its hard bound (most rows: one evaluation).
    const double hi = std::fmin(-row_hard_lb_[r] - rate, row_reach_[r] - rate);
    const double lo = std::fmin(hi, c0 - a_c * dt_);
    double used = 0.0;
    for (const double scale : kJerkScales) {
      if (scale < min_scale) continue;
      const Brake brake{kBrakeShare * scale * settings_.collision_jerk, a_c * 8.0 / 9.0};
      const double c = stoppable_speed(lo, hi, c0, guess, gap, brake, dt_);
      if (c > -kInf) {
        if (c < hi) lbA[r] = std::fmax(row_hard_lb_[r], -c - rate);
        used = scale;
        break;
      }
    }
    if (used != 1.0) ++relaxed;
  }
  return relaxed;
}

// Per row, without the obstacles' rate: the closing speed of v_prev, the same carried on at the
// last joint accelerations, and the most the joints' bounds (their windows included) let it reach
// this cycle. By columns: a row of the column-major A is a strided gather.
void Controller::fill_row_speeds() noexcept {
  const int m = qp_.m();
  const auto A = qp_.A();
  const auto lb = qp_.lb();
  const auto ub = qp_.ub();
  auto speed = row_speed_.head(m);
  auto guess = row_guess_.head(m);
  auto reach = row_reach_.head(m);
  speed.noalias() = A * v_prev_;
  guess.noalias() = A * a_;
  guess = -(speed + dt_ * guess);
  speed = -speed;
  reach.setZero();
  for (int i = 0; i < n_; ++i) {
    const auto a = A.col(i);
    for (int r = 0; r < m; ++r) reach[r] -= a[r] * (a[r] > 0.0 ? lb[i] : ub[i]);
  }
}

// The target: the optimum of qp_'s cost within the hard constraints only (no acceleration
// bounds, no profiles: bounds relative to v_prev would make the target follow the follower).
// The reference follows it per joint on a profile of follow_jerk, inside qp_'s bounds (the
// jerk-limited windows, acceleration bounds and cap); when that breaks a row of qp_, the nearest
// velocity that keeps them. False when either solve fails (update() then solves qp_ itself,
// relaxing as needed).
bool Controller::follow_target() noexcept {
  const int m = qp_.m();
  target_qp_.resize(n_, m);
  target_qp_.H() = qp_.H();
  target_qp_.g() = qp_.g();
  target_qp_.lb() = lb_free_;
  target_qp_.ub() = ub_free_;
  target_qp_.A() = qp_.A();
  target_qp_.lbA() = row_hard_lb_.head(m);
  target_qp_.ubA() = qp_.ubA();
  if (run_solver(target_solver_, target_qp_) != QpStatus::kOptimal) return false;
  const auto target = target_solver_.result().x();
  const double j = settings_.follow_jerk;
  const double a_max = settings_.acceleration_limit;
  const auto lb = qp_.lb();
  const auto ub = qp_.ub();
  for (int i = 0; i < n_; ++i) {
    const double a_target = std::clamp((target[i] - optimum_prev_[i]) / dt_, -a_max, a_max);
    const double a = follow_acceleration(target[i] - v_prev_[i], a_[i], a_target, j, dt_);
    v_follow_[i] = std::clamp(v_prev_[i] + a * dt_, lb[i], ub[i]);
  }
  optimum_prev_ = target;
  stats_.nwsr = target_solver_.result().nwsr;
  stats_.nac = target_solver_.result().nac;
  return rows_hold(v_follow_) || project_follower();
}

// The velocity nearest the follower's that keeps qp_'s rows and bounds, in the cost's metric
// plus a unit weight per joint (the task's motion is kept where the rows allow). It is first
// sought within the follower's own jerk window, so a row that engages steps no joint's
// acceleration by more than follow_jerk dt; only when none there keeps the rows, within qp_'s
// bounds (they hold the cap on the change of acceleration).
bool Controller::project_follower() noexcept {
  follow_qp_.resize(n_, qp_.m());
  follow_qp_.H() = qp_.H();
  follow_qp_.H().diagonal().array() += 1.0;
  follow_qp_.g().noalias() = follow_qp_.H() * v_follow_;  // into its storage: no temporary
  follow_qp_.g() *= -1.0;
  follow_qp_.A() = qp_.A();
  follow_qp_.lbA() = qp_.lbA();
  follow_qp_.ubA() = qp_.ubA();
  if (!set_follower_window() || run_solver(follow_solver_, follow_qp_) != QpStatus::kOptimal) {
    follow_qp_.lb() = qp_.lb();
    follow_qp_.ub() = qp_.ub();
    if (run_solver(follow_solver_, follow_qp_) != QpStatus::kOptimal) return false;
  }
  // Within the bounds exactly (the solver keeps them to its tolerance).
  v_follow_ = follow_solver_.result().x().cwiseMax(follow_qp_.lb()).cwiseMin(follow_qp_.ub());
  stats_.nwsr = follow_solver_.result().nwsr;
  stats_.nac = follow_solver_.result().nac;
  stats_.follow_projected = true;
  return true;
}

// follow_qp_'s bounds to the follower's jerk window within qp_'s: every joint's acceleration
// within follow_jerk dt of the last cycle's. False when the window is empty, or when a row the
// follower breaks is out of its reach: proved in O(n) per row, a failed solve saved (rows_hold
// left A v_follow_ in row_product_).
bool Controller::set_follower_window() noexcept {
  const auto lb = qp_.lb();
  const auto ub = qp_.ub();
  auto lo = follow_qp_.lb();
  auto hi = follow_qp_.ub();
  const double step = settings_.follow_jerk * dt_ * dt_;
  bool window = true;
  for (int i = 0; i < n_; ++i) {
    const double v = v_prev_[i] + a_[i] * dt_;
    lo[i] = std::fmax(lb[i], v - step);
    hi[i] = std::fmin(ub[i], v + step);
    window = window && lo[i] <= hi[i];
  }
  const auto av = row_product_.head(qp_.m());
  for (int r = 0; window && r < qp_.m(); ++r) {
    const bool holds = av[r] >= qp_.lbA()[r] && av[r] <= qp_.ubA()[r];
    window = holds || !row_unreachable(follow_qp_, r, proof_margin());
  }
  return window;
}

bool Controller::rows_hold(const Eigen::VectorXd& v) noexcept {
  const int m = qp_.m();
  auto av = row_product_.head(m);
  av.noalias() = qp_.A() * v;  // by columns: a row of the column-major A is a strided gather
  const auto lbA = qp_.lbA();
  const auto ubA = qp_.ubA();
  for (int r = 0; r < m; ++r) {
    if (!(av[r] >= lbA[r] && av[r] <= ubA[r])) return false;
  }
  return true;
}

void Controller::apply_hard_constraints() noexcept {
  apply_acceleration_bounds(1.0);
  qp_.lbA() = row_hard_lb_.head(qp_.m());
}

void Controller::use_hard_constraints() noexcept {
  apply_hard_constraints();
  smooth_active_ = false;
}

bool Controller::hard_qp_proved_infeasible() noexcept {
  apply_hard_constraints();
  return row_outside_bounds(qp_, proof_margin()) >= 0;
}

double Controller::proof_margin() const noexcept {
  return kProofMargin * solver_.settings().feasibility_tolerance;
}

void Controller::fill_qp() noexcept {
  fill_cost();
  fill_bounds();
  fill_collision_rows();
  smooth_active_ = settings_.jerk_limit > 0.0;
  smooth_joints_relaxed_ = 0;
  if (smooth_active_) {
    smooth_joints_relaxed_ = fill_smooth_bounds(1.0);
  }
}

void Controller::build() noexcept {
  const auto start = std::chrono::steady_clock::now();
  compute_kinematics();
  fill_qp();
  stats_.build_time = seconds_since(start);
}

// The fallback QP over [v; s]: collision rows of pairs at or above d_buff may be short by the
// slack s >= 0 (penalised by slack_weight); pairs already below d_buff must not get closer.
bool Controller::solve_softened() noexcept {
  const int m = qp_.m();
  soft_qp_.resize(n_ + 1, m);
  auto H = soft_qp_.H();
  H.setZero();
  H.topLeftCorner(n_, n_) = qp_.H();
  H(n_, n_) = settings_.slack_weight;
  soft_qp_.g().head(n_) = qp_.g();
  soft_qp_.g()[n_] = 0.0;
  soft_qp_.lb().head(n_) = lb_free_;
  soft_qp_.ub().head(n_) = ub_free_;
  soft_qp_.lb()[n_] = 0.0;
  soft_qp_.ub()[n_] = kInf;
  auto A = soft_qp_.A();
  for (int k = 0; k < m; ++k) {
    A.row(k).head(n_) = qp_.A().row(k);
    const bool below = row_distance_[k] < settings_.d_buff;
    A(k, n_) = below ? 0.0 : 1.0;
    soft_qp_.lbA()[k] = below ? std::fmin(qp_.lbA()[k], 0.0) : qp_.lbA()[k];
    soft_qp_.ubA()[k] = qp_.ubA()[k];
  }
  const QpStatus status = run_solver(soft_solver_, soft_qp_);
  stats_.fallback_status = status;
  if (status != QpStatus::kOptimal) return false;
  stats_.slack = soft_solver_.result().x()[n_];
  stats_.nwsr = soft_solver_.result().nwsr;
  stats_.nac = soft_solver_.result().nac;
  return true;
}

void Controller::integrate(const Eigen::Ref<const Eigen::VectorXd>& v) noexcept {
  v_ = v;
  a_ = (v_ - v_prev_) / dt_;
  q_ += v_ * dt_;
  v_prev_ = v_;
}

CycleOutcome Controller::update(const CycleInput& input) noexcept {
  const auto start = std::chrono::steady_clock::now();
  stats_.slack = 0.0;
  stats_.outcome = CycleOutcome::kOk;
  stats_.reason = "";
  stats_.acceleration_scale = 1.0;
  stats_.jerk_relaxed = false;
  stats_.num_time_caps = 0;
  stats_.follow_projected = false;
  solves_ = 0;
  solve_failed_ = false;
  replayed_caps_ = input.time_caps;
  if (!apply_tracking_policy(input)) solve_cycle(start);
  replayed_caps_ = {};
  world_->advance_obstacles(dt_);  // where the obstacles will be at the next cycle
  ++stats_.cycle;
  stats_.cycle_time = seconds_since(start);
  return stats_.outcome;
}

bool Controller::apply_tracking_policy(const CycleInput& input) noexcept {
  stats_.tracking_deviation = 0.0;
  if (input.q_measured.size() != n_) return false;
  stats_.tracking_deviation = (q_ - input.q_measured).cwiseAbs().maxCoeff();
  if (!(stats_.tracking_deviation <= settings_.tracking_tolerance)) {
    stats_.outcome = CycleOutcome::kTrackingFault;
    if (settings_.tracking_policy == TrackingPolicy::kResync) {
      stats_.reason = "measured joints beyond tracking_tolerance: reference resynced";
      resync(input.q_measured);
      return false;  // the cycle goes on from the measured state
    }
    stats_.reason = "measured joints beyond tracking_tolerance: reference held";
    stats_.build_time = stats_.solve_time = 0.0;
    stats_.nwsr = stats_.nac = 0;
    v_.setZero();
    v_prev_.setZero();
    a_.setZero();
    optimum_prev_.setZero();
    return true;
  }
  return false;
}

// Every decision of a cycle depends on its inputs only, never on how long it took: the replay
// (tools/replay) reruns it offline. The time a cycle can take is bounded by the fixed number of
// solves below, each capped by max_iterations (and qp_max_time, the flagged last resort).
void Controller::solve_cycle(std::chrono::steady_clock::time_point start) noexcept {
  search_goals();
  compute_kinematics();
  for (Arm& arm : arms_) {
    arm.trajectory.step(dt_, arm.tip, arm.desired);
    track_segment(arm);
  }
  fill_qp();
  for (std::size_t i = 0; i < arms_.size(); ++i) arms_[i].progress.inside_buffer = arm_inside_[i];
  stats_.build_time = seconds_since(start);

  stats_.solve_time = 0.0;
  stats_.fallback_status = QpStatus::kOptimal;
  if (settings_.follow_jerk > 0.0 && smooth_active_ && smooth_joints_relaxed_ == 0 &&
      stats_.min_distance >= settings_.d_buff - kFollowerDepth && follow_target()) {
    stats_.qp_status = QpStatus::kOptimal;
    integrate(v_follow_);
    return;
  }
  QpStatus status = solve_qp();
  stats_.qp_status = status;
  const CycleOutcome entry = stats_.outcome;  // kTrackingFault stays the cycle's outcome
  if (settings_.jerk_limit > 0.0) status = relax_jerk(status, entry);
  if (status != QpStatus::kOptimal && settings_.acceleration_limit > 0.0) {
    status = relax_acceleration(entry);
  }
  if (status == QpStatus::kOptimal) {
    stats_.nwsr = solver_.result().nwsr;
    stats_.nac = solver_.result().nac;
    integrate(solver_.result().x());
  } else if (solve_softened()) {
    stats_.outcome = CycleOutcome::kSoftened;
    stats_.reason = status == QpStatus::kInfeasible ? "QP infeasible: collision rows softened"
                                                    : "QP not solved: collision rows softened";
    integrate(soft_solver_.result().x().head(n_));
  } else {
    stats_.outcome = CycleOutcome::kHeld;
    stats_.reason = "QP and softened QP failed: holding (v = 0)";
    v_.setZero();
    integrate(v_);
  }
  optimum_prev_ = v_;  // the follower's next target rate starts from what was commanded
}

QpStatus Controller::solve_qp() noexcept {
  return run_solver(solver_, qp_);
}

QpStatus Controller::skip_solve(QpSolver& solver) noexcept {
  ++solves_;
  solver.reset_warm_start();
  return QpStatus::kInfeasible;
}

QpStatus Controller::run_solver(QpSolver& solver, const QpProblem& qp) noexcept {
  static_assert(kMaxSolvesPerCycle ==
                3 + 1 + std::size(kJerkScales) + std::size(kAccelerationScales) + 1);
  // The retries of a relaxed cycle mostly fail as the first solve did, on a row its bounds
  // cannot reach: proved in O(mn) instead of a solve (4 us for two arms). The solver forgets its
  // warm start, as after an infeasible solve, so the solves that follow are the same.
  if (solve_failed_ && row_outside_bounds(qp, proof_margin()) >= 0) return skip_solve(solver);
  const int index = solves_++;
  int cap_step = -1;
  for (const SolveTimeCap& cap : replayed_caps_) {
    if (cap.solve == index) cap_step = cap.step;
  }
  const QpStatus status = solver.solve(qp, cap_step);
  stats_.solve_time += solver.result().solve_time;
  if (status != QpStatus::kOptimal) solve_failed_ = true;
  if (status == QpStatus::kTimeLimit && stats_.num_time_caps < kMaxSolvesPerCycle) {
    stats_.time_caps[static_cast<std::size_t>(stats_.num_time_caps++)] = {index,
                                                                          solver.result().steps};
  }
  return status;
}

// The joints' profiles and cap are widened step by step (the acceleration jumps no more than the
// constraints make it), last only the hard constraints are left. Every step is flagged.
// Every smooth window and row bound lies inside the hard constraints, so when those are proved
// infeasible no wider jerk bound can help: the widened fills and their solves are skipped.
QpStatus Controller::relax_jerk(QpStatus status, CycleOutcome entry) noexcept {
  if (smooth_active_ && status != QpStatus::kOptimal && hard_qp_proved_infeasible()) {
    smooth_joints_relaxed_ = n_;
    smooth_active_ = false;  // qp_ holds the hard constraints already
    status = skip_solve(solver_);
  }
  for (const double scale : kJerkScales) {
    if (!smooth_active_ || status == QpStatus::kOptimal) break;
    if (scale == 1.0) continue;
    apply_acceleration_bounds(1.0);
    fill_smooth_bounds(scale);
    smooth_joints_relaxed_ = n_;  // every joint's jerk bound is wider this cycle
    status = solve_qp();
  }
  if (smooth_active_ && status != QpStatus::kOptimal) {
    use_hard_constraints();
    status = solve_qp();
  }
  stats_.jerk_relaxed = !smooth_active_ || smooth_joints_relaxed_ > 0;
  if (stats_.jerk_relaxed) {
    if (entry == CycleOutcome::kOk) stats_.outcome = CycleOutcome::kAccelerationRelaxed;
    stats_.reason = smooth_active_ ? "jerk bound relaxed: widened this cycle"
                                   : "jerk bound relaxed: solved with the hard constraints only";
  }
  return status;
}

// Acceleration bounds go first: position and velocity limits and clearances never do. They are
// widened step by step, so v jumps no more than the other constraints make it.
QpStatus Controller::relax_acceleration(CycleOutcome entry) noexcept {
  QpStatus status = QpStatus::kInfeasible;
  for (const double scale : kAccelerationScales) {
    apply_acceleration_bounds(scale);
    status = solve_qp();
    stats_.acceleration_scale = scale;
    if (status == QpStatus::kOptimal) break;
  }
  stats_.fallback_status = status;
  if (entry == CycleOutcome::kOk) stats_.outcome = CycleOutcome::kAccelerationRelaxed;
  stats_.reason = std::isinf(stats_.acceleration_scale)
                      ? "QP infeasible with acceleration bounds: solved without them"
                      : "QP infeasible with acceleration bounds: solved with them widened";
  return status;
}

}  // namespace ikinqp
