#include "messages.h"

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <stdexcept>

namespace ikinqp::daemon {

void set_reason(Rejection& out, const char* format, ...) noexcept {
  va_list args;
  va_start(args, format);
  std::vsnprintf(out.text.data(), out.text.size(), format, args);
  va_end(args);
}

namespace {

bool finite(const double* values, std::size_t n) noexcept {
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(values[i])) return false;
  }
  return true;
}

bool unit_quaternion(const double q[4]) noexcept {
  const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  return std::abs(norm - 1.0) <= kUnitTolerance;
}

// LCM decode: < 0 for a wrong fingerprint or a packet shorter than the message says.
template <typename Message>
bool decode(Message& msg, const void* data, int size, const char* what, Rejection& why) {
  if (data == nullptr || size <= 0 || msg.decode(data, 0, size) < 0) {
    set_reason(why, "%s: does not decode (wrong fingerprint or truncated, %d bytes)", what, size);
    return false;
  }
  return true;
}

}  // namespace

Decoder::Decoder(std::vector<ArmInfo> arms) : arms_(std::move(arms)) {
  if (arms_.size() > static_cast<std::size_t>(kMaxArms)) {
    throw std::invalid_argument("the daemon handles at most " + std::to_string(kMaxArms) +
                                " arms, the scenario has " + std::to_string(arms_.size()));
  }
  for (const ArmInfo& a : arms_) {
    if (a.dof < 0 || a.dof > kMaxArmDof) {
      throw std::invalid_argument("arm " + a.name + ": " + std::to_string(a.dof) +
                                  " joints; the daemon handles at most " +
                                  std::to_string(kMaxArmDof));
    }
  }
}

int Decoder::arm_index(std::string_view name) const noexcept {
  for (std::size_t i = 0; i < arms_.size(); ++i) {
    if (arms_[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

bool Decoder::decode_state(const void* data, int size, StateInput& out, Rejection& why) {
  return decode(state_, data, size, "STATE", why) && check_state(state_, out, why);
}

bool Decoder::decode_waypoint(const void* data, int size, WaypointInput& out, Rejection& why) {
  return decode(waypoint_, data, size, "WAYPOINT", why) && check_waypoint(waypoint_, out, why);
}

bool Decoder::decode_obstacle(const void* data, int size, ObstacleInput& out, Rejection& why) {
  return decode(obstacle_, data, size, "OBSTACLE", why) && check_obstacle(obstacle_, out, why);
}

bool Decoder::check_state(const ikinqp::state_t& msg, StateInput& out,
                          Rejection& why) const noexcept {
  std::array<bool, kMaxArms> seen{};
  for (const ikinqp::arm_state_t& a : msg.arms) {
    const int k = arm_index(a.name);
    if (k < 0) {
      set_reason(why, "STATE: unknown arm '%.40s'", a.name.c_str());
      return false;
    }
    const ArmInfo& info = arms_[static_cast<std::size_t>(k)];
    if (seen[static_cast<std::size_t>(k)]) {
      set_reason(why, "STATE: arm '%s' twice", info.name.c_str());
      return false;
    }
    seen[static_cast<std::size_t>(k)] = true;
    if (a.dof != info.dof) {
      set_reason(why, "STATE: arm '%s' has %d joints, expected %d", info.name.c_str(), a.dof,
                 info.dof);
      return false;
    }
    const auto n = static_cast<std::size_t>(a.dof);
    if (!finite(a.q.data(), n) || !finite(a.qd.data(), n)) {
      set_reason(why, "STATE: arm '%s': non-finite q or qd", info.name.c_str());
      return false;
    }
    for (std::size_t j = 0; j < n; ++j) {
      out.q[static_cast<std::size_t>(k)][j] = a.q[j];
      out.qd[static_cast<std::size_t>(k)][j] = a.qd[j];
    }
  }
  for (std::size_t k = 0; k < arms_.size(); ++k) {
    if (!seen[k]) {
      set_reason(why, "STATE: arm '%s' missing", arms_[k].name.c_str());
      return false;
    }
  }
  out.utime = msg.utime;
  out.step = msg.step;
  out.command_cycle = msg.command_cycle;
  return true;
}

bool Decoder::check_waypoint(const ikinqp::waypoint_t& msg, WaypointInput& out,
                             Rejection& why) const noexcept {
  const int k = arm_index(msg.arm);
  if (k < 0) {
    set_reason(why, "WAYPOINT %lld: unknown arm '%.40s'", static_cast<long long>(msg.id),
               msg.arm.c_str());
    return false;
  }
  if (!finite(msg.position, 3) || !finite(msg.orientation, 4) || !std::isfinite(msg.duration)) {
    set_reason(why, "WAYPOINT %lld: non-finite position, orientation or duration",
               static_cast<long long>(msg.id));
    return false;
  }
  if (!unit_quaternion(msg.orientation)) {
    set_reason(why, "WAYPOINT %lld: orientation is not a unit quaternion",
               static_cast<long long>(msg.id));
    return false;
  }
  if (msg.duration <= 0.0) {
    set_reason(why, "WAYPOINT %lld: duration %g s, expected > 0", static_cast<long long>(msg.id),
               msg.duration);
    return false;
  }
  if (msg.mode != ikinqp::waypoint_t::APPEND && msg.mode != ikinqp::waypoint_t::REPLACE) {
    set_reason(why, "WAYPOINT %lld: unknown mode %d", static_cast<long long>(msg.id), msg.mode);
    return false;
  }
  out.arm = k;
  out.id = msg.id;
  for (int i = 0; i < 3; ++i) out.position[static_cast<std::size_t>(i)] = msg.position[i];
  for (int i = 0; i < 4; ++i) out.orientation[static_cast<std::size_t>(i)] = msg.orientation[i];
  out.duration = msg.duration;
  out.replace = msg.mode == ikinqp::waypoint_t::REPLACE;
  return true;
}

bool Decoder::check_obstacle(const ikinqp::obstacle_t& msg, ObstacleInput& out,
                             Rejection& why) const noexcept {
  using O = ikinqp::obstacle_t;
  const int8_t action = msg.action;
  if (action < O::ADD || action > O::CLEAR) {
    set_reason(why, "OBSTACLE %d: unknown action %d", msg.id, action);
    return false;
  }
  if (action != O::CLEAR && msg.id < 0) {
    set_reason(why, "OBSTACLE %d: negative id", msg.id);
    return false;
  }
  out = ObstacleInput{};
  out.utime = msg.utime;
  out.id = msg.id;
  out.action = action;
  out.shape = msg.shape;
  if (action == O::ADD || action == O::MOVE) {
    if (!finite(msg.position, 3) || !finite(msg.orientation, 4) || !finite(msg.velocity, 3)) {
      set_reason(why, "OBSTACLE %d: non-finite position, orientation or velocity", msg.id);
      return false;
    }
    if (!unit_quaternion(msg.orientation)) {
      set_reason(why, "OBSTACLE %d: orientation is not a unit quaternion", msg.id);
      return false;
    }
  }
  if (action == O::ADD) {
    int sizes = 0;  // entries of size[] the shape uses
    switch (msg.shape) {
      case O::SPHERE:
        sizes = 1;
        break;
      case O::CAPSULE:
      case O::CYLINDER:
        sizes = 2;
        break;
      case O::BOX:
        sizes = 3;
        break;
      default:
        set_reason(why, "OBSTACLE %d: unknown shape %d", msg.id, msg.shape);
        return false;
    }
    for (int i = 0; i < sizes; ++i) {
      // A capsule may have zero half length (a sphere); every other size must be positive.
      const bool zero_ok = msg.shape == O::CAPSULE && i == 1;
      if (!std::isfinite(msg.size[i]) || msg.size[i] < 0.0 || (!zero_ok && msg.size[i] == 0.0)) {
        set_reason(why, "OBSTACLE %d: size[%d] = %g m, expected > 0", msg.id, i, msg.size[i]);
        return false;
      }
    }
  }
  if (action == O::ATTACH) {
    const int k = arm_index(msg.arm);
    if (k < 0) {
      set_reason(why, "OBSTACLE %d: ATTACH to unknown arm '%.40s'", msg.id, msg.arm.c_str());
      return false;
    }
    const std::vector<std::string>& links = arms_[static_cast<std::size_t>(k)].links;
    for (std::size_t l = 0; l < links.size(); ++l) {
      if (links[l] == msg.link) out.link = static_cast<int>(l);
    }
    if (out.link < 0) {
      set_reason(why, "OBSTACLE %d: ATTACH to unknown link '%.40s' of arm '%s'", msg.id,
                 msg.link.c_str(), msg.arm.c_str());
      return false;
    }
    out.arm = k;
  }
  for (int i = 0; i < 3; ++i) {
    out.position[static_cast<std::size_t>(i)] = msg.position[i];
    out.velocity[static_cast<std::size_t>(i)] = msg.velocity[i];
    out.size[static_cast<std::size_t>(i)] = msg.size[i];
  }
  for (int i = 0; i < 4; ++i) out.orientation[static_cast<std::size_t>(i)] = msg.orientation[i];
  return true;
}

}  // namespace ikinqp::daemon
