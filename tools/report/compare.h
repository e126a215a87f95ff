// ikinqp-report --compare: two logs of the same scenario (a run and its replay or what-if) cycle
// by cycle. No network, no plotting.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "report.h"

namespace ikinqp::report {

struct Comparison {
  std::int64_t common_cycles = 0;     // COMMAND cycles in both logs
  std::int64_t differing_cycles = 0;  // of them with any q_ref, qd_ref or qdd_ref bit different
  std::int64_t first_diff = -1;       // first such cycle; -1: none
  double max_q_diff = 0.0;            // largest |q_ref(A) - q_ref(B)| [rad]
  std::int64_t max_cycle = -1;
  std::string max_arm;
  int max_joint = -1;
  Summary a, b;
};

Comparison compare(const Log& a, const Log& b);
std::string describe(const Comparison& c, const std::string& name_a, const std::string& name_b);
// compare.csv: per common cycle, time from A's first COMMAND and the largest |q_ref| difference.
// Returns the path. Throws std::runtime_error when it cannot be written.
std::string write_compare_csv(const Log& a, const Log& b, const std::string& dir);

}  // namespace ikinqp::report
