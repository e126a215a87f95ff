// ikinqp-sim: MuJoCo stand-in for the Gen3 arms. See options.cc for the command line.
#include <cstdio>
#include <exception>

#include "ikinqp_common/scenario.h"
#include "lcm_bridge.h"
#include "options.h"
#include "renderer.h"
#include "run_loop.h"
#include "setup_error.h"
#include "simulator.h"

namespace {

int run(const ikinqp::sim::Options& o) {
  using namespace ikinqp::sim;
  const ikinqp::config::Scenario scenario = ikinqp::config::load_scenario(o.config);
  Simulator sim(scenario, scenario.controller.obstacle_capacity);
  if (!o.snapshot.empty()) {
    Renderer renderer(sim.model(), workspace_camera(scenario), false);
    write_png(o.snapshot, renderer.snapshot(sim.model(), sim.data()));
    std::fprintf(stderr, "ikinqp-sim: wrote %s\n", o.snapshot.c_str());
    return 0;
  }
  LcmBridge lcm(sim, scenario.lcm, ikinqp::config::lcm_url(scenario, o.lcm_url));
  std::unique_ptr<Renderer> viewer;
  LoopOptions loop;
  loop.duration = o.duration;
  if (o.viewer) {
    viewer = std::make_unique<Renderer>(sim.model(), workspace_camera(scenario), true);
    loop.frame = [&viewer](const Simulator& s) { return viewer->show(s.model(), s.data()); };
  }
  install_stop_signals();
  return o.lockstep ? run_lockstep(sim, lcm, loop) : run_realtime(sim, lcm, loop);
}

}  // namespace

int main(int argc, char** argv) {
  std::string error;
  const std::optional<ikinqp::sim::Options> options = ikinqp::sim::parse_options(argc, argv, error);
  if (!options) {
    std::fprintf(stderr, "ikinqp-sim: %s\n%s", error.c_str(), ikinqp::sim::usage());
    return 2;
  }
  try {
    return run(*options);
  } catch (const ikinqp::config::ConfigError& e) {
    std::fprintf(stderr, "ikinqp-sim: bad config: %s\n", e.what());
  } catch (const ikinqp::sim::SetupError& e) {
    std::fprintf(stderr, "ikinqp-sim: %s\n", e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ikinqp-sim: set-up failed: %s\n", e.what());
  }
  return 2;
}
