#pragma once
// The standard-form QP every solver takes:
//   minimize ½ xᵀ P x + qᵀ x   subject to   l ≤ A x ≤ u
// P is stored as its upper triangle (diagonal included) in CSC; A in CSC.
// Numbers of magnitude ≥ kInfinity (1e20), ±Inf included, are infinite: in l and u an infinite
// bound (no bound on that side), in P, A and q invalid (a coefficient must be a finite number).
#include <Eigen/Dense>
#include <Eigen/SparseCore>
#include <string>

#include "mpc/linalg/sparse.hpp"
#include "mpc/qp/solver_info.hpp"

namespace mpc {

/// Bounds at or beyond this magnitude are treated as infinite; coefficients (P, A, q) must stay
/// below it.
inline constexpr double kInfinity = 1e20;

/// A finite number in the QP's sense, |v| < kInfinity (false for NaN and ±Inf): what every
/// entry of P, A and q must be, and what makes a side of a bound a bound.
inline bool qp_finite(double v) { return v < kInfinity && v > -kInfinity; }
/// A usable pair of bounds: no NaN, l ≤ u, l < kInfinity (a lower bound may not be +infinite)
/// and u > −kInfinity (an upper bound not −infinite). l ≤ −kInfinity or u ≥ kInfinity (±Inf
/// included) is no bound on that side.
inline bool qp_bounds_ok(double l, double u) { return l <= u && l < kInfinity && u > -kInfinity; }

struct Qp {
  SparseMatrix P;     ///< n x n, upper triangle only, compressed
  Eigen::VectorXd q;  ///< n
  SparseMatrix A;     ///< m x n, compressed
  Eigen::VectorXd l;  ///< m
  Eigen::VectorXd u;  ///< m
  int n() const { return static_cast<int>(P.cols()); }
  int m() const { return static_cast<int>(A.rows()); }
  /// Sizes, compression, upper-triangularity, every entry of P, A, q qp_finite, every pair of
  /// bounds qp_bounds_ok. Throws InputError naming the field and the entry.
  void validate() const;
  /// ½ xᵀ P x + qᵀ x with P's upper triangle mirrored.
  double objective(const Eigen::Ref<const Eigen::VectorXd>& x) const;
};

/// y = P x with P given as its upper triangle (mirrored on the fly). No allocation.
void symmetric_upper_multiply(const SparseMatrix& P_upper, const Eigen::Ref<const Eigen::VectorXd>& x,
                              Eigen::Ref<Eigen::VectorXd> y);

enum class SolveStatus {
  solved,
  solved_inaccurate,
  max_iterations,
  time_limit,
  primal_infeasible,
  dual_infeasible,
  non_convex,
  invalid_input,
  unsolved,
};

const char* to_string(SolveStatus s);
/// True for solved and solved_inaccurate.
bool is_success(SolveStatus s);

/// What a solve returns. A non-success status still carries the last iterate.
struct QpResult {
  SolveStatus status = SolveStatus::unsolved;
  Eigen::VectorXd x;       ///< n, primal solution (or last iterate)
  Eigen::VectorXd y;       ///< m, dual solution (y > 0 on active upper bounds)
  double objective = 0.0;  ///< ½ xᵀ P x + qᵀ x
  int iterations = 0;
  double primal_residual = 0.0;  ///< ‖A x − z‖∞
  double dual_residual = 0.0;    ///< ‖P x + q + Aᵀ y‖∞
  double setup_time = 0.0;       ///< [s], of the last setup
  double solve_time = 0.0;       ///< [s], of this solve
  /// m, set when status is primal_infeasible: δy/‖δy‖∞ with Aᵀδy ≈ 0 and
  /// uᵀmax(δy, 0) + lᵀmin(δy, 0) < 0 (a Farkas certificate); zero otherwise.
  Eigen::VectorXd primal_infeasibility_certificate;
  /// n, set when status is dual_infeasible: δx/‖δx‖∞ with P δx ≈ 0, qᵀδx < 0 and A δx in the
  /// recession cone of [l, u] (a descent direction of unbounded cost); zero otherwise.
  Eigen::VectorXd dual_infeasibility_certificate;
};

/// Interface of every in-house solver. Lifetime: setup() once with the full QP (sizes
/// everything and factors); per step update_q / update_bounds and solve(), which
/// allocate nothing (also with the iteration record on).
class QpSolver {
 public:
  virtual ~QpSolver() = default;
  virtual const char* name() const = 0;
  /// Copies the QP and prepares the workspace. Returns invalid_input / non_convex on bad
  /// data (never throws for numerics), unsolved when ready. Every solver answers the same
  /// faults the same way, at setup or in the solve after an update: NaN or a magnitude ≥
  /// kInfinity (±Inf included) in q, P or A, NaN in l or u, l > u, a lower bound ≥ kInfinity or
  /// an upper one ≤ −kInfinity → invalid_input; a P that is not positive semidefinite →
  /// non_convex. Bounds ≤ −kInfinity (lower) or ≥ kInfinity (upper) are no bound.
  virtual SolveStatus setup(const Qp& qp) = 0;
  virtual void update_q(const Eigen::Ref<const Eigen::VectorXd>& q) = 0;
  virtual void update_bounds(const Eigen::Ref<const Eigen::VectorXd>& l,
                             const Eigen::Ref<const Eigen::VectorXd>& u) = 0;
  /// New values of P (upper triangle) and A with the same sparsity pattern as at setup.
  /// Returns false if the pattern differs (then a new setup() is needed).
  virtual bool update_matrices(const SparseMatrix& P_upper, const SparseMatrix& A) = 0;
  /// Start the next solve from this primal/dual pair.
  virtual void warm_start(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& y) = 0;
  virtual const QpResult& solve() = 0;
  virtual const QpResult& result() const = 0;
  /// What the last solve did beyond QpResult: the alternative of this solver (AdmmInfo, ...).
  virtual const SolverInfo& info() const = 0;
  /// Per-iteration record of the following solves, off by default. Turning it on reserves one
  /// record per iteration the settings allow (allocates, here only); each solve then clears the
  /// record and appends to it. Off (the default), solves record nothing.
  virtual void record_iterations(bool on) = 0;
  /// The records of the last solve (empty while recording is off).
  virtual const IterationLog& iteration_log() const = 0;
};

/// The info of solver's last solve if it is of the kind Info (AdmmInfo, IpmInfo, RiccatiInfo,
/// ActiveSetInfo), else nullptr.
template <class Info>
const Info* info_of(const QpSolver& solver) {
  return std::get_if<Info>(&solver.info());
}

}  // namespace mpc
