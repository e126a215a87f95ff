// Command line of ikinqp-sim.
#pragma once

#include <optional>
#include <string>

namespace ikinqp::sim {

struct Options {
  std::string config;     // scenario YAML
  bool lockstep = false;  // one step per COMMAND instead of the wall clock
  bool viewer = false;    // GLFW window
  std::string snapshot;   // render this PNG headless and exit; empty = no
  std::string lcm_url;    // overrides the scenario's; empty = scenario's
  double duration = 0.0;  // stop after this much sim time [s]; 0 = run until signalled
};

// Parses argv; on a usage error returns nothing and sets `error` (main prints it with usage()).
std::optional<Options> parse_options(int argc, const char* const* argv, std::string& error);
const char* usage();

}  // namespace ikinqp::sim
