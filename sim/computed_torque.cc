#include "computed_torque.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "setup_error.h"

namespace ikinqp::sim {

ComputedTorque::ComputedTorque(ModelPtr nominal, ComputedTorqueGains gains,
                               std::vector<double> effort, std::vector<double> velocity)
    : model_(std::move(nominal)),
      data_(make_data(*model_)),
      nv_(model_->nv),
      kp_(gains.bandwidth * gains.bandwidth),
      kd_(2.0 * gains.damping_ratio * gains.bandwidth),
      effort_(std::move(effort)),
      velocity_(std::move(velocity)),
      mass_(static_cast<std::size_t>(nv_) * nv_),
      accel_(nv_) {
  if (model_->nq != model_->nv) throw SetupError("computed torque: model has non-scalar joints");
  if (static_cast<int>(effort_.size()) != nv_) throw SetupError("computed torque: effort size");
  if (velocity_.empty()) velocity_.assign(nv_, std::numeric_limits<double>::infinity());
  if (static_cast<int>(velocity_.size()) != nv_) {
    throw SetupError("computed torque: velocity limit size");
  }
}

void ComputedTorque::compute(const double* q, const double* qd, const std::vector<double>& q_ref,
                             const std::vector<double>& qd_ref, const std::vector<double>& qdd_ref,
                             std::vector<double>& tau) {
  mjModel* m = model_.get();
  mjData* d = data_.get();
  std::copy(q, q + nv_, d->qpos);
  std::copy(qd, qd + nv_, d->qvel);
  // Position stage gives qM, velocity stage qfrc_bias (gravity, Coriolis, centrifugal); the
  // nominal model has contacts disabled, so neither runs collision detection.
  mj_fwdPosition(m, d);
  mj_fwdVelocity(m, d);
  mj_fullM(m, mass_.data(), d->qM);
  for (int i = 0; i < nv_; ++i) {
    const double a = qdd_ref[i] + kd_ * (qd_ref[i] - qd[i]) + kp_ * (q_ref[i] - q[i]);
    const double v = velocity_[i];
    accel_[i] = std::isinf(v) ? a
                              : std::clamp(a, (-v - qd[i]) / kVelocityLimitTime,
                                           (v - qd[i]) / kVelocityLimitTime);
  }
  tau.resize(nv_);
  for (int i = 0; i < nv_; ++i) {
    double t = d->qfrc_bias[i];
    for (int j = 0; j < nv_; ++j) t += mass_[static_cast<std::size_t>(i) * nv_ + j] * accel_[j];
    tau[i] = std::clamp(t, -effort_[i], effort_[i]);
  }
}

}  // namespace ikinqp::sim
