// Interior point polishing.
//
// When the iteration ends short of the tolerances (iteration or time limit) or stalls with μ at
// rounding level, the active set is guessed from the final iterate (side i active when
// z_i > s_i; equality rows always) and the equality-constrained QP on it is solved directly, as
// OSQP polishes:
//   [P̄ + δ_p I   Ā_actᵀ] [x̄]   [−q̄   ]
//   [Ā_act       −δ_p I ] [ȳ] = [ b̄_act],  inactive rows ȳ_i = 0 (a −1 pivot, their Ā entries zeroed),
// by iterative refinement against the unregularized matrix (δ_p = 0) started from the
// interior-point iterate (a proximal-point iteration, so dependent active rows of degenerate
// problems do no harm), and if that point fails the test, from zero; δ_p grows ×100 while the
// factorization fails. The polished point is kept only if it meets the termination test or
// lowers max(primal residual, dual residual, duality gap); it reuses the pattern of K and its
// symbolic analysis.
#include <algorithm>
#include <limits>

#include "ipm_solver.hpp"

namespace mpc::detail::ipm {

bool IpmSolver::polish(bool require_pass) {
  evaluate_termination();
  const double before = termination_measure();
  assemble_polish();
  if (!factor_polish()) return false;
  keep_x_ = x_;
  keep_y_ = y_;
  bool have_best = false;
  if (refine_polished(before, have_best)) return true;
  if (have_best && !require_pass) {
    x_ = polish_best_.head(n_);
    y_ = polish_best_.tail(m_);
  } else {
    x_ = keep_x_;
    y_ = keep_y_;
  }
  evaluate_termination();
  return have_best && !require_pass;
}

void IpmSolver::assemble_polish() {
  const int n = n_, m = m_;
  // Unregularized reduced matrix in K_polish_, factored values (with δ_p) in polish_values_.
  double* kp = K_polish_.valuePtr();
  std::copy(K_.values(), K_.values() + K_.K.nonZeros(), kp);
  for (int j = 0; j < n; ++j) {
    kp[K_.diag[j]] = pdiag_[j];
    polish_rhs_[j] = -q_s_[j];
  }
  for (int i = 0; i < m; ++i) {
    // +1: upper side (or equality) active, −1: lower side active, 0: inactive.
    int side = 0;
    if (row_type_[i] == RowType::equality) {
      side = 1;
      polish_rhs_[n + i] = b_s_[i];
    } else if (row_type_[i] == RowType::inequality) {
      const bool up = has_u_[i] && zu_[i] > su_[i];
      const bool lo = has_l_[i] && zl_[i] > sl_[i];
      if (up && (!lo || zu_[i] >= zl_[i])) {
        side = 1;
        polish_rhs_[n + i] = u_s_[i];
      } else if (lo) {
        side = -1;
        polish_rhs_[n + i] = l_s_[i];
      }
    }
    if (side == 0) polish_rhs_[n + i] = 0.0;
    kp[K_.diag[n + i]] = side != 0 ? 0.0 : -1.0;
    kd_[i] = side != 0 ? 1.0 : 0.0;  // scratch: row i active
  }
  const int* a_inner = A_scaled_.innerIndexPtr();
  for (std::size_t p = 0; p < K_.a_slot.size(); ++p) {
    if (kd_[a_inner[p]] == 0.0) kp[K_.a_slot[p]] = 0.0;
  }
}

bool IpmSolver::factor_polish() {
  const int n = n_, m = m_;
  const double* kp = K_polish_.valuePtr();
  // δ_p raised ×100 while the factorization fails (its pivots can lose the quasi-definite signs
  // to rounding when δ_p is far below the entries of Ā).
  for (double delta = kPolishDelta; delta <= kPolishMaxDelta; delta *= 100.0) {
    std::copy(kp, kp + K_polish_.nonZeros(), polish_values_.begin());
    for (int j = 0; j < n; ++j) polish_values_[K_.diag[j]] += delta;
    for (int i = 0; i < m; ++i) {
      if (kp[K_.diag[n + i]] == 0.0) polish_values_[K_.diag[n + i]] = -delta;
    }
    if (kkt_.factor(polish_values_.data()) && kkt_.positive_pivots() == n && kkt_.negative_pivots() == m) return true;
  }
  return false;
}

bool IpmSolver::refine_polished(double before, bool& have_best) {
  const int n = n_, m = m_;
  const double* kp = K_polish_.valuePtr();
  // Refinement d ← d + K_δ⁻¹ (rhs − K₀ d), the proximal point iteration on the reduced system:
  // first from the current iterate (it converges also when the active rows are dependent, to
  // the solution nearest the iterate), then, if that point fails the termination test, from
  // d = 0 (the plain regularized solve, better when the iterate is far off).
  double best = before;
  for (int start = 0; start < 2; ++start) {
    if (start == 0) {
      polish_sol_.head(n) = keep_x_;
      for (int i = 0; i < m; ++i) polish_sol_[n + i] = kp[K_.diag[n + i]] == 0.0 ? keep_y_[i] : 0.0;
    } else {
      polish_sol_.setZero();
    }
    double prev = std::numeric_limits<double>::infinity();
    for (int k = 0; k < kPolishRefinement; ++k) {
      symmetric_upper_multiply(K_polish_, polish_sol_, kd_);
      kres_.noalias() = polish_rhs_ - kd_;
      const double r = kres_.lpNorm<Eigen::Infinity>();
      if (!(r < 0.9 * prev)) break;
      prev = r;
      kkt_.solve_in_place(kres_);
      polish_sol_ += kres_;
    }
    if (!all_finite(polish_sol_)) continue;
    x_ = polish_sol_.head(n);
    y_ = polish_sol_.tail(m);
    if (evaluate_termination()) return true;
    if (termination_measure() < best) {
      best = termination_measure();
      polish_best_ = polish_sol_;
      have_best = true;
    }
  }
  return false;
}

}  // namespace mpc::detail::ipm
