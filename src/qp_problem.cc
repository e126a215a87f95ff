#include "ikinqp/qp_problem.h"

#include <algorithm>
#include <cassert>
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

}  // namespace ikinqp
