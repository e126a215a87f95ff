#include "options.h"

#include <charconv>
#include <string_view>

namespace ikinqp::daemon {

const char* usage() noexcept {
  return "usage: ikinqp-daemon --config SCENARIO.yaml [--lockstep] [--lcm-url URL] [--cycles N]\n"
         "                     [--dump-qp FILE] [--paper-mode]\n"
         "  --config FILE   scenario (arms, environment, controller, rate, LCM, daemon settings)\n"
         "  --lockstep      one cycle per received STATE instead of the clock\n"
         "  --lcm-url URL   instead of the scenario's lcm.url (udpm needs ttl=0)\n"
         "  --cycles N      stop after N control cycles (default: until SIGINT/SIGTERM)\n"
         "  --dump-qp FILE  append every cycle's QP to FILE (debug: allocates)\n"
         "  --paper-mode    the paper's configuration: finite differences, no broad phase,\n"
         "                  cold starts\n";
}

std::optional<Options> parse_options(int argc, const char* const* argv, std::string& error) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    // Options taking a value read it from the next argument.
    auto value = [&](std::string& out) {
      if (i + 1 >= argc) {
        error = std::string(a) + ": missing value";
        return false;
      }
      out = argv[++i];
      return true;
    };
    if (a == "--help" || a == "-h") {
      error.clear();
      return std::nullopt;
    } else if (a == "--config") {
      if (!value(o.config)) return std::nullopt;
    } else if (a == "--lockstep") {
      o.lockstep = true;
    } else if (a == "--lcm-url") {
      if (!value(o.lcm_url)) return std::nullopt;
    } else if (a == "--cycles") {
      std::string text;
      if (!value(text)) return std::nullopt;
      const char* end = text.data() + text.size();
      const auto [ptr, ec] = std::from_chars(text.data(), end, o.cycles);
      if (ec != std::errc() || ptr != end || o.cycles < 0) {
        error = "--cycles: expected a non-negative integer, got '" + text + "'";
        return std::nullopt;
      }
    } else if (a == "--dump-qp") {
      if (!value(o.dump_qp)) return std::nullopt;
    } else if (a == "--paper-mode") {
      o.paper_mode = true;
    } else {
      error = "unknown argument '" + std::string(a) + "'";
      return std::nullopt;
    }
  }
  if (o.config.empty()) {
    error = "--config is required";
    return std::nullopt;
  }
  return o;
}

}  // namespace ikinqp::daemon
