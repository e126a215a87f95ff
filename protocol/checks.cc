// The rules of rules.h applied to decoded messages (Decoder::check_*).
#include <cmath>

#include "ikinqp_protocol/decoder.h"
#include "ikinqp_protocol/rules.h"
#include "ikinqp_protocol/wire_values.h"

namespace ikinqp::protocol {
namespace {

bool finite(const double* v, std::size_t n) noexcept {
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) return false;
  }
  return true;
}

double norm3(const double v[3]) noexcept {
  return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

// (w, x, y, z) within the one tolerance of unit norm; normalised into `out`.
bool unit_quaternion(const double q[4], Eigen::Quaterniond& out) noexcept {
  out = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
  if (!(std::abs(out.norm() - 1.0) <= kUnitQuaternionTolerance)) return false;
  out.normalize();
  return true;
}

// Measured joints: finite, near their limits, speeds within kStateSpeedFactor of theirs.
bool check_measured(const ikinqp::arm_state_t& a, const ArmInfo& info, Rejection& why) noexcept {
  const auto n = static_cast<std::size_t>(a.dof);
  if (!finite(a.q.data(), n) || !finite(a.qd.data(), n) || !finite(a.tau.data(), n)) {
    refuse(why, Refusal::kNonFinite, "STATE: arm '%s': non-finite q, qd or tau", info.name.c_str());
    return false;
  }
  for (std::size_t j = 0; j < n; ++j) {
    const bool q_ok =
        a.q[j] >= info.q_min[j] - kStateLimitMargin && a.q[j] <= info.q_max[j] + kStateLimitMargin;
    const bool v_ok = std::abs(a.qd[j]) <= kStateSpeedFactor * info.v_max[j];
    if (!q_ok || !v_ok || std::abs(a.tau[j]) > kMaxTorque) {
      refuse(why, Refusal::kOutOfRange, "STATE: arm '%s' joint %zu: q %g rad, qd %g rad/s, tau %g",
             info.name.c_str(), j, a.q[j], a.qd[j], a.tau[j]);
      return false;
    }
  }
  return true;
}

// A COMMAND reference: within the joint and velocity limits, to rounding.
bool check_reference(const ikinqp::arm_command_t& a, const ArmInfo& info, Rejection& why) noexcept {
  const auto n = static_cast<std::size_t>(a.dof);
  if (!finite(a.q_ref.data(), n) || !finite(a.qd_ref.data(), n) || !finite(a.qdd_ref.data(), n)) {
    refuse(why, Refusal::kNonFinite, "COMMAND: arm '%s': non-finite reference", info.name.c_str());
    return false;
  }
  constexpr double tol = kCommandLimitTolerance;
  for (std::size_t j = 0; j < n; ++j) {
    if (a.q_ref[j] < info.q_min[j] - tol || a.q_ref[j] > info.q_max[j] + tol) {
      refuse(why, Refusal::kJointLimit, "COMMAND: arm '%s' joint %zu: q_ref %g outside [%g, %g]",
             info.name.c_str(), j, a.q_ref[j], info.q_min[j], info.q_max[j]);
      return false;
    }
    if (std::abs(a.qd_ref[j]) > info.v_max[j] * (1.0 + tol) + tol) {
      refuse(why, Refusal::kVelocityLimit, "COMMAND: arm '%s' joint %zu: qd_ref %g, limit %g",
             info.name.c_str(), j, a.qd_ref[j], info.v_max[j]);
      return false;
    }
    if (std::abs(a.qdd_ref[j]) > kMaxCommandAcceleration) {
      refuse(why, Refusal::kOutOfRange, "COMMAND: arm '%s' joint %zu: qdd_ref %g",
             info.name.c_str(), j, a.qdd_ref[j]);
      return false;
    }
  }
  return true;
}

// Sizes an ADD uses: sphere r; capsule r, half length (>= 0: 0 is a sphere); cylinder r, half
// length; box half extents. Each finite, within (0, kMaxObstacleSize].
bool check_sizes(const ikinqp::obstacle_t& m, ShapeType type, Rejection& why) noexcept {
  const int used = type == ShapeType::kSphere ? 1 : type == ShapeType::kBox ? 3 : 2;
  for (int i = 0; i < used; ++i) {
    const double s = m.size[i];
    const bool zero_ok = type == ShapeType::kCapsule && i == 1;
    if (!std::isfinite(s)) {
      refuse(why, Refusal::kNonFinite, "OBSTACLE %d: size[%d] not finite", m.id, i);
      return false;
    }
    if (s < 0.0 || (s == 0.0 && !zero_ok)) {
      refuse(why, Refusal::kBadSize, "OBSTACLE %d: size[%d] = %g m, expected > 0", m.id, i, s);
      return false;
    }
    if (s > kMaxObstacleSize) {
      refuse(why, Refusal::kOutOfRange, "OBSTACLE %d: size[%d] = %g m, at most %g", m.id, i, s,
             kMaxObstacleSize);
      return false;
    }
  }
  return true;
}

Shape obstacle_shape_of(const ikinqp::obstacle_t& m, ShapeType type) noexcept {
  const Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
  switch (type) {
    case ShapeType::kSphere:
      return Shape::sphere(Eigen::Vector3d::Zero(), m.size[0]);
    case ShapeType::kCapsule:
      return Shape::capsule(Eigen::Vector3d(0, 0, -m.size[1]), Eigen::Vector3d(0, 0, m.size[1]),
                            m.size[0]);
    case ShapeType::kBox:
      return Shape::box(origin, Eigen::Vector3d(m.size[0], m.size[1], m.size[2]));
    default:
      return Shape::cylinder(origin, m.size[0], m.size[1]);
  }
}

// ADD and MOVE: a pose within the workspace, a speed within bounds.
bool check_motion(const ikinqp::obstacle_t& m, ObstacleInput& out, Rejection& why) noexcept {
  if (!finite(m.position, 3) || !finite(m.orientation, 4) || !finite(m.velocity, 3)) {
    refuse(why, Refusal::kNonFinite, "OBSTACLE %d: non-finite position, orientation or velocity",
           m.id);
    return false;
  }
  if (norm3(m.position) > kWorkspaceRadius || norm3(m.velocity) > kMaxObstacleSpeed) {
    refuse(why, Refusal::kOutOfRange,
           "OBSTACLE %d: |position| %g m (at most %g), speed %g m/s "
           "(at most %g)",
           m.id, norm3(m.position), kWorkspaceRadius, norm3(m.velocity), kMaxObstacleSpeed);
    return false;
  }
  Eigen::Quaterniond q;
  if (!unit_quaternion(m.orientation, q)) {
    refuse(why, Refusal::kNonUnitQuaternion, "OBSTACLE %d: orientation is not a unit quaternion",
           m.id);
    return false;
  }
  out.pose = Eigen::Translation3d(m.position[0], m.position[1], m.position[2]) * q;
  out.velocity = Eigen::Vector3d(m.velocity[0], m.velocity[1], m.velocity[2]);
  return true;
}

}  // namespace

bool Decoder::check_state(const ikinqp::state_t& msg, StateInput& out,
                          Rejection& why) const noexcept {
  std::array<int, kMaxArms> order{};
  if (!match_arms(msg.arms, "STATE", order, why)) return false;
  for (std::size_t i = 0; i < msg.arms.size(); ++i) {
    const ikinqp::arm_state_t& a = msg.arms[i];
    const auto k = static_cast<std::size_t>(order[i]);
    if (!check_measured(a, arms_[k], why)) return false;
    for (std::size_t j = 0; j < static_cast<std::size_t>(a.dof); ++j) {
      out.q[k][j] = a.q[j];
      out.qd[k][j] = a.qd[j];
    }
  }
  for (const ikinqp::contact_t& c : msg.contacts) {
    if (!std::isfinite(c.distance) || !finite(c.position, 3)) {
      refuse(why, Refusal::kNonFinite,
             "STATE: contact %.40s|%.40s: non-finite distance or position", c.geom_a.c_str(),
             c.geom_b.c_str());
      return false;
    }
    if (std::abs(c.distance) > kMaxContactDistance || norm3(c.position) > kWorkspaceRadius) {
      refuse(why, Refusal::kOutOfRange, "STATE: contact %.40s|%.40s: distance or position",
             c.geom_a.c_str(), c.geom_b.c_str());
      return false;
    }
  }
  out.utime = msg.utime;
  out.sender = msg.sender;
  out.step = msg.step;
  out.command_cycle = msg.command_cycle;
  return true;
}

bool Decoder::check_command(const ikinqp::command_t& msg, CommandInput& out,
                            Rejection& why) const noexcept {
  std::array<int, kMaxArms> order{};
  if (!match_arms(msg.arms, "COMMAND", order, why)) return false;
  for (std::size_t i = 0; i < msg.arms.size(); ++i) {
    const ikinqp::arm_command_t& a = msg.arms[i];
    const auto k = static_cast<std::size_t>(order[i]);
    if (!check_reference(a, arms_[k], why)) return false;
    for (std::size_t j = 0; j < static_cast<std::size_t>(a.dof); ++j) {
      out.q_ref[k][j] = a.q_ref[j];
      out.qd_ref[k][j] = a.qd_ref[j];
      out.qdd_ref[k][j] = a.qdd_ref[j];
    }
  }
  out.utime = msg.utime;
  out.cycle = msg.cycle;
  out.state_step = msg.state_step;
  return true;
}

bool Decoder::check_waypoint(const ikinqp::waypoint_t& msg, WaypointInput& out,
                             Rejection& why) const noexcept {
  const auto id = static_cast<long long>(msg.id);
  const int k = arm_index(msg.arm);
  if (k < 0) {
    refuse(why, Refusal::kUnknownArm, "WAYPOINT %lld: unknown arm '%.40s'", id, msg.arm.c_str());
    return false;
  }
  if (!finite(msg.position, 3) || !finite(msg.orientation, 4) || !std::isfinite(msg.duration)) {
    refuse(why, Refusal::kNonFinite, "WAYPOINT %lld: non-finite position, orientation or duration",
           id);
    return false;
  }
  if (norm3(msg.position) > kWorkspaceRadius) {
    refuse(why, Refusal::kOutOfRange, "WAYPOINT %lld: |position| %g m, at most %g", id,
           norm3(msg.position), kWorkspaceRadius);
    return false;
  }
  Eigen::Quaterniond q;
  if (!unit_quaternion(msg.orientation, q)) {
    refuse(why, Refusal::kNonUnitQuaternion, "WAYPOINT %lld: orientation is not a unit quaternion",
           id);
    return false;
  }
  if (!(msg.duration > 0.0 && msg.duration <= kMaxWaypointDuration)) {
    refuse(why, Refusal::kBadDuration, "WAYPOINT %lld: duration %g s, expected in (0, %g]", id,
           msg.duration, kMaxWaypointDuration);
    return false;
  }
  if (msg.mode != ikinqp::waypoint_t::APPEND && msg.mode != ikinqp::waypoint_t::REPLACE) {
    refuse(why, Refusal::kUnknownEnum, "WAYPOINT %lld: unknown mode %d", id, msg.mode);
    return false;
  }
  out.arm = k;
  out.waypoint.position = Eigen::Vector3d(msg.position[0], msg.position[1], msg.position[2]);
  out.waypoint.orientation = q;
  out.waypoint.duration = msg.duration;
  out.waypoint.replace = msg.mode == ikinqp::waypoint_t::REPLACE;
  out.waypoint.id = msg.id;
  return true;
}

bool Decoder::check_obstacle(const ikinqp::obstacle_t& msg, ObstacleInput& out,
                             Rejection& why) const noexcept {
  out = ObstacleInput{};
  if (!obstacle_action(msg.action, out.action)) {
    refuse(why, Refusal::kUnknownEnum, "OBSTACLE %d: unknown action %d", msg.id, msg.action);
    return false;
  }
  if (out.action != ObstacleAction::kClear && msg.id < 0) {
    refuse(why, Refusal::kUnknownId, "OBSTACLE %d: negative id", msg.id);
    return false;
  }
  out.utime = msg.utime;
  out.id = msg.id;
  if (out.action == ObstacleAction::kAdd) {
    ShapeType type = ShapeType::kSphere;
    if (!obstacle_shape(msg.shape, type)) {
      refuse(why, Refusal::kUnknownEnum, "OBSTACLE %d: unknown shape %d", msg.id, msg.shape);
      return false;
    }
    if (!check_sizes(msg, type, why)) return false;
    out.shape = obstacle_shape_of(msg, type);
  }
  if (out.action == ObstacleAction::kAdd || out.action == ObstacleAction::kMove) {
    if (!check_motion(msg, out, why)) return false;
  }
  if (out.action == ObstacleAction::kAttach) {
    out.arm = arm_index(msg.arm);
    if (out.arm < 0) {
      refuse(why, Refusal::kUnknownArm, "OBSTACLE %d: ATTACH to unknown arm '%.40s'", msg.id,
             msg.arm.c_str());
      return false;
    }
    const std::vector<std::string>& links = arms_[static_cast<std::size_t>(out.arm)].links;
    for (std::size_t l = 0; l < links.size(); ++l) {
      if (links[l] == msg.link) out.link = static_cast<int>(l);
    }
    if (out.link < 0) {
      refuse(why, Refusal::kUnknownLink, "OBSTACLE %d: ATTACH to unknown link '%.40s' of '%s'",
             msg.id, msg.link.c_str(), msg.arm.c_str());
      return false;
    }
  }
  return true;
}

}  // namespace ikinqp::protocol
