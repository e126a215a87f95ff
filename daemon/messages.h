// Decoding and validation of the daemon's inputs (STATE, WAYPOINT, OBSTACLE) into plain
// fixed-size structs that can cross threads through SpscRing. Runs on the receive thread: the
// LCM message objects are reused, so after the first messages decoding does not allocate either.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <ikinqp/obstacle_t.hpp>
#include <ikinqp/state_t.hpp>
#include <ikinqp/waypoint_t.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace ikinqp::daemon {

inline constexpr int kMaxArms = 8;
inline constexpr int kMaxArmDof = 16;
inline constexpr std::size_t kReasonSize = 160;  // bytes of a rejection text, NUL included

// What the daemon knows about each arm, in the controller's arm order.
struct ArmInfo {
  std::string name;
  int dof = 0;
  std::vector<std::string> links;  // link names of the arm model (ATTACH targets)
};

struct StateInput {
  std::int64_t utime = 0;  // sender's time of the measurement [us]
  std::int64_t step = 0;   // sim physics step
  std::int64_t command_cycle = -1;
  std::int64_t received_ns = 0;                               // CLOCK_MONOTONIC at reception [ns]
  std::array<std::array<double, kMaxArmDof>, kMaxArms> q{};   // [rad], controller arm order
  std::array<std::array<double, kMaxArmDof>, kMaxArms> qd{};  // [rad/s]
};

struct WaypointInput {
  int arm = -1;
  std::int64_t id = 0;
  std::array<double, 3> position{};     // world [m]
  std::array<double, 4> orientation{};  // world, unit (w, x, y, z)
  double duration = 0.0;                // [s], > 0
  bool replace = false;
};

struct ObstacleInput {
  std::int64_t utime = 0;  // the time the pose holds at, STATE clock [us]
  std::int32_t id = 0;
  std::int8_t action = 0;               // obstacle_t::ADD ..
  std::int8_t shape = 0;                // obstacle_t::SPHERE ..
  std::array<double, 3> position{};     // world [m]
  std::array<double, 4> orientation{};  // world, unit (w, x, y, z)
  std::array<double, 3> velocity{};     // world [m/s]
  std::array<double, 3> size{};         // see obstacle_t [m]
  int arm = -1;                         // ATTACH: arm index
  int link = -1;                        // ATTACH: index into ArmInfo::links
};

struct Rejection {
  std::array<char, kReasonSize> text{};  // NUL-terminated, truncated to fit
  std::string_view view() const noexcept { return text.data(); }
};

// printf-style into a Rejection (truncating); never allocates.
void set_reason(Rejection& out, const char* format, ...) noexcept
    __attribute__((format(printf, 2, 3)));

// Quaternion norm tolerance, as the core's waypoint check: | |q| - 1 | <= 1e-3.
inline constexpr double kUnitTolerance = 1e-3;

class Decoder {
 public:
  // Throws std::invalid_argument when there are more arms or joints than the fixed structs hold.
  explicit Decoder(std::vector<ArmInfo> arms);

  const std::vector<ArmInfo>& arms() const noexcept { return arms_; }
  int arm_index(std::string_view name) const noexcept;  // -1 when unknown

  // Each returns true and fills `out`, or returns false and says why in `why`. A packet that does
  // not decode (wrong fingerprint, truncated, trailing garbage is accepted as LCM does) is refused.
  bool decode_state(const void* data, int size, StateInput& out, Rejection& why);
  bool decode_waypoint(const void* data, int size, WaypointInput& out, Rejection& why);
  bool decode_obstacle(const void* data, int size, ObstacleInput& out, Rejection& why);

  // Validation of decoded messages (also used by the tools before sending).
  bool check_state(const ikinqp::state_t& msg, StateInput& out, Rejection& why) const noexcept;
  bool check_waypoint(const ikinqp::waypoint_t& msg, WaypointInput& out,
                      Rejection& why) const noexcept;
  bool check_obstacle(const ikinqp::obstacle_t& msg, ObstacleInput& out,
                      Rejection& why) const noexcept;

 private:
  std::vector<ArmInfo> arms_;
  ikinqp::state_t state_;
  ikinqp::waypoint_t waypoint_;
  ikinqp::obstacle_t obstacle_;
};

}  // namespace ikinqp::daemon
