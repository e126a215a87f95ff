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

int row_outside_bounds(const QpProblem& qp, double margin) noexcept {
  const auto A = qp.A();
  const auto lb = qp.lb();
  const auto ub = qp.ub();
  for (int i = 0; i < qp.m(); ++i) {
    const double lo = qp.lbA()[i];
    const double hi = qp.ubA()[i];
    if (lo == -kInf && hi == kInf) continue;
    double largest = 0.0;   // max of a_i'x over the bounds
    double smallest = 0.0;  // min
    double scale = 1.0;
    for (int j = 0; j < qp.n(); ++j) {
      const double a = A(i, j);
      if (a == 0.0) continue;
      largest += a > 0.0 ? a * ub[j] : a * lb[j];
      smallest += a > 0.0 ? a * lb[j] : a * ub[j];
      scale += std::abs(a) * std::fmax(1.0, std::fmax(std::abs(lb[j]), std::abs(ub[j])));
    }
    // An infinite bound makes its sum infinite (never below lo) or NaN: no proof either way.
    if (largest < lo - margin * (scale + std::abs(lo))) return i;
    if (smallest > hi + margin * (scale + std::abs(hi))) return i;
  }
  return -1;
}

}  // namespace ikinqp
