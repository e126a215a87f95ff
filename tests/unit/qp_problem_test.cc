#include "ikinqp/qp_problem.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "ikinqp/qp_solver.h"
#include "qp_fixture.h"

namespace ikinqp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(QpProblem, StartsAtCapacityWithNoConstraints) {
  const QpProblem p(4, 6);
  EXPECT_EQ(p.n(), 4);
  EXPECT_EQ(p.m(), 6);
  EXPECT_EQ(p.max_n(), 4);
  EXPECT_EQ(p.max_m(), 6);
  EXPECT_TRUE(p.H().isIdentity());
  EXPECT_TRUE(p.g().isZero());
  EXPECT_TRUE((p.lb().array() == -kInf).all());
  EXPECT_TRUE((p.ubA().array() == kInf).all());
}

TEST(QpProblem, ResizeKeepsStorageAndViewsHaveActiveSize) {
  QpProblem p(5, 8);
  p.A()(1, 2) = 3.0;
  p.lbA()[1] = -2.0;
  const double* storage = p.A().data();
  p.resize(3, 2);
  EXPECT_EQ(p.A().rows(), 2);
  EXPECT_EQ(p.A().cols(), 3);
  EXPECT_EQ(p.H().rows(), 3);
  EXPECT_EQ(p.g().size(), 3);
  EXPECT_EQ(p.ubA().size(), 2);
  EXPECT_EQ(p.A().data(), storage);
  EXPECT_EQ(p.A()(1, 2), 3.0);
  EXPECT_EQ(p.lbA()[1], -2.0);
  p.resize(5, 8);
  EXPECT_EQ(p.A()(1, 2), 3.0);
  const QpProblem& view = p;
  EXPECT_EQ(view.A().rows(), 8);
  p.lb().setZero();
  p.clear_bounds();
  EXPECT_TRUE((view.lb().array() == -kInf).all());
}

TEST(QpProblem, RowOutsideBoundsFindsARowTheBoundsCannotReach) {
  QpProblem p(2, 3);
  p.lb().setZero();
  p.ub().setOnes();
  p.A() << 1, 0,  //
      1, 1,       //
      1, -1;
  p.lbA() << 0.5, 2.0, -kInf;  // row 1 reaches 2 at (1, 1) exactly
  p.ubA() << kInf, kInf, 0.0;
  EXPECT_EQ(row_outside_bounds(p, 1e-8), -1);
  p.lbA()[1] = 2.0 + 1e-6;  // beyond the margin's 1e-8 (1 + 2 + 2)
  EXPECT_EQ(row_outside_bounds(p, 1e-8), 1);
  p.lbA()[1] = 2.0 + 1e-9;  // within it: the solver could call it solved
  EXPECT_EQ(row_outside_bounds(p, 1e-8), -1);
  p.lbA()[1] = 2.0;
  p.ubA()[2] = -1.5;  // x0 - x1 >= -1 over the box
  EXPECT_EQ(row_outside_bounds(p, 1e-8), 2);
  EXPECT_TRUE(row_unreachable(p, 2, 1e-8));  // the same test row by row
  EXPECT_FALSE(row_unreachable(p, 0, 1e-8));
  EXPECT_FALSE(row_unreachable(p, 1, 1e-8));
  p.lb()[1] = -kInf;  // x1 unbounded below: x0 - x1 can be anything large, no longer a proof
  p.ub()[1] = kInf;
  EXPECT_EQ(row_outside_bounds(p, 1e-8), -1);
}

// The solver is the oracle. Each trial puts one row's bound at what the box reaches plus an
// offset of either sign from 1e-12 to 1e-3 (the other rows well inside): a QP the check calls
// infeasible the solver finds infeasible, and a row the box reaches is never called a proof.
TEST(QpProblem, RowOutsideBoundsNeverRejectsAQpTheSolverSolves) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int n = 6;
  const int m = 8;
  QpProblem p(n, m);
  // The oracle has no time cap: under the sanitizers beside other tests a solve took over the
  // default 1 ms and stopped at kTimeLimit.
  QpSolver solver(n, m, testing::untimed());
  int proved = 0;
  int solved = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const Eigen::MatrixXd r = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return u(rng); });
    p.H() = r * r.transpose() + Eigen::MatrixXd::Identity(n, n);
    p.g() = Eigen::VectorXd::NullaryExpr(n, [&] { return u(rng); });
    p.lb() = Eigen::VectorXd::NullaryExpr(n, [&] { return -0.5 + 0.5 * u(rng); });
    p.ub() = p.lb() + Eigen::VectorXd::NullaryExpr(n, [&] { return 1.0 + u(rng); });
    p.A() = Eigen::MatrixXd::NullaryExpr(m, n, [&] { return u(rng); });
    const int tight = trial % m;
    const double offset = (trial % 2 == 0 ? 1.0 : -1.0) * std::pow(10.0, -7.5 + 4.5 * u(rng));
    for (int i = 0; i < m; ++i) {
      double reach = 0.0;
      for (int j = 0; j < n; ++j) {
        reach += std::max(p.A()(i, j) * p.lb()[j], p.A()(i, j) * p.ub()[j]);
      }
      p.lbA()[i] = i == tight ? reach + offset : reach - 10.0;
      p.ubA()[i] = kInf;
    }
    const int row = row_outside_bounds(p, 1e-8);
    const QpStatus status = solver.solve(p);
    if (offset < 0.0) {
      EXPECT_EQ(row, -1) << "trial " << trial << ": the box reaches every row";
    }
    if (row >= 0) {
      ++proved;
      EXPECT_EQ(row, tight);
      EXPECT_EQ(status, QpStatus::kInfeasible) << "trial " << trial << ", offset " << offset;
    }
    if (status == QpStatus::kOptimal) ++solved;
  }
  EXPECT_GT(proved, 300);
  EXPECT_GT(solved, 900);
}

}  // namespace
}  // namespace ikinqp
