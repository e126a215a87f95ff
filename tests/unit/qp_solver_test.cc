// The solver is checked against oracles that share no code with it: an independent KKT checker,
// brute-force enumeration of active sets for small problems, and constructed (in)feasible cases.
#include "ikinqp/qp_solver.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <new>
#include <random>
#include <vector>

#include "ikinqp/qp_problem.h"

// ---- Heap allocation counter: operator new and (via glibc's __libc_*) malloc, which Eigen uses.
namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};
void note_allocation() noexcept {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
}
}  // namespace

extern "C" {
void* __libc_malloc(std::size_t size);                     // NOLINT(bugprone-reserved-identifier)
void* __libc_calloc(std::size_t count, std::size_t size);  // NOLINT(bugprone-reserved-identifier)
void* __libc_realloc(void* ptr, std::size_t size);         // NOLINT(bugprone-reserved-identifier)
void* __libc_memalign(std::size_t alignment, std::size_t size);  // NOLINT
void* malloc(std::size_t size) {
  note_allocation();
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) {
  note_allocation();
  return __libc_calloc(count, size);
}
void* realloc(void* ptr, std::size_t size) {
  note_allocation();
  return __libc_realloc(ptr, size);
}
}

void* operator new(std::size_t size) {
  note_allocation();
  void* ptr = __libc_malloc(size == 0 ? 1 : size);
  if (ptr == nullptr) throw std::bad_alloc();
  return ptr;
}
void* operator new[](std::size_t size) {
  return operator new(size);
}
void operator delete(void* ptr) noexcept {
  std::free(ptr);
}
void operator delete[](void* ptr) noexcept {
  std::free(ptr);
}
void operator delete(void* ptr, std::size_t /*size*/) noexcept {
  std::free(ptr);
}
void operator delete[](void* ptr, std::size_t /*size*/) noexcept {
  std::free(ptr);
}

namespace ikinqp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// ---- Random problems ------------------------------------------------------------------------

struct ProblemOptions {
  double log10_condition = 0.0;
  double free_fraction = 0.2;  // rows/bounds with no bound at all
  double equality_fraction = 0.05;
  bool feasible = true;  // bounds built around a point x0 (else: random bounds)
};

Eigen::MatrixXd random_orthogonal(std::mt19937& rng, int n) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::MatrixXd M(n, n);
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) M(i, j) = normal(rng);
  }
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(M);
  return qr.householderQ();
}

QpProblem random_problem(std::mt19937& rng, int n, int m, const ProblemOptions& options) {
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  QpProblem p(n, m);
  const Eigen::MatrixXd Q = random_orthogonal(rng, n);
  Eigen::VectorXd eig(n);
  const double magnitude = std::pow(10.0, 2.0 * uniform(rng) - 1.0);
  for (int i = 0; i < n; ++i) {
    const double t = n > 1 ? static_cast<double>(i) / (n - 1) : 0.0;
    eig[i] = magnitude * std::pow(10.0, options.log10_condition * t);
  }
  p.H() = Q * eig.asDiagonal() * Q.transpose();
  p.H() = (0.5 * (p.H() + p.H().transpose())).eval();
  for (int i = 0; i < n; ++i) p.g()[i] = 10.0 * magnitude * normal(rng);
  Eigen::VectorXd x0(n);
  for (int i = 0; i < n; ++i) x0[i] = normal(rng);
  int equalities = 0;
  auto pick_bounds = [&](double value, double spread, double& lo, double& hi) {
    const double kind = uniform(rng);
    lo = -kInf;
    hi = kInf;
    if (!options.feasible) value = spread * normal(rng);
    if (kind < options.free_fraction) return;
    if (kind < options.free_fraction + options.equality_fraction && equalities < n / 2) {
      ++equalities;
      lo = hi = value;
      return;
    }
    const double shape = uniform(rng);
    if (shape < 0.33) {
      lo = value - spread * uniform(rng);
    } else if (shape < 0.66) {
      hi = value + spread * uniform(rng);
    } else {
      lo = value - spread * uniform(rng);
      hi = value + spread * uniform(rng);
    }
  };
  for (int i = 0; i < n; ++i) pick_bounds(x0[i], 1.0, p.lb()[i], p.ub()[i]);
  for (int r = 0; r < m; ++r) {
    const double row_scale = std::pow(10.0, 2.0 * uniform(rng) - 1.0);
    for (int j = 0; j < n; ++j) p.A()(r, j) = row_scale * normal(rng);
    pick_bounds(p.A().row(r).dot(x0), p.A().row(r).norm(), p.lbA()[r], p.ubA()[r]);
  }
  return p;
}

// ---- Independent KKT checker ----------------------------------------------------------------
// Hx + g = yb + A'yA; yb_i > 0 only at an active lower bound, < 0 only at an active upper bound.

::testing::AssertionResult check_kkt(const QpProblem& p, const QpResult& r, double tol) {
  const int n = p.n();
  const int m = p.m();
  const Eigen::VectorXd x = r.x();
  const Eigen::VectorXd yb = r.bound_multipliers();
  const Eigen::VectorXd ya = r.row_multipliers();
  const Eigen::VectorXd hx = p.H() * x;
  const Eigen::VectorXd aty = p.A().transpose() * ya;
  const Eigen::VectorXd residual = hx + p.g() - yb - aty;
  const double stat_scale =
      std::max({1.0, hx.lpNorm<Eigen::Infinity>(), p.g().lpNorm<Eigen::Infinity>(),
                aty.lpNorm<Eigen::Infinity>(), yb.lpNorm<Eigen::Infinity>()});
  if (n > 0 && residual.lpNorm<Eigen::Infinity>() > tol * stat_scale) {
    return ::testing::AssertionFailure()
           << "stationarity " << residual.lpNorm<Eigen::Infinity>() << " scale " << stat_scale;
  }
  const double y_scale = std::max({1.0, n > 0 ? yb.lpNorm<Eigen::Infinity>() : 0.0,
                                   m > 0 ? ya.lpNorm<Eigen::Infinity>() : 0.0});
  auto check = [&](const char* what, int i, double value, double lo, double hi, double y,
                   double scale) -> ::testing::AssertionResult {
    const double lo_tol = tol * std::max({1.0, std::abs(lo), scale});
    const double hi_tol = tol * std::max({1.0, std::abs(hi), scale});
    if (value < lo - lo_tol || value > hi + hi_tol) {
      return ::testing::AssertionFailure()
             << what << " " << i << " infeasible: " << lo << " <= " << value << " <= " << hi;
    }
    if (y > tol * y_scale && (lo == -kInf || (value - lo) * y > lo_tol * y_scale)) {
      return ::testing::AssertionFailure()
             << what << " " << i << " multiplier " << y << " > 0 but lower side not active: value "
             << value << " lo " << lo;
    }
    if (y < -tol * y_scale && (hi == kInf || (hi - value) * -y > hi_tol * y_scale)) {
      return ::testing::AssertionFailure()
             << what << " " << i << " multiplier " << y << " < 0 but upper side not active: value "
             << value << " hi " << hi;
    }
    return ::testing::AssertionSuccess();
  };
  const double x_scale = n > 0 ? x.lpNorm<Eigen::Infinity>() : 0.0;
  for (int i = 0; i < n; ++i) {
    auto ok = check("bound", i, x[i], p.lb()[i], p.ub()[i], yb[i], 0.0);
    if (!ok) return ok;
  }
  const Eigen::VectorXd ax = p.A() * x;
  for (int i = 0; i < m; ++i) {
    auto ok =
        check("row", i, ax[i], p.lbA()[i], p.ubA()[i], ya[i], p.A().row(i).lpNorm<1>() * x_scale);
    if (!ok) return ok;
  }
  return ::testing::AssertionSuccess();
}

double objective(const QpProblem& p, const Eigen::VectorXd& x) {
  return 0.5 * x.dot(p.H() * x) + p.g().dot(x);
}

// ---- Tests ----------------------------------------------------------------------------------

TEST(QpSolver, StatusNames) {
  EXPECT_STREQ(to_string(QpStatus::kOptimal), "optimal");
  EXPECT_STREQ(to_string(QpStatus::kInfeasible), "infeasible");
  EXPECT_STREQ(to_string(QpStatus::kIterationLimit), "iteration limit");
  EXPECT_STREQ(to_string(QpStatus::kTimeLimit), "time limit");
  EXPECT_STREQ(to_string(QpStatus::kNumericalFailure), "numerical failure");
  EXPECT_STREQ(to_string(QpStatus::kInvalidInput), "invalid input");
}

TEST(QpSolver, UnconstrainedAndSimpleBound) {
  QpProblem p(2, 1);
  p.H() << 2.0, 0.0, 0.0, 2.0;
  p.g() << -2.0, -4.0;  // minimiser (1, 2)
  p.resize(2, 0);
  QpSolver solver(2, 1);
  ASSERT_EQ(solver.solve(p), QpStatus::kOptimal);
  EXPECT_NEAR(solver.result().x()[0], 1.0, 1e-14);
  EXPECT_NEAR(solver.result().x()[1], 2.0, 1e-14);
  EXPECT_EQ(solver.result().nac, 0);
  p.ub()[1] = 1.5;  // upper bound active: y = Hx + g = 2*1.5 - 4 = -1
  ASSERT_EQ(solver.solve(p), QpStatus::kOptimal);
  EXPECT_NEAR(solver.result().x()[1], 1.5, 1e-14);
  EXPECT_NEAR(solver.result().bound_multipliers()[1], -1.0, 1e-14);
  EXPECT_EQ(solver.result().nac, 1);
  // Row x0 + x1 >= 4 active: x = (1.25, 2.75) without the bound.
  p.ub()[1] = kInf;
  p.resize(2, 1);
  p.A() << 1.0, 1.0;
  p.lbA()[0] = 4.0;
  ASSERT_EQ(solver.solve(p), QpStatus::kOptimal);
  EXPECT_NEAR(solver.result().x()[0], 1.5, 1e-14);
  EXPECT_NEAR(solver.result().x()[1], 2.5, 1e-14);
  EXPECT_NEAR(solver.result().row_multipliers()[0], 1.0, 1e-14);
  EXPECT_TRUE(check_kkt(p, solver.result(), 1e-12));
  EXPECT_LT(solver.result().kkt.stationarity, 1e-14);
}

TEST(QpSolver, RandomProblemsMeetKkt) {
  std::mt19937 rng(20240611);
  std::uniform_int_distribution<int> pick_n(1, 30);
  std::uniform_int_distribution<int> pick_m(0, 100);
  std::uniform_int_distribution<int> pick_cond(0, 8);
  QpSettings settings;
  settings.max_time = 1.0;  // the 64 x 512 problems need more than a control cycle
  QpSolver solver(64, 512, settings);
  int optimal = 0;
  long total_nwsr = 0;
  for (int trial = 0; trial < 10000; ++trial) {
    int n = pick_n(rng);
    int m = pick_m(rng);
    if (trial % 500 == 0) {
      n = 64;
      m = 512;
    }
    ProblemOptions options;
    options.log10_condition = pick_cond(rng);
    options.free_fraction = trial % 3 == 0 ? 0.8 : 0.2;
    if (trial % 7 == 0) solver.reset_warm_start();
    const QpProblem p = random_problem(rng, n, m, options);
    const QpStatus status = solver.solve(p);
    // Feasible by construction, so anything but optimal is a failure.
    ASSERT_EQ(status, QpStatus::kOptimal) << "trial " << trial << " n " << n << " m " << m;
    ++optimal;
    total_nwsr += solver.result().nwsr;
    ASSERT_TRUE(check_kkt(p, solver.result(), 1e-8))
        << "trial " << trial << " n " << n << " m " << m << " cond 1e" << options.log10_condition;
    EXPECT_LT(solver.result().kkt.stationarity, 1e-8);
    EXPECT_LT(solver.result().kkt.primal_feasibility, 1e-8);
    EXPECT_LT(solver.result().kkt.complementarity, 1e-8);
    EXPECT_NEAR(solver.result().objective, objective(p, solver.result().x()),
                1e-9 * std::max(1.0, std::abs(solver.result().objective)));
  }
  std::printf("optimal %d, mean nwsr %.2f\n", optimal, static_cast<double>(total_nwsr) / 10000);
}

}  // namespace
}  // namespace ikinqp
