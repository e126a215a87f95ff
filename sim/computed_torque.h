// Computed-torque control: tau = M(q) (qdd_ref + Kd (qd_ref - qd) + Kp (q_ref - q)) + bias(q, qd),
// clamped to the effort limits. M and bias come from a nominal model of its own (URDF inertias,
// no mass scale, no friction or damping): the plant's mismatch then shows as tracking error, as it
// would on hardware, instead of being cancelled by a controller that knows the plant exactly.
// Like a joint drive, it never accelerates a joint beyond its velocity limit: the commanded
// acceleration is capped so the speed approaches the limit with time constant kVelocityLimitTime,
// whatever error it is catching up.
#pragma once

#include <vector>

#include "mujoco_model.h"

namespace ikinqp::sim {

struct ComputedTorqueGains {
  double bandwidth = 30.0;     // natural frequency of the error dynamics [rad/s]
  double damping_ratio = 1.0;  // [-]
};

class ComputedTorque {
 public:
  // `nominal`: arms only, joints only of hinge/slide type (nq == nv). `effort`: |tau| limit per
  // dof [N m] (or [N] for slides), infinity for none; `velocity`: |qd| limit per dof [rad/s],
  // infinity for none (empty: none at all).
  ComputedTorque(ModelPtr nominal, ComputedTorqueGains gains, std::vector<double> effort,
                 std::vector<double> velocity = {});
  static constexpr double kVelocityLimitTime = 0.01;  // [s]

  int dofs() const { return nv_; }
  double kp() const { return kp_; }  // [1/s^2]
  double kd() const { return kd_; }  // [1/s]

  // All vectors are indexed by dof (size dofs()): q [rad], qd [rad/s], references likewise and
  // qdd_ref [rad/s^2]; tau [N m] is written.
  void compute(const double* q, const double* qd, const std::vector<double>& q_ref,
               const std::vector<double>& qd_ref, const std::vector<double>& qdd_ref,
               std::vector<double>& tau);

 private:
  ModelPtr model_;
  DataPtr data_;
  int nv_;
  double kp_, kd_;
  std::vector<double> effort_;
  std::vector<double> velocity_;
  std::vector<mjtNum> mass_, accel_;  // dense M (nv x nv), commanded acceleration
};

}  // namespace ikinqp::sim
