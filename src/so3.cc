#include "ikinqp/so3.h"

#include <Eigen/Geometry>
#include <cmath>

namespace ikinqp {

Eigen::Vector3d so3_log(const Eigen::Matrix3d& rotation) noexcept {
  // Through the quaternion: stable at every angle, unlike acos of the trace near 0 and pi.
  Eigen::Quaterniond q(rotation);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // shortest: angle in [0, pi]
  const double s = q.vec().norm();
  if (s < 1e-12) return 2.0 * q.vec();  // first order: angle ~ 2 s
  const double angle = 2.0 * std::atan2(s, q.w());
  return q.vec() * (angle / s);
}

Eigen::Matrix3d so3_exp(const Eigen::Vector3d& rotation_vector) noexcept {
  const double angle = rotation_vector.norm();
  if (angle < 1e-12) {
    Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
    r(0, 1) = -rotation_vector.z();
    r(0, 2) = rotation_vector.y();
    r(1, 0) = rotation_vector.z();
    r(1, 2) = -rotation_vector.x();
    r(2, 0) = -rotation_vector.y();
    r(2, 1) = rotation_vector.x();
    return r;
  }
  return Eigen::AngleAxisd(angle, rotation_vector / angle).toRotationMatrix();
}

}  // namespace ikinqp
