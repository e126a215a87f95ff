// OBSTACLE poses carry the time they hold at (obstacle_t.utime, in the clock of STATE). A receiver
// that is already later moves an ADD/MOVE pose on by velocity x the difference, so an update that
// arrives a few cycles late neither sets a moving obstacle back nor jumps it forward when the
// delay changes. Times from another clock (more than kMaxLead apart, or in the future) are taken
// as they come.
#pragma once

#include <cstdint>

namespace ikinqp::config {

constexpr double kMaxObstacleLead = 0.1;  // [s]

// How far [s] to advance a pose stamped `pose_utime` [us] to the receiver's `now_utime` [us].
constexpr double obstacle_lead(std::int64_t pose_utime, std::int64_t now_utime) noexcept {
  // In double: any two int64 times, however far apart, give a finite difference (no overflow).
  const double lead = 1e-6 * (static_cast<double>(now_utime) - static_cast<double>(pose_utime));
  return (lead > 0.0 && lead <= kMaxObstacleLead) ? lead : 0.0;
}

}  // namespace ikinqp::config
