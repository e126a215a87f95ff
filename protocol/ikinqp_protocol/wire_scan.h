// A walk over an LCM packet in its wire format that checks every count and string length against
// the sizes a receiver accepts, and that everything fits in the packet, before lcm-gen's decoder
// sees it: that decoder sizes arrays from the count fields first (a 36-byte packet can ask for
// gigabytes) and throws on a malformed string. Reads only; never allocates, never throws.
#pragma once

#include <cstdint>

#include "ikinqp_protocol/refusal.h"

namespace ikinqp::protocol {

// The largest message a receiver takes; set from the scenario at set-up.
struct WireLimits {
  int arms = 0;     // most arms of STATE and COMMAND (the scenario's; fewer: the check refuses)
  int max_dof = 0;  // joints of any arm
  int max_contacts = 0;
  int max_name = 0;      // bytes of a string, NUL excluded
  int max_set_size = 0;  // primitives of an OBSTACLE SET (the scenario's obstacle_set_capacity)
};

bool scan_state(const void* data, int size, const WireLimits& limits, Rejection& why) noexcept;
bool scan_command(const void* data, int size, const WireLimits& limits, Rejection& why) noexcept;
bool scan_waypoint(const void* data, int size, const WireLimits& limits, Rejection& why) noexcept;
bool scan_obstacle(const void* data, int size, const WireLimits& limits, Rejection& why) noexcept;

}  // namespace ikinqp::protocol
