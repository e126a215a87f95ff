#include "options.h"

#include <cmath>
#include <cstdlib>
#include <string_view>

namespace ikinqp::sim {

const char* usage() {
  return "usage: ikinqp-sim --config SCENARIO.yaml [--lockstep | --realtime] [--viewer]\n"
         "                  [--snapshot FILE.png] [--lcm-url URL] [--duration SECONDS]\n";
}

std::optional<Options> parse_options(int argc, const char* const* argv, std::string& error) {
  Options o;
  bool realtime = false;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    const auto value = [&](std::string& out) {
      if (i + 1 >= argc) {
        error = std::string(a) + " needs a value";
        return false;
      }
      out = argv[++i];
      return true;
    };
    std::string text;
    if (a == "--config") {
      if (!value(o.config)) return std::nullopt;
    } else if (a == "--lockstep") {
      o.lockstep = true;
    } else if (a == "--realtime") {
      realtime = true;
    } else if (a == "--viewer") {
      o.viewer = true;
    } else if (a == "--snapshot") {
      if (!value(o.snapshot)) return std::nullopt;
    } else if (a == "--lcm-url") {
      if (!value(o.lcm_url)) return std::nullopt;
    } else if (a == "--duration") {
      if (!value(text)) return std::nullopt;
      char* end = nullptr;
      o.duration = std::strtod(text.c_str(), &end);
      if (end == text.c_str() || *end != '\0' || !std::isfinite(o.duration) || o.duration < 0.0) {
        error = "--duration: expected seconds >= 0, got '" + text + "'";
        return std::nullopt;
      }
    } else {
      error = "unknown argument '" + std::string(a) + "'";
      return std::nullopt;
    }
  }
  if (o.config.empty()) {
    error = "--config is required";
    return std::nullopt;
  }
  if (o.lockstep && realtime) {
    error = "--lockstep and --realtime exclude each other";
    return std::nullopt;
  }
  return o;
}

}  // namespace ikinqp::sim
