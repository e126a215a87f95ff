#include "ikinqp/goal_ik.h"

#include <Eigen/Cholesky>
#include <cmath>

#include "ikinqp/so3.h"

namespace ikinqp {
namespace {

// splitmix64: a fixed, platform-independent sequence, so seed k is the same on every run.
double unit_random(std::uint64_t key) noexcept {
  std::uint64_t z = key + 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30U)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27U)) * 0x94D049BB133111EBULL;
  z ^= z >> 31U;
  return static_cast<double>(z >> 11U) * 0x1.0p-53;  // [0, 1)
}

}  // namespace

GoalIk::GoalIk(const ArmModel& model, const GoalIkSettings& settings)
    : model_(&model),
      settings_(settings),
      data_(model),
      q_start_(Eigen::VectorXd::Zero(model.dof())),
      q_posture_(Eigen::VectorXd::Zero(model.dof())),
      q_(Eigen::VectorXd::Zero(model.dof())),
      jacobian_(Eigen::MatrixXd::Zero(6, model.dof())) {
  seed_ = settings_.seeds;  // nothing to search before start()
}

void GoalIk::start(const Eigen::Isometry3d& goal, const Eigen::Ref<const Eigen::VectorXd>& q_start,
                   const Eigen::Ref<const Eigen::VectorXd>& q_posture) noexcept {
  goal_ = goal;
  q_start_ = q_start;
  q_posture_ = q_posture;
  seed_ = 0;
  candidate_seed_ = -1;
  seed_started_ = false;
  closest_ = std::numeric_limits<double>::infinity();
}

void GoalIk::start_seed() noexcept {
  if (seed_ == 0) {
    q_ = q_start_;
  } else if (seed_ == 1) {
    q_ = q_posture_;
  } else {
    for (int j = 0; j < model_->dof(); ++j) {
      const JointInfo& joint = model_->joint(j);
      const double lo = joint.continuous ? -settings_.continuous_range : model_->q_min()[j];
      const double hi = joint.continuous ? settings_.continuous_range : model_->q_max()[j];
      const auto key = (static_cast<std::uint64_t>(seed_) << 8U) + static_cast<std::uint64_t>(j);
      q_[j] = lo + (hi - lo) * unit_random(key);
    }
  }
  q_ = q_.cwiseMax(model_->q_min()).cwiseMin(model_->q_max());
  iteration_ = 0;
  seed_started_ = true;
}

bool GoalIk::iterate() noexcept {
  forward_kinematics(*model_, q_, data_);
  const Eigen::Isometry3d& tip = tip_pose(*model_, data_);
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = goal_.translation() - tip.translation();
  e.tail<3>() = so3_log(goal_.linear() * tip.linear().transpose());
  const double ep = e.head<3>().norm();
  closest_ = std::fmin(closest_, ep);
  if (ep < settings_.position_tolerance && e.tail<3>().norm() < settings_.orientation_tolerance) {
    return true;
  }
  tip_jacobian(*model_, data_, jacobian_);
  Eigen::Matrix<double, 6, 6> jjt;
  jjt.noalias() = jacobian_ * jacobian_.transpose();
  jjt.diagonal().array() += settings_.damping;
  const Eigen::Matrix<double, 6, 1> y = jjt.ldlt().solve(e);
  // The step, scaled down as a whole so its largest joint change is max_step.
  double largest = 0.0;
  for (int j = 0; j < model_->dof(); ++j) {
    largest = std::fmax(largest, std::abs(jacobian_.col(j).dot(y)));
  }
  const double scale = largest > settings_.max_step ? settings_.max_step / largest : 1.0;
  for (int j = 0; j < model_->dof(); ++j) q_[j] += scale * jacobian_.col(j).dot(y);
  q_ = q_.cwiseMax(model_->q_min()).cwiseMin(model_->q_max());
  return false;
}

// A continuous joint's angle is taken within pi of its start: the same pose, and no turn the arm
// does not need (the random seeds and the iterations can land whole turns away).
void GoalIk::wrap_continuous_joints() noexcept {
  for (int j = 0; j < model_->dof(); ++j) {
    q_[j] = nearest_equivalent(model_->joint(j), q_start_[j], q_[j]);
  }
}

GoalIkEvent GoalIk::step(int& budget) noexcept {
  while (seed_ < settings_.seeds) {
    if (!seed_started_) start_seed();
    while (iteration_ < settings_.iterations_per_seed) {
      if (budget <= 0) return GoalIkEvent::kWorking;
      --budget;
      ++iteration_;
      if (iterate()) {
        wrap_continuous_joints();
        candidate_seed_ = seed_;
        seed_started_ = false;  // the next call starts the next seed
        ++seed_;
        return GoalIkEvent::kCandidate;
      }
    }
    seed_started_ = false;
    ++seed_;
  }
  return GoalIkEvent::kExhausted;
}

}  // namespace ikinqp
