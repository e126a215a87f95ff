// Random end-effector poses on the scenario's waypoint sphere (DESIGN.md section 5), one seeded
// stream per arm. Orientation: the end-effector z axis points outward along the sphere normal
// (away from the centre), the way an arm reaching out to that point holds its tool; the x axis
// is world "down" (-z) projected onto the tangent plane (world +x at the poles), so the pose is a
// function of the point alone.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>

#include "ikinqp_common/scenario.h"

namespace ikinqp::tools {

struct Pose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();               // world [m]
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // world, unit
};

// The orientation above for a point on the sphere around `centre`.
Eigen::Quaterniond normal_orientation(const Eigen::Vector3d& centre, const Eigen::Vector3d& point);

class SphereSampler {
 public:
  // Stream `stream` (the arm index) of seed `seed`: the same pair gives the same sequence on any
  // platform (own generator and transforms, not std:: distributions). Throws std::invalid_argument
  // when no point of the sphere is at or above min_height, or the radius is not positive.
  SphereSampler(const config::WaypointConfig& sphere, std::uint64_t seed, int stream);

  Pose next();  // uniform on the sphere's part at or above min_height

 private:
  double uniform();  // [0, 1)

  config::WaypointConfig sphere_;
  std::uint64_t state_;
};

}  // namespace ikinqp::tools
