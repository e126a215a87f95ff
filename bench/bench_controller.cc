// The full control cycle (kinematics, distances, QP build, solve, integration) for the paper's
// scenarios and for four arms, in fast mode (analytic gradients, broad phase, warm start) and in
// paper mode (finite differences, no broad phase, cold start). Each cycle's own duration
// (CycleStats::cycle_time) is collected over the same 5 s of motion in both modes: the arms
// follow seeded random waypoints (T = 5 s);
// counters give the median and p99 per cycle, and the run ends with the fast/paper ratios.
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

void run_cycles(benchmark::State& state, const std::string& name, bool paper) {
  ikinqp::config::Scenario sc = ikinqp::testing::scenario(name);
  if (paper) sc.controller = ControllerSettings::paper_mode(sc.controller);
  auto c = ikinqp::testing::controller(sc);
  std::vector<ikinqp::testing::SphereWaypoints> streams;
  for (int a = 0; a < c->num_arms(); ++a) streams.emplace_back(sc.waypoints, 100 + a);
  std::vector<double> cycle;
  std::vector<double> solve;  // the QP solves of each cycle
  cycle.reserve(200000);
  solve.reserve(200000);
  double nwsr = 0, nac = 0, rows = 0, checked = 0;
  for (auto _ : state) {
    for (int a = 0; a < c->num_arms(); ++a) {
      if (c->waypoints_queued(a) == 0)
        c->add_waypoint(a, streams[static_cast<std::size_t>(a)].next(5.0));
    }
    c->update();
    const ikinqp::CycleStats& s = c->stats();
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
  state.counters["candidate_pairs"] = c->collision_world().num_pairs();
  medians()[name + (paper ? "/paper" : "/fast")] = median;
}

// Runtime spheres as the perception frame of one obstacle set.
void add_cloud(ikinqp::config::Scenario& sc, std::unique_ptr<Controller>& c, int spheres) {
  if (spheres == 0) return;
  const std::vector<ikinqp::Shape> links = ikinqp::bench::link_shapes(sc, *c);
  const std::vector<ikinqp::Shape> cloud = ikinqp::bench::sphere_cloud(
      links, spheres, Eigen::Vector3d(-1.2, -1.6, 0.0), Eigen::Vector3d(1.2, 1.6, 1.4),
      sc.controller.d_infl + 0.01, 7);
  c->collision_world().set_obstacle_set(0, cloud, Eigen::Vector3d::Zero());
}

// The cycle with `spheres` runtime spheres while the arms follow waypoints; median and p99 of
// each cycle's own duration.
void run_scale(benchmark::State& state, const std::string& name, int spheres) {
  ikinqp::config::Scenario sc = ikinqp::testing::scenario(name);
  sc.controller.obstacle_sets = 1;
  sc.controller.obstacle_set_capacity = spheres;
  auto c = ikinqp::testing::controller(sc);
  add_cloud(sc, c, spheres);
  std::vector<ikinqp::testing::SphereWaypoints> streams;
  for (int a = 0; a < c->num_arms(); ++a) streams.emplace_back(sc.waypoints, 100 + a);
  std::vector<double> cycle;
  cycle.reserve(200000);
  double rows = 0, checked = 0, outcome_ok = 0;
  for (auto _ : state) {
    for (int a = 0; a < c->num_arms(); ++a) {
      if (c->waypoints_queued(a) == 0)
        c->add_waypoint(a, streams[static_cast<std::size_t>(a)].next(5.0));
    }
    c->update();
    const ikinqp::CycleStats& s = c->stats();
    cycle.push_back(s.cycle_time);
    rows += s.collision_rows;
    checked += s.pairs_checked;
    outcome_ok += s.outcome == ikinqp::CycleOutcome::kOk ? 1 : 0;
  }
  const double n = static_cast<double>(cycle.size());
  state.counters["median_us"] = 1e6 * percentile(cycle, 0.5);
  state.counters["p99_us"] = 1e6 * percentile(cycle, 0.99);
  state.counters["rows"] = rows / n;
  state.counters["pairs_checked"] = checked / n;
  state.counters["ok_fraction"] = outcome_ok / n;
  medians()["scale/" + name + "/" + std::to_string(spheres)] = percentile(cycle, 0.5);
}

void register_all() {
  for (const char* name : {"scenario1_floor", "scenario3_two_arms", "four_arms"}) {
    for (const int spheres : {0, 16, 64, 256, 1024}) {
      benchmark::RegisterBenchmark(
          (std::string("scale/") + name + "/spheres:" + std::to_string(spheres)).c_str(),
          [name, spheres](benchmark::State& s) { run_scale(s, name, spheres); })
          ->Iterations(5000)
          ->Unit(benchmark::kMicrosecond);
    }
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
  benchmark::Shutdown();
  return 0;
}
