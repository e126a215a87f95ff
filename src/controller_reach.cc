// The controller's reach part: each active waypoint's goal configuration (GoalIk, spread over the
// cycles), the joint-space leg that takes an arm there when its Cartesian segment cannot, and the
// outcome of every segment. All of it runs inside update(), in cycle order, from the controller's
// own state only, so a rerun of the same inputs repeats it exactly.
#include <algorithm>
#include <cmath>
#include <limits>

#include "ikinqp/controller.h"
#include "ikinqp/so3.h"

namespace ikinqp {
namespace {

// A collision check of a candidate costs about one world update: counted as this many iterations
// of the budget, and at most one runs per cycle.
constexpr int kGoalCheckCost = 10;
// A candidate's path is checked at this many - 1 inner points (one a cycle).
constexpr int kPathSamples = 6;
constexpr double kInfDistance = std::numeric_limits<double>::infinity();
// The ramps of cruise_scaling a leg chooses from.
constexpr double kLegRamps[] = {0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5};
// Legs plan for this fraction of the velocity, acceleration and jerk limits: headroom for
// feedback.
constexpr double kLegLimitFraction = 0.8;
// An arm within this of its goal in every joint is there, for a leg that waits for it [rad].
constexpr double kAtGoal = 0.05;
// The weight of an arm's leg, in joint_leg_weight, while another arm has no goal: the QP shares a
// collision row's motion between the two arms by their costs, and at 1 an arm without a goal
// pushed one at its goal off it by up to 230 mm (scratch traces of the two-arm closed loop).
constexpr double kLegPriority = 100.0;

bool involves(const PairState& p, int arm) noexcept {
  return p.body_a.arm == arm || p.body_b.arm == arm;
}

bool between_arms(const PairState& p) noexcept {
  return p.body_a.kind == BodyKind::kArmLink && p.body_b.kind == BodyKind::kArmLink &&
         p.body_a.arm != p.body_b.arm;
}

}  // namespace

// The arm at s of its way from `from` to `goal`, continuous joints the short way.
void Controller::partway(const Arm& arm, const Eigen::Ref<const Eigen::VectorXd>& from,
                         const Eigen::VectorXd& goal, double s,
                         Eigen::Ref<Eigen::VectorXd> out) noexcept {
  for (int j = 0; j < arm.dof; ++j) {
    out[j] = from[j] + s * joint_move(arm.model->joint(j), from[j], goal[j]);
  }
}

// Arm `index` at q; each other arm at s of its way from where it is to its goal configuration
// when it has one (s = 1: its goal must be clear of where the others are going), else where it is.
// arms_only: the pairs between arms only.
bool Controller::configuration_clear(int index, const Eigen::Ref<const Eigen::VectorXd>& q,
                                     double s, double clearance, bool arms_only) noexcept {
  for (std::size_t i = 0; i < arms_.size(); ++i) {
    const Arm& other = arms_[i];
    auto q_other = q_path_.segment(other.offset, other.dof);
    if (static_cast<int>(i) == index) {
      q_other = q;  // q may be this very segment
    } else if (other.progress.goal == GoalSearch::kFound) {
      partway(other, q_.segment(other.offset, other.dof), other.q_goal, s, q_other);
    } else {
      q_other = q_.segment(other.offset, other.dof);
    }
    forward_kinematics(*other.model, q_other, check_data_[i]);
  }
  world_->probe(check_data_);  // before the cycle's update(), which links to the last one
  for (int k = 0; k < world_->num_pairs(); ++k) {
    const PairState& p = world_->pair(k);
    if (arms_only && !between_arms(p)) continue;
    if (p.within_influence && involves(p, index) && p.distance < clearance) return false;
  }
  return true;
}

// With other arms, a goal-clear candidate's straight joint path (the leg's, from where the arm
// is) is checked at kPathSamples - 1 inner points, one a cycle, against the other arms moving to
// their goals alike: two straight legs through each other deadlock at d_buff, where the QP slides
// a leg round a fixed obstacle. The first candidate whose path is clear is taken; when the seeds
// run out, the first goal-clear one (better than no goal: the other arm may move away).
void Controller::check_candidate(Arm& arm, int index) noexcept {
  const Eigen::VectorXd& candidate = arm.goal_ik->candidate();
  if (arm.path_sample == 0) {
    if (!configuration_clear(index, candidate, 1.0, settings_.d_buff + settings_.goal_clearance,
                             false))
      return;
    if (arms_.size() == 1) {
      take_goal(arm, candidate);
      return;
    }
    if (!arm.has_fallback) {
      arm.q_fallback = candidate;
      arm.has_fallback = true;
    }
    arm.path_sample = 1;
    return;
  }
  const double s = static_cast<double>(arm.path_sample) / kPathSamples;
  auto q_s = q_path_.segment(arm.offset, arm.dof);
  partway(arm, q_.segment(arm.offset, arm.dof), candidate, s, q_s);
  if (!configuration_clear(index, q_s, arm.path_after ? 1.0 : s, settings_.d_buff, true)) {
    // Two legs that cross may pass one after the other: the path again, the others at their goals.
    arm.path_after = !arm.path_after && others_have_goals(index);
    arm.path_sample = arm.path_after ? 1 : 0;
    return;
  }
  if (++arm.path_sample < kPathSamples) return;
  take_goal(arm, candidate);
  arm.leg_after = arm.path_after;
  arm.path_sample = 0;
  arm.path_after = false;
}

// The arm's goal configuration is q, counted in goals_found_ (an arm without one searches again).
void Controller::take_goal(Arm& arm, const Eigen::VectorXd& q) noexcept {
  arm.q_goal = q;
  arm.progress.goal = GoalSearch::kFound;
  ++goals_found_;
  start_route(arm);
}

// Some other arm has a goal configuration.
bool Controller::others_have_goals(int index) const noexcept {
  for (std::size_t i = 0; i < arms_.size(); ++i) {
    if (static_cast<int>(i) != index && arms_[i].progress.goal == GoalSearch::kFound) return true;
  }
  return false;
}

// The arm has a goal and is within kAtGoal of it in every joint.
bool Controller::at_goal(const Arm& arm) const noexcept {
  if (arm.progress.goal != GoalSearch::kFound) return false;
  for (int j = 0; j < arm.dof; ++j) {
    if (std::abs(joint_move(arm.model->joint(j), q_[arm.offset + j], arm.q_goal[j])) > kAtGoal)
      return false;
  }
  return true;
}

// Some other arm has a goal and is not yet at it (blocked_only: a goal whose straight path the
// others block).
bool Controller::others_on_their_way(int index, bool blocked_only) const noexcept {
  for (std::size_t i = 0; i < arms_.size(); ++i) {
    const Arm& other = arms_[i];
    if (static_cast<int>(i) != index && other.progress.goal == GoalSearch::kFound &&
        (other.goal_blocked || !blocked_only) && !at_goal(other))
      return true;
  }
  return false;
}

// Some other arm has an active waypoint and no goal configuration for it (yet).
bool Controller::others_without_goals(int index) const noexcept {
  for (std::size_t i = 0; i < arms_.size(); ++i) {
    const Arm& other = arms_[i];
    if (static_cast<int>(i) != index && other.trajectory.active() &&
        other.progress.goal != GoalSearch::kFound)
      return true;
  }
  return false;
}

// Some other arm is on its way back to its posture.
bool Controller::others_retreating(int index) const noexcept {
  for (std::size_t i = 0; i < arms_.size(); ++i) {
    const Arm& other = arms_[i];
    if (static_cast<int>(i) != index && other.retreating && other.leg_time < other.leg_duration)
      return true;
  }
  return false;
}

// An arm before this one has no goal for its active waypoint, or (`still`: this one is making
// room for it) searches again.
bool Controller::earlier_without_goal(int index, bool still) const noexcept {
  for (int i = 0; i < index; ++i) {
    const Arm& other = arms_[static_cast<std::size_t>(i)];
    if (!other.trajectory.active()) continue;
    if (other.progress.goal == GoalSearch::kNotFound) return true;
    if (still && other.progress.goal == GoalSearch::kSearching) return true;
  }
  return false;
}

// No other arm is searching or on its way to its goal. An arm whose path is blocked is not waited
// for: it may not get there, and two legs waiting for each other both miss.
bool Controller::others_at_goals(int index) const noexcept {
  for (std::size_t i = 0; i < arms_.size(); ++i) {
    const Arm& other = arms_[i];
    if (static_cast<int>(i) == index) continue;
    if (other.progress.goal == GoalSearch::kSearching) return false;
    if (other.progress.goal == GoalSearch::kFound && !other.goal_blocked && !at_goal(other))
      return false;
  }
  return true;
}

// The active waypoint's goal search, from where the arm is and the others are now.
void Controller::restart_search(Arm& arm) noexcept {
  const Waypoint& w = arm.trajectory.current();
  Eigen::Isometry3d goal = Eigen::Isometry3d::Identity();
  goal.translation() = w.position;
  goal.linear() = w.orientation.toRotationMatrix();
  arm.goal_ik->start(goal, q_.segment(arm.offset, arm.dof), arm.q_posture);
  arm.progress.goal = settings_.goal_search_budget > 0 ? GoalSearch::kSearching : GoalSearch::kNone;
  arm.has_fallback = false;
  arm.path_sample = 0;
  arm.path_after = false;
  arm.leg_after = false;
  arm.leg_waiting = false;
  arm.goal_blocked = false;
  arm.route = RouteCheck::kNone;
  arm.leg_now = false;
  arm.via = false;
  arm.search_epoch = goals_found_;
  arm.others_were_moving = false;
}

// An arm whose waypoint has no goal configuration gives way: it holds where it is while another
// arm is on its way to its goal (whose path was checked against this one standing), and from the
// first cycle it is within d_infl of an arm at its goal for as long as the others have goals
// (moving on, it would push that arm off; moving off and back, it came back at speed). It
// searches again when another arm finds a goal (its search checked where that arm was) and when the
// others arrive. Two arms whose goals seemed to exclude each other then reach one, and the other
// gets as close as it can without pushing it. It goes back to its posture instead of holding when
// the other's goal is a fallback (its straight path blocked by this arm standing), and when an
// earlier arm has no goal either: the later arm makes room, the earlier one searches again once
// it is back.
void Controller::give_way(Arm& arm, int index) noexcept {
  const bool active = arm.trajectory.active();
  const bool no_goal = active && arm.progress.goal == GoalSearch::kNotFound;
  const bool others_moving = others_on_their_way(index, false) || others_retreating(index);
  // A search run again while holding holds on.
  const bool waiting = no_goal || (arm.yielding && arm.progress.goal == GoalSearch::kSearching);
  // Two arms without a goal: the later one makes room for the earlier one to search again.
  const bool defer = waiting && earlier_without_goal(index, arm.retreating);
  // Once near an arm at its goal it holds on while others have goals: moving off and back again,
  // it would rush at that arm and push it.
  const bool near = others_have_goals(index) && (arm.held_near || near_other_arm(index));
  const bool hold = active && waiting && (others_moving || defer || near);
  arm.held_near = hold && near;
  // Holding in the way of a blocked leg, or of that search, does not help: back to the posture.
  const bool retreat = hold && (defer || others_on_their_way(index, true));
  if (hold && (!arm.yielding || (retreat && !arm.retreating))) start_hold(arm, retreat);
  if (!hold) arm.retreating = false;
  if (no_goal && (arm.search_epoch != goals_found_ || (arm.others_were_moving && !others_moving)))
    restart_search(arm);
  arm.yielding = hold;
  arm.others_were_moving = others_moving;
}

// A leg that stays where the arm is (its time stays 0), or (retreat) one back to its posture.
void Controller::start_hold(Arm& arm, bool retreat) noexcept {
  arm.q_leg_start = q_.segment(arm.offset, arm.dof);
  arm.q_leg_end = arm.q_leg_start;
  arm.leg_time = 0.0;
  arm.leg_duration = 1.0;  // any: fill_leg_cost divides by it
  arm.retreating = retreat;
  if (!retreat) return;
  for (int j = 0; j < arm.dof; ++j) {  // a continuous joint turns the short way
    arm.q_leg_end[j] =
        nearest_equivalent(arm.model->joint(j), arm.q_leg_start[j], arm.q_posture[j]);
  }
  const LegPlan plan = plan_leg(arm, arm.q_leg_start, arm.q_leg_end);
  arm.leg_duration = plan.duration;
  arm.leg_ramp = plan.ramp;
}

// A pair of this arm with another arm is within d_infl (it has a row in the QP).
bool Controller::near_other_arm(int index) const noexcept {
  for (int k = 0; k < world_->num_pairs(); ++k) {
    const PairState& p = world_->pair(k);
    if (p.within_influence && between_arms(p) && involves(p, index)) return true;
  }
  return false;
}

void Controller::search_goals() noexcept {
  int budget = settings_.goal_search_budget;
  for (std::size_t i = 0; i < arms_.size() && budget > 0; ++i) {
    Arm& arm = arms_[i];
    while (arm.progress.goal == GoalSearch::kSearching && budget > 0) {
      if (arm.path_sample == 0) {
        const GoalIkEvent event = arm.goal_ik->step(budget);
        if (event == GoalIkEvent::kWorking) break;
        if (event == GoalIkEvent::kExhausted) {
          if (arm.has_fallback) {
            arm.goal_blocked = true;
            take_goal(arm, arm.q_fallback);
          } else {
            arm.progress.goal = GoalSearch::kNotFound;
          }
          break;
        }
      }
      check_candidate(arm, static_cast<int>(i));
      budget = 0;  // one check per cycle: it costs a world update
    }
    if (budget > 0 && arm.route != RouteCheck::kNone) {
      check_route(arm, static_cast<int>(i), budget);
      budget = 0;
    }
    budget -= kGoalCheckCost;
  }
}

// The fastest cruise_scaling move from `from` to `to` within kLegLimitFraction of the velocity,
// acceleration and jerk limits (the follower's, when it has one), over a few ramps: a short ramp
// for a long move, a long one for a short move.
Controller::LegPlan Controller::plan_leg(const Arm& arm,
                                         const Eigen::Ref<const Eigen::VectorXd>& from,
                                         const Eigen::VectorXd& to) const noexcept {
  const double f = kLegLimitFraction;
  const double a_max = settings_.acceleration_limit * f;
  const double j_max =
      (settings_.follow_jerk > 0.0 ? settings_.follow_jerk : settings_.jerk_limit) * f;
  LegPlan best{kInfDistance, 0.5};
  for (const double ramp : kLegRamps) {
    const double speed = 1.0 / (1.0 - ramp);  // cruise_scaling's peaks per unit move and time
    const double acceleration = 1.5 / (ramp * (1.0 - ramp));
    const double jerk = 6.0 / (ramp * ramp * (1.0 - ramp));
    double duration = dt_;
    for (int j = 0; j < arm.dof; ++j) {
      const double move = std::abs(joint_move(arm.model->joint(j), from[j], to[j]));
      duration = std::fmax(duration, speed * move / (arm.model->velocity_limit()[j] * f));
      if (a_max > 0.0) duration = std::fmax(duration, std::sqrt(acceleration * move / a_max));
      if (j_max > 0.0) duration = std::fmax(duration, std::cbrt(jerk * move / j_max));
    }
    if (duration < best.duration) best = {duration, ramp};
  }
  return best;
}

// From the reference now to `to`, in the segment's remaining time less kLegSettle (its
// via_fraction, for the first part of a leg through a via), or longer when the joints' limits
// need it.
void Controller::start_leg(Arm& arm, const Eigen::VectorXd& to, const LegPlan& plan) noexcept {
  arm.q_leg_start = q_.segment(arm.offset, arm.dof);
  for (int j = 0; j < arm.dof; ++j) {  // a continuous joint turns the short way
    arm.q_leg_end[j] = nearest_equivalent(arm.model->joint(j), arm.q_leg_start[j], to[j]);
  }
  const double remaining = arm.trajectory.current().duration - arm.trajectory.segment_time();
  const double share = arm.via ? arm.via_fraction : 1.0;
  arm.leg_duration = std::fmax((remaining - kLegSettle) * share, plan.duration);
  arm.leg_ramp = plan.ramp;
  arm.leg_time = 0.0;
  arm.leg_waiting = arm.leg_after;
  arm.progress.joint_leg = true;
}

// Cost of an arm on its leg: W |v - (q_leg' + K (q_leg - q))|^2 in place of the task terms.
void Controller::fill_leg_cost(Arm& arm) noexcept {
  double s = 0.0;
  double ds = 0.0;
  cruise_scaling(arm.leg_ramp, arm.leg_time / arm.leg_duration, s, ds);
  const int index = static_cast<int>(&arm - arms_.data());
  const bool priority = arm.progress.joint_leg && others_without_goals(index);
  const double w = settings_.joint_leg_weight * (priority ? kLegPriority : 1.0);
  const double diag = settings_.damping + settings_.smoothing + settings_.posture;
  const int o = arm.offset;
  auto H = qp_.H();
  auto g = qp_.g();
  H.block(o, o, arm.dof, arm.dof).diagonal().setConstant(w + diag);
  for (int j = 0; j < arm.dof; ++j) {
    const double move = arm.q_leg_end[j] - arm.q_leg_start[j];
    const double q_leg = arm.q_leg_start[j] + s * move;
    const double v_leg = ds / arm.leg_duration * move;
    g[o + j] = -w * (v_leg + settings_.pose_gain_position * (q_leg - q_[o + j])) -
               settings_.smoothing * v_prev_[o + j] -
               settings_.posture * settings_.posture_gain * (arm.q_posture[j] - q_[o + j]);
  }
}

// A waiting leg holds its start until the others are at their goals, or until only its own
// time is left; it then takes the rest of the segment, less kLegSettle, or what its limits need.
void Controller::release_leg(Arm& arm, int index) noexcept {
  if (!arm.trajectory.active()) {
    arm.leg_waiting = false;
    arm.progress.joint_leg = false;
    return;
  }
  const LegPlan plan = plan_leg(arm, q_.segment(arm.offset, arm.dof), arm.q_leg_end);
  const double remaining =
      arm.trajectory.current().duration - arm.trajectory.segment_time() - kLegSettle;
  if (!others_at_goals(index) && remaining > plan.duration + dt_) return;
  arm.leg_waiting = false;
  arm.leg_duration = std::fmax(remaining, plan.duration);
  arm.leg_ramp = plan.ramp;
}

void Controller::end_segment(Arm& arm, int index) noexcept {
  const Waypoint& w = arm.trajectory.ended_waypoint();
  WaypointProgress& p = arm.progress;
  const double ep = (arm.tip.translation() - w.position).norm();
  const double eo = so3_log(w.orientation.toRotationMatrix() * arm.tip.linear().transpose()).norm();
  p.closest = std::fmin(p.closest, ep);
  p.outcome_distance = p.closest;
  p.ended = true;
  ++p.outcomes;
  p.outcome_id = w.id;
  p.blocked_by_pair = false;
  if (ep < settings_.reach_position && eo < settings_.reach_orientation) {
    p.outcome = WaypointOutcome::kReached;
  } else if (p.goal == GoalSearch::kNotFound) {
    p.outcome = WaypointOutcome::kUnreachable;
  } else {
    p.outcome = WaypointOutcome::kBlocked;
    double nearest = kInfDistance;
    for (int k = 0; k < world_->num_pairs(); ++k) {
      const PairState& pair = world_->pair(k);
      if (pair.within_influence && involves(pair, index) && pair.distance < nearest) {
        nearest = pair.distance;
        p.blocked_by_pair = true;
        p.blocking_a = pair.body_a;
        p.blocking_b = pair.body_b;
      }
    }
  }
}

// After the trajectory's step: a new segment starts its search; a running one may hand over to
// its leg; an ended one gets its outcome.
void Controller::track_segment(Arm& arm) noexcept {
  const int index = static_cast<int>(&arm - arms_.data());
  WaypointProgress& p = arm.progress;
  p.ended = false;
  if (arm.trajectory.ended()) end_segment(arm, index);
  if (arm.trajectory.segments_started() != arm.segments_seen) {  // a new (or restarted) segment
    arm.segments_seen = arm.trajectory.segments_started();
    const Waypoint& w = arm.trajectory.current();
    restart_search(arm);
    arm.yielding = false;
    arm.retreating = false;
    arm.held_near = false;
    p.id = w.id;
    p.joint_leg = false;
    p.via_leg = false;
    p.closest = kInfDistance;
  }
  p.active = arm.trajectory.active();
  give_way(arm, index);
  if (p.joint_leg && arm.leg_waiting) {
    release_leg(arm, index);
  } else if (p.joint_leg || arm.retreating) {  // never both: a retreating arm has no goal
    arm.leg_time = std::fmin(arm.leg_time + dt_, arm.leg_duration);
    // At the via: on to the goal (after its segment, the pose holds instead).
    if (arm.via && p.active && arm.leg_time >= arm.leg_duration) {
      arm.via = false;
      start_leg(arm, arm.q_goal, plan_leg(arm, q_.segment(arm.offset, arm.dof), arm.q_goal));
    }
    // A finished leg holds its goal until the segment ends; after it the pose holds.
    if (!p.active && arm.leg_time >= arm.leg_duration) p.joint_leg = false;
  }
  p.giving_way = arm.yielding || (p.joint_leg && arm.leg_waiting);
  if (!p.active) return;
  const Waypoint& w = arm.trajectory.current();
  p.progress = std::clamp(arm.trajectory.segment_time() / w.duration, 0.0, 1.0);
  p.closest = std::fmin(p.closest, (arm.tip.translation() - w.position).norm());
  if (p.goal != GoalSearch::kFound || p.joint_leg || arm.route != RouteCheck::kNone) return;
  const double ep = (arm.desired.position - arm.tip.translation()).norm();
  const double eo = so3_log(arm.desired.rotation * arm.tip.linear().transpose()).norm();
  // A goal only other seeds than the start reach is another arm configuration: a leg at once.
  // A segment that no longer follows its path hands over as soon as its leg fits in the time
  // left: a leg ends on an exact goal configuration, a Cartesian path that recovers late often
  // ends millimetres short (waiting until the last moment a leg fits lost 1-2 % of the T = 15 s
  // waypoints, README).
  // A leg that waits for the others holds the arm out of their way from the start.
  // A route check that found the segment's path blocked and a leg clear: that leg at once.
  // A fallback goal too (a Cartesian segment to a two-arm fallback from the start seed reached
  // 1.3 % fewer at T = 5 s over seeds 31-127, README).
  const bool other_configuration =
      arm.goal_ik->seed() != 0 || arm.goal_blocked || arm.leg_after || arm.leg_now;
  const bool stalled = ep > settings_.stall_position || eo > settings_.stall_orientation;
  if (!other_configuration && !stalled) return;
  const Eigen::VectorXd& to = arm.via ? arm.q_via : arm.q_goal;
  const LegPlan plan = plan_leg(arm, q_.segment(arm.offset, arm.dof), to);
  const double remaining = w.duration - arm.trajectory.segment_time() - kLegSettle;
  if (remaining >= plan.duration) start_leg(arm, to, plan);
}

}  // namespace ikinqp
