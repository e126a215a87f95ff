// Command line of ikinqp-daemon.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace ikinqp::daemon {

struct Options {
  std::string config;       // scenario YAML
  bool lockstep = false;    // one cycle per STATE (also set by the scenario's daemon.lockstep)
  std::string lcm_url;      // overrides the scenario's; empty = scenario's
  std::int64_t cycles = 0;  // stop after this many control cycles; 0 = until signalled
  std::string dump_qp;      // append every QP to this file; empty = the scenario's setting
  bool paper_mode = false;  // finite-difference gradients, no broad phase, cold starts
};

// Parses argv; on a usage error returns nothing and sets `error`. --help sets error to "".
std::optional<Options> parse_options(int argc, const char* const* argv, std::string& error);
const char* usage() noexcept;

}  // namespace ikinqp::daemon
