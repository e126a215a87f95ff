// A dense QP  min 1/2 x'Hx + g'x  s.t.  lb <= x <= ub,  lbA <= Ax <= ubA,  with storage sized once.
#pragma once

#include <Eigen/Core>

namespace ikinqp {

// Storage is allocated for capacities (max_n, max_m) at construction; resize() only changes the
// active sizes, so a controller can refill the same problem every cycle without allocating.
// Accessors return views of the active size. A missing bound is +-infinity; lb == ub (or
// lbA == ubA) makes an equality.
class QpProblem {
 public:
  using MatrixView = Eigen::Block<Eigen::MatrixXd>;
  using ConstMatrixView = Eigen::Block<const Eigen::MatrixXd>;
  using VectorView = Eigen::VectorBlock<Eigen::VectorXd>;
  using ConstVectorView = Eigen::VectorBlock<const Eigen::VectorXd>;

  // Active sizes start at (max_n, max_m); H = I, g = 0, A = 0, all bounds infinite.
  QpProblem(int max_n, int max_m);

  // Requires 0 <= n <= max_n(), 0 <= m <= max_m() (clamped otherwise). Keeps stored values.
  void resize(int n, int m) noexcept;

  int n() const noexcept { return n_; }
  int m() const noexcept { return m_; }
  int max_n() const noexcept { return static_cast<int>(g_.size()); }
  int max_m() const noexcept { return static_cast<int>(lbA_.size()); }

  MatrixView H() noexcept { return H_.topLeftCorner(n_, n_); }
  VectorView g() noexcept { return g_.head(n_); }
  VectorView lb() noexcept { return lb_.head(n_); }
  VectorView ub() noexcept { return ub_.head(n_); }
  MatrixView A() noexcept { return A_.topLeftCorner(m_, n_); }
  VectorView lbA() noexcept { return lbA_.head(m_); }
  VectorView ubA() noexcept { return ubA_.head(m_); }

  ConstMatrixView H() const noexcept { return H_.topLeftCorner(n_, n_); }
  ConstVectorView g() const noexcept { return g_.head(n_); }
  ConstVectorView lb() const noexcept { return lb_.head(n_); }
  ConstVectorView ub() const noexcept { return ub_.head(n_); }
  ConstMatrixView A() const noexcept { return A_.topLeftCorner(m_, n_); }
  ConstVectorView lbA() const noexcept { return lbA_.head(m_); }
  ConstVectorView ubA() const noexcept { return ubA_.head(m_); }

  // Sets every bound of the active size to +-infinity (no constraint).
  void clear_bounds() noexcept;

 private:
  int n_ = 0;
  int m_ = 0;
  Eigen::MatrixXd H_;
  Eigen::VectorXd g_;
  Eigen::VectorXd lb_;
  Eigen::VectorXd ub_;
  Eigen::MatrixXd A_;
  Eigen::VectorXd lbA_;
  Eigen::VectorXd ubA_;
};

// A row that the bounds alone keep out of its range: over lb <= x <= ub, the largest a_i'x is
// below lbA_i, or the smallest above ubA_i, by more than `margin` times the magnitudes involved
// (1 + |bound| + sum_j |a_ij| max(1, |lb_j|, |ub_j|)). The row and the bounds then prove the QP
// infeasible (a Farkas certificate), however tolerant the solver. -1 when no single row does.
int row_outside_bounds(const QpProblem& qp, double margin) noexcept;
// The same test for one row.
bool row_unreachable(const QpProblem& qp, int row, double margin) noexcept;

}  // namespace ikinqp
