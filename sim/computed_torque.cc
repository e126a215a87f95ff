#include "computed_torque.h"

#include <algorithm>

#include "setup_error.h"

namespace ikinqp::sim {

ComputedTorque::ComputedTorque(ModelPtr nominal, ServoGains gains)
    : model_(std::move(nominal)),
      data_(make_data(*model_)),
      nv_(model_->nv),
      gains_(std::move(gains)),
      mass_(static_cast<std::size_t>(nv_) * nv_) {
  if (model_->nq != model_->nv) throw SetupError("computed torque: model has non-scalar joints");
  if (static_cast<int>(gains_.stiffness.size()) != nv_ ||
      static_cast<int>(gains_.damping.size()) != nv_) {
    throw SetupError("computed torque: servo gains sized unlike the model's dofs");
  }
}

void ComputedTorque::compute(const double* q, const double* qd, const std::vector<double>& q_ref,
                             const std::vector<double>& qd_ref, const std::vector<double>& qdd_ref,
                             std::vector<double>& ctrl) {
  mjModel* m = model_.get();
  mjData* d = data_.get();
  std::copy(q, q + nv_, d->qpos);
  std::copy(qd, qd + nv_, d->qvel);
  // Position stage gives qM, velocity stage qfrc_bias (gravity, Coriolis, centrifugal); the
  // nominal model has contacts disabled, so neither runs collision detection.
  mj_fwdPosition(m, d);
  mj_fwdVelocity(m, d);
  mj_fullM(m, mass_.data(), d->qM);
  ctrl.resize(nv_);
  for (int i = 0; i < nv_; ++i) {
    double t = d->qfrc_bias[i];
    for (int j = 0; j < nv_; ++j) t += mass_[static_cast<std::size_t>(i) * nv_ + j] * qdd_ref[j];
    const std::size_t k = static_cast<std::size_t>(i);
    ctrl[k] = t + gains_.stiffness[k] * q_ref[k] + gains_.damping[k] * qd_ref[k];
  }
}

}  // namespace ikinqp::sim
