// Where each arm's joints live in a compiled model (qpos/qvel addresses, actuators, effort limits).
#pragma once

#include <mujoco/mujoco.h>

#include <string>
#include <vector>

#include "ikinqp_common/scenario.h"

namespace ikinqp::sim {

struct ArmLayout {
  std::string name;
  std::vector<std::string> joints;  // URDF joint names, chain order
  std::vector<int> qpos;            // qpos address per joint
  std::vector<int> dof;             // qvel address per joint
  std::vector<int> actuator;        // servo per joint
  std::vector<double> effort;       // |tau| limit per joint [N m]; infinity when the URDF has none
  int dofs() const { return static_cast<int>(joints.size()); }
};

// One layout per scenario arm, in scenario order. Throws SetupError when q_init does not match
// an arm's joint count.
std::vector<ArmLayout> arm_layouts(const mjModel& m, const config::Scenario& scenario);

}  // namespace ikinqp::sim
