#include "ikinqp_common/scenario.h"

#include "ikinqp_protocol/lcm_url.h"

#include <lcm/lcm.h>
#include <sched.h>
#include <unistd.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>

#include "ikinqp_common/scenario_limits.h"
#include "ikinqp_protocol/limits.h"
#include "start_check.h"
#include "yaml_reader.h"

namespace ikinqp::config {
namespace {

namespace fs = std::filesystem;
using limits::kWorkspaceBound;

constexpr double kMaxFinite = std::numeric_limits<double>::max();
const Range kFinite{.lo = -kMaxFinite, .hi = kMaxFinite};
const Range kCoordinate{
    .lo = -kWorkspaceBound, .hi = kWorkspaceBound, .unit = "m", .note = "the workspace bound"};
const Range kSize{.lo = 0.0,
                  .hi = kWorkspaceBound,
                  .unit = "m",
                  .lo_open = true,
                  .note = "a size > 0 within the workspace bound"};
const Range kAngle{.lo = -limits::kMaxAngle, .hi = limits::kMaxAngle, .unit = "rad"};

// A section that may be absent: then its defaults are read (and checked) from an empty map.
MapReader section(MapReader& top, const std::string& key) {
  if (top.has(key)) return top.map(key);
  top.take_optional(key);
  return {YAML::Node(YAML::NodeType::Map), top.file(), key};
}

std::string resolve(const std::string& base_file, const std::string& relative) {
  const fs::path p(relative);
  if (p.is_absolute()) return p.string();
  return (fs::path(base_file).parent_path() / p).lexically_normal().string();
}

Eigen::Quaterniond rpy_to_quaternion(const Eigen::Vector3d& rpy) {
  return Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX());
}

// {position: [x y z], rpy: [r p y]} or {position, quaternion: [w x y z]}
Eigen::Isometry3d read_pose(MapReader r) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = r.vec3("position", Eigen::Vector3d::Zero(), kCoordinate);
  if (r.has("rpy") && r.has("quaternion")) r.fail("give rpy or quaternion, not both");
  if (r.has("rpy")) {
    pose.linear() = rpy_to_quaternion(r.vec3("rpy", kAngle)).toRotationMatrix();
  } else if (r.has("quaternion")) {
    const std::vector<double> q = r.numbers("quaternion", kFinite);
    if (q.size() != 4) r.fail("quaternion", "expected 4 numbers (w, x, y, z)");
    const Eigen::Quaterniond quat(q[0], q[1], q[2], q[3]);
    if (std::abs(quat.norm() - 1.0) > 1e-6) r.fail("quaternion", "expected a unit quaternion");
    pose.linear() = quat.normalized().toRotationMatrix();
  }
  r.finish();
  return pose;
}

Eigen::Isometry3d optional_pose(MapReader& r) {
  return r.has("pose") ? read_pose(r.map("pose")) : Eigen::Isometry3d::Identity();
}

// The keys of one shape; the caller finishes `r` (an environment entry also has a name).
Shape read_shape(MapReader& r) {
  const std::string type = r.text("type");
  if (type == "sphere")
    return Shape::sphere(r.vec3("center", kCoordinate), r.number("radius", kSize));
  if (type == "capsule") {
    const Eigen::Vector3d from = r.vec3("from", kCoordinate);
    const Eigen::Vector3d to = r.vec3("to", kCoordinate);
    return Shape::capsule(from, to, r.number("radius", kSize));
  }
  if (type == "box") {
    const Eigen::Isometry3d pose = optional_pose(r);
    return Shape::box(pose, r.vec3("half_extents", kSize));
  }
  if (type == "cylinder") {
    const Eigen::Isometry3d pose = optional_pose(r);
    const double radius = r.number("radius", kSize);
    return Shape::cylinder(pose, radius, r.number("half_length", kSize));
  }
  if (type == "halfspace") {
    const Eigen::Vector3d n = r.vec3("normal", kFinite);
    if (!(n.norm() > 1e-9 && std::isfinite(n.norm()))) {
      r.fail("normal", "expected a non-zero normal of finite length");
    }
    const double offset = r.number("offset", 0.0, kFinite);
    if (!kCoordinate.contains(offset / n.norm())) {
      r.fail("offset", "expected the plane within " + kCoordinate.text() + " of the origin, got " +
                           format_number(offset / n.norm()) + " m (offset / |normal|)");
    }
    return Shape::half_space(n, offset);
  }
  r.fail("type", "expected sphere, capsule, box, cylinder or halfspace, got '" + type + "'");
}

void check_link(const MapReader& r, const std::string& key, const std::string& link,
                const std::vector<std::string>& links, const std::string& urdf) {
  if (std::find(links.begin(), links.end(), link) != links.end()) return;
  r.fail(key, "unknown link '" + link + "' (not in " + urdf + ")");
}

// exclude: [[link, link], ...]
void read_excluded(MapReader& top, const std::vector<std::string>& links, RobotCollision& out) {
  const YAML::Node ex = top.take("exclude");
  if (!ex.IsSequence()) top.fail("exclude", "expected a list of [link, link] pairs");
  for (std::size_t i = 0; i < ex.size(); ++i) {
    const std::string key = "exclude[" + std::to_string(i) + "]";
    const YAML::Node e = ex[i];
    if (!e.IsSequence() || e.size() != 2 || !e[0].IsScalar() || !e[1].IsScalar()) {
      top.fail(key, "expected a pair [link, link]");
    }
    check_link(top, key, e[0].Scalar(), links, "the URDF");
    check_link(top, key, e[1].Scalar(), links, "the URDF");
    out.excluded.emplace_back(e[0].Scalar(), e[1].Scalar());
  }
}

}  // namespace

std::vector<std::string> urdf_link_names(const std::string& urdf_xml, const std::string& path) {
  const UrdfLogCapture log;  // urdfdom would print its own lines
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(urdf_xml);
  if (!model) {
    throw ConfigError(path + ": not a valid URDF document" +
                      (log.first_error().empty() ? "" : " (" + log.first_error() + ")"));
  }
  std::vector<std::string> names;
  for (const auto& [name, link] : model->links_) names.push_back(name);
  return names;
}

RobotCollision load_collision(const std::string& path, const std::vector<std::string>& links) {
  MapReader top(load_yaml(path), path, "");
  RobotCollision out;
  out.path = path;
  out.robot = top.text("robot");
  MapReader by_link = top.map("links");
  for (const std::string& link : by_link.keys()) {
    const std::string key = "links." + link;
    check_link(top, key, link, links, "the URDF");
    const YAML::Node list = by_link.take(link);
    if (!list.IsSequence()) top.fail(key, "expected a list of shapes");
    for (std::size_t i = 0; i < list.size(); ++i) {
      if (out.shapes.size() >= static_cast<std::size_t>(limits::kMaxArmShapes)) {
        top.fail(key, "expected at most " + std::to_string(limits::kMaxArmShapes) +
                          " shapes in the file");
      }
      MapReader r(list[i], path, key + "[" + std::to_string(i) + "]");
      out.shapes.push_back({link, read_shape(r)});
      r.finish();
    }
  }
  if (top.has("exclude")) read_excluded(top, links, out);
  top.finish();
  return out;
}

int Scenario::arm_index(const std::string& arm_name) const noexcept {
  for (std::size_t i = 0; i < arms.size(); ++i) {
    if (arms[i].name == arm_name) return static_cast<int>(i);
  }
  return -1;
}

std::string lcm_url(const Scenario& scenario, const std::string& override_url) {
  if (override_url.empty()) return scenario.lcm.url;
  const std::string why = protocol::check_lcm_url(override_url, scenario.lcm.allow_remote);
  if (!why.empty()) throw ConfigError("--lcm-url: " + why);
  return override_url;
}

namespace {

ArmConfig read_arm(MapReader r, const Scenario& sc) {
  ArmConfig arm;
  arm.name = r.name("name", protocol::kMaxNameLength);
  if (sc.arm_index(arm.name) >= 0) r.fail("name", "duplicate arm name '" + arm.name + "'");
  arm.description_path = resolve(sc.path, r.text("description"));
  arm.urdf_xml = read_text(arm.description_path, sc.path + ": " + r.child_path("description"));
  std::vector<std::string> links;
  try {
    links = urdf_link_names(arm.urdf_xml, arm.description_path);
  } catch (const ConfigError& e) {
    r.fail("description", e.what());
  }
  arm.root_link = r.text("root_link", arm.root_link);
  check_link(r, "root_link", arm.root_link, links, arm.description_path);
  arm.tip_link = r.text("tip_link", arm.tip_link);
  check_link(r, "tip_link", arm.tip_link, links, arm.description_path);
  const std::string collision_path = resolve(sc.path, r.text("collision"));
  if (!fs::is_regular_file(collision_path)) {
    r.fail("collision", "no such file '" + collision_path + "'");
  }
  try {
    arm.collision = load_collision(collision_path, links);
  } catch (const ConfigError& e) {
    r.fail("collision", e.what());  // its own file and key path, after the scenario's
  }
  if (r.has("base")) arm.base = read_pose(r.map("base"));
  // Their lengths and the joint limits are checked against the URDF chain by check_arms.
  arm.q_init = r.numbers("q_init", kFinite);
  if (r.has("q_posture")) arm.q_posture = r.numbers("q_posture", kFinite);
  r.finish();
  return arm;
}

void read_arms(MapReader& top, Scenario& sc) {
  const YAML::Node arms = top.take("arms");
  if (!arms.IsSequence() || arms.size() < 1 ||
      arms.size() > static_cast<std::size_t>(protocol::kMaxArms)) {
    top.fail("arms",
             "expected a list of 1 to " + std::to_string(protocol::kMaxArms) + " arms, got " +
                 (arms.IsSequence() ? std::to_string(arms.size()) : "'" + node_text(arms) + "'"));
  }
  for (std::size_t i = 0; i < arms.size(); ++i) {
    sc.arms.push_back(read_arm(MapReader(arms[i], sc.path, "arms[" + std::to_string(i) + "]"), sc));
  }
}

void read_environment(MapReader& top, Scenario& sc) {
  const YAML::Node env = top.take("environment");
  if (!env.IsSequence() || env.size() > static_cast<std::size_t>(limits::kMaxEnvironmentShapes)) {
    top.fail("environment", "expected a list of at most " +
                                std::to_string(limits::kMaxEnvironmentShapes) + " shapes");
  }
  for (std::size_t i = 0; i < env.size(); ++i) {
    MapReader r(env[i], sc.path, "environment[" + std::to_string(i) + "]");
    const std::string name = r.name("name", protocol::kMaxNameLength);
    for (const EnvironmentShape& e : sc.environment) {
      if (e.name == name) r.fail("name", "duplicate environment name '" + name + "'");
    }
    sc.environment.push_back({name, read_shape(r)});
    r.finish();
  }
}

// Cost weights and gains; gains are error feedback per cycle, so gain < rate (gain dt < 1).
void read_weights(MapReader& r, double rate, ControllerConfig& c) {
  const Range weight{.lo = 0.0, .hi = limits::kMaxWeight};
  const Range gain{.lo = 0.0, .hi = rate, .unit = "1/s", .hi_open = true, .note = "< rate"};
  c.xi = r.number("xi", c.xi,
                  {.lo = 0.0,
                   .hi = rate,
                   .unit = "1/s",
                   .lo_open = true,
                   .hi_open = true,
                   .note = "xi < rate"});
  c.twist_weight_position = r.number("twist_weight_position", c.twist_weight_position, weight);
  c.twist_weight_orientation =
      r.number("twist_weight_orientation", c.twist_weight_orientation, weight);
  c.pose_gain_position = r.number("pose_gain_position", c.pose_gain_position, gain);
  c.pose_gain_orientation = r.number("pose_gain_orientation", c.pose_gain_orientation, gain);
  c.damping = r.number("damping", c.damping, weight);
  c.smoothing = r.number("smoothing", c.smoothing, weight);
  c.posture = r.number("posture", c.posture, weight);
  if (!(c.damping + c.smoothing + c.posture > 0.0)) {
    r.fail("damping", "damping + smoothing + posture must be > 0 (keeps H positive definite)");
  }
  c.posture_gain = r.number("posture_gain", c.posture_gain, gain);
  c.slack_weight = r.number("slack_weight", c.slack_weight,
                            {.lo = 0.0, .hi = limits::kMaxSlackWeight, .lo_open = true});
}

// Reach and waypoint outcomes (issue 13): goal search, joint legs, climbing out of the buffer.
void read_reach(MapReader& r, ControllerConfig& c) {
  const Range length{.lo = 0.0, .hi = kWorkspaceBound, .unit = "m", .lo_open = true};
  const Range angle{.lo = 0.0, .hi = limits::kMaxAngle, .unit = "rad", .lo_open = true};
  c.escape_speed =
      r.number("escape_speed", c.escape_speed,
               {.lo = 0.0, .hi = limits::kMaxEscapeSpeed, .unit = "m/s", .lo_open = true});
  c.goal_search_budget = static_cast<int>(
      r.integer("goal_search_budget", c.goal_search_budget, 0, limits::kMaxGoalSearchBudget));
  c.goal_clearance =
      r.number("goal_clearance", c.goal_clearance, {.lo = 0.0, .hi = kWorkspaceBound, .unit = "m"});
  c.stall_position = r.number("stall_position", c.stall_position, length);
  c.stall_orientation = r.number("stall_orientation", c.stall_orientation, angle);
  c.joint_leg_weight = r.number("joint_leg_weight", c.joint_leg_weight,
                                {.lo = 0.0, .hi = limits::kMaxWeight, .lo_open = true});
  c.reach_position = r.number("reach_position", c.reach_position, length);
  c.reach_orientation = r.number("reach_orientation", c.reach_orientation, angle);
  c.segment_settle = r.number("segment_settle", c.segment_settle,
                              {.lo = 0.0, .hi = PoseTrajectory::kMaxDuration, .unit = "s"});
}

// dump_qp: a file (relative to the scenario) in an existing directory; empty = off.
std::string read_dump_path(MapReader& r, const std::string& scenario_path, std::string path) {
  path = r.text("dump_qp", path);
  if (path.empty()) return path;
  path = resolve(scenario_path, path);
  const fs::path dir = fs::path(path).parent_path();
  if (!fs::is_directory(dir) || fs::is_directory(path)) {
    r.fail("dump_qp", "expected a file in an existing directory, got '" + path + "'");
  }
  return path;
}

void read_controller(MapReader r, const Scenario& sc, ControllerConfig& c) {
  c.d_buff =
      r.number("d_buff", c.d_buff, {.lo = 0.0, .hi = kWorkspaceBound, .unit = "m", .note = ">= 0"});
  c.d_infl = r.number("d_infl", c.d_infl,
                      {.lo = c.d_buff,
                       .hi = kWorkspaceBound,
                       .unit = "m",
                       .lo_open = true,
                       .note = "d_infl > d_buff"});
  read_weights(r, sc.rate, c);
  c.acceleration_limit =
      r.number("acceleration_limit", c.acceleration_limit,
               {.lo = 0.0, .hi = limits::kMaxAcceleration, .unit = "rad/s^2", .note = "0 = off"});
  c.collision_deceleration =
      r.number("collision_deceleration", c.collision_deceleration,
               {.lo = 0.0, .hi = limits::kMaxAcceleration, .unit = "m/s^2", .note = "0 = off"});
  // Smooth reference (issue 13): jerk-limited approach of the joint limits.
  c.jerk_limit = r.number("jerk_limit", c.jerk_limit,
                          {.lo = 0.0,
                           .hi = limits::kMaxJerk,
                           .unit = "rad/s^3",
                           .note = "0 = off; needs acceleration_limit > 0"});
  if (c.jerk_limit > 0.0 && !(c.acceleration_limit > 0.0)) {
    r.fail("jerk_limit", "needs acceleration_limit > 0");
  }
  c.collision_jerk = r.number("collision_jerk", c.collision_jerk,
                              {.lo = 0.0,
                               .hi = limits::kMaxJerk,
                               .unit = "m/s^3",
                               .note = "0 = off; used with jerk_limit and collision_deceleration"});
  c.follow_jerk = r.number("follow_jerk", c.follow_jerk,
                           {.lo = 0.0,
                            .hi = limits::kMaxJerk,
                            .unit = "rad/s^3",
                            .note = "0 = off; used with jerk_limit"});
  c.finite_difference_step =
      r.number("finite_difference_step", c.finite_difference_step,
               {.lo = limits::kMinDifferenceStep, .hi = limits::kMaxDifferenceStep, .unit = "rad"});
  c.gradient = r.choice("gradient",
                        {{"analytic", GradientMode::kAnalytic},
                         {"finite_difference", GradientMode::kFiniteDifference}},
                        c.gradient);
  c.broad_phase = r.flag("broad_phase", c.broad_phase);
  c.warm_start = r.flag("warm_start", c.warm_start);
  c.profile = r.choice("profile", {{"versine", Profile::kVersine}, {"quintic", Profile::kQuintic}},
                       c.profile);
  c.qp_max_iterations = static_cast<int>(
      r.integer("qp_max_iterations", c.qp_max_iterations, 1, limits::kMaxQpIterations));
  c.qp_max_time = r.number("qp_max_time", c.qp_max_time,
                           {.lo = limits::kMinQpTime,
                            .hi = 1.0 / sc.rate,
                            .unit = "s",
                            .note = "at most one control period"});
  c.obstacle_capacity = static_cast<int>(
      r.integer("obstacle_capacity", c.obstacle_capacity, 0, protocol::kMaxObstacleCapacity));
  c.obstacle_sets =
      static_cast<int>(r.integer("obstacle_sets", c.obstacle_sets, 0, protocol::kMaxObstacleSets));
  c.obstacle_set_capacity = static_cast<int>(r.integer(
      "obstacle_set_capacity", c.obstacle_set_capacity, 0, protocol::kMaxObstacleSetSize));
  c.pair_capacity =
      static_cast<int>(r.integer("pair_capacity", c.pair_capacity, 1, protocol::kMaxPairCapacity));
  c.tracking_tolerance =
      r.number("tracking_tolerance", c.tracking_tolerance,
               {.lo = 0.0, .hi = limits::kMaxAngle, .unit = "rad", .lo_open = true});
  c.tracking_policy = r.choice(
      "tracking_policy", {{"resync", TrackingPolicy::kResync}, {"hold", TrackingPolicy::kHold}},
      c.tracking_policy);
  c.dump_qp = read_dump_path(r, sc.path, c.dump_qp);
  read_reach(r, c);
  r.finish();
}

// LCM subscribes by regular expression and caps channel names at LCM_MAX_CHANNEL_NAME_LENGTH.
std::string read_channel(MapReader& ch, const std::string& key, const std::string& fallback) {
  std::string v = ch.text(key, fallback);
  const bool plain = std::all_of(v.begin(), v.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '/';
  });
  if (v.empty() || v.size() > LCM_MAX_CHANNEL_NAME_LENGTH || !plain) {
    ch.fail(key, "expected 1 to " + std::to_string(LCM_MAX_CHANNEL_NAME_LENGTH) +
                     " of A-Z a-z 0-9 _ - / (LCM channels are regular expressions), got '" + v +
                     "'");
  }
  return v;
}

void read_channels(MapReader ch, LcmConfig& l) {
  const std::pair<const char*, std::string*> channels[] = {{"state", &l.state_channel},
                                                           {"command", &l.command_channel},
                                                           {"waypoint", &l.waypoint_channel},
                                                           {"obstacle", &l.obstacle_channel},
                                                           {"status", &l.status_channel}};
  for (std::size_t i = 0; i < std::size(channels); ++i) {
    *channels[i].second = read_channel(ch, channels[i].first, *channels[i].second);
    for (std::size_t j = 0; j < i; ++j) {
      if (*channels[j].second == *channels[i].second) {
        ch.fail(channels[i].first, "the same channel as " + ch.child_path(channels[j].first));
      }
    }
  }
  ch.finish();
}

void read_lcm(MapReader r, LcmConfig& l) {
  l.url = r.text("url", l.url);
  l.allow_remote = r.flag("allow_remote", l.allow_remote);
  const std::string bad_url = protocol::check_lcm_url(l.url, l.allow_remote);
  if (!bad_url.empty()) r.fail("url", bad_url);
  read_channels(section(r, "channels"), l);
  r.finish();
}

// STATE and COMMAND timeouts: from two control periods to limits::kMaxTimeout.
Range timeout_range(double rate) {
  return {.lo = limits::kMinTimeoutPeriods / rate,
          .hi = limits::kMaxTimeout,
          .unit = "s",
          .note = "two control periods to " + format_number(limits::kMaxTimeout) + " s"};
}

void read_daemon(MapReader r, double rate, DaemonConfig& d) {
  d.state_timeout = r.number("state_timeout", d.state_timeout, timeout_range(rate));
  d.sender_handover = r.number("sender_handover", d.sender_handover,
                               {.lo = d.state_timeout,
                                .hi = limits::kMaxSenderHandover,
                                .unit = "s",
                                .note = ">= state_timeout"});
  d.lockstep = r.flag("lockstep", d.lockstep);
  // What this system allows: SCHED_FIFO priorities, and the CPUs it has.
  const int fifo_min = sched_get_priority_min(SCHED_FIFO);
  const int fifo_max = sched_get_priority_max(SCHED_FIFO);
  const std::string fifo = "0 = normal scheduling, or SCHED_FIFO " + std::to_string(fifo_min) +
                           ".." + std::to_string(fifo_max);
  d.sched_priority =
      static_cast<int>(r.integer("sched_priority", d.sched_priority, 0, fifo_max, fifo));
  if (d.sched_priority > 0 && d.sched_priority < fifo_min) {
    r.fail("sched_priority", "expected " + fifo + ", got " + std::to_string(d.sched_priority));
  }
  const long cpus = sysconf(_SC_NPROCESSORS_CONF);
  d.cpu = static_cast<int>(
      r.integer("cpu", d.cpu, -1, cpus - 1, "-1 = no pinning; " + std::to_string(cpus) + " CPUs"));
  d.lock_memory = r.flag("lock_memory", d.lock_memory);
  r.finish();
}

// One value per joint in both lists, and a servo the implicit step keeps stable.
void read_servo_lists(const MapReader& r, const SimConfig& s) {
  const std::size_t n = s.servo_stiffness.size();
  if (n == 0 || n > static_cast<std::size_t>(limits::kMaxServoJoints)) {
    r.fail("servo_stiffness", "expected 1 to " + std::to_string(limits::kMaxServoJoints) +
                                  " values, got " + std::to_string(n));
  }
  if (s.servo_damping.size() != n) {
    r.fail("servo_damping", "expected one value per servo_stiffness value (" + std::to_string(n) +
                                "), got " + std::to_string(s.servo_damping.size()));
  }
  for (std::size_t j = 0; j < n; ++j) {
    if (s.servo_stiffness[j] / s.physics_rate > s.servo_damping[j]) {
      r.fail("servo_damping", "joint " + std::to_string(j + 1) + ": expected at least " +
                                  "servo_stiffness / physics_rate = " +
                                  format_number(s.servo_stiffness[j] / s.physics_rate) +
                                  " N m s/rad (a stable step), got " +
                                  format_number(s.servo_damping[j]));
    }
  }
}

void read_sim(MapReader r, double rate, SimConfig& s) {
  s.physics_rate =
      r.number("physics_rate", s.physics_rate,
               {.lo = rate, .hi = limits::kMaxPhysicsRate, .unit = "Hz", .note = ">= rate"});
  const Range stiffness{.lo = 0.0,
                        .hi = limits::kMaxServoStiffness,
                        .unit = "N m/rad",
                        .lo_open = true,
                        .note = "MuJoCo Menagerie's Gen3 servo"};
  const Range damping{.lo = 0.0,
                      .hi = limits::kMaxServoDamping,
                      .unit = "N m s/rad",
                      .lo_open = true,
                      .note = "MuJoCo Menagerie's Gen3 servo"};
  if (r.has("servo_stiffness")) s.servo_stiffness = r.numbers("servo_stiffness", stiffness);
  if (r.has("servo_damping")) s.servo_damping = r.numbers("servo_damping", damping);
  read_servo_lists(r, s);
  s.command_timeout = r.number("command_timeout", s.command_timeout, timeout_range(rate));
  s.mass_scale = r.number("mass_scale", s.mass_scale,
                          {.lo = limits::kMinMassScale, .hi = limits::kMaxMassScale});
  s.joint_friction = r.number("joint_friction", s.joint_friction,
                              {.lo = 0.0, .hi = limits::kMaxJointFriction, .unit = "N m"});
  s.joint_damping = r.number("joint_damping", s.joint_damping,
                             {.lo = 0.0, .hi = limits::kMaxJointDamping, .unit = "N m s/rad"});
  r.finish();
}

void read_waypoints(MapReader r, double rate, WaypointConfig& w) {
  w.centre = r.vec3("centre", w.centre, kCoordinate);
  w.radius = r.number("radius", w.radius, kSize);
  w.min_height = r.number("min_height", w.min_height,
                          {.lo = -kWorkspaceBound,
                           .hi = w.centre.z() + w.radius,
                           .unit = "m",
                           .note = "at most the sphere's top, centre z + radius"});
  w.duration = r.number("duration", w.duration,
                        {.lo = 1.0 / rate,
                         .hi = limits::kMaxSegmentDuration,
                         .unit = "s",
                         .note = "at least one control period"});
  w.seed = static_cast<std::uint64_t>(r.integer("seed", static_cast<long long>(w.seed), 0,
                                                std::numeric_limits<std::int64_t>::max()));
  r.finish();
}

}  // namespace

Scenario load_scenario(const std::string& path) {
  MapReader top(load_yaml(path), path, "");
  Scenario sc;
  sc.path = path;
  sc.name = top.name("name", protocol::kMaxNameLength);
  sc.description = top.text("description", "");
  sc.rate =
      top.number("rate", sc.rate, {.lo = limits::kMinRate, .hi = limits::kMaxRate, .unit = "Hz"});
  read_arms(top, sc);
  if (top.has("environment")) read_environment(top, sc);
  read_controller(section(top, "controller"), sc, sc.controller);
  read_lcm(section(top, "lcm"), sc.lcm);
  read_daemon(section(top, "daemon"), sc.rate, sc.daemon);
  read_sim(section(top, "sim"), sc.rate, sc.sim);
  read_waypoints(section(top, "waypoints"), sc.rate, sc.waypoints);
  top.finish();
  check_arms(sc);
  return sc;
}

}  // namespace ikinqp::config
