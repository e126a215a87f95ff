#include "sweep_plan.h"

#include <algorithm>
#include <cmath>

namespace ikinqp::tools {

SweepPlan::SweepPlan(const Sweep& sweep) : sweep_(sweep) {
  double length = 0.0;  // [m]
  for (std::size_t k = 0; k < 3; ++k) {
    direction_[k] = sweep.to[k] - sweep.from[k];
    length += direction_[k] * direction_[k];
  }
  length = std::sqrt(length);
  if (length > 0.0) {
    for (double& d : direction_) d /= length;
  }
  pass_ = std::llround(1e6 * length / sweep.speed);
  period_ = std::max<std::int64_t>(1, std::llround(1e6 / sweep.rate));
  total_ = pass_ * sweep.passes;
}

SweepPoint SweepPlan::at(std::int64_t t) const {
  SweepPoint p;
  if (t >= total_) {
    p.done = true;
    p.position = sweep_.passes % 2 == 1 ? sweep_.to : sweep_.from;
    return p;
  }
  const std::int64_t pass = t / pass_;
  const bool forward = pass % 2 == 0;
  // Along the pass at its speed, from its start: exactly velocity x time within a pass.
  const double along = sweep_.speed * 1e-6 * static_cast<double>(t - pass * pass_);  // [m]
  const std::array<double, 3>& start = forward ? sweep_.from : sweep_.to;
  const double sign = forward ? 1.0 : -1.0;
  for (std::size_t k = 0; k < 3; ++k) {
    p.position[k] = start[k] + sign * along * direction_[k];
    p.velocity[k] = sign * sweep_.speed * direction_[k];
  }
  return p;
}

std::int64_t SweepPlan::next(std::int64_t t) const {
  std::int64_t due = (t / period_ + 1) * period_;
  if (pass_ > 0) due = std::min(due, (t / pass_ + 1) * pass_);
  return std::min(due, total_);
}

}  // namespace ikinqp::tools
