// ikinqp-daemon: see daemon.h and the README.
#include <signal.h>

#include <cstdio>

#include "daemon.h"

namespace {

void on_signal(int) {
  ikinqp::daemon::Daemon::request_stop();
}

}  // namespace

int main(int argc, char** argv) {
  std::string error;
  const auto options = ikinqp::daemon::parse_options(argc, argv, error);
  if (!options) {
    if (error.empty()) return std::fputs(ikinqp::daemon::usage(), stdout), 0;
    std::fprintf(stderr, "ikinqp-daemon: %s\n%s", error.c_str(), ikinqp::daemon::usage());
    return 2;
  }
  std::unique_ptr<ikinqp::daemon::Daemon> daemon;
  try {
    daemon = std::make_unique<ikinqp::daemon::Daemon>(
        ikinqp::config::load_scenario(options->config), *options);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ikinqp-daemon: %s\n", e.what());
    return 2;
  }
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  return daemon->run();
}
