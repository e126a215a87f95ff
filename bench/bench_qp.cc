// Per-cycle QP timings on drifting IK-like sequences. Each benchmark iteration solves the next
// problem of a pre-generated sequence; median_us and p99_us are over the individual solves.
#include <benchmark/benchmark.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "ikinqp/qp_problem.h"
#include "ikinqp/qp_solver.h"

namespace {

using ikinqp::QpProblem;
using ikinqp::QpSettings;
using ikinqp::QpSolver;
using ikinqp::QpStatus;

constexpr double kInf = std::numeric_limits<double>::infinity();

struct SequenceSpec {
  int n;          // joints: two arms of n/2
  int task_rows;  // rows of each arm's Jacobian (6 pose rows)
  int m;          // constraint rows
  int free_rows;  // rows with both bounds infinite (far collision pairs)
  int steps;
};

// H = c J'J + lambda I with J block diagonal (one block per arm), g from a task error, joint
// velocity bounds, and unit-ish collision gradient rows with bounds so a handful are active.
std::vector<QpProblem> drifting_sequence(const SequenceSpec& spec, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const int n = spec.n;
  const int half = n / 2;
  Eigen::MatrixXd jac = Eigen::MatrixXd::Zero(2 * spec.task_rows, n);
  for (int arm = 0; arm < 2; ++arm) {
    for (int i = 0; i < spec.task_rows; ++i) {
      for (int j = 0; j < half; ++j) {
        jac(arm * spec.task_rows + i, arm * half + j) = normal(rng);
      }
    }
  }
  Eigen::VectorXd error(2 * spec.task_rows);
  for (auto& e : error) {
    e = normal(rng);
  }
  Eigen::MatrixXd rows(spec.m, n);
  for (int r = 0; r < spec.m; ++r) {
    for (int j = 0; j < n; ++j) {
      rows(r, j) = normal(rng);
    }
    rows.row(r).normalize();
  }
  Eigen::VectorXd margin(spec.m);
  for (auto& v : margin) {
    v = 0.05 + 0.3 * std::abs(normal(rng));
  }
  std::vector<QpProblem> sequence;
  sequence.reserve(static_cast<std::size_t>(spec.steps));
  const double weight = 10.0;
  const double lambda = 1e-3;
  for (int step = 0; step < spec.steps; ++step) {
    QpProblem p(n, spec.m);
    p.H() = weight * jac.transpose() * jac + lambda * Eigen::MatrixXd::Identity(n, n);
    p.g() = -weight * jac.transpose() * error;
    p.lb().setConstant(-1.0);  // [rad/s] joint velocity limits
    p.ub().setConstant(1.0);
    p.A() = rows;
    const Eigen::VectorXd x_free = -p.H().llt().solve(p.g());
    const Eigen::VectorXd x_inside = 0.5 * x_free.cwiseMax(-1.0).cwiseMin(1.0);
    for (int r = 0; r < spec.m; ++r) {
      p.lbA()[r] = -kInf;
      p.ubA()[r] = r < spec.free_rows ? kInf : rows.row(r).dot(x_inside) + margin[r];
    }
    sequence.push_back(std::move(p));
    // Drift: the arms move a little each cycle.
    for (int arm = 0; arm < 2; ++arm) {
      for (int i = 0; i < spec.task_rows; ++i) {
        for (int j = 0; j < half; ++j) {
          jac(arm * spec.task_rows + i, arm * half + j) += 1e-3 * normal(rng);
        }
      }
    }
    for (auto& e : error) {
      e += 1e-3 * normal(rng);
    }
    for (int r = 0; r < spec.m; ++r) {
      for (int j = 0; j < n; ++j) {
        rows(r, j) += 1e-3 * normal(rng);
      }
      margin[r] += 1e-3 * normal(rng);
    }
  }
  return sequence;
}

// How a solve meets its problem. kRefilled copies it into one QpProblem before the timed solve,
// as the controller refills its problem every cycle (the data is in cache). kUncached solves the
// stored problems where they are: 2000 of them exceed the caches, so each solve starts cold.
enum class Input : bool { kRefilled, kUncached };

void run(benchmark::State& state, const SequenceSpec& spec, bool warm,
         Input input = Input::kRefilled) {
  const std::vector<QpProblem> sequence = drifting_sequence(spec, 12345);
  QpSettings settings;
  settings.warm_start = warm;
  settings.max_time = 1.0;  // measure, do not cap
  QpSolver solver(64, 512, settings);
  std::vector<double> times;
  times.reserve(1 << 20);
  std::size_t k = 0;
  long nwsr = 0;
  long nac = 0;
  long solves = 0;
  QpProblem refilled(spec.n, spec.m);
  for (auto _ : state) {
    if (input == Input::kRefilled) {
      refilled = sequence[k];
    }
    const QpProblem& p = input == Input::kRefilled ? refilled : sequence[k];
    const auto start = std::chrono::steady_clock::now();
    const QpStatus status = solver.solve(p);
    const auto stop = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(status);
    if (status != QpStatus::kOptimal) {
      state.SkipWithError(ikinqp::to_string(status));
      break;
    }
    if (times.size() < times.capacity()) {
      times.push_back(std::chrono::duration<double, std::micro>(stop - start).count());
    }
    nwsr += solver.result().nwsr;
    nac += solver.result().nac;
    ++solves;
    if (++k == sequence.size()) {
      k = 0;
    }
  }
  if (times.empty()) {
    return;
  }
  std::sort(times.begin(), times.end());
  const auto at = [&](double q) {
    return times[std::min(times.size() - 1,
                          static_cast<std::size_t>(q * static_cast<double>(times.size())))];
  };
  state.counters["median_us"] = at(0.5);
  state.counters["p99_us"] = at(0.99);
  state.counters["nwsr"] = static_cast<double>(nwsr) / static_cast<double>(solves);
  state.counters["nac"] = static_cast<double>(nac) / static_cast<double>(solves);
}

const SequenceSpec kN14M30{14, 6, 30, 0, 2000};
const SequenceSpec kN28M80{28, 6, 80, 0, 1000};
const SequenceSpec kN14M200{14, 6, 200, 170, 2000};  // 170 far pairs with infinite bounds

void BM_Qp_n14_m30_warm(benchmark::State& state) {
  run(state, kN14M30, true);
}
void BM_Qp_n14_m30_warm_uncached(benchmark::State& state) {
  run(state, kN14M30, true, Input::kUncached);
}
void BM_Qp_n14_m30_cold(benchmark::State& state) {
  run(state, kN14M30, false);
}
void BM_Qp_n28_m80_warm(benchmark::State& state) {
  run(state, kN28M80, true);
}
void BM_Qp_n28_m80_cold(benchmark::State& state) {
  run(state, kN28M80, false);
}
void BM_Qp_n14_m200_mostly_free_warm(benchmark::State& state) {
  run(state, kN14M200, true);
}
void BM_Qp_n14_m200_mostly_free_cold(benchmark::State& state) {
  run(state, kN14M200, false);
}

BENCHMARK(BM_Qp_n14_m30_warm);
BENCHMARK(BM_Qp_n14_m30_warm_uncached);
BENCHMARK(BM_Qp_n14_m30_cold);
BENCHMARK(BM_Qp_n28_m80_warm);
BENCHMARK(BM_Qp_n28_m80_cold);
BENCHMARK(BM_Qp_n14_m200_mostly_free_warm);
BENCHMARK(BM_Qp_n14_m200_mostly_free_cold);

}  // namespace

BENCHMARK_MAIN();
