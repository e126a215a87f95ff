#include "ikinqp_protocol/decoder.h"

#include <algorithm>
#include <exception>
#include <stdexcept>

#include "ikinqp/kinematics.h"

namespace ikinqp::protocol {
namespace {

// lcm-gen's decode after the scan; it may still throw (bad_alloc), which becomes a refusal.
template <typename Message>
bool lcm_decode(Message& msg, const void* data, int size, const char* what,
                Rejection& why) noexcept {
  try {
    if (msg.decode(data, 0, size) >= 0) return true;
    refuse(why, Refusal::kUndecodable, "%s: does not decode (%d bytes)", what, size);
  } catch (const std::exception& e) {
    refuse(why, Refusal::kUndecodable, "%s: decoding failed: %.80s", what, e.what());
  }
  return false;
}

}  // namespace

std::vector<ArmInfo> arm_infos(const config::Scenario& scenario) {
  std::vector<ArmInfo> out;
  for (const config::ArmConfig& a : scenario.arms) {
    ArmInfo info;
    info.name = a.name;
    try {
      const ArmModel model = ArmModel::from_urdf(a.urdf_xml, a.root_link, a.tip_link);
      info.dof = model.dof();
      for (int l = 0; l < model.num_links(); ++l) info.links.push_back(model.link_name(l));
      for (int j = 0; j < model.dof(); ++j) {
        info.q_min.push_back(model.q_min()[j]);
        info.q_max.push_back(model.q_max()[j]);
        info.v_max.push_back(model.velocity_limit()[j]);
      }
    } catch (const std::exception& e) {
      throw config::ConfigError(scenario.path + ": arm '" + a.name + "': " + e.what());
    }
    out.push_back(std::move(info));
  }
  return out;
}

Decoder::Decoder(std::vector<ArmInfo> arms, int obstacle_sets, int obstacle_set_capacity)
    : arms_(std::move(arms)), sets_(obstacle_sets) {
  if (obstacle_sets < 0 || obstacle_sets > kMaxObstacleSets || obstacle_set_capacity < 0 ||
      obstacle_set_capacity > kMaxObstacleSetSize) {
    throw std::invalid_argument(std::to_string(obstacle_sets) + " obstacle sets of " +
                                std::to_string(obstacle_set_capacity) + " primitives; at most " +
                                std::to_string(kMaxObstacleSets) + " of " +
                                std::to_string(kMaxObstacleSetSize));
  }
  // A set decodes into buffers of its largest size, reserved here: no decode allocates.
  const auto n = static_cast<std::size_t>(obstacle_set_capacity);
  limits_.max_set_size = obstacle_set_capacity;
  set_shapes_.resize(n);
  obstacle_.shapes.reserve(n);
  obstacle_.positions.reserve(3 * n);
  obstacle_.orientations.reserve(4 * n);
  obstacle_.sizes.reserve(3 * n);
  if (arms_.size() > static_cast<std::size_t>(kMaxArms)) {
    throw std::invalid_argument("at most " + std::to_string(kMaxArms) + " arms, got " +
                                std::to_string(arms_.size()));
  }
  limits_.arms = static_cast<int>(arms_.size());
  limits_.max_contacts = kMaxContacts;
  limits_.max_name = kMaxNameLength;
  for (const ArmInfo& a : arms_) {
    if (a.dof < 0 || a.dof > kMaxArmDof) {
      throw std::invalid_argument("arm " + a.name + ": " + std::to_string(a.dof) +
                                  " joints; at most " + std::to_string(kMaxArmDof));
    }
    limits_.max_dof = std::max(limits_.max_dof, a.dof);
  }
}

Decoder::Decoder(const config::Scenario& scenario)
    : Decoder(arm_infos(scenario), scenario.controller.obstacle_sets,
              scenario.controller.obstacle_set_capacity) {}

int Decoder::arm_index(std::string_view name) const noexcept {
  for (std::size_t i = 0; i < arms_.size(); ++i) {
    if (arms_[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

bool Decoder::decode_state(const void* data, int size, StateInput& out, Rejection& why) noexcept {
  return scan_state(data, size, limits_, why) && lcm_decode(state_, data, size, "STATE", why) &&
         check_state(state_, out, why);
}

bool Decoder::decode_command(const void* data, int size, CommandInput& out,
                             Rejection& why) noexcept {
  return scan_command(data, size, limits_, why) &&
         lcm_decode(command_, data, size, "COMMAND", why) && check_command(command_, out, why);
}

bool Decoder::decode_waypoint(const void* data, int size, WaypointInput& out,
                              Rejection& why) noexcept {
  return scan_waypoint(data, size, limits_, why) &&
         lcm_decode(waypoint_, data, size, "WAYPOINT", why) && check_waypoint(waypoint_, out, why);
}

bool Decoder::decode_obstacle(const void* data, int size, ObstacleInput& out,
                              Rejection& why) noexcept {
  return scan_obstacle(data, size, limits_, why) &&
         lcm_decode(obstacle_, data, size, "OBSTACLE", why) &&
         check_obstacle(obstacle_, out, why, set_shapes_);
}

template <typename ArmMessage>
bool Decoder::match_arms(const std::vector<ArmMessage>& arms, const char* what,
                         std::array<int, kMaxArms>& order, Rejection& why) const noexcept {
  std::array<bool, kMaxArms> seen{};
  if (arms.size() != arms_.size()) {
    refuse(why, Refusal::kArmCount, "%s: %zu arms, expected %zu", what, arms.size(), arms_.size());
    return false;
  }
  for (std::size_t i = 0; i < arms.size(); ++i) {
    const int k = arm_index(arms[i].name);
    if (k < 0) {
      refuse(why, Refusal::kUnknownArm, "%s: unknown arm '%.40s'", what, arms[i].name.c_str());
      return false;
    }
    const ArmInfo& info = arms_[static_cast<std::size_t>(k)];
    if (seen[static_cast<std::size_t>(k)]) {
      refuse(why, Refusal::kArmCount, "%s: arm '%s' twice", what, info.name.c_str());
      return false;
    }
    seen[static_cast<std::size_t>(k)] = true;
    if (arms[i].dof != info.dof) {
      refuse(why, Refusal::kWrongDof, "%s: arm '%s' has %d joints, expected %d", what,
             info.name.c_str(), arms[i].dof, info.dof);
      return false;
    }
    order[i] = k;
  }
  return true;
}

template bool Decoder::match_arms(const std::vector<ikinqp::arm_state_t>&, const char*,
                                  std::array<int, kMaxArms>&, Rejection&) const noexcept;
template bool Decoder::match_arms(const std::vector<ikinqp::arm_command_t>&, const char*,
                                  std::array<int, kMaxArms>&, Rejection&) const noexcept;

}  // namespace ikinqp::protocol
