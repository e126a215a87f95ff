// The only code that turns LCM messages into the core's typed inputs: each packet is first
// scanned against the scenario's sizes (wire_scan.h), then decoded by lcm-gen's code into message
// objects kept here (reused, so after the first messages nothing allocates), then checked by the
// rules of rules.h. Nothing here throws out of a decode or a check.
#pragma once

#include <ikinqp/command_t.hpp>
#include <ikinqp/obstacle_t.hpp>
#include <ikinqp/state_t.hpp>
#include <ikinqp/waypoint_t.hpp>
#include <span>
#include <string_view>
#include <vector>

#include "ikinqp_common/scenario.h"
#include "ikinqp_protocol/inputs.h"
#include "ikinqp_protocol/refusal.h"
#include "ikinqp_protocol/wire_scan.h"

namespace ikinqp::protocol {

// One ArmInfo per scenario arm, from its URDF chain. Throws config::ConfigError naming the arm
// when the chain does not build or has more joints than kMaxArmDof.
std::vector<ArmInfo> arm_infos(const config::Scenario& scenario);

class Decoder {
 public:
  // Throws std::invalid_argument when there are more arms or joints than the fixed structs hold,
  // or more obstacle sets or primitives per set than limits.h allows. `obstacle_sets` x
  // `obstacle_set_capacity`: the scenario's (controller.obstacle_sets, obstacle_set_capacity).
  explicit Decoder(std::vector<ArmInfo> arms, int obstacle_sets = 0, int obstacle_set_capacity = 0);
  // The scenario's arms (arm_infos()) and obstacle sets; throws as both do.
  explicit Decoder(const config::Scenario& scenario);

  const std::vector<ArmInfo>& arms() const noexcept { return arms_; }
  const WireLimits& limits() const noexcept { return limits_; }
  int arm_index(std::string_view name) const noexcept;  // -1 when unknown

  // Each returns true and fills `out`, or false and says why in `why`.
  bool decode_state(const void* data, int size, StateInput& out, Rejection& why) noexcept;
  bool decode_command(const void* data, int size, CommandInput& out, Rejection& why) noexcept;
  bool decode_waypoint(const void* data, int size, WaypointInput& out, Rejection& why) noexcept;
  // A SET's primitives go to set_shapes() (out.set_size of them).
  bool decode_obstacle(const void* data, int size, ObstacleInput& out, Rejection& why) noexcept;
  // The primitives of the last SET decoded (world frame [m]; valid until the next decode).
  std::span<const Shape> set_shapes(int n) const noexcept {
    return {set_shapes_.data(), static_cast<std::size_t>(n)};
  }
  int obstacle_sets() const noexcept { return sets_; }

  // The checks of decoded messages (the tools also check what they send).
  bool check_state(const ikinqp::state_t& msg, StateInput& out, Rejection& why) const noexcept;
  bool check_command(const ikinqp::command_t& msg, CommandInput& out,
                     Rejection& why) const noexcept;
  bool check_waypoint(const ikinqp::waypoint_t& msg, WaypointInput& out,
                      Rejection& why) const noexcept;
  // A SET's primitives go to `set_shapes` (refused when they do not fit in it).
  bool check_obstacle(const ikinqp::obstacle_t& msg, ObstacleInput& out, Rejection& why,
                      std::span<Shape> set_shapes = {}) const noexcept;

 private:
  // Arms of a STATE or COMMAND: each scenario arm exactly once, with its joint count; fills
  // `order` with the scenario index of each message arm.
  template <typename ArmMessage>
  bool match_arms(const std::vector<ArmMessage>& arms, const char* what,
                  std::array<int, kMaxArms>& order, Rejection& why) const noexcept;

  std::vector<ArmInfo> arms_;
  WireLimits limits_;
  ikinqp::state_t state_;
  ikinqp::command_t command_;
  ikinqp::waypoint_t waypoint_;
  ikinqp::obstacle_t obstacle_;
  int sets_ = 0;
  std::vector<Shape> set_shapes_;  // obstacle_set_capacity, the last SET's first
};

}  // namespace ikinqp::protocol
