#include "ikinqp_common/scenario.h"

#include <yaml-cpp/yaml.h>

#include <urdf_parser/urdf_parser.h>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

namespace ikinqp::config {
namespace {

namespace fs = std::filesystem;

std::string read_text(const std::string& path, const std::string& where) {
  std::ifstream in(path);
  if (!in) throw ConfigError(where + ": cannot open file '" + path + "'");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// A YAML map being read: every key must be consumed, so finish() refuses unknown ones.
class MapReader {
 public:
  MapReader(const YAML::Node& node, std::string file, std::string path)
      : node_(node), file_(std::move(file)), path_(std::move(path)) {
    if (!node_.IsMap()) fail("expected a map");
  }

  [[noreturn]] void fail(const std::string& what) const {
    throw ConfigError(file_ + ": " + (path_.empty() ? "<top>" : path_) + ": " + what);
  }
  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw ConfigError(file_ + ": " + child_path(key) + ": " + what);
  }
  std::string child_path(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }
  const std::string& file() const { return file_; }

  bool has(const std::string& key) const { return static_cast<bool>(node_[key]); }

  YAML::Node take(const std::string& key) {
    seen_.insert(key);
    YAML::Node n = node_[key];
    if (!n) fail(key, "missing required key");
    return n;
  }

  MapReader map(const std::string& key) { return {take(key), file_, child_path(key)}; }

  double number(const std::string& key) { return to_number(take(key), child_path(key)); }
  double number(const std::string& key, double fallback) {
    return has(key) ? number(key) : (seen_.insert(key), fallback);
  }
  double non_negative(const std::string& key, double fallback) {
    const double v = number(key, fallback);
    if (v < 0.0) fail(key, "expected a number >= 0, got " + std::to_string(v));
    return v;
  }
  double positive(const std::string& key) {
    const double v = number(key);
    if (!(v > 0.0)) fail(key, "expected a number > 0, got " + std::to_string(v));
    return v;
  }
  double positive(const std::string& key, double fallback) {
    return has(key) ? positive(key) : (seen_.insert(key), fallback);
  }
  std::string text(const std::string& key) {
    YAML::Node n = take(key);
    if (!n.IsScalar()) fail(key, "expected a string");
    return n.as<std::string>();
  }
  std::string text(const std::string& key, const std::string& fallback) {
    return has(key) ? text(key) : (seen_.insert(key), fallback);
  }
  bool flag(const std::string& key, bool fallback) {
    if (!has(key)) return seen_.insert(key), fallback;
    YAML::Node n = take(key);
    bool v = false;
    if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v)) {
      fail(key, "expected true or false, got '" + scalar_text(n) + "'");
    }
    return v;
  }
  long integer(const std::string& key, long fallback) {
    if (!has(key)) return seen_.insert(key), fallback;
    const double v = number(key);
    if (v != std::floor(v) || std::abs(v) > 1e15) fail(key, "expected an integer");
    return static_cast<long>(v);
  }
  std::vector<double> numbers(const std::string& key) {
    return to_numbers(take(key), child_path(key));
  }
  Eigen::Vector3d vec3(const std::string& key) {
    const std::vector<double> v = numbers(key);
    if (v.size() != 3) fail(key, "expected 3 numbers, got " + std::to_string(v.size()));
    return {v[0], v[1], v[2]};
  }
  Eigen::Vector3d vec3(const std::string& key, const Eigen::Vector3d& fallback) {
    return has(key) ? vec3(key) : (seen_.insert(key), fallback);
  }
  template <typename Enum>
  Enum choice(const std::string& key, std::initializer_list<std::pair<const char*, Enum>> options,
              Enum fallback) {
    if (!has(key)) return seen_.insert(key), fallback;
    const std::string v = text(key);
    std::string names;
    for (const auto& [name, value] : options) {
      if (v == name) return value;
      names += names.empty() ? name : std::string(", ") + name;
    }
    fail(key, "expected one of " + names + ", got '" + v + "'");
  }

  void finish() const {
    for (const auto& kv : node_) {
      const std::string key = kv.first.as<std::string>();
      if (!seen_.count(key)) fail(key, "unknown key");
    }
  }

  double to_number(const YAML::Node& n, const std::string& where) const {
    double v = 0.0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, v)) {
      throw ConfigError(file_ + ": " + where + ": expected a number, got '" + scalar_text(n) + "'");
    }
    if (!std::isfinite(v)) throw ConfigError(file_ + ": " + where + ": expected a finite number");
    return v;
  }
  std::vector<double> to_numbers(const YAML::Node& n, const std::string& where) const {
    if (!n.IsSequence()) throw ConfigError(file_ + ": " + where + ": expected a list of numbers");
    std::vector<double> out;
    for (std::size_t i = 0; i < n.size(); ++i) {
      out.push_back(to_number(n[i], where + "[" + std::to_string(i) + "]"));
    }
    return out;
  }

 private:
  static std::string scalar_text(const YAML::Node& n) {
    return n.IsScalar() ? n.Scalar() : (n.IsSequence() ? "<list>" : "<map>");
  }

  YAML::Node node_;
  std::string file_;
  std::string path_;
  std::set<std::string> seen_;
};

YAML::Node load_yaml(const std::string& path) {
  if (!fs::is_regular_file(path)) throw ConfigError(path + ": no such file");
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw ConfigError(path + ": line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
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
  pose.translation() = r.vec3("position", Eigen::Vector3d::Zero());
  if (r.has("rpy") && r.has("quaternion")) r.fail("give rpy or quaternion, not both");
  if (r.has("rpy")) {
    pose.linear() = rpy_to_quaternion(r.vec3("rpy")).toRotationMatrix();
  } else if (r.has("quaternion")) {
    const std::vector<double> q = r.numbers("quaternion");
    if (q.size() != 4) r.fail("quaternion", "expected 4 numbers (w, x, y, z)");
    const Eigen::Quaterniond quat(q[0], q[1], q[2], q[3]);
    if (std::abs(quat.norm() - 1.0) > 1e-6) r.fail("quaternion", "expected a unit quaternion");
    pose.linear() = quat.normalized().toRotationMatrix();
  }
  r.finish();
  return pose;
}

double positive_size(MapReader& r, const std::string& key) {
  const double v = r.number(key);
  if (!(v > 0.0)) r.fail(key, "expected a size > 0, got " + std::to_string(v));
  return v;
}

Shape read_shape(MapReader r) {
  const std::string type = r.text("type");
  Shape s;
  if (type == "sphere") {
    s = Shape::sphere(r.vec3("center"), positive_size(r, "radius"));
  } else if (type == "capsule") {
    const Eigen::Vector3d from = r.vec3("from");
    const Eigen::Vector3d to = r.vec3("to");
    s = Shape::capsule(from, to, positive_size(r, "radius"));
  } else if (type == "box") {
    const Eigen::Isometry3d pose =
        r.has("pose") ? read_pose(r.map("pose")) : Eigen::Isometry3d::Identity();
    const Eigen::Vector3d half = r.vec3("half_extents");
    if (!(half.minCoeff() > 0.0)) r.fail("half_extents", "expected sizes > 0");
    s = Shape::box(pose, half);
  } else if (type == "cylinder") {
    const Eigen::Isometry3d pose =
        r.has("pose") ? read_pose(r.map("pose")) : Eigen::Isometry3d::Identity();
    const double radius = positive_size(r, "radius");
    s = Shape::cylinder(pose, radius, positive_size(r, "half_length"));
  } else if (type == "halfspace") {
    const Eigen::Vector3d n = r.vec3("normal");
    if (!(n.norm() > 1e-9)) r.fail("normal", "expected a non-zero normal");
    s = Shape::half_space(n, r.number("offset", 0.0));
  } else {
    r.fail("type", "expected sphere, capsule, box, cylinder or halfspace, got '" + type + "'");
  }
  r.finish();
  return s;
}

void check_link(const MapReader& r, const std::string& key, const std::string& link,
                const std::vector<std::string>& links, const std::string& urdf) {
  for (const auto& l : links) {
    if (l == link) return;
  }
  r.fail(key, "unknown link '" + link + "' (not in " + urdf + ")");
}

}  // namespace

std::vector<std::string> urdf_link_names(const std::string& urdf_xml, const std::string& path) {
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(urdf_xml);
  if (!model) throw ConfigError(path + ": not a valid URDF document");
  std::vector<std::string> names;
  for (const auto& [name, link] : model->links_) names.push_back(name);
  return names;
}

RobotCollision load_collision(const std::string& path, const std::vector<std::string>& links) {
  MapReader top(load_yaml(path), path, "");
  RobotCollision out;
  out.path = path;
  out.robot = top.text("robot");
  const YAML::Node links_node = top.take("links");
  if (!links_node.IsMap()) top.fail("links", "expected a map of link name to a list of shapes");
  for (const auto& kv : links_node) {
    const std::string link = kv.first.as<std::string>();
    const std::string key = "links." + link;
    check_link(top, key, link, links, "the URDF");
    if (!kv.second.IsSequence()) top.fail(key, "expected a list of shapes");
    for (std::size_t i = 0; i < kv.second.size(); ++i) {
      out.shapes.push_back(
          {link, read_shape(MapReader(kv.second[i], path, key + "[" + std::to_string(i) + "]"))});
    }
  }
  if (top.has("exclude")) {
    const YAML::Node ex = top.take("exclude");
    if (!ex.IsSequence()) top.fail("exclude", "expected a list of [link, link] pairs");
    for (std::size_t i = 0; i < ex.size(); ++i) {
      const std::string key = "exclude[" + std::to_string(i) + "]";
      if (!ex[i].IsSequence() || ex[i].size() != 2) top.fail(key, "expected a pair [link, link]");
      const std::string a = ex[i][0].as<std::string>();
      const std::string b = ex[i][1].as<std::string>();
      check_link(top, key, a, links, "the URDF");
      check_link(top, key, b, links, "the URDF");
      out.excluded.emplace_back(a, b);
    }
  }
  top.finish();
  return out;
}

int Scenario::arm_index(const std::string& arm_name) const noexcept {
  for (std::size_t i = 0; i < arms.size(); ++i) {
    if (arms[i].name == arm_name) return static_cast<int>(i);
  }
  return -1;
}

Scenario load_scenario(const std::string& path) {
  MapReader top(load_yaml(path), path, "");
  Scenario sc;
  sc.path = path;
  sc.name = top.text("name");
  sc.description = top.text("description", "");
  sc.rate = top.positive("rate", sc.rate);

  const YAML::Node arms = top.take("arms");
  if (!arms.IsSequence() || arms.size() == 0) top.fail("arms", "expected a non-empty list of arms");
  for (std::size_t i = 0; i < arms.size(); ++i) {
    MapReader r(arms[i], path, "arms[" + std::to_string(i) + "]");
    ArmConfig arm;
    arm.name = r.text("name");
    if (arm.name.empty()) r.fail("name", "expected a non-empty name");
    if (sc.arm_index(arm.name) >= 0) r.fail("name", "duplicate arm name '" + arm.name + "'");
    arm.description_path = resolve(path, r.text("description"));
    arm.urdf_xml = read_text(arm.description_path, path + ": " + r.child_path("description"));
    const std::vector<std::string> links = urdf_link_names(arm.urdf_xml, arm.description_path);
    arm.root_link = r.text("root_link", arm.root_link);
    check_link(r, "root_link", arm.root_link, links, arm.description_path);
    arm.tip_link = r.text("tip_link", arm.tip_link);
    check_link(r, "tip_link", arm.tip_link, links, arm.description_path);
    const std::string collision_path = resolve(path, r.text("collision"));
    if (!fs::is_regular_file(collision_path)) {
      r.fail("collision", "no such file '" + collision_path + "'");
    }
    arm.collision = load_collision(collision_path, links);
    if (r.has("base")) arm.base = read_pose(r.map("base"));
    arm.q_init = r.numbers("q_init");
    if (r.has("q_posture")) arm.q_posture = r.numbers("q_posture");
    r.finish();
    sc.arms.push_back(std::move(arm));
  }

  if (top.has("environment")) {
    const YAML::Node env = top.take("environment");
    if (!env.IsSequence()) top.fail("environment", "expected a list of shapes");
    for (std::size_t i = 0; i < env.size(); ++i) {
      const std::string key = "environment[" + std::to_string(i) + "]";
      if (!env[i].IsMap() || !env[i]["name"]) top.fail(key, "expected a shape with a name");
      YAML::Node shape = YAML::Clone(env[i]);
      const std::string name = shape["name"].as<std::string>();
      shape.remove("name");
      for (const auto& e : sc.environment) {
        if (e.name == name) top.fail(key, "duplicate environment name '" + name + "'");
      }
      sc.environment.push_back({name, read_shape(MapReader(shape, path, key))});
    }
  }

  if (top.has("controller")) {
    MapReader r = top.map("controller");
    ControllerConfig& c = sc.controller;
    c.d_buff = r.non_negative("d_buff", c.d_buff);
    c.d_infl = r.positive("d_infl", c.d_infl);
    if (c.d_infl <= c.d_buff) r.fail("d_infl", "expected d_infl > d_buff");
    c.xi = r.positive("xi", c.xi);
    c.twist_weight_position = r.non_negative("twist_weight_position", c.twist_weight_position);
    c.twist_weight_orientation =
        r.non_negative("twist_weight_orientation", c.twist_weight_orientation);
    c.pose_gain_position = r.non_negative("pose_gain_position", c.pose_gain_position);
    c.pose_gain_orientation = r.non_negative("pose_gain_orientation", c.pose_gain_orientation);
    c.damping = r.non_negative("damping", c.damping);
    c.smoothing = r.non_negative("smoothing", c.smoothing);
    c.posture = r.non_negative("posture", c.posture);
    if (!(c.damping + c.smoothing + c.posture > 0.0)) {
      r.fail("damping", "damping + smoothing + posture must be > 0 (keeps H positive definite)");
    }
    c.posture_gain = r.non_negative("posture_gain", c.posture_gain);
    c.acceleration_limit = r.non_negative("acceleration_limit", c.acceleration_limit);
    c.collision_deceleration = r.non_negative("collision_deceleration", c.collision_deceleration);
    c.slack_weight = r.positive("slack_weight", c.slack_weight);
    c.finite_difference_step = r.positive("finite_difference_step", c.finite_difference_step);
    c.gradient = r.choice("gradient",
                          {{"analytic", GradientMode::kAnalytic},
                           {"finite_difference", GradientMode::kFiniteDifference}},
                          c.gradient);
    c.broad_phase = r.flag("broad_phase", c.broad_phase);
    c.warm_start = r.flag("warm_start", c.warm_start);
    c.profile = r.choice(
        "profile", {{"versine", Profile::kVersine}, {"quintic", Profile::kQuintic}}, c.profile);
    c.qp_max_iterations = static_cast<int>(r.integer("qp_max_iterations", c.qp_max_iterations));
    if (c.qp_max_iterations < 1) r.fail("qp_max_iterations", "expected an integer >= 1");
    c.qp_max_time = r.positive("qp_max_time", c.qp_max_time);
    c.obstacle_capacity = static_cast<int>(r.integer("obstacle_capacity", c.obstacle_capacity));
    if (c.obstacle_capacity < 0) r.fail("obstacle_capacity", "expected an integer >= 0");
    c.dump_qp = r.text("dump_qp", c.dump_qp);
    r.finish();
  }
  if (sc.controller.xi >= sc.rate) top.fail("controller.xi", "expected xi < rate (1/dt)");

  if (top.has("lcm")) {
    MapReader r = top.map("lcm");
    LcmConfig& l = sc.lcm;
    l.url = r.text("url", l.url);
    if (l.url.rfind("udpm://", 0) == 0 && l.url.find("ttl=0") == std::string::npos) {
      r.fail("url", "a udpm:// URL must carry ttl=0 (traffic stays on this host)");
    }
    if (r.has("channels")) {
      MapReader ch = r.map("channels");
      l.state_channel = ch.text("state", l.state_channel);
      l.command_channel = ch.text("command", l.command_channel);
      l.waypoint_channel = ch.text("waypoint", l.waypoint_channel);
      l.obstacle_channel = ch.text("obstacle", l.obstacle_channel);
      l.status_channel = ch.text("status", l.status_channel);
      ch.finish();
    }
    r.finish();
  }

  if (top.has("daemon")) {
    MapReader r = top.map("daemon");
    DaemonConfig& d = sc.daemon;
    d.state_timeout = r.positive("state_timeout", d.state_timeout);
    d.lockstep = r.flag("lockstep", d.lockstep);
    d.sched_priority = static_cast<int>(r.integer("sched_priority", d.sched_priority));
    if (d.sched_priority < 0 || d.sched_priority > 99) r.fail("sched_priority", "expected 0..99");
    d.cpu = static_cast<int>(r.integer("cpu", d.cpu));
    d.lock_memory = r.flag("lock_memory", d.lock_memory);
    r.finish();
  }

  if (top.has("sim")) {
    MapReader r = top.map("sim");
    SimConfig& s = sc.sim;
    s.physics_rate = r.positive("physics_rate", s.physics_rate);
    s.bandwidth = r.positive("bandwidth", s.bandwidth);
    s.damping_ratio = r.positive("damping_ratio", s.damping_ratio);
    s.command_timeout = r.positive("command_timeout", s.command_timeout);
    s.mass_scale = r.positive("mass_scale", s.mass_scale);
    s.joint_friction = r.non_negative("joint_friction", s.joint_friction);
    s.joint_damping = r.non_negative("joint_damping", s.joint_damping);
    r.finish();
  }

  if (top.has("waypoints")) {
    MapReader r = top.map("waypoints");
    WaypointConfig& w = sc.waypoints;
    w.centre = r.vec3("centre", w.centre);
    w.radius = r.positive("radius", w.radius);
    w.min_height = r.number("min_height", w.min_height);
    w.duration = r.positive("duration", w.duration);
    w.seed = static_cast<std::uint64_t>(r.integer("seed", static_cast<long>(w.seed)));
    r.finish();
  }
  top.finish();
  return sc;
}

}  // namespace ikinqp::config
