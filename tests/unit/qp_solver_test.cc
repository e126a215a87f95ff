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

#include "allocation_counter.h"
#include "ikinqp/qp_problem.h"
#include "qp_fixture.h"

// Heap allocations: operator new and Eigen's malloc (tests/support/allocation_counter.h).
namespace {
auto& g_allocations = ikinqp::testing::allocations;
auto& g_counting = ikinqp::testing::counting;
}  // namespace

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
    for (int i = 0; i < n; ++i) {
      M(i, j) = normal(rng);
    }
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
  for (int i = 0; i < n; ++i) {
    p.g()[i] = 10.0 * magnitude * normal(rng);
  }
  Eigen::VectorXd x0(n);
  for (int i = 0; i < n; ++i) {
    x0[i] = normal(rng);
  }
  int equalities = 0;
  auto pick_bounds = [&](double value, double spread, double& lo, double& hi) {
    const double kind = uniform(rng);
    lo = -kInf;
    hi = kInf;
    if (!options.feasible) {
      value = spread * normal(rng);
    }
    if (kind < options.free_fraction) {
      return;
    }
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
  for (int i = 0; i < n; ++i) {
    pick_bounds(x0[i], 1.0, p.lb()[i], p.ub()[i]);
  }
  for (int r = 0; r < m; ++r) {
    const double row_scale = std::pow(10.0, 2.0 * uniform(rng) - 1.0);
    for (int j = 0; j < n; ++j) {
      p.A()(r, j) = row_scale * normal(rng);
    }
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
    if (!ok) {
      return ok;
    }
  }
  const Eigen::VectorXd ax = p.A() * x;
  for (int i = 0; i < m; ++i) {
    auto ok =
        check("row", i, ax[i], p.lbA()[i], p.ubA()[i], ya[i], p.A().row(i).lpNorm<1>() * x_scale);
    if (!ok) {
      return ok;
    }
  }
  return ::testing::AssertionSuccess();
}

double objective(const QpProblem& p, const Eigen::VectorXd& x) {
  return 0.5 * x.dot(p.H() * x) + p.g().dot(x);
}

using testing::untimed;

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
  QpSolver solver(2, 1, untimed());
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
  QpSolver solver(64, 512, untimed());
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
    if (trial % 7 == 0) {
      solver.reset_warm_start();
    }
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

TEST(QpSolver, KktCheckerRejectsWrongAnswers) {
  // Negative control: the oracle must be able to fail.
  std::mt19937 rng(7);
  QpSolver solver(10, 20, untimed());
  ProblemOptions options;
  options.free_fraction = 0.0;
  const QpProblem p = random_problem(rng, 10, 20, options);
  ASSERT_EQ(solver.solve(p), QpStatus::kOptimal);
  ASSERT_GT(solver.result().nac, 0);
  ASSERT_TRUE(check_kkt(p, solver.result(), 1e-8));
  QpResult wrong = solver.result();
  QpProblem shifted = p;
  shifted.g()[0] += 1e-3;  // same answer, different problem
  EXPECT_FALSE(check_kkt(shifted, wrong, 1e-8));
  QpProblem tightened = p;
  for (int i = 0; i < 10; ++i) {
    if (solver.result().bound_multipliers()[i] == 0.0) {
      tightened.lb()[i] = solver.result().x()[i] + 1.0;
      tightened.ub()[i] = kInf;
      break;
    }
  }
  EXPECT_FALSE(check_kkt(tightened, wrong, 1e-8));
}

// ---- Enumeration oracle ---------------------------------------------------------------------
// Every active set (each bound/row at lower, upper or inactive; at most n active) gives an
// equality-constrained KKT system; a primal-feasible solution with correctly signed multipliers
// is the unique optimum of a strictly convex QP. None at all means the QP is infeasible.

struct OracleAnswer {
  bool feasible = false;
  Eigen::VectorXd x;
};

class EnumerationOracle {
 public:
  explicit EnumerationOracle(const QpProblem& p) : p_(p), n_(p.n()) {
    for (int i = 0; i < p.n(); ++i) {
      Eigen::VectorXd normal = Eigen::VectorXd::Unit(n_, i);
      add(normal, p.lb()[i], p.ub()[i]);
    }
    for (int i = 0; i < p.m(); ++i) {
      add(p.A().row(i).transpose(), p.lbA()[i], p.ubA()[i]);
    }
  }

  OracleAnswer solve() {
    answer_ = OracleAnswer{};
    active_.clear();
    recurse(0);
    return answer_;
  }

 private:
  struct Constraint {
    Eigen::VectorXd normal;
    double lo;
    double hi;
  };
  struct Active {
    int index;
    int side;  // +1 lower, -1 upper, 0 equality
  };

  void add(const Eigen::VectorXd& normal, double lo, double hi) {
    if (lo == -kInf && hi == kInf) {
      return;
    }
    constraints_.push_back({normal, lo, hi});
  }

  void recurse(std::size_t c) {
    if (answer_.feasible) {
      return;
    }
    if (c == constraints_.size()) {
      evaluate();
      return;
    }
    recurse(c + 1);
    if (static_cast<int>(active_.size()) >= n_) {
      return;
    }
    const Constraint& con = constraints_[c];
    const int index = static_cast<int>(c);
    if (con.lo == con.hi) {
      active_.push_back({index, 0});
      recurse(c + 1);
      active_.pop_back();
      return;
    }
    if (con.lo > -kInf) {
      active_.push_back({index, 1});
      recurse(c + 1);
      active_.pop_back();
    }
    if (con.hi < kInf) {
      active_.push_back({index, -1});
      recurse(c + 1);
      active_.pop_back();
    }
  }

  void evaluate() {
    const int k = static_cast<int>(active_.size());
    Eigen::MatrixXd kkt = Eigen::MatrixXd::Zero(n_ + k, n_ + k);
    Eigen::VectorXd rhs(n_ + k);
    kkt.topLeftCorner(n_, n_) = p_.H();
    rhs.head(n_) = -p_.g();
    for (int j = 0; j < k; ++j) {
      const Constraint& con = constraints_[active_[j].index];
      kkt.block(0, n_ + j, n_, 1) = -con.normal;
      kkt.block(n_ + j, 0, 1, n_) = con.normal.transpose();
      rhs[n_ + j] = active_[j].side < 0 ? con.hi : con.lo;
    }
    Eigen::FullPivLU<Eigen::MatrixXd> lu(kkt);
    if (!lu.isInvertible()) {
      return;
    }
    const Eigen::VectorXd sol = lu.solve(rhs);
    const Eigen::VectorXd x = sol.head(n_);
    const double tol = 1e-9;
    for (int j = 0; j < k; ++j) {
      const double u = sol[n_ + j];
      const double u_tol = tol * std::max(1.0, sol.tail(k).lpNorm<Eigen::Infinity>());
      if (active_[j].side > 0 && u < -u_tol) {
        return;
      }
      if (active_[j].side < 0 && u > u_tol) {
        return;
      }
    }
    const double x_scale = x.lpNorm<Eigen::Infinity>();
    for (const Constraint& con : constraints_) {
      const double v = con.normal.dot(x);
      const double rounding = con.normal.lpNorm<1>() * x_scale;  // of the product a'x
      if (v < con.lo - tol * std::max({1.0, std::abs(con.lo), rounding})) {
        return;
      }
      if (v > con.hi + tol * std::max({1.0, std::abs(con.hi), rounding})) {
        return;
      }
    }
    answer_.feasible = true;
    answer_.x = x;
  }

  const QpProblem& p_;
  int n_;
  std::vector<Constraint> constraints_;
  std::vector<Active> active_;
  OracleAnswer answer_;
};

TEST(QpSolver, MatchesEnumerationOracle) {
  std::mt19937 rng(4242);
  std::uniform_int_distribution<int> pick_n(1, 6);
  std::uniform_int_distribution<int> pick_m(0, 8);
  std::uniform_int_distribution<int> pick_cond(0, 4);
  QpSolver solver(6, 8, untimed());
  int feasible = 0;
  int infeasible = 0;
  for (int trial = 0; trial < 600; ++trial) {
    const int n = pick_n(rng);
    const int m = pick_m(rng);
    ProblemOptions options;
    options.log10_condition = pick_cond(rng);
    options.feasible = trial % 2 == 0;  // random bounds: often infeasible
    options.free_fraction = 0.1;
    options.equality_fraction = 0.1;
    const QpProblem p = random_problem(rng, n, m, options);
    const OracleAnswer oracle = EnumerationOracle(p).solve();
    const QpStatus status = solver.solve(p);
    if (!oracle.feasible) {
      ++infeasible;
      EXPECT_EQ(status, QpStatus::kInfeasible)
          << "trial " << trial << " n " << n << " m " << m << "\nH\n"
          << p.H() << "\ng " << p.g().transpose() << "\nlb " << p.lb().transpose() << "\nub "
          << p.ub().transpose() << "\nA\n"
          << p.A() << "\nlbA " << p.lbA().transpose() << "\nubA " << p.ubA().transpose() << "\nx "
          << solver.result().x().transpose() << "\nyb "
          << solver.result().bound_multipliers().transpose() << "\nya "
          << solver.result().row_multipliers().transpose() << " kkt "
          << check_kkt(p, solver.result(), 1e-8);
      continue;
    }
    ++feasible;
    ASSERT_EQ(status, QpStatus::kOptimal) << "trial " << trial;
    const Eigen::VectorXd x = solver.result().x();
    EXPECT_LT((x - oracle.x).lpNorm<Eigen::Infinity>(),
              1e-8 * std::max(1.0, oracle.x.lpNorm<Eigen::Infinity>()))
        << "trial " << trial;
    const double f_oracle = objective(p, oracle.x);
    EXPECT_NEAR(solver.result().objective, f_oracle, 1e-8 * std::max(1.0, std::abs(f_oracle)));
  }
  std::printf("enumeration: %d feasible, %d infeasible\n", feasible, infeasible);
  EXPECT_GT(feasible, 200);
  EXPECT_GT(infeasible, 50);
}

// ---- Constructed infeasible and degenerate problems -----------------------------------------

QpProblem identity_problem(int n, int m, double target) {
  QpProblem p(n, m);
  p.H().setIdentity();
  p.g().setConstant(-target);  // unconstrained minimiser x = target
  p.A().setZero();
  return p;
}

TEST(QpSolver, ContradictingRowsAreInfeasible) {
  QpProblem p = identity_problem(2, 2, 0.0);
  p.A() << 1.0, 1.0, 1.0, 1.0;
  p.lbA()[0] = 2.0;
  p.ubA()[1] = 1.0;
  QpSolver solver(2, 2, untimed());
  EXPECT_EQ(solver.solve(p), QpStatus::kInfeasible);
  // Two equalities on the same row with different values.
  p.lbA() << 1.0, 2.0;
  p.ubA() << 1.0, 2.0;
  EXPECT_EQ(solver.solve(p), QpStatus::kInfeasible);
  // Three half-planes with empty intersection.
  QpProblem t = identity_problem(2, 3, 0.0);
  t.A() << 1.0, 0.0, 0.0, 1.0, -1.0, -1.0;
  t.lbA() << 1.0, 1.0, -1.5;
  QpSolver solver3(2, 3, untimed());
  EXPECT_EQ(solver3.solve(t), QpStatus::kInfeasible);
}

TEST(QpSolver, BoundsAgainstRowsAreInfeasible) {
  QpProblem p = identity_problem(3, 1, 0.5);
  p.lb().setZero();
  p.ub().setOnes();
  p.A() << 1.0, 1.0, 1.0;
  p.lbA()[0] = 3.5;
  QpSolver solver(3, 1, untimed());
  EXPECT_EQ(solver.solve(p), QpStatus::kInfeasible);
  p.lbA()[0] = 3.0;  // exactly the corner: feasible
  ASSERT_EQ(solver.solve(p), QpStatus::kOptimal);
  EXPECT_NEAR(solver.result().x()[0], 1.0, 1e-12);
  EXPECT_TRUE(check_kkt(p, solver.result(), 1e-10));
  // A zero row whose bounds exclude 0.
  p.A().setZero();
  p.lbA()[0] = 1.0;
  EXPECT_EQ(solver.solve(p), QpStatus::kInfeasible);
}

TEST(QpSolver, InvalidInputIsRejected) {
  QpProblem p = identity_problem(2, 1, 0.0);
  QpSolver solver(2, 1, untimed());
  p.lb()[0] = 1.0;
  p.ub()[0] = 0.0;
  EXPECT_EQ(solver.solve(p), QpStatus::kInvalidInput);
  p.lb()[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(solver.solve(p), QpStatus::kInvalidInput);
  p.lb()[0] = -kInf;
  p.lbA()[0] = 2.0;
  p.ubA()[0] = 1.0;
  EXPECT_EQ(solver.solve(p), QpStatus::kInvalidInput);
  p.lbA()[0] = -kInf;
  p.H()(1, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(solver.solve(p), QpStatus::kInvalidInput);
  p.H()(1, 1) = -1.0;  // not positive definite
  EXPECT_EQ(solver.solve(p), QpStatus::kNumericalFailure);
  QpProblem big = identity_problem(3, 1, 0.0);
  EXPECT_EQ(solver.solve(big), QpStatus::kInvalidInput);  // beyond capacity
}

TEST(QpSolver, DegenerateProblemsDoNotCycle) {
  QpSolver solver(4, 40, untimed());
  // 20 rows through the point (1, 1), all active or weakly active at the optimum.
  {
    QpProblem p = identity_problem(2, 20, 3.0);
    for (int i = 0; i < 20; ++i) {
      const double angle = 0.05 * i;
      p.A()(i, 0) = std::cos(angle);
      p.A()(i, 1) = std::sin(angle);
      p.ubA()[i] = std::cos(angle) + std::sin(angle);
    }
    ASSERT_EQ(solver.solve(p), QpStatus::kOptimal);
    EXPECT_NEAR(solver.result().x()[0], 1.0, 1e-10);
    EXPECT_NEAR(solver.result().x()[1], 1.0, 1e-10);
    EXPECT_LT(solver.result().nwsr, 40);
    EXPECT_TRUE(check_kkt(p, solver.result(), 1e-9));
  }
  // Duplicate rows, a row duplicating a bound, fixed variables, consistent redundant equalities.
  {
    QpProblem p = identity_problem(4, 6, 2.0);
    p.A().row(0) << 1.0, 1.0, 0.0, 0.0;
    p.A().row(1) << 1.0, 1.0, 0.0, 0.0;
    p.A().row(2) << 1.0, 0.0, 0.0, 0.0;
    p.A().row(3) << 0.0, 0.0, 1.0, 1.0;
    p.A().row(4) << 0.0, 0.0, 2.0, 2.0;
    p.A().row(5) << 0.0, 0.0, 1.0, 0.0;
    p.ubA()[0] = p.ubA()[1] = 1.0;  // x0 + x1 <= 1, twice
    p.ub()[0] = 0.25;
    p.ubA()[2] = 0.25;               // x0 <= 0.25 as bound and as row
    p.lbA()[3] = p.ubA()[3] = 1.0;   // x2 + x3 = 1
    p.lbA()[4] = p.ubA()[4] = 2.0;   // the same equality, scaled
    p.lb()[2] = p.ub()[2] = 0.25;    // x2 fixed
    p.lbA()[5] = p.ubA()[5] = 0.25;  // and fixed again by a row
    ASSERT_EQ(solver.solve(p), QpStatus::kOptimal);
    const auto x = solver.result().x();
    EXPECT_NEAR(x[0], 0.25, 1e-12);
    EXPECT_NEAR(x[1], 0.75, 1e-12);
    EXPECT_NEAR(x[2], 0.25, 1e-12);
    EXPECT_NEAR(x[3], 0.75, 1e-12);
    EXPECT_TRUE(check_kkt(p, solver.result(), 1e-9));
    EXPECT_LT(solver.result().nwsr, 20);
  }
  // Nearly parallel rows (1e-9 apart), both binding near the optimum.
  {
    QpProblem p = identity_problem(2, 2, 3.0);
    p.A() << 1.0, 1.0, 1.0, 1.0 + 1e-9;
    p.ubA() << 2.0, 2.0;
    ASSERT_EQ(solver.solve(p), QpStatus::kOptimal);
    EXPECT_NEAR(solver.result().x()[0] + solver.result().x()[1], 2.0, 1e-8);
    EXPECT_TRUE(check_kkt(p, solver.result(), 1e-8));
  }
  // Random degenerate problems: many duplicated rows and equalities through one point.
  std::mt19937 rng(99);
  std::normal_distribution<double> normal(0.0, 1.0);
  QpSolver big(20, 80, untimed());
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 2 + trial % 15;
    const int m = 4 * n;
    QpProblem p = random_problem(rng, n, m, ProblemOptions{});
    Eigen::VectorXd x0(n);
    for (int i = 0; i < n; ++i) {
      x0[i] = normal(rng);
    }
    for (int r = 0; r < m; ++r) {
      if (r % 3 == 1) {
        p.A().row(r) = p.A().row(r - 1);  // duplicates
      }
      const double v = p.A().row(r).dot(x0);
      p.lbA()[r] = r % 5 == 0 ? v : -kInf;  // equalities through x0 (consistent, redundant)
      p.ubA()[r] = v;                       // every row passes through x0
    }
    for (int i = 0; i < n; ++i) {
      p.lb()[i] = i % 4 == 0 ? x0[i] : -kInf;
      p.ub()[i] = i % 4 == 0 ? x0[i] : kInf;
    }
    ASSERT_EQ(big.solve(p), QpStatus::kOptimal)
        << "trial " << trial << " nwsr " << big.result().nwsr << " time "
        << big.result().solve_time;
    EXPECT_TRUE(check_kkt(p, big.result(), 1e-8)) << "trial " << trial;
    EXPECT_LT(big.result().nwsr, 10 * (n + m)) << "trial " << trial;
  }
}

// 10 variables, 30 rows, every bound and row finite: solves take several steps.
QpProblem capped_problem(unsigned seed) {
  std::mt19937 rng(seed);
  ProblemOptions options;
  options.free_fraction = 0.0;
  return random_problem(rng, 10, 30, options);
}

TEST(QpSolver, IterationAndTimeCapsAreReported) {
  const QpProblem p = capped_problem(5);
  QpSolver reference(10, 30, untimed());
  ASSERT_EQ(reference.solve(p), QpStatus::kOptimal);
  ASSERT_GT(reference.result().nwsr, 1);
  QpSettings settings = untimed();
  settings.max_iterations = 1;
  QpSolver capped(10, 30, settings);
  EXPECT_EQ(capped.solve(p), QpStatus::kIterationLimit);
  EXPECT_TRUE(capped.result().iteration_limit_hit);
  EXPECT_FALSE(capped.result().time_limit_hit);
  EXPECT_LE(capped.result().nwsr, 1);
  settings.max_iterations = 1000;
  settings.max_time = 0.0;
  QpSolver timed(10, 30, settings);
  EXPECT_EQ(timed.solve(p), QpStatus::kTimeLimit);
  EXPECT_TRUE(timed.result().time_limit_hit);
  EXPECT_FALSE(timed.result().iteration_limit_hit);
  EXPECT_STREQ(to_string(timed.result().status), "time limit");
}

// A replayed time cap (solve's time_cap_step): the solve ends with kTimeLimit before that step,
// whatever the clock, and the same cap gives the same iterate; a cap past the last step changes
// nothing.
TEST(QpSolver, ReplayedTimeCapStopsAtTheGivenStep) {
  const QpProblem p = capped_problem(11);
  QpSolver full(10, 30, untimed());
  ASSERT_EQ(full.solve(p), QpStatus::kOptimal);
  const int steps = full.result().steps;
  ASSERT_GT(steps, 2);
  for (int cap = 0; cap < steps; ++cap) {
    QpSolver a(10, 30, untimed()), b(10, 30, untimed());
    ASSERT_EQ(a.solve(p, cap), QpStatus::kTimeLimit) << "cap " << cap;
    EXPECT_TRUE(a.result().time_limit_hit);
    EXPECT_EQ(a.result().steps, cap);
    ASSERT_EQ(b.solve(p, cap), QpStatus::kTimeLimit);
    EXPECT_TRUE(a.result().x() == b.result().x()) << "cap " << cap;
    EXPECT_FALSE(a.result().x() == full.result().x()) << "cap " << cap;
  }
  QpSolver past(10, 30, untimed());
  ASSERT_EQ(past.solve(p, steps), QpStatus::kOptimal);
  EXPECT_TRUE(past.result().x() == full.result().x());
  // A live cap (max_time 0) is recorded at the step a replay gives back.
  QpSettings timed = untimed();
  timed.max_time = 0.0;
  QpSolver live(10, 30, timed);
  ASSERT_EQ(live.solve(p), QpStatus::kTimeLimit);
  QpSolver replayed(10, 30, untimed());
  ASSERT_EQ(replayed.solve(p, live.result().steps), QpStatus::kTimeLimit);
  EXPECT_TRUE(replayed.result().x() == live.result().x());
}

// ---- Warm start on a drifting sequence -------------------------------------------------------

// Two 7-dof arms: H = J'J + lambda I with J block diagonal 2 x (6x7), unit-ish rows.
class DriftingSequence {
 public:
  DriftingSequence(int n, int m, unsigned seed)
      : rng_(seed), p_(n, m), jac_(Eigen::MatrixXd::Zero(12, n)) {
    for (int arm = 0; arm < 2; ++arm) {
      for (int i = 0; i < 6; ++i) {
        for (int j = 0; j < n / 2; ++j) {
          jac_(6 * arm + i, arm * (n / 2) + j) = normal_(rng_);
        }
      }
    }
    for (int i = 0; i < n; ++i) {
      p_.g()[i] = normal_(rng_);
    }
    for (int r = 0; r < m; ++r) {
      for (int j = 0; j < n; ++j) {
        p_.A()(r, j) = normal_(rng_);
      }
      p_.A().row(r).normalize();
    }
    p_.lb().setConstant(-0.5);
    p_.ub().setConstant(0.5);
    update_h();
    // Rows pass near a point well inside the box, so the sequence stays feasible.
    const Eigen::VectorXd x_free = -p_.H().llt().solve(p_.g());
    const Eigen::VectorXd x_inside = 0.5 * x_free.cwiseMax(-0.5).cwiseMin(0.5);
    for (int r = 0; r < m; ++r) {
      p_.lbA()[r] = -kInf;
      p_.ubA()[r] = p_.A().row(r).dot(x_inside) + 0.05 + 0.2 * std::abs(normal_(rng_));
    }
  }

  const QpProblem& problem() const { return p_; }

  void step(double size) {
    jac_ += size * Eigen::MatrixXd::NullaryExpr(jac_.rows(), jac_.cols(), [&] {
                     return normal_(rng_);
                   }).cwiseProduct((jac_.array() != 0.0).cast<double>().matrix());
    update_h();
    for (int i = 0; i < p_.n(); ++i) {
      p_.g()[i] += size * normal_(rng_);
    }
    for (int r = 0; r < p_.m(); ++r) {
      for (int j = 0; j < p_.n(); ++j) {
        p_.A()(r, j) += size * normal_(rng_);
      }
      p_.ubA()[r] += size * normal_(rng_);
    }
  }

 private:
  void update_h() {
    p_.H() = jac_.transpose() * jac_ + 1e-3 * Eigen::MatrixXd::Identity(p_.n(), p_.n());
  }

  std::mt19937 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  QpProblem p_;
  Eigen::MatrixXd jac_;
};

TEST(QpSolver, WarmStartGivesColdAnswersWithFewerChanges) {
  DriftingSequence sequence(14, 30, 11);
  QpSolver cold(14, 30, untimed(false));
  QpSolver warm(14, 30, untimed());
  long cold_total = 0;
  long warm_total = 0;
  int active_total = 0;
  for (int step = 0; step < 1000; ++step) {
    sequence.step(1e-3);
    const QpProblem& p = sequence.problem();
    ASSERT_EQ(cold.solve(p), QpStatus::kOptimal) << "step " << step;
    ASSERT_EQ(warm.solve(p), QpStatus::kOptimal) << "step " << step;
    EXPECT_EQ(warm.result().warm_started, step > 0);
    const Eigen::VectorXd xc = cold.result().x();
    const Eigen::VectorXd xw = warm.result().x();
    ASSERT_LT((xc - xw).lpNorm<Eigen::Infinity>(),
              1e-8 * std::max(1.0, xc.lpNorm<Eigen::Infinity>()))
        << "step " << step;
    EXPECT_TRUE(check_kkt(p, warm.result(), 1e-8)) << "step " << step;
    cold_total += cold.result().nwsr;
    warm_total += warm.result().nwsr;
    active_total += cold.result().nac;
  }
  std::printf("nwsr over 1000 steps: cold %ld, warm %ld (mean active %.1f)\n", cold_total,
              warm_total, active_total / 1000.0);
  EXPECT_GT(active_total, 2000);  // a handful active: the comparison means something
  EXPECT_LT(static_cast<double>(warm_total), 0.3 * static_cast<double>(cold_total));
  // After reset_warm_start() the solve is cold again.
  warm.reset_warm_start();
  ASSERT_EQ(warm.solve(sequence.problem()), QpStatus::kOptimal);
  EXPECT_FALSE(warm.result().warm_started);
}

// Random problems (equalities, free rows, conditioning to 1e8, duplicated rows) each perturbed
// step by step, from tiny changes (the last working set stays optimal) to large ones (it does
// not): every warm-started answer is a KKT point with the cold-start objective.
TEST(QpSolver, WarmStartOnPerturbedRandomProblemsMeetsKkt) {
  std::mt19937 rng(20261213);
  std::uniform_int_distribution<int> pick_n(1, 24);
  std::uniform_int_distribution<int> pick_m(0, 48);
  std::uniform_int_distribution<int> pick_cond(0, 8);
  std::normal_distribution<double> normal(0.0, 1.0);
  QpSolver warm(24, 48, untimed());
  QpSolver cold(24, 48, untimed(false));
  int unchanged = 0;  // warm solves that kept the last working set as it was
  int changed = 0;
  for (int trial = 0; trial < 500; ++trial) {
    const int n = pick_n(rng);
    const int m = pick_m(rng);
    ProblemOptions options;
    options.log10_condition = pick_cond(rng);
    options.equality_fraction = 0.1;
    QpProblem p = random_problem(rng, n, m, options);
    if (trial % 5 == 0 && m >= 2) {
      p.A().row(1) = p.A().row(0);  // a dependent pair, both possibly active
      p.lbA()[1] = p.lbA()[0];
      p.ubA()[1] = p.ubA()[0];
    }
    warm.reset_warm_start();
    const Eigen::MatrixXd H0 = p.H();
    for (int step = 0; step < 12; ++step) {
      const double size = step % 3 == 0 ? 1e-1 : (step % 3 == 1 ? 1e-3 : 1e-7);
      Eigen::MatrixXd E = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return normal(rng); });
      p.H() = H0 + size * H0.norm() / n * 0.5 * (E * E.transpose()) / n;  // stays convex
      for (int i = 0; i < n; ++i) {
        p.g()[i] += size * (1.0 + std::abs(p.g()[i])) * normal(rng);
      }
      for (int r = 0; r < m; ++r) {
        const double shift = size * (1.0 + p.A().row(r).norm()) * normal(rng);
        p.lbA()[r] = p.lbA()[r] == p.ubA()[r] ? p.lbA()[r] : p.lbA()[r] - std::abs(shift);
      }
      ASSERT_EQ(cold.solve(p), QpStatus::kOptimal) << "trial " << trial << " step " << step;
      ASSERT_EQ(warm.solve(p), QpStatus::kOptimal) << "trial " << trial << " step " << step;
      ASSERT_TRUE(check_kkt(p, warm.result(), 1e-8))
          << "trial " << trial << " step " << step << " n " << n << " m " << m;
      // The objective's own rounding scale: its terms can be 1e9 and cancel to O(1).
      const double f_cold = cold.result().objective;
      const Eigen::VectorXd xc = cold.result().x();
      const double f_scale = std::max({1.0, std::abs(xc.dot(p.H() * xc)), std::abs(p.g().dot(xc))});
      ASSERT_NEAR(warm.result().objective, f_cold, 1e-8 * f_scale)
          << "trial " << trial << " step " << step;
      if (step > 0 && warm.result().nac > 0) {
        (warm.result().nwsr == 0 ? unchanged : changed) += 1;
      }
    }
  }
  std::printf("warm solves with active constraints: %d kept the working set, %d changed it\n",
              unchanged, changed);
  EXPECT_GT(unchanged, 1000);  // both ways through a warm start are taken many times
  EXPECT_GT(changed, 500);
}

// ---- No heap allocation in solve() -----------------------------------------------------------

TEST(QpSolver, SolveDoesNotAllocate) {
  IKINQP_SKIP_IF_ALLOCATIONS_UNCOUNTED();
  // Positive control: the counter sees operator new and Eigen's malloc.
  g_allocations = 0;
  g_counting = true;
  {
    std::vector<int> v(100);
    Eigen::VectorXd e(100);
    v[0] = 1;
    e[0] = 1.0;
    EXPECT_EQ(v[0] + static_cast<int>(e[0]), 2);
  }
  g_counting = false;
  EXPECT_GE(g_allocations.load(), 2);

  DriftingSequence sequence(28, 80, 3);
  QpSolver solver(64, 512, untimed());
  QpProblem infeasible = identity_problem(2, 2, 0.0);
  infeasible.A() << 1.0, 1.0, 1.0, 1.0;
  infeasible.lbA()[0] = 2.0;
  infeasible.ubA()[1] = 1.0;
  QpProblem invalid = identity_problem(2, 0, 0.0);
  invalid.lb()[0] = 1.0;
  invalid.ub()[0] = 0.0;
  g_allocations = 0;
  g_counting = true;
  int optimal = 0;
  for (int step = 0; step < 50; ++step) {
    if (step % 10 == 0) {
      solver.reset_warm_start();
    }
    optimal += solver.solve(sequence.problem()) == QpStatus::kOptimal ? 1 : 0;
    solver.solve(infeasible);
    solver.solve(invalid);
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_EQ(optimal, 50);
}

}  // namespace
}  // namespace ikinqp
