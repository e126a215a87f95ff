#include "start_check.h"

#include <algorithm>
#include <string>
#include <vector>

#include "ikinqp/collision.h"
#include "ikinqp/kinematics.h"
#include "ikinqp_common/scenario_limits.h"
#include "ikinqp_protocol/limits.h"
#include "yaml_reader.h"

namespace ikinqp::config {
namespace {

[[noreturn]] void fail(const Scenario& sc, const std::string& key, const std::string& what) {
  throw ConfigError(sc.path + ": " + key + ": " + what);
}

std::string arm_key(std::size_t arm, const std::string& key) {
  return "arms[" + std::to_string(arm) + "]." + key;
}

ArmModel arm_model(const Scenario& sc, std::size_t i) {
  const ArmConfig& a = sc.arms[i];
  const UrdfLogCapture quiet;
  try {
    return ArmModel::from_urdf(a.urdf_xml, a.root_link, a.tip_link, a.base);
  } catch (const std::exception& e) {
    fail(sc, arm_key(i, "tip_link"),
         "no chain from root_link '" + a.root_link + "' to '" + a.tip_link + "' in " +
             a.description_path + ": " + e.what());
  }
}

void check_chain(const Scenario& sc, std::size_t i, const ArmModel& m) {
  if (m.dof() < 1 || m.dof() > protocol::kMaxArmDof) {
    fail(sc, arm_key(i, "tip_link"),
         "expected a chain of 1 to " + std::to_string(protocol::kMaxArmDof) +
             " moving joints from root_link, got " + std::to_string(m.dof()));
  }
  for (int l = 0; l < m.num_links(); ++l) {
    if (m.link_name(l).size() > static_cast<std::size_t>(protocol::kMaxNameLength)) {
      fail(sc, arm_key(i, "description"),
           "link '" + m.link_name(l) + "' has a name longer than " +
               std::to_string(protocol::kMaxNameLength) + " bytes");
    }
  }
}

// q (q_init or q_posture, `key`) has one value per joint, each within the joint's limits.
void check_joints(const Scenario& sc, std::size_t i, const ArmModel& m,
                  const std::vector<double>& q, const std::string& key) {
  if (q.size() != static_cast<std::size_t>(m.dof())) {
    fail(sc, arm_key(i, key),
         "expected " + std::to_string(m.dof()) + " values (the joints of " + sc.arms[i].root_link +
             ".." + sc.arms[i].tip_link + "), got " + std::to_string(q.size()));
  }
  for (int j = 0; j < m.dof(); ++j) {
    const JointInfo& joint = m.joint(j);
    const double lo = joint.continuous ? -limits::kMaxContinuousAngle : joint.q_min;
    const double hi = joint.continuous ? limits::kMaxContinuousAngle : joint.q_max;
    const double v = q[static_cast<std::size_t>(j)];
    if (v >= lo && v <= hi) continue;
    const char* unit = joint.type == JointType::kPrismatic ? " m" : " rad";
    fail(sc, arm_key(i, key + "[" + std::to_string(j) + "]"),
         "joint '" + joint.name + "' at " + format_number(v) + unit + " is outside its limits [" +
             format_number(lo) + ", " + format_number(hi) + "]" + unit +
             (joint.continuous ? " (continuous joint: the loader's bound)" : ""));
  }
}

// The controller's name of a pair body ("ARM/LINK", "world/NAME"; see Controller::pair_name).
std::string body_name(const Scenario& sc, const CollisionWorld& world, const BodyRef& b) {
  if (b.kind == BodyKind::kArmLink) {
    return sc.arms[static_cast<std::size_t>(b.arm)].name + "/" + world.arm(b.arm).link_name(b.link);
  }
  return "world/" + sc.environment[static_cast<std::size_t>(b.index)].name;
}

CollisionWorldConfig world_config(const Scenario& sc, std::vector<ArmModel> models) {
  CollisionWorldConfig c;
  for (std::size_t i = 0; i < sc.arms.size(); ++i) {
    ArmCollisionSpec spec{std::move(models[i]), {}, sc.arms[i].collision.excluded};
    for (const LinkShape& s : sc.arms[i].collision.shapes)
      spec.shapes.emplace_back(s.link, s.shape);
    c.arms.push_back(std::move(spec));
  }
  for (const EnvironmentShape& e : sc.environment) c.environment.push_back(e.shape);
  c.obstacle_capacity = 0;  // no runtime obstacle exists at the start
  c.pair_capacity = 0;      // every pair: none may be left out of the check
  // Only pairs in contact matter: the broad phase may skip the rest (but not 0: d_infl > 0).
  c.influence_distance = std::max(sc.controller.d_buff, 1e-3);
  return c;
}

// No candidate pair the controller will have a row for penetrates at q_init. Pairs within
// d_buff are allowed: the controller climbs out of the buffer at escape_speed (and reports it).
void check_clearance(const Scenario& sc, std::vector<ArmModel> models) {
  std::unique_ptr<CollisionWorld> world;
  try {
    world = std::make_unique<CollisionWorld>(world_config(sc, std::move(models)));
  } catch (const std::exception& e) {
    fail(sc, "arms", std::string("collision model: ") + e.what());
  }
  std::vector<ArmData> data;
  for (std::size_t i = 0; i < sc.arms.size(); ++i) {
    const ArmModel& m = world->arm(static_cast<int>(i));
    data.emplace_back(m);
    forward_kinematics(m, Eigen::Map<const Eigen::VectorXd>(sc.arms[i].q_init.data(), m.dof()),
                       data.back());
  }
  world->update(data);
  int worst = -1;
  for (int k = 0; k < world->num_pairs(); ++k) {
    const PairState& p = world->pair(k);
    if (!p.active || !(p.distance < 0.0)) continue;
    if (worst < 0 || p.distance < world->pair(worst).distance) worst = k;
  }
  if (worst < 0) return;
  const PairState& p = world->pair(worst);
  fail(sc, arm_key(static_cast<std::size_t>(p.body_a.arm), "q_init"),
       "pair '" + body_name(sc, *world, p.body_a) + "|" + body_name(sc, *world, p.body_b) +
           "' is " + format_number(p.distance) + " m apart: in penetration (below d_buff = " +
           format_number(sc.controller.d_buff) + " m is allowed, the controller climbs out)");
}

}  // namespace

UrdfLogCapture::UrdfLogCapture() {
  console_bridge::useOutputHandler(this);
}

UrdfLogCapture::~UrdfLogCapture() {
  console_bridge::restorePreviousOutputHandler();
}

void UrdfLogCapture::log(const std::string& text, console_bridge::LogLevel level, const char*,
                         int) {
  if (level < console_bridge::CONSOLE_BRIDGE_LOG_ERROR || !first_error_.empty()) return;
  first_error_ = text;
  for (char& c : first_error_) c = c == '\n' ? ' ' : c;
}

void check_arms(const Scenario& sc) {
  std::vector<ArmModel> models;
  for (std::size_t i = 0; i < sc.arms.size(); ++i) {
    models.push_back(arm_model(sc, i));
    check_chain(sc, i, models.back());
    check_joints(sc, i, models.back(), sc.arms[i].q_init, "q_init");
    if (!sc.arms[i].q_posture.empty()) {
      check_joints(sc, i, models.back(), sc.arms[i].q_posture, "q_posture");
    }
  }
  check_clearance(sc, std::move(models));
}

}  // namespace ikinqp::config
