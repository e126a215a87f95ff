#include "ikinqp/qp_problem.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

namespace ikinqp {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

QpProblem::QpProblem(int max_n, int max_m)
    : n_(std::max(max_n, 0)),
      m_(std::max(max_m, 0)),
      H_(Eigen::MatrixXd::Identity(n_, n_)),
      g_(Eigen::VectorXd::Zero(n_)),
      lb_(Eigen::VectorXd::Constant(n_, -kInf)),
      ub_(Eigen::VectorXd::Constant(n_, kInf)),
      A_(Eigen::MatrixXd::Zero(m_, n_)),
      lbA_(Eigen::VectorXd::Constant(m_, -kInf)),
      ubA_(Eigen::VectorXd::Constant(m_, kInf)) {}

void QpProblem::resize(int n, int m) noexcept {
  assert(n >= 0 && n <= max_n() && m >= 0 && m <= max_m());
  n_ = std::clamp(n, 0, max_n());
  m_ = std::clamp(m, 0, max_m());
}

void QpProblem::clear_bounds() noexcept {
  lb().setConstant(-kInf);
  ub().setConstant(kInf);
  lbA().setConstant(-kInf);
  ubA().setConstant(kInf);
}

bool row_unreachable(const QpProblem& qp, int row, double margin) noexcept {
  const double lbA = qp.lbA()[row];
  const double ubA = qp.ubA()[row];
  if (lbA == -kInf && ubA == kInf) return false;
  const auto A = qp.A();
  const auto lb = qp.lb();
  const auto ub = qp.ub();
  double largest = 0.0;   // max of a_i'x over the bounds
  double smallest = 0.0;  // min
  double scale = 1.0;
  for (int j = 0; j < qp.n(); ++j) {
    const double a = A(row, j);
    if (a == 0.0) continue;
    const double l = lb[j];
    const double u = ub[j];
    largest += a > 0.0 ? a * u : a * l;
    smallest += a > 0.0 ? a * l : a * u;
    // std::max, not std::fmax: a libm call each, and the sums above are NaN-safe already.
    scale += std::abs(a) * std::max({1.0, std::abs(l), std::abs(u)});
  }
  // An infinite bound makes its sum infinite (never past the bound) or NaN: no proof.
  return largest < lbA - margin * (scale + std::abs(lbA)) ||
         smallest > ubA + margin * (scale + std::abs(ubA));
}

int row_outside_bounds(const QpProblem& qp, double margin) noexcept {
  for (int i = 0; i < qp.m(); ++i) {
    if (row_unreachable(qp, i, margin)) return i;
  }
  return -1;
}

}  // namespace ikinqp
