// Riccati polishing.
//
// Polishing (settings.polish): the Tapia indicator guesses a side active when its slack fell by
// a larger factor than its multiplier in the last step (t⁺/t < λ⁺/λ; scale-free, unlike λ > t,
// which compares a slack with a multiplier). When that guess is the same in two consecutive
// iterations, or once μ < kPolishNearMu · eps_abs (near the complementarity the termination
// test asks for; the guess not tried yet), the boxes of the guess are held at their bounds b
// by an augmented Lagrangian on one factorization of H + ρ_p (ρ_p on the held components, no
// barrier elsewhere): kPolishSweeps times z ← argmin f + yᵀ(z − b) + ½ρ_p‖z − b‖² subject to
// the dynamics (one LQ solve), y ← y + ρ_p (z − b), starting from the iterate's multipliers;
// then y_j = −(H z + h + Eᵀπ)_j on the held components. The point is kept if the multipliers
// have the right signs and it passes the termination test (slacks from z, so a violated bound
// counts as a primal residual); otherwise the guess is corrected (wrong-signed held sides
// released, violated free sides held) and solved again, up to kPolishCorrections times, before
// the iterate is restored and the iteration goes on.
#include <algorithm>

#include "riccati_solver.hpp"

namespace mpc::detail::riccati {

template <int NX, int NU, int MaxX, int MaxU>
bool RiccatiSolver<NX, NU, MaxX, MaxU>::polish() {
  keep_iterate(false);
  // The iterate's stage products (compute_residuals ran on it just before): each round starts
  // from them, and the steps that change only λ and t recompute only the box part.
  keep_hz_ = hz_;
  keep_atp_ = atp_;
  keep_re_ = r_e_;
  for (int round = 0; round <= kPolishCorrections; ++round) {
    if (round > 0) {  // a corrected guess starts from the iterate again
      keep_iterate(true);
      restore_stage_products();
    }
    if (!solve_held_guess()) break;
    if (polished_point_passes()) return true;
    if (!correct_guess()) break;
  }
  keep_iterate(true);
  restore_stage_products();
  box_residuals();
  return false;
}

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::restore_stage_products() {
  hz_ = keep_hz_;
  atp_ = keep_atp_;
  r_e_ = keep_re_;
  pr_valid_ = false;
}

template <int NX, int NU, int MaxX, int MaxU>
bool RiccatiSolver<NX, NU, MaxX, MaxU>::solve_held_guess() {
  const int nx = nx_;
  const double rho = polish_rho_;
  auto& D = dt_l_;
  // D = ρ_p on the guessed components, 0 elsewhere (no barrier); y = λ_u − λ_l of the iterate.
  for (int j = 0; j < n_; ++j) {
    const signed char g = guess_[static_cast<std::size_t>(j)];
    D[j] = g != 0 ? rho : 0.0;
    pen_[j] = g > 0 ? ub_[j] : (g < 0 ? lb_[j] : 0.0);  // the bound held
    y_box_[j] = g > 0 ? lam_u_[j] : (g < 0 ? -lam_l_[j] : 0.0);
  }
  bool ok = factor_d();
  // Augmented Lagrangian: z ← argmin f + yᵀ(z − b) + ½ ρ_p ‖z − b‖² s.t. dynamics (one exact
  // Newton step on the quadratic), then y ← y + ρ_p (z − b), on the guessed components.
  for (int c = 0; ok && c < kPolishSweeps; ++c) {
    for (int j = nx; j < n_; ++j) {
      lam_u_[j] = std::max(y_box_[j], 0.0);
      lam_l_[j] = std::max(-y_box_[j], 0.0);
    }
    if (c == 0) {
      box_residuals();  // z and π are the iterate's
    } else {
      compute_residuals();
    }
    for (int j = 0; j < n_; ++j) grad_[j] = r_d_[j] + D[j] * (z_[j] - pen_[j]);
    if (sqrt_) {
      lq_solve_sqrt();
    } else {
      lq_solve_classic();
    }
    z_ += dz_;
    pi_ += dpi_;
    for (int j = nx; j < n_; ++j) {
      if (guess_[static_cast<std::size_t>(j)] != 0) y_box_[j] += D[j] * (z_[j] - pen_[j]);
    }
    ok = all_finite(z_) && all_finite(pi_);
  }
  if (!ok) return false;
  // The multipliers of the held components take up their stationarity residual exactly
  // (y_j = −(H z + h + Eᵀπ)_j), so the rounding of the large penalty stays out of it.
  for (int j = nx; j < n_; ++j) {
    lam_u_[j] = std::max(y_box_[j], 0.0);
    lam_l_[j] = std::max(-y_box_[j], 0.0);
  }
  compute_residuals();
  for (int j = nx; j < n_; ++j) {
    if (guess_[static_cast<std::size_t>(j)] != 0) y_box_[j] -= r_d_[j];
  }
  return true;
}

template <int NX, int NU, int MaxX, int MaxU>
bool RiccatiSolver<NX, NU, MaxX, MaxU>::wrong_sign(int j) const {
  const signed char g = guess_[static_cast<std::size_t>(j)];
  return (g > 0 && y_box_[j] < 0.0) || (g < 0 && y_box_[j] > 0.0);
}

template <int NX, int NU, int MaxX, int MaxU>
bool RiccatiSolver<NX, NU, MaxX, MaxU>::polished_point_passes() {
  // The polished point: multipliers on the guessed sides with the right sign, slacks from z
  // (a violated bound shows as a primal residual), then the usual termination test.
  const int nx = nx_;
  bool signs = true;
  for (int j = nx; j < n_; ++j) signs = signs && !wrong_sign(j);
  if (!signs) return false;
  for (int j = nx; j < n_; ++j) {
    const signed char g = guess_[static_cast<std::size_t>(j)];
    lam_u_[j] = g > 0 ? y_box_[j] : 0.0;
    lam_l_[j] = g < 0 ? -y_box_[j] : 0.0;
    t_l_[j] = has_l_[j] != 0.0 ? std::max(z_[j] - lb_[j], 0.0) : 1.0;
    t_u_[j] = has_u_[j] != 0.0 ? std::max(ub_[j] - z_[j], 0.0) : 1.0;
  }
  box_residuals();  // z and π as just computed
  return converged();
}

template <int NX, int NU, int MaxX, int MaxU>
bool RiccatiSolver<NX, NU, MaxX, MaxU>::correct_guess() {
  // As a primal-dual active-set step would: release the held sides whose multiplier has the
  // wrong sign, hold the free sides the point violates (by more than eps_abs); the next round
  // costs one more factorization instead of further iterations.
  bool changed = false;
  for (int j = nx_; j < n_; ++j) {
    signed char& g = guess_[static_cast<std::size_t>(j)];
    if (wrong_sign(j)) {
      g = 0;
      changed = true;
    } else if (g == 0 && has_u_[j] != 0.0 && z_[j] > ub_[j] + settings_.eps_abs) {
      g = 1;
      changed = true;
    } else if (g == 0 && has_l_[j] != 0.0 && z_[j] < lb_[j] - settings_.eps_abs) {
      g = -1;
      changed = true;
    }
  }
  return changed;
}

MPC_RICCATI_INSTANTIATE

}  // namespace mpc::detail::riccati
