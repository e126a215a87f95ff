// Dense dual active-set QP solver (Goldfarb-Idnani) with warm start, for one small QP per cycle.
#pragma once

#include <Eigen/Core>
#include <chrono>
#include <cstdint>
#include <span>

#include "ikinqp/qp_problem.h"

namespace ikinqp {

enum class QpStatus : std::uint8_t {
  kOptimal,           // KKT point found (primal within feasibility_tolerance)
  kInfeasible,        // the constraints contradict each other (proved by a dual ray)
  kIterationLimit,    // max_iterations working-set changes done; x is the last dual iterate
  kTimeLimit,         // max_time exceeded; x is the last dual iterate
  kNumericalFailure,  // H not positive definite, or the factors broke down
  kInvalidInput,      // NaN/inf in H, g or A, NaN bound, lb > ub, lbA > ubA, or bad sizes
};

const char* to_string(QpStatus status) noexcept;

struct QpSettings {
  int max_iterations = 1000;  // cap on working-set changes (nWSR) per solve
  double max_time = 1e-3;     // [s] cap on solve time (steady_clock), checked every iteration
  // A constraint counts as violated when its scaled violation exceeds this; the scaling is
  // max(1, |bound|) for bounds and ||a_i|| * max(1, |bound| / ||a_i||) for rows.
  double feasibility_tolerance = 1e-10;
  // A new constraint normal counts as linearly dependent on the working set when the part of it
  // outside the span of the working set is below this fraction (in the H^-1 metric).
  double dependency_tolerance = 1e-10;
  // Rows with ||a_i||_inf below this are treated as 0 <= row <= 0 checks on their bounds only.
  double zero_row_tolerance = 1e-14;
  bool warm_start = true;  // start from the previous solve's working set when sizes match
};

// Scaled KKT residuals of the returned point (all infinity norms):
//   stationarity = ||Hx + g - y_b - A'y_A|| / max(1, ||Hx||, ||g||, ||A'y_A||)
//   primal_feasibility = largest violation, divided by max(1, |bound|) for bounds and by
//                        max(1, ||a_i||_2, |bound|) for rows
//   complementarity = max |y_i| * |slack_i| with the same scaling, on the side the sign of y_i
//                     selects, divided by max(1, ||y||)
struct QpKktResiduals {
  double stationarity = 0.0;
  double primal_feasibility = 0.0;
  double complementarity = 0.0;
};

// Multiplier convention: Hx + g = y_b + A'y_A; y_b[i] > 0 when lb[i] is active, < 0 when ub[i]
// is active, 0 when inactive (rows likewise with lbA/ubA). Equalities may have either sign.
class QpResult {
 public:
  using ConstVectorView = Eigen::VectorBlock<const Eigen::VectorXd>;

  QpResult(int max_n, int max_m);

  ConstVectorView x() const noexcept { return x_.head(n_); }
  ConstVectorView bound_multipliers() const noexcept { return bound_multipliers_.head(n_); }
  ConstVectorView row_multipliers() const noexcept { return row_multipliers_.head(m_); }
  int n() const noexcept { return n_; }
  int m() const noexcept { return m_; }

  QpStatus status = QpStatus::kInvalidInput;
  double objective = 0.0;   // 1/2 x'Hx + g'x
  int nwsr = 0;             // working-set changes (additions + removals), the paper's nWSR
  int nac = 0;              // active bounds + rows in the final working set
  int iterations = 0;       // outer iterations (violated constraints chosen)
  int steps = 0;            // primal/dual steps taken (the limits are checked before each)
  double solve_time = 0.0;  // [s] wall time of solve()
  bool iteration_limit_hit = false;
  bool time_limit_hit = false;
  bool warm_started = false;  // a previous working set was tried first
  QpKktResiduals kkt;

 private:
  friend class QpSolver;
  int n_ = 0;
  int m_ = 0;
  Eigen::VectorXd x_;
  Eigen::VectorXd bound_multipliers_;
  Eigen::VectorXd row_multipliers_;
};

// Allocates everything at construction; solve() neither allocates nor throws.
class QpSolver {
 public:
  QpSolver(int max_n, int max_m, const QpSettings& settings = QpSettings());

  // time_cap_step >= 0 (a replay): the solve ends with kTimeLimit before that step, as a live
  // solve whose max_time ran out there did (QpResult::steps); max_time is then not checked.
  QpStatus solve(const QpProblem& problem, int time_cap_step = -1) noexcept;
  const QpResult& result() const noexcept { return result_; }

  // The next solve starts cold (the working set of the last solve is forgotten).
  void reset_warm_start() noexcept;
  // The next problem has m rows, and row i of the last solve is its row new_row[i] (-1: gone):
  // the warm start follows rows that moved and forgets the ones that went.
  void remap_rows(std::span<const int> new_row, int m) noexcept;

  const QpSettings& settings() const noexcept { return settings_; }
  void set_settings(const QpSettings& settings) noexcept { settings_ = settings; }
  int max_n() const noexcept { return max_n_; }
  int max_m() const noexcept { return max_m_; }

 private:
  // Constraint ids: 0..n-1 are bounds, n..n+m-1 rows. Sides: +1 lower (a'x >= lb), -1 upper.
  bool validate(const QpProblem& problem) const noexcept;
  bool factorize(const QpProblem& problem) noexcept;  // P'HP = LL' with P from perm_
  // With L of P'HP (the leading dim x dim block of it when dim < n):
  void forward_solve(double* v, int from, int dim) const noexcept;  // v = L^-1 v, v[..from) = 0
  void back_solve(double* v, int dim) const noexcept;               // v = L^-T v
  void invert_factor() noexcept;                                    // J = P L^-T
  void reflect(int j, double* v, int dim) const noexcept;           // v = H_j v (reflector j in V_)
  // Householder step on column q of V_ (already L^-1 n): R column q and reflector q. Returns
  // false when the column lies in the span of columns 0..q-1.
  bool qr_append(int q, int dim) noexcept;
  // Equality point of the q normals in V_ for the first dim permuted variables: x (scattered by
  // perm_) and u. c holds the linear term (overwritten), rhs the right-hand sides.
  void qr_equality_point(double* c, const double* rhs, int q, int dim) noexcept;
  enum class RowsStatus : std::uint8_t { kOk, kInfeasible, kInvalid };
  RowsStatus prepare_rows(const QpProblem& problem) noexcept;  // compacts the finite rows
  void compute_d(int id, int side) noexcept;                   // d = J' n_p
  double constraint_value(int id) const noexcept;              // x_i or a_i'x at the current x
  double constraint_bound(const QpProblem& problem, int id, int side) const noexcept;
  double row_scale(int slot, double bound) const noexcept;  // max(||a||, |bound|)
  bool is_equality(const QpProblem& problem, int id) const noexcept;
  void flip_side(int j) noexcept;  // equality in the working set: use its other side
  bool add_to_working_set(int id, int side, double multiplier) noexcept;
  void drop_from_working_set(int k) noexcept;
  void equality_point_from_working_set(const QpProblem& problem) noexcept;
  // Drops the unusable entries of the last working set (free rows, infinite bounds), keeps the
  // first `count` others, and orders the variables free first, then guessed bounds.
  int select_guess(const QpProblem& problem, int count) noexcept;
  // The guess's equality point with its bounds fixed: factors over the free variables only,
  // bound multipliers from stationarity. False when a row is dependent or a sign is wrong.
  bool solve_with_bounds_fixed(const QpProblem& problem, int count) noexcept;
  void fix_guessed_bounds(const QpProblem& problem, int count) noexcept;
  bool factor_guessed_rows(const QpProblem& problem, int count, int& q) noexcept;
  int guessed_bound_multipliers(const QpProblem& problem, int count, int rows) noexcept;
  // The guess as a working set of the full problem, factored as L^-1 P'N = Q [R; 0] (dependent
  // normals skipped); sets x and u of its equality point. False when a multiplier has the
  // wrong sign.
  bool start_from_guess(const QpProblem& problem, int count) noexcept;
  // Flips equalities with a negative multiplier; true when no inequality's is below -1e-12.
  bool check_signs(const QpProblem& problem, int qr_columns) noexcept;
  // Forms J = P L^-T Q and R from the guess's factors (once per solve), for the first step.
  void ensure_factors() noexcept;
  void drop_wrong_sign_multipliers(const QpProblem& problem) noexcept;
  bool most_violated(const QpProblem& problem, int& id, int& side) noexcept;
  QpStatus iterate(const QpProblem& problem) noexcept;
  QpStatus budget_status() noexcept;  // kOptimal: within max_iterations and the time cap
  QpStatus add_violated(const QpProblem& problem, int p, int side, bool& projected) noexcept;
  QpStatus finish(const QpProblem& problem, QpStatus status) noexcept;
  void scatter_multipliers() noexcept;
  void report_stationarity(const QpProblem& problem) noexcept;
  void bound_residuals(const QpProblem& problem, double& primal,
                       double& complementarity) const noexcept;
  void row_residuals(double& primal, double& complementarity) noexcept;
  void keep_working_set() noexcept;

  int max_n_;
  int max_m_;
  QpSettings settings_;
  QpResult result_;

  int n_ = 0;
  int m_ = 0;
  int q_ = 0;                   // working-set size
  Eigen::MatrixXd L_;           // Cholesky factor P'HP = LL'
  Eigen::MatrixXd J_;           // P L^-T Q: first q columns span the working-set normals
  Eigen::MatrixXd R_;           // q x q upper triangular, J1'N = R
  Eigen::MatrixXd V_;           // guess: R on and above the diagonal, reflectors below
  Eigen::VectorXd inv_diag_;    // 1 / L_kk
  Eigen::VectorXi perm_;        // factor position -> variable: free ones, then guessed bounds
  Eigen::VectorXi iperm_;       // variable -> factor position
  int n_free_ = 0;              // variables not at a guessed bound
  Eigen::VectorXd tau_;         // guess reflector scales
  int guess_q_ = 0;             // reflectors in V_
  bool factors_ready_ = false;  // J_ and R_ hold the factors of the working set
  Eigen::MatrixXd AT_;          // finite rows, transposed (n x m_finite), contiguous normals
  Eigen::VectorXd row_norm2_;   // ||a_i||^2 of the finite rows
  Eigen::VectorXd row_value_;   // A x of the finite rows
  Eigen::VectorXd row_lower_;   // lbA, ubA of the finite rows
  Eigen::VectorXd row_upper_;
  Eigen::VectorXi row_index_;  // finite row -> problem row
  Eigen::VectorXi row_slot_;   // problem row -> finite row, -1 if skipped
  int m_finite_ = 0;
  bool row_value_known_ = false;  // row_value_ holds A x at the final x (finish() reuses it)
  std::chrono::steady_clock::time_point start_;
  int time_cap_step_ = -1;  // of this solve (solve()'s argument)
  Eigen::VectorXd x_;
  Eigen::VectorXd u_;            // multipliers of the working set (>= 0 for the side used)
  Eigen::VectorXd d_;            // J' n_p
  Eigen::VectorXd z_;            // primal step direction
  Eigen::VectorXd r_;            // dual step direction
  Eigen::VectorXd work_;         // scratch of size max_n
  Eigen::VectorXd work2_;        // scratch of size max(max_n, max_m)
  Eigen::VectorXi active_id_;    // working set: constraint id per position
  Eigen::VectorXi active_side_;  // +1 lower, -1 upper
  Eigen::VectorXi state_;        // per constraint id: 0 inactive, +1 lower active, -1 upper active

  // Working set of the last solve, for warm start.
  int previous_n_ = -1;
  int previous_m_ = -1;
  int previous_q_ = 0;
  Eigen::VectorXi previous_id_;
  Eigen::VectorXi previous_side_;
};

}  // namespace ikinqp
