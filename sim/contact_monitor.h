// Ground truth: MuJoCo's own contacts (penetration or touch, dist <= 0) between an arm geom and
// another arm, world or obstacle geom. Independent of the daemon's distance code by construction.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "mujoco_model.h"
#include "obstacle_pool.h"

namespace ikinqp::sim {

struct Contact {
  std::string geom_a;                // the arm side: "<arm>/<link>"
  std::string geom_b;                // "<arm>/<link>", "world/<name>" or "obstacle/<id>"
  double distance = 0.0;             // signed [m], negative in penetration
  std::array<double, 3> position{};  // world [m]
};

class ContactMonitor {
 public:
  // `arms`: scenario arm names; geoms of bodies "<arm>/..." are that arm's.
  ContactMonitor(const mjModel& m, const std::vector<std::string>& arms);

  // Contacts of the last collision pass in `d`, into `out` (cleared first).
  void scan(const mjData& d, const ObstaclePool& obstacles, std::vector<Contact>& out) const;

 private:
  std::string label(int geom, const ObstaclePool& obstacles) const;

  std::vector<std::string> label_;  // per geom; empty for obstacle slots
  std::vector<bool> arm_geom_;      // per geom
};

}  // namespace ikinqp::sim
