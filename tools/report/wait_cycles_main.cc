// ikinqp-wait-cycles: the demo's driver. Waits for the daemon's first OK STATUS, runs COMMAND
// (e.g. ikinqp-waypoints --append-all), then waits until the daemon has run N more cycles.
// Lockstep runs faster than real time, so cycles, not seconds, say when the motion is done.
#include <lcm/lcm-cpp.hpp>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <ikinqp/status_t.hpp>
#include <optional>
#include <string>
#include <vector>

#include "ikinqp_protocol/lcm_url.h"

#include "run_command.h"

namespace {

using Clock = std::chrono::steady_clock;

constexpr const char* kUsage =
    "usage: ikinqp-wait-cycles --lcm-url URL [--allow-remote] --cycles N [--timeout SECONDS]\n"
    "                          [--status-channel CHAN] -- COMMAND [ARGS...]\n";

struct Options {
  std::string url;
  bool allow_remote = false;  // a udpm URL with ttl >= 1 (ikinqp_protocol/lcm_url.h)
  std::string channel = "IKINQP_STATUS";
  long long cycles = 0;
  double timeout = 300.0;  // [s] wall clock, overall
  std::vector<std::string> command;
};

std::optional<Options> parse(int argc, char** argv) {
  Options o;
  int i = 1;
  for (; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--") break;
    if (a == "--allow-remote") {
      o.allow_remote = true;
      continue;
    }
    if (i + 1 >= argc) return std::nullopt;
    if (a == "--lcm-url") {
      o.url = argv[++i];
    } else if (a == "--status-channel") {
      o.channel = argv[++i];
    } else if (a == "--cycles") {
      o.cycles = std::atoll(argv[++i]);
    } else if (a == "--timeout") {
      o.timeout = std::atof(argv[++i]);
    } else {
      return std::nullopt;
    }
  }
  for (++i; i < argc; ++i) o.command.emplace_back(argv[i]);
  if (o.url.empty() || o.cycles <= 0 || o.command.empty()) return std::nullopt;
  return o;
}

struct Latest {
  long long cycle = -1;
  long long count = 0;  // STATUS handled
  bool ok_seen = false;
  // Raw: a malformed STATUS is skipped, never thrown out of LCM's handler.
  static void on_status(const lcm::ReceiveBuffer* rbuf, const std::string&, Latest* self) {
    try {
      if (self->msg.decode(rbuf->data, 0, static_cast<int>(rbuf->data_size)) < 0) return;
    } catch (const std::exception&) {
      return;
    }
    self->cycle = self->msg.cycle;
    ++self->count;
    self->ok_seen = self->ok_seen || self->msg.outcome == ikinqp::status_t::OK;
  }
  ikinqp::status_t msg;
};

int run(const Options& o) {
  const std::string bad_url = ikinqp::protocol::check_lcm_url(o.url, o.allow_remote);
  if (!bad_url.empty()) {
    std::fprintf(stderr, "ikinqp-wait-cycles: %s\n", bad_url.c_str());
    return 2;
  }
  lcm::LCM lcm(o.url);
  if (!lcm.good()) {
    std::fprintf(stderr, "ikinqp-wait-cycles: cannot open LCM at %s\n", o.url.c_str());
    return 1;
  }
  Latest latest;
  lcm.subscribeFunction(o.channel, &Latest::on_status, &latest);
  const auto deadline = Clock::now() + std::chrono::duration<double>(o.timeout);
  const auto spin_until = [&](auto done) {
    while (!done()) {
      if (Clock::now() > deadline) return false;
      lcm.handleTimeout(50);
    }
    return true;
  };
  if (!spin_until([&] { return latest.ok_seen; })) {
    std::fprintf(stderr, "ikinqp-wait-cycles: no OK STATUS within %.0f s\n", o.timeout);
    return 1;
  }
  const int rc = ikinqp::tools::run_command(o.command);
  if (rc != 0) {
    std::fprintf(stderr, "ikinqp-wait-cycles: %s exited with %d\n", o.command[0].c_str(), rc);
    return 1;
  }
  // N cycles from the end of the command: what queued while it ran is from before.
  lcm.handleTimeout(0);
  while (lcm.handleTimeout(0) > 0) {
  }
  const long long heard = latest.count;
  if (!spin_until([&] { return latest.count > heard; })) {
    std::fprintf(stderr, "ikinqp-wait-cycles: no STATUS after the command\n");
    return 1;
  }
  const long long start = latest.cycle;
  const auto t0 = Clock::now();
  if (!spin_until([&] { return latest.cycle >= start + o.cycles; })) {
    std::fprintf(stderr, "ikinqp-wait-cycles: timed out at cycle %lld of %lld\n", latest.cycle,
                 start + o.cycles);
    return 1;
  }
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  std::printf("ikinqp-wait-cycles: cycles %lld..%lld ran in %.1f s wall clock\n", start,
              latest.cycle, wall);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::optional<Options> o = parse(argc, argv);
  if (!o) {
    std::fputs(kUsage, stderr);
    return 2;
  }
  return run(*o);
}
