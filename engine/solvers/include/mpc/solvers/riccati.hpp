#pragma once
// Riccati-structured primal-dual interior-point solver for the stage-wise MPC QP (the HPIPM
// class of method). It takes the sparse QP that QpBuilder makes from an MpcProblem
// (mpc_problem.hpp, SparseLayout x = [q_0..q_N, u_0..u_{N-1}]) and never forms a sparse
// matrix: per stage k it keeps dense blocks Q_k, R_k, A_k, B_k, c_k and box bounds, and each
// Mehrotra predictor-corrector iteration solves the Newton system by one backward Riccati
// factorization, O(N (nx + nu)^3), followed by two cheap backward/forward vector sweeps per
// step (the predictor and the corrector share the factorization). Stages use the square-root
// form: per stage one triangular product [B A]ᵀ L_{k+1}, one symmetric rank update and one
// in-place Cholesky factor of the (nu + nx) x (nu + nx) stage matrix, whose last block is the
// Cholesky factor of the next cost-to-go Hessian; the classic form serves the compile-time stage
// shapes of the shipped robots (nx/nu 4/1 and 8/3, whose unrolled fixed-size products are faster)
// and is the fallback when a cost-to-go Hessian is only semidefinite.
//
// Results are in the sparse QP's terms, so they compare directly with the ADMM solver:
// x in the sparse layout and y for every row of the sparse A with P x + q + Aᵀ y = 0
// (y > 0 on active upper bounds, y < 0 on active lower bounds).
//
// What a change invalidates: new x̂, reference or bounds → update_q / update_bounds (no
// refactorization, there is none to keep: the Riccati factorization is redone every
// iteration); new Q, QN, R or A, B values → update_matrices; new N, nx, nu → a new solver.
#include <memory>
#include <string>
#include <vector>

#include "mpc/qp/mpc_problem.hpp"
#include "mpc/qp/qp.hpp"

namespace mpc {

struct RiccatiSettings {
  /// Termination, with ‖·‖ = ‖·‖∞ and scales taken at the current iterate:
  ///   ‖P x + q + Aᵀ y‖ ≤ eps_abs + eps_rel max(‖P x‖, ‖q‖, ‖Aᵀ y‖)      (stationarity)
  ///   ‖dynamics residual‖, ‖box residual‖ ≤ eps_abs + eps_rel max(‖x‖, ‖x̂‖, ‖c‖)  (feasibility)
  ///   max_i λ_i t_i ≤ eps_abs max(1, max_i λ_i) over the finite box sides (slack t, multiplier
  ///   λ): complementarity relative to the multiplier scale ...
  double eps_abs = 1e-8;  ///< (> 0)
  /// Relative part of the stationarity and feasibility tests (≥ 0). Long horizons with large
  /// references have cost gradients of 1e4..1e6 (ballbot 5 m step, N = 200): an absolute 1e-8 is
  /// then below what double precision can resolve and the iteration breaks down short of it.
  double eps_rel = 1e-12;
  /// ... and the duality gap t_lᵀλ_l + t_uᵀλ_u ≤ eps_gap · max(1, |½ xᵀPx + qᵀx|) (> 0): at a
  /// feasible point it bounds how far the objective is above the optimum, so this is the
  /// relative objective accuracy.
  double eps_gap = 1e-9;
  int max_iter = 50;        ///< iteration limit (≥ 1)
  double time_limit = 0.0;  ///< [s], 0 = none
  /// Start from the previous solution shifted by one stage (q_k ← q_{k+1}, u_k ← u_{k+1}, last
  /// stage repeated), with slacks and multipliers pushed into the interior.
  bool warm_start = true;
  double step_fraction = 0.995;  ///< fraction of the step to the boundary taken, in (0, 1)
  /// Smallest complementarity of the cold starting point (> 0). The cold start uses
  /// μ₀ = max(mu0, ‖P x₀ + q‖∞) (x₀: q_0 = x̂, the rest 0), so the box multipliers start at the
  /// scale of the cost gradient they must balance; with μ₀ = 1 on a cost gradient of 6e4 the
  /// iterates hug the bounds and the steps stall at 1e-3 (ballbot 5 m step).
  double mu0 = 1.0;
  /// Smallest slack and multiplier of a warm starting point (> 0, in the units of the bounds
  /// and multipliers): how far the previous active set is pushed back into the interior.
  /// 3e-2 balances a settled loop (which a smaller push returns to sooner) against one whose
  /// active set moves every step (which a larger push lets leave the old set sooner).
  double warm_push = 3e-2;
  /// Once the active-set guess (slacks falling faster than their multipliers) repeats between
  /// iterations, solve the LQ problem with those boxes held at their bounds (an augmented-
  /// Lagrangian solve on one factorization) and stop there if it passes the termination test:
  /// an exact active-set solution, often after one or two iterations in a settled closed loop.
  /// A rejected guess is corrected (wrong-signed held sides released, violated free sides
  /// held) and solved again, up to twice, before the iteration goes on.
  bool polish = true;
  /// Primal infeasibility test on the dual iterate, every iteration, with δy = y / ‖y‖∞:
  /// ‖Aᵀ δy‖∞ ≤ eps_prim_inf and uᵀ max(δy, 0) + lᵀ min(δy, 0) ≤ −eps_prim_inf (> 0). When the
  /// boxes are unreachable the multipliers diverge along such a certificate.
  double eps_prim_inf = 1e-6;
  /// One message per bad field, naming it ("riccati.max_iter: must be >= 1, got 0"); empty if valid.
  std::vector<std::string> validate() const;
};

/// A QpSolver for QPs built by QpBuilder from `problem` (only its sizes nx, nu, N are used;
/// weights, dynamics and bounds are read from the Qp given to setup() / the updates).
/// setup() returns invalid_input if the Qp does not have the SparseLayout structure of the
/// problem (sizes, block-diagonal P, the dynamics/bound row pattern of A) and non_convex if a
/// weight block is not positive semidefinite. solve() statuses: solved, max_iterations,
/// time_limit (last iterate returned), invalid_input (the faults every solver refuses, see QpSolver::setup, and
/// dynamics or initial rows with l ≠ u or infinite), non_convex (the first Riccati factorization failed: the reduced
/// Hessian is not positive definite; a failure in a later iteration is a numerical breakdown and returns max_iterations
/// with that iterate), primal_infeasible (the box constraints cannot be met from x̂; the result carries the Farkas
/// certificate). info() is a RiccatiInfo. Throws InputError("riccati.<field>") if the settings are invalid.
std::unique_ptr<QpSolver> make_riccati_solver(const MpcProblem& problem, const RiccatiSettings& settings = {});

}  // namespace mpc
