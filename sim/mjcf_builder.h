// MJCF text for a scenario, generated from the same URDFs, collision files and scenario the daemon
// reads: nothing about the robots is written by hand.
#pragma once

#include <string>

#include "ikinqp_common/scenario.h"

namespace ikinqp::sim {

struct MjcfOptions {
  // The plant: scenario mismatch (mass scale, friction, damping), environment, obstacle pool and
  // contacts. Off gives the controller's nominal model: arms only, nominal inertias, no contacts.
  bool plant = true;
  int obstacle_slots = 16;  // mocap bodies for runtime obstacles (plant only)
  int obstacle_sets = 0;    // obstacle sets, each of obstacle_set_capacity mocap bodies
  int obstacle_set_capacity = 0;
};

// Names inside the generated model. Arm bodies and joints are "<arm>/<urdf name>"; arm geoms
// "<arm>/<link>/<index>"; environment geoms "world/<name>"; obstacle slots "obstacle_slot/<i>";
// obstacle sets: a body "obstacle_set/<set>" with geoms "obstacle_set/<set>#<element>" (the
// daemon's name of a set primitive).
std::string arm_item_name(const std::string& arm, const std::string& urdf_name);
std::string obstacle_slot_name(int slot);
std::string obstacle_set_body_name(int set);
std::string obstacle_set_slot_name(int set, int element);
inline constexpr const char* kObstacleSetPrefix = "obstacle_set/";

// Throws SetupError naming the arm and URDF element it cannot model.
std::string build_mjcf(const config::Scenario& scenario, const MjcfOptions& options);

}  // namespace ikinqp::sim
