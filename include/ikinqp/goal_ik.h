// Goal configurations of a waypoint: an inverse-kinematics search over one arm's joints, run in
// slices (a budget of iterations per call) so a caller can spread it over control cycles.
//
// Deterministic: the seeds are the start configuration, the posture, then a fixed pseudo-random
// sequence, and nothing depends on clocks, so the same inputs give the same candidates in the
// same order (a replay recomputes them). Each seed runs damped least squares on the tip pose with
// the joints projected into their limits; a seed that converges gives a candidate, which the
// caller checks (collisions are the caller's: this class knows kinematics only) and either takes
// or rejects, and the search moves on to the next seed.
//
// Set-up (the constructor) allocates; start() and step() do not.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <limits>

#include "ikinqp/kinematics.h"

namespace ikinqp {

struct GoalIkSettings {
  int seeds = 32;                        // starts per search: start, posture, then pseudo-random
  int iterations_per_seed = 120;         // damped-least-squares steps before a seed is given up
  double position_tolerance = 1e-5;      // candidate: tip within this of the goal [m]
  double orientation_tolerance = 1e-4;   // and within this rotation angle [rad]
  double damping = 1e-2;                 // lambda^2 of (J J' + lambda^2 I) [m^2]
  double max_step = 0.4;                 // largest joint change per iteration [rad]
  double continuous_range = 3.14159265;  // seeds of continuous joints in [-this, this] [rad]
};

enum class GoalIkEvent : std::uint8_t {
  kWorking,    // the budget ran out mid-search
  kCandidate,  // candidate() converged to the goal within the joint limits: take or reject
  kExhausted,  // every seed tried: no (further) candidate
};

class GoalIk {
 public:
  GoalIk(const ArmModel& model, const GoalIkSettings& settings);

  // Starts a search for `goal` (world frame) from q_start [rad]; q_posture [rad] is the second
  // seed. Forgets any previous search.
  void start(const Eigen::Isometry3d& goal, const Eigen::Ref<const Eigen::VectorXd>& q_start,
             const Eigen::Ref<const Eigen::VectorXd>& q_posture) noexcept;

  // Runs at most `budget` iterations (decremented by those used); returns at a candidate, when
  // the seeds are exhausted, or when the budget is spent. After kCandidate the next call goes
  // on with the next seed.
  GoalIkEvent step(int& budget) noexcept;

  const Eigen::VectorXd& candidate() const noexcept { return q_; }  // [rad]
  int seed() const noexcept { return candidate_seed_; }  // of the last candidate, -1: none
  bool exhausted() const noexcept { return seed_ >= settings_.seeds; }
  // Smallest tip position error any iterate reached so far [m]: how close the goal came.
  double closest_position() const noexcept { return closest_; }

 private:
  void start_seed() noexcept;
  // One damped-least-squares step; true when the pose is within the tolerances.
  bool iterate() noexcept;
  void wrap_continuous_joints() noexcept;

  const ArmModel* model_;
  GoalIkSettings settings_;
  ArmData data_;
  Eigen::Isometry3d goal_ = Eigen::Isometry3d::Identity();
  Eigen::VectorXd q_start_, q_posture_, q_;
  Eigen::MatrixXd jacobian_;  // 6 x dof
  int seed_ = 0;
  int candidate_seed_ = -1;
  int iteration_ = 0;
  bool seed_started_ = false;
  double closest_ = std::numeric_limits<double>::infinity();
};

}  // namespace ikinqp
