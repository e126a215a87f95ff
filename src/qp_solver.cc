// Goldfarb-Idnani dual active-set method (Math. Programming 27, 1983), written for this project.
//
// With H = LL' and J = L^-T Q, the working-set normals N satisfy J'N = [R; 0] (R upper
// triangular), so J1 spans the normals and J2 their H-orthogonal complement. A violated
// constraint p with normal n_p enters along the primal step z = J2 J2'n_p and the dual step
// r = R^-1 J1'n_p; a working-set constraint whose multiplier would turn negative first leaves
// (partial step). Every step keeps the iterate optimal for the working set with multipliers >= 0,
// so the dual objective never decreases and the method cannot cycle on degenerate data.
// Bounds are constraints with normal +-e_i, so J'n_p is a row of J (O(n) instead of O(n^2)).
#include "ikinqp/qp_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

namespace ikinqp {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double seconds_since(std::chrono::steady_clock::time_point start) noexcept {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Plane rotation [c s; -s c] that maps (a, b) to (h, 0); returns false when b is already 0.
bool givens(double a, double b, double& c, double& s, double& h) noexcept {
  if (b == 0.0) {
    return false;
  }
  h = std::sqrt(a * a + b * b);  // entries are O(1..1e8): no overflow concern, 5x faster than hypot
  c = a / h;
  s = b / h;
  return true;
}

// Applies the rotation to two columns: left' = c left + s right, right' = -s left + c right.
void rotate_columns(double* left, double* right, int n, double c, double s) noexcept {
  for (int i = 0; i < n; ++i) {
    const double a = left[i];
    const double b = right[i];
    left[i] = c * a + s * b;
    right[i] = -s * a + c * b;
  }
}

}  // namespace

const char* to_string(QpStatus status) noexcept {
  switch (status) {
    case QpStatus::kOptimal:
      return "optimal";
    case QpStatus::kInfeasible:
      return "infeasible";
    case QpStatus::kIterationLimit:
      return "iteration limit";
    case QpStatus::kTimeLimit:
      return "time limit";
    case QpStatus::kNumericalFailure:
      return "numerical failure";
    case QpStatus::kInvalidInput:
      return "invalid input";
  }
  return "unknown";
}

QpResult::QpResult(int max_n, int max_m)
    : x_(Eigen::VectorXd::Zero(std::max(max_n, 0))),
      bound_multipliers_(Eigen::VectorXd::Zero(std::max(max_n, 0))),
      row_multipliers_(Eigen::VectorXd::Zero(std::max(max_m, 0))) {}

QpSolver::QpSolver(int max_n, int max_m, const QpSettings& settings)
    : max_n_(std::max(max_n, 0)),
      max_m_(std::max(max_m, 0)),
      settings_(settings),
      result_(max_n_, max_m_),
      L_(Eigen::MatrixXd::Zero(max_n_, max_n_)),
      J_(Eigen::MatrixXd::Zero(max_n_, max_n_)),
      R_(Eigen::MatrixXd::Zero(max_n_, max_n_)),
      V_(Eigen::MatrixXd::Zero(max_n_, max_n_)),
      inv_diag_(Eigen::VectorXd::Zero(max_n_)),
      perm_(Eigen::VectorXi::LinSpaced(max_n_, 0, max_n_ - 1)),
      iperm_(Eigen::VectorXi::LinSpaced(max_n_, 0, max_n_ - 1)),
      tau_(Eigen::VectorXd::Zero(max_n_)),
      AT_(Eigen::MatrixXd::Zero(max_n_, max_m_)),
      row_norm2_(Eigen::VectorXd::Zero(max_m_)),
      row_value_(Eigen::VectorXd::Zero(max_m_)),
      row_lower_(Eigen::VectorXd::Zero(max_m_)),
      row_upper_(Eigen::VectorXd::Zero(max_m_)),
      row_index_(Eigen::VectorXi::Zero(max_m_)),
      row_slot_(Eigen::VectorXi::Constant(max_m_, -1)),
      x_(Eigen::VectorXd::Zero(max_n_)),
      u_(Eigen::VectorXd::Zero(max_n_)),
      d_(Eigen::VectorXd::Zero(max_n_)),
      z_(Eigen::VectorXd::Zero(max_n_)),
      r_(Eigen::VectorXd::Zero(max_n_)),
      work_(Eigen::VectorXd::Zero(max_n_)),
      work2_(Eigen::VectorXd::Zero(std::max(max_n_, max_m_))),
      active_id_(Eigen::VectorXi::Zero(max_n_)),
      active_side_(Eigen::VectorXi::Zero(max_n_)),
      state_(Eigen::VectorXi::Zero(max_n_ + max_m_)),
      previous_id_(Eigen::VectorXi::Zero(max_n_)),
      previous_side_(Eigen::VectorXi::Zero(max_n_)) {}

void QpSolver::reset_warm_start() noexcept {
  previous_n_ = -1;
  previous_m_ = -1;
  previous_q_ = 0;
}

void QpSolver::remap_rows(std::span<const int> new_row, int m) noexcept {
  if (previous_n_ < 0) return;
  int kept = 0;
  for (int k = 0; k < previous_q_; ++k) {
    int id = previous_id_[k];
    if (id >= previous_n_) {
      const auto row = static_cast<std::size_t>(id - previous_n_);
      if (row >= new_row.size() || new_row[row] < 0) continue;
      id = previous_n_ + new_row[row];
    }
    previous_id_[kept] = id;
    previous_side_[kept] = previous_side_[k];
    ++kept;
  }
  previous_q_ = kept;
  previous_m_ = m;
}

bool QpSolver::validate(const QpProblem& problem) const noexcept {
  if (n_ > max_n_ || m_ > max_m_) {
    return false;
  }
  // H is checked by factorize() and A by prepare_rows(), which read them anyway.
  if (!problem.g().allFinite()) {
    return false;
  }
  for (int i = 0; i < n_; ++i) {
    const double lo = problem.lb()[i];
    const double hi = problem.ub()[i];
    // !(lo <= hi) also catches NaN.
    if (!(lo <= hi) || lo == kInf || hi == -kInf) {
      return false;
    }
  }
  for (int i = 0; i < m_; ++i) {
    const double lo = problem.lbA()[i];
    const double hi = problem.ubA()[i];
    if (!(lo <= hi) || lo == kInf || hi == -kInf) {
      return false;
    }
  }
  return true;
}

bool QpSolver::factorize(const QpProblem& problem) noexcept {
  const int n = n_;
  const auto H = problem.H();
  const int* p = perm_.data();
  const Eigen::Index ld = L_.outerStride();
  double* L = L_.data();
  // Right-looking Cholesky of P'HP on the lower triangle; every inner loop runs down a
  // contiguous column.
  for (int j = 0; j < n; ++j) {
    for (int i = j; i < n; ++i) {
      L[i + j * ld] = H(p[i], p[j]);
    }
  }
  for (int j = 0; j < n; ++j) {
    double* col_j = L + j * ld;
    const double pivot = col_j[j];
    if (!(pivot > 0.0) || !std::isfinite(pivot)) {
      return false;
    }
    const double root = std::sqrt(pivot);
    col_j[j] = root;
    const double inv = 1.0 / root;
    inv_diag_[j] = inv;
    for (int i = j + 1; i < n; ++i) {
      col_j[i] *= inv;
    }
    for (int k = j + 1; k < n; ++k) {
      const double f = col_j[k];
      // The controller's H is block-diagonal by arm, and so is L (no fill-in across blocks): a
      // zero skips a column that would only subtract zeros.
      if (f == 0.0) continue;
      double* col_k = L + k * ld;
      for (int i = k; i < n; ++i) {
        col_k[i] -= f * col_j[i];
      }
    }
  }
  return true;
}

void QpSolver::forward_solve(double* v, int from, int dim) const noexcept {
  const Eigen::Index ld = L_.outerStride();
  const double* L = L_.data();
  for (int k = from; k < dim; ++k) {
    const double* col_k = L + k * ld;
    const double vk = v[k] * inv_diag_[k];
    v[k] = vk;
    if (vk == 0.0) continue;  // as in factorize: the unit vectors of invert_factor stay sparse
    for (int i = k + 1; i < dim; ++i) {
      v[i] -= vk * col_k[i];
    }
  }
}

void QpSolver::back_solve(double* v, int dim) const noexcept {
  const Eigen::Index ld = L_.outerStride();
  const double* L = L_.data();
  for (int k = dim - 1; k >= 0; --k) {
    const double* col_k = L + k * ld;
    double dot = 0.0;
    for (int i = k + 1; i < dim; ++i) {
      dot += col_k[i] * v[i];
    }
    v[k] = (v[k] - dot) * inv_diag_[k];
  }
}

void QpSolver::invert_factor() noexcept {
  // H^-1 = P L^-T L^-1 P', so J = P L^-T: row perm[j] of J is column j of L^-1 (zero above j).
  const int n = n_;
  double* y = work2_.data();
  for (int j = 0; j < n; ++j) {
    for (int i = j; i < n; ++i) {
      y[i] = 0.0;
    }
    y[j] = 1.0;
    forward_solve(y, j, n);
    const int row = perm_[j];
    for (int i = 0; i < j; ++i) {
      J_(row, i) = 0.0;
    }
    for (int i = j; i < n; ++i) {
      J_(row, i) = y[i];
    }
  }
}

void QpSolver::reflect(int j, double* v, int dim) const noexcept {
  // H_j = I - tau_j w w' with w = (0..0, 1, V(j+1..dim-1, j)).
  const double tau = tau_[j];
  if (tau == 0.0) {
    return;
  }
  const double* w = V_.data() + j * V_.outerStride();
  double dot = v[j];
  for (int i = j + 1; i < dim; ++i) {
    dot += w[i] * v[i];
  }
  dot *= tau;
  v[j] -= dot;
  for (int i = j + 1; i < dim; ++i) {
    v[i] -= dot * w[i];
  }
}

bool QpSolver::qr_append(int q, int dim) noexcept {
  double* w = V_.data() + q * V_.outerStride();
  for (int j = 0; j < q; ++j) {
    reflect(j, w, dim);
  }
  double head2 = 0.0;
  for (int i = 0; i < q; ++i) {
    head2 += w[i] * w[i];
  }
  double tail2 = 0.0;
  for (int i = q + 1; i < dim; ++i) {
    tail2 += w[i] * w[i];
  }
  const double alpha = w[q];
  const double outside2 = alpha * alpha + tail2;
  const double tol = settings_.dependency_tolerance;
  if (!(outside2 > tol * tol * (head2 + outside2))) {
    return false;  // in the span of the columns before it (or not finite)
  }
  if (tail2 == 0.0) {
    tau_[q] = 0.0;
    return true;
  }
  const double beta = alpha >= 0.0 ? -std::sqrt(outside2) : std::sqrt(outside2);
  tau_[q] = (beta - alpha) / beta;
  const double scale = 1.0 / (alpha - beta);
  for (int i = q + 1; i < dim; ++i) {
    w[i] *= scale;
  }
  w[q] = beta;
  return true;
}

void QpSolver::qr_equality_point(double* c, const double* rhs, int q, int dim) noexcept {
  // In y = Q'L'P'x (first dim permuted variables) the objective is 1/2|y|^2 + (Q'L^-1 c)'y and
  // the working set reads R'y1 = rhs: y1 = R^-T rhs, y2 = -c2, u = R^-1 (y1 + c1).
  forward_solve(c, 0, dim);
  for (int j = 0; j < q; ++j) {
    reflect(j, c, dim);
  }
  const auto R = [this](int i, int j) { return V_(i, j); };
  double* y = work_.data();
  for (int j = 0; j < q; ++j) {
    double dot = 0.0;
    for (int i = 0; i < j; ++i) {
      dot += R(i, j) * y[i];
    }
    y[j] = (rhs[j] - dot) / R(j, j);
  }
  for (int i = q; i < dim; ++i) {
    y[i] = -c[i];
  }
  for (int j = q - 1; j >= 0; --j) {
    double dot = 0.0;
    for (int i = j + 1; i < q; ++i) {
      dot += R(j, i) * u_[i];
    }
    u_[j] = (y[j] + c[j] - dot) / R(j, j);
  }
  for (int j = q - 1; j >= 0; --j) {
    reflect(j, y, dim);
  }
  back_solve(y, dim);
  for (int k = 0; k < dim; ++k) {
    x_[perm_[k]] = y[k];
  }
}

QpSolver::RowsStatus QpSolver::prepare_rows(const QpProblem& problem) noexcept {
  m_finite_ = 0;
  bool zero_row_infeasible = false;
  const auto A = problem.A();
  const Eigen::Index lda = A.outerStride();
  for (int i = 0; i < m_; ++i) {
    row_slot_[i] = -1;
    const double lo = problem.lbA()[i];
    const double hi = problem.ubA()[i];
    if (lo == -kInf && hi == kInf) {
      continue;  // far collision pairs: free rows cost this check only
    }
    // Plain strided gather with the norm summed on the way (two sums, to halve the add chain):
    // reading the column back after the stores would stall on store forwarding.
    const double* a = A.data() + i;
    double* c = AT_.data() + m_finite_ * AT_.outerStride();
    double sum0 = 0.0;
    double sum1 = 0.0;
    int j = 0;
    for (; j + 1 < n_; j += 2) {
      const double v0 = a[j * lda];
      const double v1 = a[(j + 1) * lda];
      c[j] = v0;
      c[j + 1] = v1;
      sum0 += v0 * v0;
      sum1 += v1 * v1;
    }
    if (j < n_) {
      const double v = a[j * lda];
      c[j] = v;
      sum0 += v * v;
    }
    const double norm2 = sum0 + sum1;
    if (!std::isfinite(norm2)) {
      return RowsStatus::kInvalid;
    }
    const double zero = settings_.zero_row_tolerance;
    if (norm2 <= zero * zero) {
      // 0 = a'x must lie within the bounds; otherwise no x is feasible.
      if (lo > settings_.feasibility_tolerance * std::max(1.0, std::abs(lo)) ||
          hi < -settings_.feasibility_tolerance * std::max(1.0, std::abs(hi))) {
        zero_row_infeasible = true;
      }
      continue;
    }
    const int slot = m_finite_++;
    row_slot_[i] = slot;
    row_index_[slot] = i;
    row_norm2_[slot] = norm2;  // the root is taken only for rows that need a scale
    row_lower_[slot] = lo;
    row_upper_[slot] = hi;
  }
  return zero_row_infeasible ? RowsStatus::kInfeasible : RowsStatus::kOk;
}

double QpSolver::constraint_value(int id) const noexcept {
  if (id < n_) {
    return x_[id];
  }
  const int slot = row_slot_[id - n_];
  return AT_.col(slot).head(n_).dot(x_.head(n_));
}

double QpSolver::constraint_bound(const QpProblem& problem, int id, int side) const noexcept {
  if (id < n_) {
    return side > 0 ? problem.lb()[id] : problem.ub()[id];
  }
  const int slot = row_slot_[id - n_];
  return side > 0 ? row_lower_[slot] : row_upper_[slot];
}

void QpSolver::compute_d(int id, int side) noexcept {
  const int n = n_;
  auto d = d_.head(n);
  if (id < n) {
    d = J_.row(id).head(n).transpose();
  } else {
    const int slot = row_slot_[id - n];
    d.noalias() = J_.topLeftCorner(n, n).transpose() * AT_.col(slot).head(n);
  }
  if (side < 0) {
    d = -d;
  }
}

bool QpSolver::add_to_working_set(int id, int side, double multiplier) noexcept {
  const int n = n_;
  const int q = q_;
  // Rotate d[q+1..n-1] into d[q]; the same rotations on J keep J'N = [R; 0].
  for (int j = n - 1; j > q; --j) {
    double c = 0.0;
    double s = 0.0;
    double h = 0.0;
    if (!givens(d_[j - 1], d_[j], c, s, h)) {
      continue;
    }
    d_[j - 1] = h;
    d_[j] = 0.0;
    rotate_columns(&J_(0, j - 1), &J_(0, j), n, c, s);
  }
  if (q >= n || d_[q] == 0.0 || !std::isfinite(d_[q])) {
    return false;
  }
  R_.col(q).head(q + 1) = d_.head(q + 1);
  active_id_[q] = id;
  active_side_[q] = side;
  u_[q] = multiplier;
  state_[id] = side;
  ++q_;
  return true;
}

void QpSolver::drop_from_working_set(int k) noexcept {
  const int n = n_;
  const int q = q_;
  state_[active_id_[k]] = 0;
  for (int j = k; j < q - 1; ++j) {
    R_.col(j).head(j + 2) = R_.col(j + 1).head(j + 2);
    active_id_[j] = active_id_[j + 1];
    active_side_[j] = active_side_[j + 1];
    u_[j] = u_[j + 1];
  }
  // R is now upper Hessenberg from column k on: rotate the subdiagonal away.
  for (int j = k; j < q - 1; ++j) {
    double c = 0.0;
    double s = 0.0;
    double h = 0.0;
    if (!givens(R_(j, j), R_(j + 1, j), c, s, h)) {
      continue;
    }
    R_(j, j) = h;
    R_(j + 1, j) = 0.0;
    for (int col = j + 1; col < q - 1; ++col) {
      const double a = R_(j, col);
      const double b = R_(j + 1, col);
      R_(j, col) = c * a + s * b;
      R_(j + 1, col) = -s * a + c * b;
    }
    rotate_columns(&J_(0, j), &J_(0, j + 1), n, c, s);
  }
  --q_;
}

void QpSolver::equality_point_from_working_set(const QpProblem& problem) noexcept {
  // In y = J^-1 x the objective is 1/2|y|^2 + (J'g)'y and the working set reads R'y1 = b, so
  // y1 = R^-T b, y2 = -J2'g, and the multipliers are u = R^-1 (y1 + J1'g).
  const int n = n_;
  const int q = q_;
  auto c = z_.head(n);
  c.noalias() = J_.topLeftCorner(n, n).transpose() * problem.g();
  auto y = work_.head(n);
  for (int j = 0; j < q; ++j) {
    const int side = active_side_[j];
    const double b = side * constraint_bound(problem, active_id_[j], side);
    const double dot = R_.col(j).head(j).dot(y.head(j));
    y[j] = (b - dot) / R_(j, j);
  }
  y.tail(n - q) = -c.tail(n - q);
  x_.head(n).noalias() = J_.topLeftCorner(n, n) * y;
  for (int j = q - 1; j >= 0; --j) {
    const double dot = R_.row(j).segment(j + 1, q - j - 1).dot(u_.segment(j + 1, q - j - 1));
    u_[j] = (y[j] + c[j] - dot) / R_(j, j);
  }
}

double QpSolver::row_scale(int slot, double bound) const noexcept {
  return std::max(std::sqrt(row_norm2_[slot]), std::abs(bound));
}

bool QpSolver::is_equality(const QpProblem& problem, int id) const noexcept {
  if (id < n_) {
    return problem.lb()[id] == problem.ub()[id];
  }
  const int slot = row_slot_[id - n_];
  return row_lower_[slot] == row_upper_[slot];
}

void QpSolver::flip_side(int j) noexcept {
  // Negating a normal negates its column of J'N = [R; 0]; R stays triangular.
  u_[j] = -u_[j];
  active_side_[j] = -active_side_[j];
  state_[active_id_[j]] = active_side_[j];
  R_.col(j).head(j + 1) *= -1.0;
}

int QpSolver::select_guess(const QpProblem& problem, int count) noexcept {
  const int n = n_;
  int kept = 0;
  for (int k = 0; k < count; ++k) {
    const int id = previous_id_[k];
    const int side = previous_side_[k];
    if (id >= n && row_slot_[id - n] < 0) {
      continue;  // row became free
    }
    if (state_[id] != 0 || std::isinf(constraint_bound(problem, id, side))) {
      continue;
    }
    state_[id] = side;
    previous_id_[kept] = id;
    previous_side_[kept] = side;
    ++kept;
  }
  // Variables at a guessed bound go last: the leading block of the factor of P'HP is then the
  // factor of H over the free variables, and L^-1 e_i of a guessed bound is short.
  int k = 0;
  for (int i = 0; i < n; ++i) {
    if (state_[i] == 0) {
      perm_[k++] = i;
    }
  }
  n_free_ = k;
  for (int j = 0; j < kept; ++j) {
    if (previous_id_[j] < n) {
      perm_[k++] = previous_id_[j];
    }
  }
  for (int j = 0; j < n; ++j) {
    iperm_[perm_[j]] = j;
  }
  for (int j = 0; j < kept; ++j) {
    state_[previous_id_[j]] = 0;
  }
  return kept;
}

bool QpSolver::solve_with_bounds_fixed(const QpProblem& problem, int count) noexcept {
  fix_guessed_bounds(problem, count);
  int q = 0;
  if (!factor_guessed_rows(problem, count, q)) return false;
  qr_equality_point(z_.data(), work2_.data(), q, n_free_);
  q_ = guessed_bound_multipliers(problem, count, q);
  return check_signs(problem, 0);
}

// x at the guessed bounds, and z_ = g_F + H_FB x_B: the linear term over the free variables of
// min 1/2 x'H_FF x + (g_F + H_FB x_B)'x s.t. the guessed rows.
void QpSolver::fix_guessed_bounds(const QpProblem& problem, int count) noexcept {
  const int n = n_;
  const int f = n_free_;
  const int* p = perm_.data();
  const auto H = problem.H();
  const auto g = problem.g();
  for (int k = 0; k < count; ++k) {
    const int id = previous_id_[k];
    if (id < n) {
      x_[id] = constraint_bound(problem, id, previous_side_[k]);
    }
  }
  double* c = z_.data();
  for (int k = 0; k < f; ++k) {
    c[k] = g[p[k]];
  }
  for (int b = f; b < n; ++b) {
    const double xb = x_[p[b]];
    const double* h = H.data() + p[b] * H.outerStride();
    for (int k = 0; k < f; ++k) {
      c[k] += h[p[k]] * xb;
    }
  }
}

// The guessed rows into the working set (q of them), their normals over the free variables
// QR-factored into V_ and their right-hand sides less the fixed variables' share into work2_.
// False when there are more rows than free variables or a row is dependent.
bool QpSolver::factor_guessed_rows(const QpProblem& problem, int count, int& q) noexcept {
  const int n = n_;
  const int f = n_free_;
  const int* p = perm_.data();
  double* rhs = work2_.data();
  for (int k = 0; k < count; ++k) {
    const int id = previous_id_[k];
    if (id < n) {
      continue;
    }
    if (q == f) {
      return false;
    }
    const int side = previous_side_[k];
    const double* a = AT_.data() + row_slot_[id - n] * AT_.outerStride();
    double* w = V_.data() + q * V_.outerStride();
    for (int i = 0; i < f; ++i) {
      w[i] = side * a[p[i]];
    }
    forward_solve(w, 0, f);
    if (!qr_append(q, f)) {
      return false;  // the general path decides which of the dependent rows to keep
    }
    double b = constraint_bound(problem, id, side);
    for (int i = f; i < n; ++i) {
      b -= a[p[i]] * x_[p[i]];
    }
    rhs[q] = side * b;
    active_id_[q] = id;
    active_side_[q] = side;
    state_[id] = side;
    ++q;
  }
  return true;
}

// The guessed bounds into the working set after the `rows` rows, their multipliers from
// stationarity: Hx + g = sum side_j u_j n_j. Returns the working set's size.
int QpSolver::guessed_bound_multipliers(const QpProblem& problem, int count, int rows) noexcept {
  const int n = n_;
  const auto H = problem.H();
  const auto g = problem.g();
  int q = rows;
  for (int k = 0; k < count; ++k) {
    const int id = previous_id_[k];
    if (id >= n) {
      continue;
    }
    const int side = previous_side_[k];
    double y = H.col(id).dot(x_.head(n)) + g[id];
    for (int j = 0; j < rows; ++j) {
      const int slot = row_slot_[active_id_[j] - n];
      y -= active_side_[j] * u_[j] * AT_(id, slot);
    }
    active_id_[q] = id;
    active_side_[q] = side;
    u_[q] = side * y;
    state_[id] = side;
    ++q;
  }
  return q;
}

bool QpSolver::start_from_guess(const QpProblem& problem, int count) noexcept {
  const int n = n_;
  const int* p = perm_.data();
  double* rhs = work2_.data();
  int q = 0;
  for (int k = 0; k < count && q < n; ++k) {
    const int id = previous_id_[k];
    const int side = previous_side_[k];
    double* w = V_.data() + q * V_.outerStride();
    int from = 0;
    if (id < n) {
      from = iperm_[id];  // L^-1 e_i is zero above i
      std::fill(w, w + n, 0.0);
      w[from] = side;
    } else {
      const double* a = AT_.data() + row_slot_[id - n] * AT_.outerStride();
      for (int i = 0; i < n; ++i) {
        w[i] = side * a[p[i]];
      }
    }
    forward_solve(w, from, n);
    if (!qr_append(q, n)) {
      continue;  // dependent: the slot is overwritten by the next normal
    }
    rhs[q] = side * constraint_bound(problem, id, side);
    active_id_[q] = id;
    active_side_[q] = side;
    state_[id] = side;
    ++q;
  }
  q_ = q;
  guess_q_ = q;
  double* c = z_.data();
  for (int k = 0; k < n; ++k) {
    c[k] = problem.g()[p[k]];
  }
  qr_equality_point(c, rhs, q, n);
  return check_signs(problem, q);
}

bool QpSolver::check_signs(const QpProblem& problem, int qr_columns) noexcept {
  // Keep the guess only where its multipliers have the right sign; equalities just flip side.
  const int q = q_;
  const double scale = std::max(1.0, q > 0 ? u_.head(q).cwiseAbs().maxCoeff() : 0.0);
  bool signs_ok = true;
  for (int j = 0; j < q; ++j) {
    if (u_[j] >= 0.0) {
      continue;
    }
    if (is_equality(problem, active_id_[j])) {
      u_[j] = -u_[j];
      active_side_[j] = -active_side_[j];
      state_[active_id_[j]] = active_side_[j];
      if (j < qr_columns) {
        V_.col(j).head(j + 1) *= -1.0;  // the normal's column of R
      }
    } else if (u_[j] < -1e-12 * scale) {
      signs_ok = false;
    }
  }
  if (signs_ok) {
    for (int j = 0; j < q; ++j) {
      u_[j] = std::max(u_[j], 0.0);
    }
  }
  return signs_ok;
}

void QpSolver::ensure_factors() noexcept {
  if (factors_ready_) {
    return;
  }
  factors_ready_ = true;
  invert_factor();
  // J = L^-T H_0 ... H_{q-1}: each reflector mixes columns j.. of J.
  const int n = n_;
  double* t = work2_.data();
  for (int j = 0; j < guess_q_; ++j) {
    const double tau = tau_[j];
    if (tau == 0.0) {
      continue;
    }
    const auto w = V_.col(j);
    for (int r = 0; r < n; ++r) {
      double dot = J_(r, j);
      for (int i = j + 1; i < n; ++i) {
        dot += J_(r, i) * w[i];
      }
      t[r] = tau * dot;
    }
    for (int r = 0; r < n; ++r) {
      J_(r, j) -= t[r];
    }
    for (int i = j + 1; i < n; ++i) {
      const double wi = w[i];
      for (int r = 0; r < n; ++r) {
        J_(r, i) -= t[r] * wi;
      }
    }
  }
  for (int j = 0; j < guess_q_; ++j) {
    R_.col(j).head(j + 1) = V_.col(j).head(j + 1);
  }
}

void QpSolver::drop_wrong_sign_multipliers(const QpProblem& problem) noexcept {
  ensure_factors();
  for (;;) {
    // Also after the last drop: x must be the equality point of the set that is kept.
    equality_point_from_working_set(problem);
    const double scale = std::max(1.0, q_ > 0 ? u_.head(q_).cwiseAbs().maxCoeff() : 0.0);
    int worst = -1;
    double worst_value = -1e-12 * scale;
    for (int j = 0; j < q_; ++j) {
      if (u_[j] >= 0.0) {
        continue;
      }
      if (is_equality(problem, active_id_[j])) {
        flip_side(j);
      } else if (u_[j] < worst_value) {
        worst_value = u_[j];
        worst = j;
      }
    }
    if (worst < 0) {
      break;
    }
    drop_from_working_set(worst);
    ++result_.nwsr;
  }
  for (int j = 0; j < q_; ++j) {
    u_[j] = std::max(u_[j], 0.0);
  }
}

bool QpSolver::most_violated(const QpProblem& problem, int& id, int& side) noexcept {
  const int n = n_;
  double best = settings_.feasibility_tolerance;
  id = -1;
  side = 0;
  const auto lb = problem.lb();
  const auto ub = problem.ub();
  for (int i = 0; i < n; ++i) {
    if (state_[i] != 0) {
      continue;
    }
    const double xi = x_[i];
    const double lo = lb[i];
    const double hi = ub[i];
    if (xi < lo) {
      const double v = (lo - xi) / std::max(1.0, std::abs(lo));
      if (v > best) {
        best = v;
        id = i;
        side = 1;
      }
    } else if (xi > hi) {
      const double v = (xi - hi) / std::max(1.0, std::abs(hi));
      if (v > best) {
        best = v;
        id = i;
        side = -1;
      }
    }
  }
  const int mf = m_finite_;
  if (mf > 0) {
    auto values = row_value_.head(mf);
    values.noalias() = AT_.topLeftCorner(n, mf).transpose() * x_.head(n);
    for (int s = 0; s < mf; ++s) {
      const int row_id = n + row_index_[s];
      if (state_[row_id] != 0) {
        continue;
      }
      const double value = values[s];
      if (value < row_lower_[s]) {
        const double v = (row_lower_[s] - value) / row_scale(s, row_lower_[s]);
        if (v > best) {
          best = v;
          id = row_id;
          side = 1;
        }
      } else if (value > row_upper_[s]) {
        const double v = (value - row_upper_[s]) / row_scale(s, row_upper_[s]);
        if (v > best) {
          best = v;
          id = row_id;
          side = -1;
        }
      }
    }
  }
  return id >= 0;
}

QpStatus QpSolver::solve(const QpProblem& problem, int time_cap_step) noexcept {
  start_ = std::chrono::steady_clock::now();
  time_cap_step_ = time_cap_step;
  n_ = problem.n();
  m_ = problem.m();
  q_ = 0;
  guess_q_ = 0;
  factors_ready_ = false;
  result_.n_ = std::min(n_, max_n_);
  result_.m_ = std::min(m_, max_m_);
  result_.nwsr = 0;
  result_.iterations = 0;
  result_.steps = 0;
  result_.iteration_limit_hit = false;
  result_.time_limit_hit = false;
  result_.warm_started = false;
  row_value_known_ = false;
  if (!validate(problem)) {
    return finish(problem, QpStatus::kInvalidInput);
  }
  const int n = n_;
  state_.head(n + m_).setZero();
  const RowsStatus rows = prepare_rows(problem);
  if (rows == RowsStatus::kInvalid) {
    return finish(problem, QpStatus::kInvalidInput);
  }
  const bool warm = settings_.warm_start && rows == RowsStatus::kOk && previous_n_ == n &&
                    previous_m_ == m_ && previous_q_ > 0;
  result_.warm_started = warm;
  const int count = select_guess(problem, warm ? previous_q_ : 0);
  if (!factorize(problem)) {
    const bool finite = problem.H().allFinite();
    return finish(problem, finite ? QpStatus::kNumericalFailure : QpStatus::kInvalidInput);
  }
  if (rows == RowsStatus::kInfeasible) {
    return finish(problem, QpStatus::kInfeasible);
  }
  if (n_free_ < n) {
    // Most solves of a slowly changing sequence end at the guess: check it on the free
    // variables alone first, which is cheaper than the general start below.
    int p = -1;
    int side = 0;
    if (solve_with_bounds_fixed(problem, count) && !most_violated(problem, p, side)) {
      row_value_known_ = true;
      return finish(problem, QpStatus::kOptimal);
    }
    state_.head(n + m_).setZero();
    q_ = 0;
  }
  if (!start_from_guess(problem, count)) {
    drop_wrong_sign_multipliers(problem);
  }

  return iterate(problem);
}

// Dual iterations: the most violated constraint enters the working set (members leave on the
// way) until none is violated or a limit stops the solve.
QpStatus QpSolver::iterate(const QpProblem& problem) noexcept {
  bool polished = false;
  bool projected = true;  // x is exactly the working set's equality point (no steps taken)
  for (;;) {
    int p = -1;
    int side = 0;
    if (!most_violated(problem, p, side)) {
      if (polished || projected) {
        row_value_known_ = true;  // most_violated() just computed A x at this x
        return finish(problem, QpStatus::kOptimal);
      }
      // The steps x += t z drift off the working set by rounding; project back once and
      // re-check, so active constraints hold to rounding of one solve.
      polished = true;
      equality_point_from_working_set(problem);
      for (int j = 0; j < q_; ++j) {
        if (u_[j] < 0.0 && is_equality(problem, active_id_[j])) {
          flip_side(j);
        }
        u_[j] = std::max(u_[j], 0.0);
      }
      continue;
    }
    ++result_.iterations;
    ensure_factors();  // J and R are formed only once a step is needed
    const QpStatus status = add_violated(problem, p, side, projected);
    if (status != QpStatus::kOptimal) return finish(problem, status);
  }
}

// Limits checked before every step: working-set changes, then time, or, when a replay gives
// it, the step at which the live solve's time ran out (so the replay stops where it did).
QpStatus QpSolver::budget_status() noexcept {
  if (result_.nwsr >= settings_.max_iterations) {
    result_.iteration_limit_hit = true;
    return QpStatus::kIterationLimit;
  }
  const bool out_of_time = time_cap_step_ >= 0 ? result_.steps >= time_cap_step_
                                               : seconds_since(start_) > settings_.max_time;
  if (out_of_time) {
    result_.time_limit_hit = true;
    return QpStatus::kTimeLimit;
  }
  ++result_.steps;
  return QpStatus::kOptimal;
}

// Steps until p (violated, on `side`) enters; each blocking member leaves on the way.
// kOptimal: p entered. `projected` is cleared by a primal step.
QpStatus QpSolver::add_violated(const QpProblem& problem, int p, int side,
                                bool& projected) noexcept {
  const int n = n_;
  const double bound = side * constraint_bound(problem, p, side);
  double u_plus = 0.0;  // multiplier of p while it enters
  for (;;) {
    if (const QpStatus budget = budget_status(); budget != QpStatus::kOptimal) return budget;
    const int q = q_;
    compute_d(p, side);
    auto z = z_.head(n);
    z.noalias() = J_.middleCols(q, n - q).topRows(n) * d_.segment(q, n - q);
    const double d2_norm2 = d_.segment(q, n - q).squaredNorm();
    const double d_norm2 = d_.head(n).squaredNorm();
    // r = R^-1 d1 by back substitution.
    for (int j = q - 1; j >= 0; --j) {
      const double dot = R_.row(j).segment(j + 1, q - j - 1).dot(r_.segment(j + 1, q - j - 1));
      r_[j] = (d_[j] - dot) / R_(j, j);
    }
    // maxCoeff of an empty vector asserts in Debug builds.
    const double r_floor = 1e-14 * std::max(1.0, q > 0 ? r_.head(q).cwiseAbs().maxCoeff() : 0.0);
    double t1 = kInf;  // dual step until a working-set multiplier reaches zero
    int k = -1;
    for (int j = 0; j < q; ++j) {
      if (r_[j] > r_floor) {
        const double t = u_[j] / r_[j];
        if (t < t1) {
          t1 = t;
          k = j;
        }
      }
    }
    const double tol = settings_.dependency_tolerance;
    const bool dependent = d2_norm2 <= tol * tol * d_norm2;
    const double slack = side * constraint_value(p) - bound;  // < 0 while p is violated
    const double t2 = dependent ? kInf : std::max(-slack, 0.0) / d2_norm2;  // primal step
    const double t = std::min(t1, t2);
    if (t == kInf) return QpStatus::kInfeasible;
    if (t2 < kInf) {
      x_.head(n) += t * z;
      projected = false;
    }
    u_.head(q) -= t * r_.head(q);
    u_plus += t;
    if (t2 <= t1) {
      if (!add_to_working_set(p, side, u_plus)) return QpStatus::kNumericalFailure;
      ++result_.nwsr;
      return QpStatus::kOptimal;
    }
    u_[k] = 0.0;
    drop_from_working_set(k);
    ++result_.nwsr;
  }
}

QpStatus QpSolver::finish(const QpProblem& problem, QpStatus status) noexcept {
  QpResult& res = result_;
  res.status = status;
  const int n = res.n_;
  res.bound_multipliers_.head(n).setZero();
  res.row_multipliers_.head(res.m_).setZero();
  if (status == QpStatus::kInvalidInput || status == QpStatus::kNumericalFailure) {
    res.x_.head(n).setZero();
    res.nac = 0;
    res.objective = 0.0;
    res.kkt = QpKktResiduals{kInf, kInf, kInf};
    reset_warm_start();
    res.solve_time = seconds_since(start_);
    return status;
  }
  if (status == QpStatus::kInfeasible && q_ == 0 && n > 0) {
    // Rejected before iterating (zero row): report the unconstrained minimiser.
    ensure_factors();
    equality_point_from_working_set(problem);
  }
  res.x_.head(n) = x_.head(n);
  scatter_multipliers();
  res.nac = q_;
  report_stationarity(problem);
  double primal = 0.0;
  double complementarity = 0.0;
  bound_residuals(problem, primal, complementarity);
  row_residuals(primal, complementarity);
  res.kkt.primal_feasibility = std::max(primal, 0.0);
  const auto yb = res.bound_multipliers_.head(n);
  const auto ya = res.row_multipliers_.head(res.m_);
  const double y_scale = std::max(
      {1.0, n > 0 ? yb.cwiseAbs().maxCoeff() : 0.0, res.m_ > 0 ? ya.cwiseAbs().maxCoeff() : 0.0});
  res.kkt.complementarity = complementarity / y_scale;
  if (status == QpStatus::kInfeasible) {
    reset_warm_start();
  } else {
    keep_working_set();
  }
  res.solve_time = seconds_since(start_);
  return status;
}

// The working set's multipliers, signed by their side, into the bound and row multipliers.
void QpSolver::scatter_multipliers() noexcept {
  const int n = result_.n_;
  for (int j = 0; j < q_; ++j) {
    const int id = active_id_[j];
    const double y = active_side_[j] * u_[j];
    if (id < n) {
      result_.bound_multipliers_[id] = y;
    } else {
      result_.row_multipliers_[id - n] = y;
    }
  }
}

// The objective and |Hx + g - yb - A'ya|_inf, relative to the largest of its terms.
void QpSolver::report_stationarity(const QpProblem& problem) noexcept {
  QpResult& res = result_;
  const int n = res.n_;
  const auto x = res.x_.head(n);
  const auto yb = res.bound_multipliers_.head(n);
  const auto ya = res.row_multipliers_.head(res.m_);
  const auto H = problem.H();
  const auto g = problem.g();
  auto hx = work_.head(n);
  hx.noalias() = H * x;
  res.objective = 0.5 * x.dot(hx) + g.dot(x);
  auto aty = d_.head(n);
  aty.setZero();
  for (int j = 0; j < q_; ++j) {
    const int id = active_id_[j];
    if (id >= n) {
      aty += ya[id - n] * AT_.col(row_slot_[id - n]).head(n);
    }
  }
  const double scale =
      std::max({1.0, hx.cwiseAbs().maxCoeff(), g.cwiseAbs().maxCoeff(), aty.cwiseAbs().maxCoeff()});
  double stationarity = 0.0;
  for (int i = 0; i < n; ++i) {
    stationarity = std::max(stationarity, std::abs(hx[i] + g[i] - yb[i] - aty[i]));
  }
  res.kkt.stationarity = n > 0 ? stationarity / scale : 0.0;
}

// Bound violation and complementarity of x, each relative to max(1, |bound|), into the maxima.
void QpSolver::bound_residuals(const QpProblem& problem, double& primal,
                               double& complementarity) const noexcept {
  const auto x = result_.x_.head(result_.n_);
  const auto yb = result_.bound_multipliers_.head(result_.n_);
  for (int i = 0; i < result_.n_; ++i) {
    const double lo = problem.lb()[i];
    const double hi = problem.ub()[i];
    if (lo > -kInf) {
      primal = std::max(primal, (lo - x[i]) / std::max(1.0, std::abs(lo)));
    }
    if (hi < kInf) {
      primal = std::max(primal, (x[i] - hi) / std::max(1.0, std::abs(hi)));
    }
    if (yb[i] > 0.0) {
      complementarity =
          std::max(complementarity, yb[i] * std::abs(x[i] - lo) / std::max(1.0, std::abs(lo)));
    } else if (yb[i] < 0.0) {
      complementarity =
          std::max(complementarity, -yb[i] * std::abs(hi - x[i]) / std::max(1.0, std::abs(hi)));
    }
  }
}

// The same over the rows, relative to max(1, ||a||, |bound|). Only finite rows can be violated
// or carry multipliers; zero rows were checked in set-up.
void QpSolver::row_residuals(double& primal, double& complementarity) noexcept {
  const int mf = m_finite_;
  const auto x = result_.x_.head(result_.n_);
  const auto ya = result_.row_multipliers_.head(result_.m_);
  auto ax = work2_.head(mf);
  if (row_value_known_) {
    ax = row_value_.head(mf);
  } else {
    ax.noalias() = AT_.topLeftCorner(result_.n_, mf).transpose() * x;
  }
  for (int s = 0; s < mf; ++s) {
    const int i = row_index_[s];
    const double lo = row_lower_[s];
    const double hi = row_upper_[s];
    // Scales are formed only where a term is nonzero (a violated or an active row).
    if (lo - ax[s] > 0.0) {
      primal = std::max(primal, (lo - ax[s]) / std::max(1.0, row_scale(s, lo)));
    }
    if (ax[s] - hi > 0.0) {
      primal = std::max(primal, (ax[s] - hi) / std::max(1.0, row_scale(s, hi)));
    }
    if (ya[i] > 0.0) {
      complementarity =
          std::max(complementarity, ya[i] * std::abs(ax[s] - lo) / std::max(1.0, row_scale(s, lo)));
    } else if (ya[i] < 0.0) {
      complementarity = std::max(complementarity,
                                 -ya[i] * std::abs(hi - ax[s]) / std::max(1.0, row_scale(s, hi)));
    }
  }
}

// The final working set: the next solve's warm start.
void QpSolver::keep_working_set() noexcept {
  previous_n_ = n_;
  previous_m_ = m_;
  previous_q_ = q_;
  previous_id_.head(q_) = active_id_.head(q_);
  previous_side_.head(q_) = active_side_.head(q_);
}

}  // namespace ikinqp
