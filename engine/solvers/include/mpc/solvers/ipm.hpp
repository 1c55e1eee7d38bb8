#pragma once
// Primal-dual interior-point QP solver (Mehrotra predictor-corrector) with proximal
// regularization (a proximal method of multipliers around the barrier subproblems):
//   minimize ½ xᵀ P x + qᵀ x   subject to   l ≤ A x ≤ u
// Equality rows (l = u) keep a free multiplier, rows with one or two finite sides get a slack
// and a multiplier per side, rows with both sides infinite are ignored. Each iteration factors
// the reduced quasi-definite KKT matrix
//   [P + ρI   Aᵀ ]
//   [A       −W  ],   W = diag(δ) on equality rows, (Σ_sides (s/z + δ)⁻¹)⁻¹ on inequality rows,
// whose pattern never changes (symbolic analysis once at setup), by a sparse LDLᵀ.
//
// What a knob invalidates: q, l, u (update_q / update_bounds) → nothing; P, A values
// (update_matrices) → equilibration and the convexity check; every IpmSettings field → a new
// solver (settings are fixed at construction).
#include <memory>
#include <string>
#include <vector>

#include "mpc/qp/qp.hpp"

namespace mpc {

struct IpmSettings {
  /// Termination, in the original units, with ‖·‖ = ‖·‖∞ and z = Π_[l,u](A x):
  ///   ‖A x − z‖ ≤ ε_abs + ε_rel max(‖A x‖, ‖z‖)
  ///   ‖P x + q + Aᵀ y‖ ≤ ε_abs + ε_rel max(‖P x‖, ‖Aᵀ y‖, ‖q‖)
  ///   |xᵀ P x + qᵀ x + uᵀ max(y, 0) + lᵀ min(y, 0)| ≤ ε_abs + ε_rel max(|xᵀ P x|, |qᵀ x|, |uᵀ y⁺ + lᵀ y⁻|)
  double eps_abs = 1e-8;          ///< absolute tolerance (≥ 0)
  double eps_rel = 1e-8;          ///< relative tolerance (≥ 0)
  bool check_duality_gap = true;  ///< include the duality gap in the termination test
  /// Relative tolerance of the infeasibility certificates (> 0): a Farkas vector δy with
  /// ‖Aᵀ δy‖ ≤ ε ‖δy‖, uᵀ δy⁺ + lᵀ δy⁻ ≤ −ε ‖δy‖, or a ray δx with ‖P δx‖ ≤ ε ‖δx‖,
  /// qᵀ δx ≤ −ε ‖δx‖ and A δx in the recession cone of [l, u] (within ε ‖δx‖).
  double eps_prim_inf = 1e-6;
  double eps_dual_inf = 1e-6;
  int max_iter = 250;        ///< iteration limit (≥ 1); slowly converging degenerate problems (LISWET*) need ~200
  double time_limit = 0.0;   ///< [s], 0 = none
  double rho_init = 1e-6;    ///< initial primal proximal weight ρ (> 0)
  double delta_init = 1e-4;  ///< initial dual proximal weight δ (> 0)
  /// ρ and δ shrink with the barrier parameter down to this floor (> 0, ≤ rho_init, delta_init);
  /// when progress stalls at the floor it drops once to reg_finetune_limit (> 0, ≤ reg_limit).
  double reg_limit = 1e-10;
  double reg_finetune_limit = 1e-13;
  double step_fraction = 0.995;  ///< fraction-to-the-boundary τ, in (0, 1]
  int max_refinement = 5;        ///< iterative-refinement passes per KKT solve (≥ 0)
  int max_factor_retries = 10;   ///< refactorizations with ρ, δ ×100 after a failed one (≥ 0)
  /// Ruiz equilibration passes on [P Aᵀ; A 0] (≥ 0); tolerances stay in the original units.
  int scaling_iterations = 10;
  bool scale_cost = false;  ///< also scale the cost (P, q) in the equilibration
  /// Start each solve from the previous solution (or from warm_start()'s x, y) with slacks and
  /// multipliers pushed into the interior to s z = warm_start_mu; otherwise (the default) from
  /// the regularized least-squares point every solve. IPMs gain little from warm starts.
  bool warm_start = false;
  double warm_start_mu = 1e-3;  ///< (> 0), complementarity of the warm-started point
  /// When the iteration stops short of the tolerances (iteration or time limit) or stalls with
  /// μ at rounding level, solve the equality-constrained QP on the guessed active set once and
  /// keep that point if it is better (see ipm.cpp). Costs one extra factorization when used.
  bool polish = true;
  /// One message per bad field, naming it ("ipm.max_iter: must be >= 1, got 0"); empty if valid.
  std::vector<std::string> validate() const;
};

/// Throws InputError naming the first bad field of settings (all of them in the message).
/// info() is an IpmInfo.
std::unique_ptr<QpSolver> make_ipm_solver(const IpmSettings& settings = {});

}  // namespace mpc
