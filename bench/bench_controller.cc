// The full control cycle (kinematics, distances, QP build, solve, integration) for the paper's
// scenarios and for four arms, in fast mode (analytic gradients, broad phase, warm start) and in
// paper mode (finite differences, no broad phase, cold start). Each cycle's own duration
// (CycleStats::cycle_time) is collected over the same 5 s of motion in both modes: the arms
// follow seeded random waypoints (T = 5 s);
// counters give the median and p99 per cycle, and the run ends with the fast/paper ratios.
// scale/*: the same cycle with 0-1024 runtime spheres (obstacle sets, a tenth near the arms);
// far/*: two arms with spheres all far from them, for the cost of one far obstacle.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "../tests/unit/controller_fixture.h"
#include "scale_obstacles.h"

namespace {

using ikinqp::Controller;
using ikinqp::ControllerSettings;

std::map<std::string, double>& medians() {
  static std::map<std::string, double> m;
  return m;
}

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

// Runs cycles with every arm following seeded random waypoints (T = 5 s).
class WaypointDriver {
 public:
  WaypointDriver(const ikinqp::config::Scenario& sc, Controller& c) : c_(c) {
    for (int a = 0; a < c.num_arms(); ++a) streams_.emplace_back(sc.waypoints, 100 + a);
  }
  const ikinqp::CycleStats& cycle() {
    for (int a = 0; a < c_.num_arms(); ++a) {
      if (c_.waypoints_queued(a) == 0)
        c_.add_waypoint(a, streams_[static_cast<std::size_t>(a)].next(5.0));
    }
    c_.update();
    return c_.stats();
  }

 private:
  Controller& c_;
  std::vector<ikinqp::testing::SphereWaypoints> streams_;
};

void run_cycles(benchmark::State& state, const std::string& name, bool paper) {
  ikinqp::config::Scenario sc = ikinqp::testing::scenario(name);
  if (paper) sc.controller = ControllerSettings::paper_mode(sc.controller);
  auto c = ikinqp::testing::controller(sc);
  WaypointDriver driver(sc, *c);
  std::vector<double> cycle;
  std::vector<double> solve;  // the QP solves of each cycle
  cycle.reserve(200000);
  solve.reserve(200000);
  double nwsr = 0, nac = 0, rows = 0, checked = 0, projected = 0;
  for (auto _ : state) {
    const ikinqp::CycleStats& s = driver.cycle();
    projected += s.follow_projected;
    cycle.push_back(s.cycle_time);
    solve.push_back(s.solve_time);
    nwsr += s.nwsr;
    nac += s.nac;
    rows += s.collision_rows;
    checked += s.pairs_checked;
  }
  const double n = static_cast<double>(cycle.size());
  const double median = percentile(cycle, 0.5);
  state.counters["median_us"] = 1e6 * median;
  state.counters["p99_us"] = 1e6 * percentile(cycle, 0.99);
  state.counters["qp_median_us"] = 1e6 * percentile(solve, 0.5);
  state.counters["nWSR"] = nwsr / n;
  state.counters["NAC"] = nac / n;
  state.counters["rows"] = rows / n;
  state.counters["pairs_checked"] = checked / n;
  state.counters["projected"] = projected / n;  // cycles whose follower velocity was projected
  state.counters["pair_capacity"] = c->collision_world().pair_capacity();
  medians()[name + (paper ? "/paper" : "/fast")] = median;
}

// Runtime spheres as perception frames of obstacle sets (kMaxObstacleSetSize each); near_every:
// one sphere in that many near an arm, 0 for none.
void add_cloud(ikinqp::config::Scenario& sc, std::unique_ptr<Controller>& c, int spheres,
               int near_every) {
  if (spheres == 0) return;
  const std::vector<ikinqp::Shape> links = ikinqp::bench::link_shapes(sc, *c);
  const std::vector<ikinqp::Shape> cloud = ikinqp::bench::sphere_cloud(
      links, spheres, Eigen::Vector3d(-1.2, -1.6, 0.0), Eigen::Vector3d(1.2, 1.6, 1.4),
      sc.controller.d_infl + 0.01, 7, near_every);
  const int per_set = sc.controller.obstacle_set_capacity;
  for (int s = 0; s * per_set < spheres; ++s) {
    const auto first = cloud.begin() + s * per_set;
    const std::vector<ikinqp::Shape> frame(first, first + std::min(per_set, spheres - s * per_set));
    c->collision_world().set_obstacle_set(s, frame, Eigen::Vector3d::Zero());
  }
}

// The cycle with `spheres` runtime spheres while the arms follow waypoints; median and p99 of
// each cycle's own duration.
void run_scale(benchmark::State& state, const std::string& name, int spheres, int near_every) {
  ikinqp::config::Scenario sc = ikinqp::testing::scenario(name);
  sc.controller.obstacle_set_capacity = std::min(spheres, 1024);
  sc.controller.obstacle_sets = (spheres + 1023) / 1024;
  auto c = ikinqp::testing::controller(sc);
  add_cloud(sc, c, spheres, near_every);
  WaypointDriver driver(sc, *c);
  std::vector<double> cycle, build, solve;
  cycle.reserve(200000);
  build.reserve(200000);
  solve.reserve(200000);
  double rows = 0, checked = 0, outcome_ok = 0;
  for (auto _ : state) {
    const ikinqp::CycleStats& s = driver.cycle();
    cycle.push_back(s.cycle_time);
    build.push_back(s.build_time);
    solve.push_back(s.solve_time);
    rows += s.collision_rows;
    checked += s.pairs_checked;
    outcome_ok += s.outcome == ikinqp::CycleOutcome::kOk ? 1 : 0;
  }
  const double n = static_cast<double>(cycle.size());
  state.counters["median_us"] = 1e6 * percentile(cycle, 0.5);
  state.counters["p99_us"] = 1e6 * percentile(cycle, 0.99);
  // Where the cycle goes: building the QP (kinematics, distances, rows) and its solves.
  state.counters["build_median_us"] = 1e6 * percentile(build, 0.5);
  state.counters["qp_median_us"] = 1e6 * percentile(solve, 0.5);
  state.counters["rows"] = rows / n;
  state.counters["pairs_checked"] = checked / n;
  state.counters["ok_fraction"] = outcome_ok / n;
  medians()[(near_every > 0 ? "scale/" : "far/") + name + "/" + std::to_string(spheres)] =
      percentile(cycle, 0.5);
}

void register_all() {
  for (const char* name : {"scenario1_floor", "scenario3_two_arms", "four_arms"}) {
    for (const int spheres : {0, 16, 64, 256, 1024}) {
      benchmark::RegisterBenchmark(
          (std::string("scale/") + name + "/spheres:" + std::to_string(spheres)).c_str(),
          [name, spheres](benchmark::State& s) { run_scale(s, name, spheres, 10); })
          ->Iterations(5000)
          ->Unit(benchmark::kMicrosecond);
    }
  }
  // Far spheres only (all beyond 0.3 m of the arms at the start): the cost of one far obstacle.
  for (const int spheres : {0, 1024, 4096}) {
    benchmark::RegisterBenchmark(
        ("far/scenario3_two_arms/spheres:" + std::to_string(spheres)).c_str(),
        [spheres](benchmark::State& s) { run_scale(s, "scenario3_two_arms", spheres, 0); })
        ->Iterations(5000)
        ->Unit(benchmark::kMicrosecond);
  }
  for (const char* name :
       {"scenario1_floor", "scenario2_sphere", "scenario3_two_arms", "four_arms"}) {
    benchmark::RegisterBenchmark((std::string("cycle/") + name + "/fast").c_str(),
                                 [name](benchmark::State& s) { run_cycles(s, name, false); })
        ->Iterations(5000)
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark((std::string("cycle/") + name + "/paper").c_str(),
                                 [name](benchmark::State& s) { run_cycles(s, name, true); })
        ->Iterations(5000)
        ->Unit(benchmark::kMicrosecond);
  }
}

}  // namespace

int main(int argc, char** argv) {
  register_all();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  std::printf("\nmedian cycle, paper mode / fast mode (same run):\n");
  for (const char* name :
       {"scenario1_floor", "scenario2_sphere", "scenario3_two_arms", "four_arms"}) {
    const auto fast = medians().find(std::string(name) + "/fast");
    const auto paper = medians().find(std::string(name) + "/paper");
    if (fast == medians().end() || paper == medians().end()) continue;
    std::printf("  %-20s fast %8.2f us   paper %9.2f us   ratio %6.1fx\n", name, 1e6 * fast->second,
                1e6 * paper->second, paper->second / fast->second);
  }
  const auto far0 = medians().find("far/scenario3_two_arms/0");
  const auto far4096 = medians().find("far/scenario3_two_arms/4096");
  if (far0 != medians().end() && far4096 != medians().end()) {
    std::printf("two arms, cost per far sphere (median, 4096 vs 0): %.2f ns\n",
                1e9 * (far4096->second - far0->second) / 4096.0);
  }
  benchmark::Shutdown();
  return 0;
}
