// The route to a lone arm's goal configuration. The QP slides a Cartesian segment round an
// obstacle in the arm's null space, but a segment whose straight line runs into one stalls
// against it, and a leg started from there stalls too (scenario 2 at T = 5 s: tips 0.2-1 m short,
// README). So once the goal is found, while the segment has barely begun, its path is followed by
// IK at kRouteSamples - 1 poses and checked against the environment; when a pose is not clear, the
// straight leg to the goal is checked, then legs through a via configuration (the posture, then
// pseudo-random ones about the leg's midpoint), and the first clear one whose two parts fit in the
// segment's time is taken at once; when none is, the goal search goes on for another arm
// configuration (route_blocked). One world check a cycle, within the goal search's budget.
#include <cmath>

#include "ikinqp/controller.h"

namespace ikinqp {
namespace {

// Points per checked path, 0.1-0.2 m apart on the scenarios' 1-2 m paths against a ball of
// 0.1 m (14 gave the same totals, README).
constexpr int kRouteSamples = 10;
// Via candidates per route, the posture first.
constexpr int kViaCandidates = 100;
// Half-width of the random candidates about the straight leg's midpoint, per joint [rad]: drawn
// over the whole joint range, about 2 of 100 fitted in a 5 s segment; 0.6 reached 5 fewer of
// 760 (README).
constexpr double kViaSpread = 1.0;

// splitmix64: a fixed sequence from the seed, so a replay draws the same candidates.
double uniform(std::uint64_t& state) noexcept {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

}  // namespace

// A goal from the start seed is the segment's own arm configuration: its path first. A goal from
// another seed is a leg at once: its straight path first. Several arms keep their checks between
// arms (check_candidate): a route check of every arm against the environment moved two arms'
// reach by -1.3 % at T = 5 s and +0.6 % at T = 15 s (README), and was not kept.
void Controller::start_route(Arm& arm) noexcept {
  arm.route = RouteCheck::kNone;
  if (arms_.size() != 1 || arm.goal_blocked) return;  // a fallback's route was not clear
  arm.route = arm.goal_ik->seed() == 0 ? RouteCheck::kSegment : RouteCheck::kLeg;
  arm.route_sample = 1;
  arm.route_candidate = 0;
  arm.route_random = static_cast<std::uint64_t>(arm.segments_seen);
  arm.q_route_start = q_.segment(arm.offset, arm.dof);
  arm.q_route = arm.q_route_start;
  arm.path_ik->start(arm.trajectory.path_pose(1.0 / kRouteSamples), arm.q_route, arm.q_posture);
}

void Controller::check_route(Arm& arm, int index, int& budget) noexcept {
  switch (arm.route) {
    case RouteCheck::kSegment:
      check_segment_path(arm, index, budget);
      return;
    case RouteCheck::kLeg:
      check_straight_leg(arm, index);
      budget = 0;
      return;
    case RouteCheck::kVia:
      check_via(arm, index);
      budget = 0;
      return;
    case RouteCheck::kNone:
      return;
  }
}

// The segment at sample / kRouteSamples of its path, by IK from the last sample.
void Controller::check_segment_path(Arm& arm, int index, int& budget) noexcept {
  const GoalIkEvent event = arm.path_ik->step(budget);
  if (event == GoalIkEvent::kWorking) return;
  budget = 0;
  bool clear = event == GoalIkEvent::kCandidate;  // a pose IK does not reach stalls the QP too
  if (clear) {
    arm.q_route = arm.path_ik->candidate();
    clear = configuration_clear(index, arm.q_route, 1.0, settings_.d_buff, false);
  }
  if (!clear) {
    arm.route = RouteCheck::kLeg;
    arm.route_sample = 1;
    return;
  }
  if (++arm.route_sample < kRouteSamples) {
    const double s = static_cast<double>(arm.route_sample) / kRouteSamples;
    arm.path_ik->start(arm.trajectory.path_pose(s), arm.q_route, arm.q_posture);
    return;
  }
  arm.route = RouteCheck::kNone;  // the segment's path is clear: it goes its way
}

// The straight leg from where the route check began to the goal, at its inner samples.
void Controller::check_straight_leg(Arm& arm, int index) noexcept {
  const double s = static_cast<double>(arm.route_sample) / kRouteSamples;
  if (!joint_path_clear(index, arm.q_route_start, arm.q_goal, s)) {
    arm.route = RouteCheck::kVia;
    arm.route_sample = 0;
    if (!next_via_candidate(arm)) route_blocked(arm);
    return;
  }
  if (++arm.route_sample < kRouteSamples) return;
  arm.leg_now = true;
  arm.route = RouteCheck::kNone;
}

// Sample 0 is the via itself, 1 .. kRouteSamples - 1 the leg to it, then the leg from it to the
// goal (which is clear).
void Controller::check_via(Arm& arm, int index) noexcept {
  const int n = kRouteSamples;
  const int k = arm.route_sample;
  bool clear = false;
  if (k == 0) {
    clear = configuration_clear(index, arm.q_via, 1.0, settings_.d_buff, false);
  } else if (k < n) {
    clear = joint_path_clear(index, arm.q_route_start, arm.q_via, static_cast<double>(k) / n);
  } else {
    clear = joint_path_clear(index, arm.q_via, arm.q_goal, static_cast<double>(k - n + 1) / n);
  }
  if (!clear) {
    arm.route_sample = 0;
    if (!next_via_candidate(arm)) route_blocked(arm);
    return;
  }
  if (++arm.route_sample < 2 * n - 1) return;
  arm.leg_now = true;
  arm.via = true;
  arm.progress.via_leg = true;
  arm.route = RouteCheck::kNone;
}

// No route to this goal is clear: it is the fallback, and the search goes on with its next seed
// (another arm configuration may have a clear route: scenario 2 at T = 5 s reached 0.7 % more of
// its waypoints, README). When the seeds run out, search_goals takes the fallback; when this was
// the last seed, this goal stays, and the leg rules of track_segment apply to it.
void Controller::route_blocked(Arm& arm) noexcept {
  arm.route = RouteCheck::kNone;
  if (arm.goal_ik->exhausted()) return;
  if (!arm.has_fallback) {
    arm.q_fallback = arm.q_goal;
    arm.has_fallback = true;
  }
  arm.progress.goal = GoalSearch::kSearching;
}

// The next candidate whose two legs fit in the segment's time left less kLegSettle (no world
// check: the plans only); false when none is left.
bool Controller::next_via_candidate(Arm& arm) noexcept {
  const double left =
      arm.trajectory.current().duration - arm.trajectory.segment_time() - kLegSettle;
  while (arm.route_candidate < kViaCandidates) {
    const int m = arm.route_candidate++;
    for (int j = 0; j < arm.dof; ++j) {
      const JointInfo& joint = arm.model->joint(j);
      const double from = arm.q_route_start[j];
      if (m == 0) {
        arm.q_via[j] = nearest_equivalent(joint, from, arm.q_posture[j]);
        continue;
      }
      const double middle = from + 0.5 * joint_move(joint, from, arm.q_goal[j]);
      const double q = middle + (2.0 * uniform(arm.route_random) - 1.0) * kViaSpread;
      arm.q_via[j] = joint.continuous ? q : std::fmin(std::fmax(q, joint.q_min), joint.q_max);
    }
    const double to_via = plan_leg(arm, arm.q_route_start, arm.q_via).duration;
    const double to_goal = plan_leg(arm, arm.q_via, arm.q_goal).duration;
    if (to_via + to_goal <= left) {
      arm.via_fraction = to_via / (to_via + to_goal);
      return true;
    }
  }
  return false;
}

// The arm at s of the straight joint path from `from` to `to` (continuous joints the short way)
// keeps d_buff from everything.
bool Controller::joint_path_clear(int index, const Eigen::VectorXd& from, const Eigen::VectorXd& to,
                                  double s) noexcept {
  const Arm& arm = arms_[static_cast<std::size_t>(index)];
  auto q = q_path_.segment(arm.offset, arm.dof);
  partway(arm, from, to, s, q);
  return configuration_clear(index, q, 1.0, settings_.d_buff, false);
}

}  // namespace ikinqp
