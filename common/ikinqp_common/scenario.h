// A scenario file: arms (description, collision model, base pose), environment, controller
// weights and limits, rate, LCM URL and channels, sim and waypoint settings. Read by the daemon,
// the sim and the tools alike: one source of truth.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "ikinqp/controller_settings.h"
#include "ikinqp/shape.h"
#include "ikinqp_common/scenario_limits.h"

namespace ikinqp::config {

// Refused configuration: the message names the file, the key path and what was expected.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct LinkShape {
  std::string link;  // URDF link that carries the shape
  Shape shape;       // in the link frame
};

// Per-robot collision file (next to the URDF): shapes per link and never-colliding link pairs.
struct RobotCollision {
  std::string path;
  std::string robot;
  std::vector<LinkShape> shapes;
  std::vector<std::pair<std::string, std::string>> excluded;  // besides parent-child pairs
};

struct ArmConfig {
  std::string name;
  std::string description_path;  // URDF, absolute
  std::string urdf_xml;          // its content
  std::string root_link = "base_link";
  std::string tip_link = "EndEffector_Link";
  RobotCollision collision;
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();  // root link in the world frame
  std::vector<double> q_init;     // initial reference when no STATE has arrived [rad]
  std::vector<double> q_posture;  // posture target in the redundancy [rad]; empty = q_init
};

struct EnvironmentShape {
  std::string name;
  Shape shape;  // in the world frame
};

using ControllerConfig = ikinqp::ControllerSettings;
using ikinqp::GradientMode;
using ikinqp::Profile;
using ikinqp::TrackingPolicy;

struct LcmConfig {
  std::string url = "udpm://239.255.76.67:7667?ttl=0";
  bool allow_remote = false;  // allow ttl >= 1 (other hosts); see ikinqp_protocol/lcm_url.h
  std::string state_channel = "IKINQP_STATE";
  std::string command_channel = "IKINQP_COMMAND";
  std::string waypoint_channel = "IKINQP_WAYPOINT";
  std::string obstacle_channel = "IKINQP_OBSTACLE";
  std::string status_channel = "IKINQP_STATUS";
};

struct DaemonConfig {
  double state_timeout = 0.05;   // STATE older than this: hold the reference [s]
  double sender_handover = 1.0;  // a new STATE sender is followed after the old one has been
                                 // silent this long [s] (a restart); >= state_timeout
  bool lockstep = false;         // one cycle per STATE instead of the clock
  int sched_priority = 0;        // SCHED_FIFO priority; 0 = normal scheduling
  int cpu = -1;                  // pin to this CPU; -1 = no pinning
  bool lock_memory = false;      // mlockall
};

struct SimConfig {
  double physics_rate = 1000.0;  // [Hz]
  // Joint servo of every arm, one value per joint in chain order (arms with more joints are
  // refused): a PD on the joint error plus the computed-torque feed-forward. The defaults are
  // MuJoCo Menagerie's Gen3 position servos (joints 1-4, then the wrist's 5-7).
  std::vector<double> servo_stiffness = {2000, 2000, 2000, 2000, 500, 500, 500};  // [N m/rad]
  std::vector<double> servo_damping = {100, 100, 100, 100, 50, 50, 50};           // [N m s/rad]
  double command_timeout = 0.1;  // no COMMAND for this long: hold position [s]
  double mass_scale = 1.0;       // model mismatch: sim masses and inertias times this
  double joint_friction = 0.0;   // model mismatch: dry friction per joint [N m]
  double joint_damping = 0.0;    // model mismatch: viscous damping per joint [N m s/rad]
};

struct WaypointConfig {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // sphere centre, world frame [m]
  double radius = 0.9;                               // [m]
  double min_height = -limits::kWorkspaceBound;  // waypoints below this world z are not drawn [m]
  double duration = 15.0;                        // segment duration [s]
  std::uint64_t seed = 1;
};

struct Scenario {
  std::string path;  // the file it was read from
  std::string name;
  std::string description;
  double rate = 1000.0;  // control rate [Hz]
  std::vector<ArmConfig> arms;
  std::vector<EnvironmentShape> environment;
  ControllerConfig controller;
  LcmConfig lcm;
  DaemonConfig daemon;
  SimConfig sim;
  WaypointConfig waypoints;

  int arm_index(const std::string& name) const noexcept;  // -1 when unknown
};

// Reads and validates a scenario; relative paths inside (dump_qp too) are relative to the file.
// Throws ConfigError, one line "FILE: KEY.PATH: what was expected", on unknown, duplicate or
// missing keys, missing or oversized files, wrong types, non-finite numbers, values out of their
// range (scenario_limits.h, ikinqp_protocol/limits.h, this system's CPUs and SCHED_FIFO
// priorities), duplicate names, unknown links, joint counts that differ from the URDF chain, and a
// start (q_init) outside the joint limits or with a pair closer than controller.d_buff.
Scenario load_scenario(const std::string& path);

// The LCM URL an executable uses: `override_url` (its --lcm-url) when given, else the scenario's;
// checked by the one URL rule (ikinqp_protocol/lcm_url.h). Throws ConfigError saying why.
std::string lcm_url(const Scenario& scenario, const std::string& override_url);

// Reads a robot collision file; `links` are the URDF's link names (for validation).
RobotCollision load_collision(const std::string& path, const std::vector<std::string>& links);

// Link names of a URDF document (throws ConfigError naming `path` when it does not parse).
std::vector<std::string> urdf_link_names(const std::string& urdf_xml, const std::string& path);

}  // namespace ikinqp::config
