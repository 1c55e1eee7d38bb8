#pragma once
// ADMM QP solver (the OSQP algorithm): the quasi-definite KKT system
//   [P + σI   Aᵀ     ] [x̃]   [σ x − q      ]
//   [A       −diag(1/ρ)] [ν ] = [z − y/ρ      ]
// is factored once by a sparse LDLᵀ; each iteration is one solve and projections. Rows free on
// both sides are dropped at setup (their y is 0); an update_bounds that gives one of them a
// finite bound rebuilds the structure (allocates, once). Statuses at the iteration or time
// limit: solved_inaccurate if both residuals are within 10× their tolerances, else
// max_iterations / time_limit. non_convex when P + σI (scaled) has a pivot below
// −1e-9 max(1, max |P_jj|); a KKT matrix that cannot be factored with a convex P is
// invalid_input. Optional polishing (settings.polish) and, with the MPC stage layout, a shifted
// warm start (settings.shift_warm_start); info() (an AdmmInfo) says what a solve did.
#include <memory>
#include <string>
#include <vector>

#include "mpc/qp/mpc_problem.hpp"
#include "mpc/qp/qp.hpp"

namespace mpc {

struct AdmmSettings {
  double rho = 0.1;            ///< ADMM step size (> 0)
  double sigma = 1e-6;         ///< primal regularization (> 0)
  double alpha = 1.6;          ///< over-relaxation, in (0, 2)
  double eps_abs = 1e-4;       ///< absolute tolerance (≥ 0)
  double eps_rel = 1e-4;       ///< relative tolerance (≥ 0)
  double eps_prim_inf = 1e-5;  ///< primal infeasibility tolerance
  double eps_dual_inf = 1e-5;  ///< dual infeasibility tolerance
  int max_iter = 4000;         ///< iteration limit (≥ 1)
  /// Check termination every this many iterations (≥ 1), and after the first iteration of a
  /// warm-started solve (a closed loop at rest is often solved by its start).
  int check_interval = 5;
  double time_limit = 0.0;  ///< [s], 0 = none
  bool warm_start = true;   ///< start from the previous solution
  /// Adapt ρ from the ratio of scaled primal and dual residuals:
  ///   ρ ← ρ · sqrt((‖r_prim‖∞ / max(‖Ax‖∞, ‖z‖∞)) / (‖r_dual‖∞ / max(‖Px‖∞, ‖Aᵀy‖∞, ‖q‖∞)))
  /// refactoring the KKT matrix only when ρ moves by more than adaptive_rho_tolerance.
  bool adaptive_rho = true;
  /// Ruiz equilibration passes on the KKT matrix [P Aᵀ; A 0] before solving (0 = none, ≥ 0):
  /// the solver iterates on P̄ = c D P D, q̄ = c D q, Ā = E A D, [l̄, ū] = E [l, u]; tolerances
  /// and results are always in the original units.
  int scaling_iterations = 10;
  int adaptive_rho_interval = 25;  ///< iterations between ρ estimates (≥ 1)
  /// Refactor when the ρ estimate differs from ρ by more than this factor (> 1). OSQP uses 5;
  /// 2 follows the estimate more closely, which on binding MPC problems saves more iterations
  /// than the extra factorizations cost.
  double adaptive_rho_tolerance = 2.0;
  /// Anderson acceleration (type II) of the iteration s = (x̄, z̄, R⁻¹ȳ) ↦ g(s): each plain step
  /// g(s_k) is replaced by g(s_k) − ΔG γ, γ = argmin ‖f_k − ΔF γ‖₂ over the differences of the
  /// last anderson_memory residuals f = g(s) − s and images g (0 = off, ≥ 0). The history
  /// restarts at every solve, every ρ change and when ‖f‖₂ grows 100× above its best; the
  /// termination test is always made on a plain ADMM iterate. Off by default: on binding MPC
  /// problems the accelerated iterates move the guessed active set around, so the early
  /// polishing (which ends most solves there) starts later; it pays on general QPs solved to
  /// tight tolerances.
  int anderson_memory = 0;
  /// At a termination check whose residuals are within early_polish_factor × the tolerances,
  /// guess the active set from (z̄, ȳ) as OSQP's polishing does (lower-active z̄_i − l̄_i < −ȳ_i,
  /// upper-active ū_i − z̄_i < ȳ_i); when the guess is the one of the previous check and not yet
  /// tried, solve the KKT system on it. If that point meets the tolerances and its y has the
  /// active sides' signs, it is the solution (an exact KKT point: the objective is exact). At
  /// most early_polish_max such attempts per solve, plus one on the converged iterate's set.
  /// The defaults (with polish_corrections) suit MPC problems whose boxes bind and move every
  /// step.
  bool early_polish = true;
  double early_polish_factor = 100.0;  ///< (≥ 1)
  int early_polish_max = 10;           ///< (≥ 0)
  /// With early_polish: a warm-started solve also tries polishing at its first check (one
  /// iteration from the warm start), on the active set guessed there, with its corrections,
  /// whether or not the cached factorization fits. A closed loop whose active set moves by a
  /// few rows a step is then solved by a few active-set corrections from the last step's set
  /// instead of a long ADMM run.
  bool warm_polish = true;
  /// After a solved (or solved_inaccurate) ADMM run, guess the active constraints from y and
  /// solve the equality-constrained KKT system on them (OSQP's polishing); the polished point is
  /// kept only if its residuals are no larger (QpResult::polished). Off by default: a closed
  /// loop pays one extra factorization per step for digits its tracking does not need; turn it
  /// on for high-accuracy or absolute-gap benchmarks (the Maros–Meszaros runner).
  bool polish = false;
  double polish_delta = 1e-6;  ///< polishing: regularization δ and the |y| active threshold (> 0)
  int polish_refine_iter = 3;  ///< polishing: iterative refinement steps (≥ 0)
  /// An early polishing point rejected for its residuals or multiplier signs gets up to this many
  /// primal-dual active-set corrections (a wrong-sign active row leaves, a violated inactive row
  /// joins), each a new factorization and solve (≥ 0). On the stage path (stage_solver_min_block)
  /// a factorization is one block Cholesky over the stages, so corrections are cheap there. The
  /// correction rounds decide on the unrefined solve; the set that needs no more correction is
  /// solved again with refinement on its factorization.
  int polish_corrections = 12;
  /// With the MPC stage layout (make_admm_solver(problem, ...), make_solver with a problem):
  /// after update_q / update_bounds, also try the previous solution moved one stage earlier
  /// (q_k ← q_{k+1}, u_k ← u_{k+1}, duals likewise; q_N from the model) and start from the one
  /// of the two with the smaller residual.
  bool shift_warm_start = true;
  /// Leave rows free on both sides (l = −∞, u = +∞) out of the iteration. A dropped row that
  /// later gets a finite bound rebuilds the structure once (allocates): turn this off for
  /// problems whose rows switch between free and bounded at run time (a filling MHE window).
  bool drop_free_rows = true;
  /// With the MPC stage layout and stages of at least this many variables (nx + nu ≥ it; 0 =
  /// any size, a value above nx + nu = off), solve the KKT system of each iteration through its
  /// reduced form P̄ + σI + Āᵀ R Ā, block tridiagonal over the stages, by a dense block
  /// Cholesky factor (O(N (nx+nu)²) per iteration) instead of the sparse LDLᵀ of the whole KKT
  /// matrix. Same iterates up to rounding; a QP whose rows couple stages further apart uses the
  /// LDLᵀ. The block factor pays from stages of about a dozen variables; below, a step of a few
  /// iterations is faster on the LDLᵀ.
  int stage_solver_min_block = 12;
  /// One message per bad field, naming it ("admm.rho: must be > 0, got -1"); empty if valid.
  std::vector<std::string> validate() const;
};

/// Throws InputError naming the first bad setting (all of them in the message).
std::unique_ptr<QpSolver> make_admm_solver(const AdmmSettings& settings = {});
/// The same solver knowing the MPC stage layout (SparseLayout of `problem`), used for the
/// shifted warm start; a QP of other dimensions given to setup() is solved without it.
std::unique_ptr<QpSolver> make_admm_solver(const MpcProblem& problem, const AdmmSettings& settings = {});

}  // namespace mpc
