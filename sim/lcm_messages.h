// Between the protocol's typed inputs and the simulator's own types, and the simulator's state to
// STATE; no transport here, so tests need no LCM. Decoding and checking is the protocol's
// (ikinqp_protocol/decoder.h), the same code the daemon runs.
#pragma once

#include <ikinqp/state_t.hpp>
#include <span>
#include <string>
#include <vector>

#include "ikinqp_protocol/inputs.h"
#include "ikinqp_protocol/refusal.h"
#include "simulator.h"

namespace ikinqp::sim {

// utime is sim time [us]; `sender` names this run of the sim (state_t.sender); `refusals` are
// the inputs the sim refused, by code.
ikinqp::state_t to_message(const SimState& state, std::int64_t sender = 1,
                           const protocol::RefusalCounts& refusals = {});

// A checked COMMAND (every arm, scenario order) as the simulator's command.
Command to_command(const protocol::CommandInput& in, const std::vector<ArmLayout>& arms);

// Applies a checked OBSTACLE to the pool; returns why the pool refused it (full, unknown id,
// attached), empty when applied. `arms` gives the link names of ATTACH. `now` is the sim time
// [s]: an ADD/MOVE pose stamped a little earlier (utime) is moved on by its velocity to now
// (ikinqp_common/obstacle_time.h), as the daemon does. `set_shapes`: a SET's primitives (world
// frame, in.set_size of them; Decoder::set_shapes()).
std::string apply_obstacle(const protocol::ObstacleInput& in,
                           const std::vector<protocol::ArmInfo>& arms, ObstaclePool& pool,
                           double now = 0.0, std::span<const Shape> set_shapes = {});

}  // namespace ikinqp::sim
