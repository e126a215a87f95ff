// The path and schedule of `ikinqp-obstacles sweep`, in integer microseconds of the clock the
// sweep runs on (STATE's), so that positions, stamps and velocities agree exactly: between two
// updates of one pass, the pose moves by velocity x their time difference.
#pragma once

#include <array>
#include <cstdint>

#include "tool_options.h"

namespace ikinqp::tools {

struct SweepPoint {
  std::array<double, 3> position{};  // [m]
  std::array<double, 3> velocity{};  // [m/s]
  bool done = false;                 // past the last pass: at rest at its end
};

class SweepPlan {
 public:
  explicit SweepPlan(const Sweep& sweep);

  // The pose at `t` [us] since the sweep started (t >= 0).
  SweepPoint at(std::int64_t t) const;
  // When the update after `t` [us] is due: the next multiple of 1/rate, or sooner the next turn
  // or the end (so the velocity changes exactly where the path turns). > t while t < total().
  std::int64_t next(std::int64_t t) const;
  std::int64_t total() const { return total_; }  // [us] every pass

 private:
  Sweep sweep_;
  std::array<double, 3> direction_{};  // unit, from -> to
  std::int64_t pass_ = 0;              // [us] one pass
  std::int64_t period_ = 1;            // [us] between updates
  std::int64_t total_ = 0;             // [us]
};

}  // namespace ikinqp::tools
