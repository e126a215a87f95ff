// Solver settings for tests: they run on loaded machines, so only the time-cap tests use a real
// time cap.
#pragma once

#include "ikinqp/qp_solver.h"

namespace ikinqp::testing {

inline QpSettings untimed(bool warm_start = true) {
  QpSettings settings;
  settings.max_time = 10.0;
  settings.warm_start = warm_start;
  return settings;
}

}  // namespace ikinqp::testing
