#pragma once
// What every in-house solver shares beyond its method, written once (OSQP keeps the same in its
// API layer): the bookkeeping of setup() and solve() (status, timing, which data a solve must
// refuse), the size checks of the updates and the warm start, the per-iteration record and the
// checks behind each Settings::validate(). Internal to the solvers room.
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "mpc/common/timing.hpp"
#include "mpc/qp/qp.hpp"

namespace mpc::detail {

/// True if every entry of v is finite.
bool all_finite(const Eigen::Ref<const Eigen::VectorXd>& v);
/// The checks of every update, shared by the solvers (O(size), no allocation): every entry
/// qp_finite (|v| < kInfinity: no NaN, no ±Inf, nothing at or beyond 1e20), every pair
/// (l_i, u_i) qp_bounds_ok (no NaN, l ≤ u, no +infinite lower or −infinite upper bound). Data
/// that fail make the next solve return invalid_input.
bool all_qp_finite(const Eigen::Ref<const Eigen::VectorXd>& v);
bool all_qp_finite(const SparseMatrix& M);
bool all_bounds_ok(const Eigen::Ref<const Eigen::VectorXd>& l, const Eigen::Ref<const Eigen::VectorXd>& u);
/// Same sizes, both compressed, same column pointers and row indices.
bool same_pattern(const SparseMatrix& a, const SparseMatrix& b);

/// A QpSolver's shared state and steps. A solver calls begin_setup / end_setup around its
/// setup, the check_* functions in its updates, begin_solve / end_early / end_solve around its
/// solve and record() once per iteration; result(), info(), the iteration record and (unless
/// the solver overrides it) warm_start() are implemented here.
class SolverBase : public QpSolver {
 public:
  const QpResult& result() const final { return result_; }
  const SolverInfo& info() const final { return info_; }
  void record_iterations(bool on) final;
  const IterationLog& iteration_log() const final { return log_; }
  /// Keeps x (n) and y (m) as the start of the next solve; throws InputError("<name>.warm_start.x"
  /// or ".y") for a wrong size. Ignored before a setup that passed validation; a non-finite entry
  /// makes the next solve return invalid_input.
  void warm_start(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& y) override;

 protected:
  /// `info`: this solver's alternative of SolverInfo. `max_records`: records one solve can make
  /// (the settings' iteration limit and the starting point). n, m: the QP's sizes when they are
  /// fixed at construction (the MPC-structured solvers), else 0 until setup.
  SolverBase(SolverInfo info, int max_records, int n = 0, int m = 0);

  /// Starts a setup for a QP with n variables and m rows: the clock, no solution and no warm
  /// start kept, the data valid, the result zero of those sizes (certificates too). Returns false,
  /// with the setup ended as invalid_input, if qp.validate() rejects the QP.
  bool begin_setup(const Qp& qp, int n, int m);
  /// Ends a setup: setup_status_ and the result's status ← status, setup time taken.
  SolveStatus end_setup(SolveStatus status);
  /// The last setup succeeded (setup_status_ unsolved).
  bool ready() const { return setup_status_ == SolveStatus::unsolved; }
  /// Updates are taken: the last setup passed validation (it may have found the QP non-convex,
  /// which an update_matrices can mend).
  bool accepts_data() const { return setup_status_ != SolveStatus::invalid_input; }

  /// InputError("qp.q") unless q has n entries; likewise qp.l and qp.u with m.
  void check_q_size(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  void check_bounds_size(const Eigen::Ref<const Eigen::VectorXd>& l, const Eigen::Ref<const Eigen::VectorXd>& u) const;
  /// The start of update_matrices for a solver keeping `qp`: false if P_upper or A differs from
  /// qp's pattern, else their values are copied into qp and matrices_valid_ says if all are
  /// qp_finite.
  bool take_matrix_values(const SparseMatrix& P_upper, const SparseMatrix& A, Qp& qp);
  /// matrices_valid_ ← every value of P_upper and A is qp_finite; returns it.
  bool check_matrix_values(const SparseMatrix& P_upper, const SparseMatrix& A) {
    matrices_valid_ = all_qp_finite(P_upper) && all_qp_finite(A);
    return matrices_valid_;
  }

  /// Starts a solve: the clock, the iteration record cleared, no iterations yet. Returns the
  /// status the solve must end with at once (end_early): the setup's failure, or invalid_input
  /// for data rejected since (the warm start is then dropped); unsolved when it may iterate.
  SolveStatus begin_solve();
  /// Ends a solve that did not iterate: status and solve time.
  const QpResult& end_early(SolveStatus status);
  /// Ends a solve: status, iterations and solve time; the solution is kept as the next start
  /// unless the iterate ran off (infeasible, non-convex, invalid).
  const QpResult& end_solve(SolveStatus status, int iterations);
  /// Both infeasibility certificates of the result ← 0.
  void clear_certificates();
  /// time_limit > 0 and more than it has passed since begin_solve() [s].
  bool time_limit_reached(double time_limit) const {
    return time_limit > 0.0 && seconds_since(solve_start_) > time_limit;
  }

  /// Whether the solve records its iterations, and the record.
  bool recording() const { return recording_; }
  void record(const IterationRecord& r) { log_.push(r); }
  /// The event of the last record (when recording).
  void mark(const char* event) {
    if (recording_) log_.mark(event);
  }

  int n_ = 0;                                              ///< variables of the QP (x)
  int m_ = 0;                                              ///< rows of the QP (y)
  SolveStatus setup_status_ = SolveStatus::invalid_input;  ///< unsolved once setup succeeded
  QpResult result_;
  SolverInfo info_;
  // Data given since setup, checked as it arrives and reported by the next solve().
  bool q_valid_ = true, bounds_valid_ = true, matrices_valid_ = true, warm_valid_ = true;
  Eigen::VectorXd warm_x_, warm_y_;  ///< n, m: the pending warm start
  bool warm_pending_ = false;        ///< warm_start() since the last solve
  bool have_solution_ = false;       ///< the last result may start the next solve

 private:
  SteadyClock::time_point setup_start_, solve_start_;
  IterationLog log_;
  int max_records_ = 0;
  bool recording_ = false;
};

/// The messages of a Settings::validate(), each "<solver>.<field>: <rule>, got <value>".
class SettingsCheck {
 public:
  explicit SettingsCheck(const char* solver) : prefix_(std::string(solver) + ".") {}
  /// The message for field unless ok.
  void require(bool ok, const char* field, const char* rule, double got);
  /// v > 0 and finite ("must be > 0"); v ≥ 0 and finite ("must be >= 0"); v ≥ min ("must be >= min").
  void positive(const char* field, double v) { require(v > 0.0 && std::isfinite(v), field, "must be > 0", v); }
  void non_negative(const char* field, double v) { require(v >= 0.0 && std::isfinite(v), field, "must be >= 0", v); }
  void at_least(const char* field, int v, int min);
  /// A message naming no single rule ("<solver>.<field>: <text>").
  void fail(const char* field, const std::string& text);
  std::vector<std::string> messages() && { return std::move(out_); }

 private:
  std::string prefix_;
  std::vector<std::string> out_;
};

/// Throws InputError naming the first message's field, with every message's text ("; "
/// between them), if there is any message.
void throw_if_invalid(const std::vector<std::string>& messages);

}  // namespace mpc::detail
