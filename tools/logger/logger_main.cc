// ikinqp-logger: records an LCM network into a log file until SIGINT or SIGTERM, then writes
// what LCM had already received and exits. The log is the input of ikinqp-report and ikinqp-replay.
#include <lcm/lcm-cpp.hpp>

#include <csignal>
#include <cstdio>
#include <exception>
#include <optional>
#include <string>

#include "ikinqp_protocol/lcm_url.h"

#include "log_recorder.h"

namespace {

constexpr const char* kUsage =
    "usage: ikinqp-logger --lcm-url URL [--allow-remote] [--quiet] FILE\n"
    "  records every channel of URL into FILE (replaced) until SIGINT or SIGTERM\n";

struct Options {
  std::string url;
  bool allow_remote = false;  // a udpm URL with ttl >= 1 (ikinqp_protocol/lcm_url.h)
  bool quiet = false;         // no summary at exit
  std::string file;
};

std::optional<Options> parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--allow-remote") {
      o.allow_remote = true;
    } else if (a == "--quiet") {
      o.quiet = true;
    } else if (a == "--lcm-url" && i + 1 < argc) {
      o.url = argv[++i];
    } else if (a.starts_with("-") || !o.file.empty()) {
      return std::nullopt;
    } else {
      o.file = a;
    }
  }
  if (o.url.empty() || o.file.empty()) return std::nullopt;
  return o;
}

volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_signal(int /*signal*/) {
  g_stop = 1;
}

int record(const Options& o) {
  const std::string bad_url = ikinqp::protocol::check_lcm_url(o.url, o.allow_remote);
  if (!bad_url.empty()) {
    std::fprintf(stderr, "ikinqp-logger: %s\n", bad_url.c_str());
    return 2;
  }
  lcm::LCM lcm(o.url);
  if (!lcm.good()) {
    std::fprintf(stderr, "ikinqp-logger: cannot open LCM at %s\n", o.url.c_str());
    return 1;
  }
  ikinqp::tools::LogRecorder recorder(lcm, o.file);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  constexpr int kFlushMs = 100;  // a reader of the live file lags at most this much
  while (g_stop == 0) {
    if (lcm.handleTimeout(kFlushMs) < 0) break;
    recorder.flush();
  }
  while (lcm.handleTimeout(0) > 0) {
  }  // what was received before the signal
  recorder.flush();
  if (!o.quiet) {
    std::fprintf(stderr, "ikinqp-logger: %lld messages to %s\n",
                 static_cast<long long>(recorder.events()), o.file.c_str());
  }
  if (recorder.write_failures() > 0) {
    std::fprintf(stderr, "ikinqp-logger: %lld messages could not be written to %s\n",
                 static_cast<long long>(recorder.write_failures()), o.file.c_str());
    return 1;
  }
  return g_stop != 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  const std::optional<Options> o = parse(argc, argv);
  if (!o) {
    std::fputs(kUsage, stderr);
    return 2;
  }
  try {
    return record(*o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ikinqp-logger: %s\n", e.what());
    return 1;
  }
}
