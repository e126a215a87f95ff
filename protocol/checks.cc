// The rules of rules.h applied to decoded messages (Decoder::check_*).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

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

// What a refusal names: "OBSTACLE 3", or "OBSTACLE SET 0 primitive 12" (formatted on refusal
// only, so a set's checks cost no formatting).
struct Subject {
  int id = 0;
  int element = -1;  // primitive of a SET; -1: a single obstacle
};
std::array<char, 64> name_of(const Subject& s) noexcept {
  std::array<char, 64> out{};
  if (s.element < 0) {
    std::snprintf(out.data(), out.size(), "OBSTACLE %d", s.id);
  } else {
    std::snprintf(out.data(), out.size(), "OBSTACLE SET %d primitive %d", s.id, s.element);
  }
  return out;
}

// Sizes a shape uses: sphere r; capsule r, half length (>= 0: 0 is a sphere); cylinder r, half
// length; box half extents. Each finite, within (0, kMaxObstacleSize].
bool check_sizes(const double size[3], ShapeType type, const Subject& who,
                 Rejection& why) noexcept {
  const int used = type == ShapeType::kSphere ? 1 : type == ShapeType::kBox ? 3 : 2;
  for (int i = 0; i < used; ++i) {
    const double s = size[i];
    const bool zero_ok = type == ShapeType::kCapsule && i == 1;
    if (!std::isfinite(s)) {
      refuse(why, Refusal::kNonFinite, "%s: size[%d] not finite", name_of(who).data(), i);
      return false;
    }
    if (s < 0.0 || (s == 0.0 && !zero_ok)) {
      refuse(why, Refusal::kBadSize, "%s: size[%d] = %g m, expected > 0", name_of(who).data(), i,
             s);
      return false;
    }
    if (s > kMaxObstacleSize) {
      refuse(why, Refusal::kOutOfRange, "%s: size[%d] = %g m, at most %g", name_of(who).data(), i,
             s, kMaxObstacleSize);
      return false;
    }
  }
  return true;
}

// A shape of a checked type and size, placed at `pose` (identity: in its own frame).
Shape obstacle_shape_of(const double size[3], ShapeType type,
                        const Eigen::Isometry3d& pose) noexcept {
  Shape out;
  switch (type) {
    case ShapeType::kSphere:
      out = Shape::sphere(Eigen::Vector3d::Zero(), size[0]);
      break;
    case ShapeType::kCapsule:
      out =
          Shape::capsule(Eigen::Vector3d(0, 0, -size[1]), Eigen::Vector3d(0, 0, size[1]), size[0]);
      break;
    case ShapeType::kBox:
      out = Shape::box(Eigen::Isometry3d::Identity(), Eigen::Vector3d(size[0], size[1], size[2]));
      break;
    default:
      out = Shape::cylinder(Eigen::Isometry3d::Identity(), size[0], size[1]);
  }
  out.pose = pose * out.pose;
  return out;
}

// The shape code and its sizes.
bool check_shape(std::int8_t code, const double size[3], const Subject& who, ShapeType& type,
                 Rejection& why) noexcept {
  if (!obstacle_shape(code, type)) {
    refuse(why, Refusal::kUnknownEnum, "%s: unknown shape %d", name_of(who).data(), code);
    return false;
  }
  return check_sizes(size, type, who, why);
}

// A pose within the workspace, a unit quaternion (normalised into `out`).
bool check_pose(const double position[3], const double orientation[4], const Subject& who,
                Eigen::Isometry3d& out, Rejection& why) noexcept {
  if (!finite(position, 3) || !finite(orientation, 4)) {
    refuse(why, Refusal::kNonFinite, "%s: non-finite position or orientation", name_of(who).data());
    return false;
  }
  if (norm3(position) > kWorkspaceRadius) {
    refuse(why, Refusal::kOutOfRange, "%s: |position| %g m, at most %g", name_of(who).data(),
           norm3(position), kWorkspaceRadius);
    return false;
  }
  Eigen::Quaterniond q;
  if (!unit_quaternion(orientation, q)) {
    refuse(why, Refusal::kNonUnitQuaternion, "%s: orientation is not a unit quaternion",
           name_of(who).data());
    return false;
  }
  out = Eigen::Translation3d(position[0], position[1], position[2]) * q;
  return true;
}

// A speed within bounds.
bool check_velocity(const double velocity[3], const Subject& who, Eigen::Vector3d& out,
                    Rejection& why) noexcept {
  if (!finite(velocity, 3)) {
    refuse(why, Refusal::kNonFinite, "%s: non-finite velocity", name_of(who).data());
    return false;
  }
  if (norm3(velocity) > kMaxObstacleSpeed) {
    refuse(why, Refusal::kOutOfRange, "%s: speed %g m/s, at most %g", name_of(who).data(),
           norm3(velocity), kMaxObstacleSpeed);
    return false;
  }
  out = Eigen::Vector3d(velocity[0], velocity[1], velocity[2]);
  return true;
}

// SET: the set index, the count (the scan checked the array lengths against it), and every
// primitive by the single obstacles' rules, into `shapes` (world frame). Writes only `shapes`
// before it accepts, so a refused set leaves the receiver's sets as they were.
bool check_set(const ikinqp::obstacle_t& m, int sets, std::span<Shape> shapes, ObstacleInput& out,
               Rejection& why) noexcept {
  if (m.id >= sets) {
    refuse(why, Refusal::kUnknownId, "OBSTACLE SET %d: the scenario has %d obstacle sets", m.id,
           sets);
    return false;
  }
  // The counts, not the vectors' sizes: lcm-gen leaves an array as it was when its count is 0.
  // The scan checked them on the wire; a message built in memory (a tool's) is checked here.
  const auto n = static_cast<std::size_t>(std::max(0, m.num_primitives));
  const auto holds = [](const auto& v, std::int32_t count, std::size_t want) {
    return count >= 0 && static_cast<std::size_t>(count) == want && v.size() >= want;
  };
  if (n > shapes.size() || !holds(m.shapes, m.num_primitives, n) ||
      !holds(m.positions, m.num_position_values, 3 * n) ||
      !holds(m.orientations, m.num_orientation_values, 4 * n) ||
      !holds(m.sizes, m.num_size_values, 3 * n)) {
    refuse(why, Refusal::kTooLarge, "OBSTACLE SET %d: %d primitives, at most %zu", m.id,
           m.num_primitives, shapes.size());
    return false;
  }
  if (!check_velocity(m.velocity, Subject{m.id, 0}, out.velocity, why)) return false;
  for (std::size_t i = 0; i < n; ++i) {
    const Subject who{m.id, static_cast<int>(i)};
    ShapeType type = ShapeType::kSphere;
    Eigen::Isometry3d pose;
    if (!check_shape(m.shapes[i], &m.sizes[3 * i], who, type, why) ||
        !check_pose(&m.positions[3 * i], &m.orientations[4 * i], who, pose, why)) {
      return false;
    }
    shapes[i] = obstacle_shape_of(&m.sizes[3 * i], type, pose);
  }
  out.set_size = static_cast<int>(n);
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

bool Decoder::check_obstacle(const ikinqp::obstacle_t& msg, ObstacleInput& out, Rejection& why,
                             std::span<Shape> set_shapes) const noexcept {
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
  if (out.action == ObstacleAction::kSet) return check_set(msg, sets_, set_shapes, out, why);
  if (msg.num_primitives != 0) {
    refuse(why, Refusal::kTooLarge, "OBSTACLE %d: %d primitives with an action other than SET",
           msg.id, msg.num_primitives);
    return false;
  }
  const Subject who{msg.id};
  if (out.action == ObstacleAction::kAdd) {
    ShapeType type = ShapeType::kSphere;
    if (!check_shape(msg.shape, msg.size, who, type, why)) return false;
    out.shape = obstacle_shape_of(msg.size, type, Eigen::Isometry3d::Identity());
  }
  if (out.action == ObstacleAction::kAdd || out.action == ObstacleAction::kMove) {
    if (!check_pose(msg.position, msg.orientation, who, out.pose, why) ||
        !check_velocity(msg.velocity, who, out.velocity, why)) {
      return false;
    }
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
