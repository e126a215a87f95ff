// Shared by the controller tests and benchmarks: a controller from a shipped scenario, and the
// paper's seeded random waypoints on the scenario's sphere.
#pragma once

#include <memory>
#include <random>
#include <string>
#include <vector>

#include "ikinqp/controller.h"
#include "ikinqp_common/controller_setup.h"
#include "ikinqp_common/scenario.h"

namespace ikinqp::testing {

inline config::Scenario scenario(const std::string& name) {
  return config::load_scenario(std::string(IKINQP_SOURCE_DIR) + "/config/" + name + ".yaml");
}

// The QP time cap is a real-time guard (its fallback is tested on its own); here it is lifted to
// 1 s so that what a test sees does not depend on the machine's load.
inline std::unique_ptr<Controller> controller(config::Scenario sc) {
  sc.controller.qp_max_time = 1.0;
  auto c = config::make_controller(sc);
  c->reset(config::initial_configuration(sc));
  return c;
}

// A waypoint at position p [m] with orientation r, duration [s] and id.
inline Waypoint pose_waypoint(const Eigen::Vector3d& p, const Eigen::Matrix3d& r, double duration,
                              std::int64_t id) {
  Waypoint w;
  w.position = p;
  w.orientation = Eigen::Quaterniond(r);
  w.duration = duration;
  w.id = id;
  return w;
}

// Uniform directions on the sphere, keeping waypoints above the scenario's min_height.
class SphereWaypoints {
 public:
  SphereWaypoints(const config::WaypointConfig& w, std::uint64_t seed) : w_(w), rng_(seed) {}

  Waypoint next(double duration) {
    std::normal_distribution<double> normal;
    for (;;) {
      const Eigen::Vector3d dir(normal(rng_), normal(rng_), normal(rng_));
      if (dir.norm() < 1e-9) continue;
      const Waypoint wp = sphere_waypoint(w_.centre, w_.radius, dir, duration);
      if (wp.position.z() >= w_.min_height) return wp;
    }
  }

 private:
  config::WaypointConfig w_;
  std::mt19937_64 rng_;
};

// One stream per arm, arm a's seeded with seed + 7919 a.
inline std::vector<SphereWaypoints> arm_waypoint_streams(const config::WaypointConfig& w,
                                                         std::uint64_t seed, int arms) {
  std::vector<SphereWaypoints> streams;
  streams.reserve(static_cast<std::size_t>(arms));
  for (int a = 0; a < arms; ++a)
    streams.emplace_back(w, seed + 7919 * static_cast<std::uint64_t>(a));
  return streams;
}

}  // namespace ikinqp::testing
