#pragma once
// Dual active-set QP solver (Goldfarb–Idnani) on the condensed MPC QP (mpc/condensed.hpp),
// hot-started from the previous step's working set.
//
// Method. The condensed QP  min ½ Uᵀ H U + gᵀ U  s.t.  lbU ≤ U ≤ ubU, lbA ≤ G U ≤ ubA  is written
// as one-sided constraints n_iᵀ U ≥ b_i (a lower side: n = a, b = lb; an upper side: n = −a,
// b = −ub). With H = L Lᵀ (once, at setup) the solver keeps, for the working set W with normals
// N_W (n x q), the factorization
//   L⁻¹ N_W = Q [R; 0],   J = L⁻ᵀ Q = [J₁ J₂]   (J: n x n, R: q x q upper triangular)
// so that the equality-constrained minimizer over W and its multipliers are
//   U = J₁ R⁻ᵀ b_W − J₂ J₂ᵀ g,   u = R⁻¹ (R⁻ᵀ b_W + J₁ᵀ g)                    (EQP)
// Adding a constraint reflects d₂ = (Jᵀ n_p)(q..n−1) onto e₀ with one Householder reflection,
// applied to J₂ as a rank-1 update J₂ − w vᵀ with w from the step direction z = J₂ d₂ already
// computed (one pass over J₂, O(n (n − q))); dropping one restores R's triangle by Givens
// rotations, applied to J in one sweep (O(n (q − k))); nothing is refactored. Constraint values
// use the structure of G (the rows of Γ): G U is the state recursion q_{k+1} = A q_k + B u_k
// (N (nx² + nx nu)) when that is cheaper than the rows' nonzero prefixes, and Jᵀ G_iᵀ uses
// only the first k nu rows of J for a stage-k row.
// Each step keeps the current point dual feasible (u ≥ 0 on inequalities) and adds the most
// violated constraint (Goldfarb & Idnani, Math. Prog. 27, 1983): primal step z = J₂ d₂, dual
// step r = R⁻¹ d₁, step length min(t₁ = min u_j / r_j over r_j > 0 [drop j], t₂ = −s_p / zᵀ n_p
// [add p]). No step in either space proves the constraints inconsistent: primal_infeasible.
//
// Hot start: W and (J, R) carry over to the next solve (only g and the bounds change); the EQP
// point of the old W is computed, constraints of W whose bound became infinite are dropped, then
// the most negative multiplier (per unit normal) is dropped one at a time (w = Jᵀ g follows the
// rotations, so each drop re-solves only u = R⁻¹ (R⁻ᵀ b_W + w₁), O(q²)) until u ≥ 0, and the
// iteration continues from there. When the active set does not change a solve costs one EQP
// evaluation (two n x n matrix–vector products), one G U product and the check.
//
// Rules. Constraint ids are 0..n−1 for the input boxes (U_j), n..n+m_G−1 for the general rows.
// The added constraint is the one with the largest violation scaled by 1/‖a_i‖₂ among those
// violated by more than `tolerance` (in the constraint's own units); ties go to the lowest id.
// The dropped constraint is the minimizer of u_j / r_j; ties go to the lowest id (a Bland-like
// order). A row with lb = ub is an equality: its multiplier is free in sign and it is never
// dropped. `max_iter` caps the working-set changes (adds + drops) of one solve. Dependence: a
// normal with ‖d₂‖² ≤ 1e−12 ‖d‖² lies in the span of W (only a dual step is taken).
// H must be positive definite; a positive semidefinite H (λ_min ≤ 1e−12 λ_max) is regularized
// to H + δ I with δ = 1e−10 max(1, λ_max); an indefinite H (λ_min < −1e−9 max(1, λ_max)) gives
// non_convex. A P whose stage blocks (Q_k, QN, R_k) are not positive semidefinite is non_convex
// at setup and after update_matrices, before it is compared with the problem's.
//
// Results are in the sparse layout of QpBuilder: x = [q_0..q_N, u_0..u_{N-1}] (states expanded),
// y for every sparse row with OSQP's sign convention; the equality-row multipliers come from the
// backward recursion
//   y_N = −(QN q_N + q_N + z_N),  y_k = Aᵀ y_{k+1} − (Q q_k + q_k + z_k)   (z_k: state-bound rows)
// so that P x + q + Aᵀ y = 0 holds for the sparse QP (dual_residual reports the input rows).
#include <memory>
#include <string>
#include <vector>

#include "mpc/qp/condensed.hpp"
#include "mpc/qp/qp.hpp"

namespace mpc {

struct ActiveSetSettings {
  int max_iter = 1000;      ///< working-set changes (adds + drops) per solve (≥ 1)
  double tolerance = 1e-9;  ///< constraint violation and multiplier-sign tolerance (> 0)
  double time_limit = 0.0;  ///< [s], 0 = none
  bool hot_start = true;    ///< start from the previous working set and its factorization
  /// One message per bad field ("active_set.max_iter: must be >= 1, got 0"); empty if valid.
  std::vector<std::string> validate() const;
};

/// A QpSolver for the MPC problem's sparse QP (QpBuilder layout) that solves the condensed QP.
/// setup(qp) checks that qp is this problem's QP (sizes, P and A); update_q / update_bounds take
/// the sparse-layout vectors; info() is an ActiveSetInfo. Throws InputError for invalid settings
/// or problem.
std::unique_ptr<QpSolver> make_active_set_solver(const MpcProblem& problem, const ActiveSetSettings& settings = {});

}  // namespace mpc
