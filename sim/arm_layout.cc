#include "arm_layout.h"

#include <cstddef>

#include <limits>

#include "setup_error.h"

namespace ikinqp::sim {

std::vector<ArmLayout> arm_layouts(const mjModel& m, const config::Scenario& scenario) {
  std::vector<ArmLayout> out;
  for (const config::ArmConfig& a : scenario.arms) {
    ArmLayout l;
    l.name = a.name;
    const std::string prefix = a.name + "/";
    // Joints are numbered in body-tree order, which is chain order for a serial arm.
    for (int j = 0; j < m.njnt; ++j) {
      const std::string name = mj_id2name(&m, mjOBJ_JOINT, j);
      if (name.rfind(prefix, 0) != 0) continue;
      l.joints.push_back(name.substr(prefix.size()));
      l.qpos.push_back(m.jnt_qposadr[j]);
      l.dof.push_back(m.jnt_dofadr[j]);
      int actuator = -1;
      for (int k = 0; k < m.nu; ++k) {
        if (m.actuator_trntype[k] == mjTRN_JOINT && m.actuator_trnid[2 * std::ptrdiff_t{k}] == j)
          actuator = k;
      }
      if (actuator < 0) throw SetupError("MuJoCo model: joint '" + name + "' has no servo");
      l.actuator.push_back(actuator);
      l.effort.push_back(m.actuator_forcelimited[actuator]
                             ? m.actuator_forcerange[2 * actuator + 1]
                             : std::numeric_limits<double>::infinity());
    }
    if (!a.q_init.empty() && a.q_init.size() != l.joints.size()) {
      throw SetupError(scenario.path + ": arm '" + a.name + "': q_init has " +
                       std::to_string(a.q_init.size()) + " values, the URDF chain " +
                       std::to_string(l.joints.size()) + " joints");
    }
    out.push_back(std::move(l));
  }
  return out;
}

}  // namespace ikinqp::sim
