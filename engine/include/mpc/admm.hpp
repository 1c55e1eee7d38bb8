#pragma once
// ADMM QP solver (the OSQP algorithm): the quasi-definite KKT system
//   [P + σI   Aᵀ     ] [x̃]   [σ x − q      ]
//   [A       −diag(1/ρ)] [ν ] = [z − y/ρ      ]
// is factored once by a sparse LDLᵀ; each iteration is one solve and projections.
#include <memory>
#include <string>
#include <vector>

#include "mpc/qp.hpp"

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
  int check_interval = 10;     ///< check termination every this many iterations (≥ 1)
  double time_limit = 0.0;     ///< [s], 0 = none
  bool warm_start = true;      ///< start from the previous solution
  /// Adapt ρ from the ratio of scaled primal and dual residuals:
  ///   ρ ← ρ · sqrt((‖r_prim‖∞ / max(‖Ax‖∞, ‖z‖∞)) / (‖r_dual‖∞ / max(‖Px‖∞, ‖Aᵀy‖∞, ‖q‖∞)))
  /// refactoring the KKT matrix only when ρ moves by more than adaptive_rho_tolerance.
  bool adaptive_rho = true;
  /// Ruiz equilibration passes on the KKT matrix [P Aᵀ; A 0] before solving (0 = none, ≥ 0):
  /// the solver iterates on P̄ = c D P D, q̄ = c D q, Ā = E A D, [l̄, ū] = E [l, u]; tolerances
  /// and results are always in the original units.
  int scaling_iterations = 10;
  int adaptive_rho_interval = 25;        ///< iterations between ρ estimates (≥ 1)
  double adaptive_rho_tolerance = 5.0;   ///< refactor when ρ changes by more than this factor (> 1)
  /// One message per bad field, naming it ("admm.rho: must be > 0, got -1"); empty if valid.
  std::vector<std::string> validate() const;
};

std::unique_ptr<QpSolver> make_admm_solver(const AdmmSettings& settings = {});

}  // namespace mpc
