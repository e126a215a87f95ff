// Rotation log and exp (axis-angle vectors), robust near 0 and pi.
#pragma once

#include <Eigen/Core>

namespace ikinqp {

// The rotation vector w with exp([w]x) = R: axis times angle, |w| in [0, pi] [rad].
Eigen::Vector3d so3_log(const Eigen::Matrix3d& rotation) noexcept;

// exp([w]x) for the rotation vector w [rad].
Eigen::Matrix3d so3_exp(const Eigen::Vector3d& rotation_vector) noexcept;

}  // namespace ikinqp
