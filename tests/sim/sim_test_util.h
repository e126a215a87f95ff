// Helpers shared by the sim tests.
#pragma once

#include <string>

#include "ikinqp_common/scenario.h"
#include "simulator.h"

namespace ikinqp::sim::testing {

inline config::Scenario scenario(const std::string& name) {
  return config::load_scenario(std::string(IKINQP_SOURCE_DIR) + "/config/" + name + ".yaml");
}

// A command holding every arm at q with zero velocity.
// Each arm's q_init from the scenario [rad].
inline std::vector<std::vector<double>> initial_q(const config::Scenario& sc) {
  std::vector<std::vector<double>> q;
  for (const config::ArmConfig& a : sc.arms) q.push_back(a.q_init);
  return q;
}

inline Command hold_command(const Simulator& sim, const std::vector<std::vector<double>>& q,
                            std::int64_t cycle) {
  Command c;
  c.cycle = cycle;
  for (std::size_t k = 0; k < sim.arms().size(); ++k) {
    const std::size_t n = static_cast<std::size_t>(sim.arms()[k].dofs());
    c.arms.push_back(
        {static_cast<int>(k), q[k], std::vector<double>(n, 0.0), std::vector<double>(n, 0.0)});
  }
  return c;
}

}  // namespace ikinqp::sim::testing
