#include "sphere_waypoints.h"

#include "ikinqp/trajectory.h"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace ikinqp::tools {

namespace {

// SplitMix64: a full-period 64-bit generator with a fixed, documented output.
std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace

// The core's convention for the paper's waypoints (tool z along the outward normal).
Eigen::Quaterniond normal_orientation(const Eigen::Vector3d& centre, const Eigen::Vector3d& point) {
  return sphere_waypoint(centre, 1.0, point - centre, 1.0).orientation;
}

SphereSampler::SphereSampler(const config::WaypointConfig& sphere, std::uint64_t seed, int stream)
    : sphere_(sphere), state_(seed) {
  if (!(sphere_.radius > 0.0)) throw std::invalid_argument("waypoints.radius: expected > 0");
  if (sphere_.centre.z() + sphere_.radius < sphere_.min_height) {
    throw std::invalid_argument("waypoints.min_height " + std::to_string(sphere_.min_height) +
                                " m is above the whole sphere");
  }
  // Streams: the arm index mixed into the seed, so arms draw independent sequences.
  std::uint64_t mix = seed ^ (0xD1B54A32D192ED03ull * static_cast<std::uint64_t>(stream + 1));
  state_ = splitmix64(mix);
}

double SphereSampler::uniform() {
  return static_cast<double>(splitmix64(state_) >> 11) * 0x1.0p-53;
}

Pose SphereSampler::next() {
  // Uniform on the sphere: z uniform in [-1, 1] (Archimedes), azimuth uniform. Restricting z to
  // the band above min_height keeps it uniform on the remaining cap.
  const double z_min = std::max(-1.0, (sphere_.min_height - sphere_.centre.z()) / sphere_.radius);
  const double z = z_min + (1.0 - z_min) * uniform();
  const double phi = 2.0 * std::numbers::pi * uniform();
  const double s = std::sqrt(std::max(0.0, 1.0 - z * z));
  Pose pose;
  pose.position =
      sphere_.centre + sphere_.radius * Eigen::Vector3d(s * std::cos(phi), s * std::sin(phi), z);
  pose.orientation = normal_orientation(sphere_.centre, pose.position);
  return pose;
}

}  // namespace ikinqp::tools
