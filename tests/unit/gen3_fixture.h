// Gen3 model for tests: the project's own URDF and collision file (config/gen3/), read with
// the adapters' loader so the tests check exactly what the daemon and the sim use.
#pragma once

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "ikinqp/collision.h"
#include "ikinqp_common/scenario.h"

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
  const std::string urdf = gen3_urdf();
  const config::RobotCollision collision =
      config::load_collision(std::string(IKINQP_SOURCE_DIR) + "/config/gen3/gen3_collision.yaml",
                             config::urdf_link_names(urdf, "gen3.urdf"));
  ArmCollisionSpec spec{
      ArmModel::from_urdf(urdf, "base_link", "EndEffector_Link", base), {}, collision.excluded};
  for (const config::LinkShape& s : collision.shapes) spec.shapes.emplace_back(s.link, s.shape);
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
