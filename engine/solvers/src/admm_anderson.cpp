// ADMM's Anderson acceleration (settings.anderson_memory = M > 0), type II on the map
// g: s = (x̄, z̄, R⁻¹ȳ) ↦ the plain iterate: with f = g(s) − s and the last M differences
// ΔF, ΔG of f and g, γ = argmin ‖f − ΔF γ‖₂ (normal equations, λ = 1e-10 · mean ‖Δf‖²,
// Cholesky) and the next state is g − ΔG γ. The history restarts at each solve, each ρ change
// and when ‖f‖₂ exceeds 100× its best since the restart; the acceleration stops for the rest
// of a solve whose residuals (over their tolerances) fail to shrink by 0.8 within 50
// iterations, which then restarts from its starting point as plain ADMM (on an infeasible
// problem the residuals stall, and the infeasibility tests need the plain iterates' path).
// Checks (termination, infeasibility, ρ estimate, active-set guesses) always see the plain
// iterate g.
#include <algorithm>
#include <cmath>

#include "admm_solver.hpp"

namespace mpc::detail::admm {

void AdmmSolver::anderson_step() {
  const int n = n_, m = mk_;
  aa_g_.head(n) = x_;
  aa_g_.segment(n, m) = z_;
  aa_g_.tail(m) = rho_inv_.cwiseProduct(y_);
  aa_f_ = aa_g_ - aa_s_;
  const double fnorm2 = aa_f_.squaredNorm();
  // Safeguard: a residual far above the best since the reset restarts from the plain step.
  if (fnorm2 > kAndersonRestart * aa_best_) anderson_reset();
  aa_best_ = std::min(aa_best_, fnorm2);
  anderson_push();
  if (aa_count_ == 0 || !anderson_solve()) return;
  // s ← g − ΔG γ.
  for (int k = 0; k < aa_count_; ++k) aa_g_ -= aa_gamma_[k] * aa_dG_.col(k);
  x_ = aa_g_.head(n);
  z_ = aa_g_.segment(n, m);
  y_ = rho_vec_.cwiseProduct(aa_g_.tail(m));
}

void AdmmSolver::anderson_push() {
  const int mem = settings_.anderson_memory;
  if (aa_have_prev_) {
    const int c = aa_head_;
    aa_dF_.col(c) = aa_f_ - aa_f_prev_;
    aa_dG_.col(c) = aa_g_ - aa_g_prev_;
    aa_head_ = (aa_head_ + 1) % mem;
    aa_count_ = std::min(aa_count_ + 1, mem);
    // Gram entries of the new column (the others are unchanged).
    for (int k = 0; k < aa_count_; ++k) {
      const double v = aa_dF_.col(c).dot(aa_dF_.col(k));
      aa_gram_(c, k) = v;
      aa_gram_(k, c) = v;
    }
  }
  aa_f_prev_ = aa_f_;
  aa_g_prev_ = aa_g_;
  aa_have_prev_ = true;
}

bool AdmmSolver::anderson_solve() {
  const int cnt = aa_count_;
  double trace = 0.0;
  for (int k = 0; k < cnt; ++k) {
    aa_gamma_[k] = aa_dF_.col(k).dot(aa_f_);
    trace += aa_gram_(k, k);
  }
  // Normal equations (ΔFᵀΔF + λI) γ = ΔFᵀ f, λ relative to the mean diagonal, by Cholesky.
  if (!(trace > 0.0) || !std::isfinite(trace)) {
    anderson_reset();
    return false;
  }
  const double lambda = kAndersonRegularization * trace / cnt;
  for (int a = 0; a < cnt; ++a) {
    for (int b = 0; b <= a; ++b) aa_chol_(a, b) = aa_gram_(a, b);
    aa_chol_(a, a) += lambda;
  }
  for (int a = 0; a < cnt; ++a) {  // L Lᵀ in the lower triangle
    for (int b = 0; b < a; ++b) {
      double v = aa_chol_(a, b);
      for (int k = 0; k < b; ++k) v -= aa_chol_(a, k) * aa_chol_(b, k);
      aa_chol_(a, b) = v / aa_chol_(b, b);
    }
    double d = aa_chol_(a, a);
    for (int k = 0; k < a; ++k) d -= aa_chol_(a, k) * aa_chol_(a, k);
    if (!(d > 0.0)) {
      anderson_reset();
      return false;
    }
    aa_chol_(a, a) = std::sqrt(d);
  }
  for (int a = 0; a < cnt; ++a) {
    double v = aa_gamma_[a];
    for (int k = 0; k < a; ++k) v -= aa_chol_(a, k) * aa_gamma_[k];
    aa_gamma_[a] = v / aa_chol_(a, a);
  }
  for (int a = cnt - 1; a >= 0; --a) {
    double v = aa_gamma_[a];
    for (int k = a + 1; k < cnt; ++k) v -= aa_chol_(k, a) * aa_gamma_[k];
    aa_gamma_[a] = v / aa_chol_(a, a);
  }
  return true;
}

}  // namespace mpc::detail::admm
