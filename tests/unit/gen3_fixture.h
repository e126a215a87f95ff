// Gen3 collision model for tests: the capsules and excluded pairs of
// config/gen3/gen3_collision.yaml, copied here because the core does not read YAML. Keep the two in
// step: a change to the yaml must be mirrored here.
#pragma once

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "ikinqp/collision.h"

namespace ikinqp::test {

inline std::string gen3_urdf() {
  const std::string path = std::string(IKINQP_SOURCE_DIR) + "/config/gen3/gen3.urdf";
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline ArmCollisionSpec gen3_spec(const Eigen::Isometry3d& base = Eigen::Isometry3d::Identity()) {
  using V = Eigen::Vector3d;
  ArmCollisionSpec spec{
      ArmModel::from_urdf(gen3_urdf(), "base_link", "EndEffector_Link", base), {}, {}};
  spec.shapes = {
      {"base_link", Shape::capsule(V(0, 0, 0.06), V(0, 0, 0.15643), 0.06)},
      {"Shoulder_Link", Shape::capsule(V(0, 0, 0), V(0, 0.005375, -0.12838), 0.06)},
      {"HalfArm1_Link", Shape::capsule(V(0, 0, 0), V(0, -0.21038, -0.006375), 0.06)},
      {"HalfArm2_Link", Shape::capsule(V(0, 0, 0), V(0, 0.006375, -0.21038), 0.06)},
      {"ForeArm_Link", Shape::capsule(V(0, 0, 0), V(0, -0.20843, -0.006375), 0.055)},
      {"SphericalWrist1_Link", Shape::capsule(V(0, 0, 0), V(0, 0.00017505, -0.10593), 0.045)},
      {"SphericalWrist2_Link", Shape::capsule(V(0, 0, 0), V(0, -0.10593, -0.00017505), 0.045)},
      {"Bracelet_Link", Shape::capsule(V(0, 0, 0), V(0, 0, -0.025), 0.045)},
  };
  spec.excluded = {{"base_link", "HalfArm1_Link"},
                   {"HalfArm1_Link", "ForeArm_Link"},
                   {"HalfArm2_Link", "SphericalWrist1_Link"},
                   {"SphericalWrist1_Link", "Bracelet_Link"}};
  return spec;
}

// Two arms on a beam 0.4 m apart (y = +-0.2), bases at the origin height.
inline Eigen::Isometry3d beam_base(double y) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(0, y, 0);
  return t;
}

inline Eigen::VectorXd gen3_home() {
  Eigen::VectorXd q(7);
  q << 0, 0.2618, 3.1416, -2.2689, 0, 0.9599, 1.5708;
  return q;
}

}  // namespace ikinqp::test
