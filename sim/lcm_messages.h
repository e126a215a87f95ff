// Between LCM messages and the simulator's own types; no transport here, so tests need no LCM.
#pragma once

#include <ikinqp/command_t.hpp>
#include <ikinqp/obstacle_t.hpp>
#include <ikinqp/state_t.hpp>
#include <string>

#include "simulator.h"

namespace ikinqp::sim {

// utime is sim time [us].
ikinqp::state_t to_message(const SimState& state);

// Arms are matched by name; returns why the message was refused, empty when `out` is filled.
std::string from_message(const ikinqp::command_t& msg, const std::vector<ArmLayout>& arms,
                         Command& out);

// Applies an OBSTACLE message to the pool; returns why it was refused, empty when applied.
// `now` is the sim time [s]: an ADD/MOVE pose stamped a little earlier (utime) is moved on by its
// velocity to now (ikinqp_common/obstacle_time.h).
std::string apply_obstacle(const ikinqp::obstacle_t& msg, ObstaclePool& pool, double now = 0.0);

}  // namespace ikinqp::sim
