// The sim's joint servo, made like the real arm's: per joint a PD on the error (stiffness kp
// [N m/rad], damping kd [N m s/rad]) plus the computed-torque feed-forward
//   tau = M(q) qdd_ref + bias(q, qd) + kp (q_ref - q) + kd (qd_ref - qd),
// clamped to the effort limits. M and bias come from a nominal model of its own (URDF inertias,
// no mass scale, no friction or damping): the plant's mismatch then shows as tracking error, as it
// would on hardware, instead of being cancelled by a controller that knows the plant exactly.
//
// The PD's -kp q - kd qd is the plant's actuator bias (mjcf_builder.cc), so MuJoCo integrates
// the damping implicitly and clamps the sum to the effort limit; this class computes the rest,
// the actuator input ctrl = feed-forward + kp q_ref + kd qd_ref.
#pragma once

#include <vector>

#include "mujoco_model.h"

namespace ikinqp::sim {

struct ServoGains {
  std::vector<double> stiffness;  // kp per dof [N m/rad]
  std::vector<double> damping;    // kd per dof [N m s/rad]
};

class ComputedTorque {
 public:
  // `nominal`: arms only, joints only of hinge/slide type (nq == nv); gains sized like its dofs.
  ComputedTorque(ModelPtr nominal, ServoGains gains);

  int dofs() const { return nv_; }
  const ServoGains& gains() const { return gains_; }

  // All vectors are indexed by dof (size dofs()): q [rad], qd [rad/s], references likewise and
  // qdd_ref [rad/s^2]; the actuator inputs ctrl [N m] are written.
  void compute(const double* q, const double* qd, const std::vector<double>& q_ref,
               const std::vector<double>& qd_ref, const std::vector<double>& qdd_ref,
               std::vector<double>& ctrl);

 private:
  ModelPtr model_;
  DataPtr data_;
  int nv_;
  ServoGains gains_;
  std::vector<mjtNum> mass_;  // dense M (nv x nv)
};

}  // namespace ikinqp::sim
