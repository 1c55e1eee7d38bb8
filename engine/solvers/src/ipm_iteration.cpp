// Primal-dual interior-point QP solver with proximal regularization (the PIQP scheme of
// Schwan, Jiang, Kuhn, Jones 2023: an interior-point method applied to proximal-method-of-
// multipliers subproblems), for
//   minimize ½ xᵀ P x + qᵀ x  subject to  l ≤ A x ≤ u.
// Row i is an equality (l_i = u_i = b_i, free multiplier y_i), an inequality with a slack and a
// multiplier per finite side (s_u = u − A x ≥ 0 with z_u ≥ 0, s_l = A x − l ≥ 0 with z_l ≥ 0,
// y_i = z_u − z_l, so y > 0 on an active upper bound) or free (ignored, y_i = 0).
// With proximal centres ξ, λ, ν and weights ρ, δ > 0, each iteration is a Newton step on
//   F1 = P x + q + Aᵀ y + ρ (x − ξ)                   = 0
//   F2 = A_i x − b_i + δ (λ_i − y_i)                  = 0   (equality rows)
//   F3 = A_i x − u_i + s_u + δ (ν_u − z_u)            = 0   (upper sides)
//   F4 = l_i − A_i x + s_l + δ (ν_l − z_l)            = 0   (lower sides)
//   s ∘ z = σ μ                                            (every side)
// Eliminating ds and dz side by side (w = s/z + δ, W_i = (Σ_sides 1/w)⁻¹, W_i = δ on
// equalities) leaves the quasi-definite system
//   [P + ρI   Aᵀ] [dx]   [−F1]
//   [A       −W ] [dy] = [ r ],  r_i = −W_i (g_u/w_u − g_l/w_l),  g = F3|F4 − F5/z,
// factored once per iteration and solved twice (Mehrotra predictor, then corrector with
// σ = (μ_aff/μ)³), with iterative refinement against the same matrix. The side multipliers are
// recovered from the row solution dy (dz_u − dz_l = dy exactly), not from Ā dx, whose use would
// multiply the solve's row residual by 1/W ≈ 1/δ on active rows. Primal and dual
// variables take separate fraction-to-the-boundary steps. The centres move to the iterate
// when the primal (dual) residual fell by 5 %; ρ and δ shrink with μ to a floor. Diverging
// iterates away from unmoved centres are tested as infeasibility certificates.
// The iterations run on the Ruiz-equilibrated problem (P̄ = c D P D, q̄ = c D q, Ā = E A D,
// [l̄, ū] = E [l, u]; x = D x̄, y = E ȳ / c); termination and results use the original units.
// Polishing: ipm_polish.cpp.
#include <algorithm>
#include <cmath>
#include <limits>

#include "ipm_solver.hpp"

namespace mpc::detail::ipm {

namespace {

/// s, z > 0 with s z = μ and z − s = c (the centred point nearest a signed slack/dual pair):
///   z = (c + √(c² + 4μ)) / 2, s = z − c, evaluated without cancellation.
void centre(double c, double mu, double& s, double& z) {
  const double r = std::sqrt(c * c + 4.0 * mu);
  if (c >= 0.0) {
    z = 0.5 * (c + r);
    s = 2.0 * mu / (c + r);
  } else {
    s = 0.5 * (r - c);
    z = 2.0 * mu / (r - c);
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Linear algebra.

void IpmSolver::set_kkt_diagonal() {
  double* k_values = K_.values();
  for (int j = 0; j < n_; ++j) k_values[K_.diag[j]] = pdiag_[j] + rho_;
  for (int i = 0; i < m_; ++i) {
    double w;
    switch (row_type_[i]) {
      case RowType::free_row:
        w = kFreeRowWeight;
        break;
      case RowType::equality:
        w = delta_;
        break;
      default: {
        // W = (Σ 1/w_side)⁻¹ with w_side = s/z + δ.
        double theta = 0.0;
        if (has_u_[i]) {
          wu_[i] = su_[i] / zu_[i] + delta_;
          theta += 1.0 / wu_[i];
        }
        if (has_l_[i]) {
          wl_[i] = sl_[i] / zl_[i] + delta_;
          theta += 1.0 / wl_[i];
        }
        w = 1.0 / theta;
      }
    }
    W_[i] = w;
    k_values[K_.diag[n_ + i]] = -w;
  }
}

bool IpmSolver::factor_kkt() {
  if (!kkt_.factor(K_.values())) return false;
  return kkt_.positive_pivots() == n_ && kkt_.negative_pivots() == m_;
}

void IpmSolver::solve_kkt() {
  sol_ = rhs_;
  kkt_.solve_in_place(sol_);
  if (settings_.max_refinement <= 0) return;
  const double tol = kRefinementTolerance * (1.0 + rhs_.lpNorm<Eigen::Infinity>());
  double prev = std::numeric_limits<double>::infinity();
  for (int k = 0; k < settings_.max_refinement; ++k) {
    symmetric_upper_multiply(K_.K, sol_, kd_);
    kres_.noalias() = rhs_ - kd_;
    const double r = kres_.lpNorm<Eigen::Infinity>();
    if (!(r > tol) || !(r < 0.5 * prev)) break;
    prev = r;
    kkt_.solve_in_place(kres_);
    sol_ += kres_;
  }
}

// ---------------------------------------------------------------------------------------------
// Residuals.

void IpmSolver::compute_scaled_residuals() {
  multiply_both(A_scaled_, x_, y_, Ax_, Aty_);
  symmetric_upper_multiply(P_scaled_, x_, Px_);
  dual_nr_ = 0.0;
  for (int j = 0; j < n_; ++j) {
    rd_[j] = Px_[j] + q_s_[j] + Aty_[j];
    dual_nr_ = std::max(dual_nr_, std::abs(rd_[j] / D_[j]));
  }
  dual_nr_ /= c_;
  prim_nr_ = 0.0;
  for (int i = 0; i < m_; ++i) {
    double r = 0.0;
    if (row_type_[i] == RowType::equality) {
      r = std::abs(Ax_[i] - b_s_[i]);
    } else if (row_type_[i] == RowType::inequality) {
      if (has_u_[i]) r = std::max(r, std::abs(Ax_[i] - u_s_[i] + su_[i]));
      if (has_l_[i]) r = std::max(r, std::abs(l_s_[i] - Ax_[i] + sl_[i]));
    }
    prim_nr_ = std::max(prim_nr_, r / E_[i]);
  }
}

void IpmSolver::compute_regularized_residuals() {
  for (int j = 0; j < n_; ++j) F1_[j] = rd_[j] + rho_ * (x_[j] - xi_[j]);
  for (int i = 0; i < m_; ++i) {
    F2_[i] = F3_[i] = F4_[i] = 0.0;
    if (row_type_[i] == RowType::equality) {
      F2_[i] = Ax_[i] - b_s_[i] + delta_ * (lam_[i] - y_[i]);
    } else if (row_type_[i] == RowType::inequality) {
      if (has_u_[i]) F3_[i] = Ax_[i] - u_s_[i] + su_[i] + delta_ * (nuu_[i] - zu_[i]);
      if (has_l_[i]) F4_[i] = l_s_[i] - Ax_[i] + sl_[i] + delta_ * (nul_[i] - zl_[i]);
    }
  }
}

void IpmSolver::newton_direction(double target, bool corrector) {
  const int n = n_;
  for (int j = 0; j < n; ++j) rhs_[j] = -F1_[j];
  for (int i = 0; i < m_; ++i) {
    double r = 0.0;
    if (row_type_[i] == RowType::equality) {
      r = -F2_[i];
    } else if (row_type_[i] == RowType::inequality) {
      // g = F3|F4 − F5/z with F5 = s z + corr − target; r = −W (g_u/w_u − g_l/w_l).
      double t = 0.0;
      if (has_u_[i]) {
        const double f5 = su_[i] * zu_[i] + (corrector ? corr_u_[i] : 0.0) - target;
        gu_[i] = F3_[i] - f5 / zu_[i];
        t += gu_[i] / wu_[i];
      }
      if (has_l_[i]) {
        const double f5 = sl_[i] * zl_[i] + (corrector ? corr_l_[i] : 0.0) - target;
        gl_[i] = F4_[i] - f5 / zl_[i];
        t -= gl_[i] / wl_[i];
      }
      r = -W_[i] * t;
    }
    rhs_[n + i] = r;
  }
  solve_kkt();
  dx_ = sol_.head(n);
  // Side variables from the row solution dy. Recovering dz from Ā dx would amplify the solve's
  // row residual by 1/W (up to 1/δ on active rows) into the dual residual; instead dz_u − dz_l = dy
  // exactly, and the residual lands, unscaled, in the primal side equations. One side: dz = ±dy.
  // Two sides: with t = r + W dy (the Ā dx that row i of the solve implies), the less active side
  // (larger w) takes dz = (±t + g)/w and the other side the difference.
  for (int i = 0; i < m_; ++i) {
    dzu_[i] = dzl_[i] = dsu_[i] = dsl_[i] = 0.0;
    if (row_type_[i] == RowType::free_row) {
      dy_[i] = 0.0;
      continue;
    }
    dy_[i] = sol_[n + i];
    if (row_type_[i] == RowType::equality) continue;
    if (has_u_[i] && has_l_[i]) {
      const double t = rhs_[n + i] + W_[i] * dy_[i];
      if (wu_[i] <= wl_[i]) {
        dzl_[i] = (gl_[i] - t) / wl_[i];
        dzu_[i] = dy_[i] + dzl_[i];
      } else {
        dzu_[i] = (t + gu_[i]) / wu_[i];
        dzl_[i] = dzu_[i] - dy_[i];
      }
    } else if (has_u_[i]) {
      dzu_[i] = dy_[i];
    } else {
      dzl_[i] = -dy_[i];
    }
    if (has_u_[i]) {
      const double f5 = su_[i] * zu_[i] + (corrector ? corr_u_[i] : 0.0) - target;
      dsu_[i] = (-f5 - su_[i] * dzu_[i]) / zu_[i];
    }
    if (has_l_[i]) {
      const double f5 = sl_[i] * zl_[i] + (corrector ? corr_l_[i] : 0.0) - target;
      dsl_[i] = (-f5 - sl_[i] * dzl_[i]) / zl_[i];
    }
  }
}

void IpmSolver::max_steps(double& alpha_p, double& alpha_d) const {
  alpha_p = 1.0;
  alpha_d = 1.0;
  for (int i = 0; i < m_; ++i) {
    if (has_u_[i]) {
      if (dsu_[i] < 0.0) alpha_p = std::min(alpha_p, -su_[i] / dsu_[i]);
      if (dzu_[i] < 0.0) alpha_d = std::min(alpha_d, -zu_[i] / dzu_[i]);
    }
    if (has_l_[i]) {
      if (dsl_[i] < 0.0) alpha_p = std::min(alpha_p, -sl_[i] / dsl_[i]);
      if (dzl_[i] < 0.0) alpha_d = std::min(alpha_d, -zl_[i] / dzl_[i]);
    }
  }
}

double IpmSolver::complementarity() const {
  if (n_sides_ == 0) return 0.0;
  double sum = 0.0;
  for (int i = 0; i < m_; ++i) {
    if (has_u_[i]) sum += su_[i] * zu_[i];
    if (has_l_[i]) sum += sl_[i] * zl_[i];
  }
  return sum / n_sides_;
}

bool IpmSolver::evaluate_termination() {
  // Original units: x = D x̄, y = E ȳ / c; A x, P x, Aᵀ y on the original data.
  for (int j = 0; j < n_; ++j) xu_[j] = D_[j] * x_[j];
  for (int i = 0; i < m_; ++i) yu_[i] = row_type_[i] == RowType::free_row ? 0.0 : E_[i] * y_[i] / c_;
  multiply_both(qp_.A, xu_, yu_, Axu_, Atyu_);
  symmetric_upper_multiply(qp_.P, xu_, Pxu_);
  double bound_term = 0.0;
  res_ = KktResiduals{};
  for (int i = 0; i < m_; ++i) {
    const double ax = Axu_[i];
    const double zi = std::clamp(ax, qp_.l[i], qp_.u[i]);
    res_.primal = std::max(res_.primal, std::abs(ax - zi));
    res_.norm_Ax = std::max(res_.norm_Ax, std::abs(ax));
    res_.norm_z = std::max(res_.norm_z, std::abs(zi));
    const double yi = yu_[i];
    if (yi > 0.0 && qp_.u[i] < kInfinity) bound_term += qp_.u[i] * yi;
    if (yi < 0.0 && qp_.l[i] > -kInfinity) bound_term += qp_.l[i] * yi;
  }
  for (int j = 0; j < n_; ++j) {
    res_.dual = std::max(res_.dual, std::abs(Pxu_[j] + qp_.q[j] + Atyu_[j]));
    res_.norm_Px = std::max(res_.norm_Px, std::abs(Pxu_[j]));
    res_.norm_Aty = std::max(res_.norm_Aty, std::abs(Atyu_[j]));
    res_.norm_q = std::max(res_.norm_q, std::abs(qp_.q[j]));
  }
  const double xPx = xu_.dot(Pxu_);
  const double qx = qp_.q.dot(xu_);
  gap_ = std::abs(xPx + qx + bound_term);
  const double ea = settings_.eps_abs;
  const double er = settings_.eps_rel;
  const bool gap_ok =
      !settings_.check_duality_gap || gap_ <= ea + er * std::max({std::abs(xPx), std::abs(qx), std::abs(bound_term)});
  return res_.within(ea, er) && gap_ok && std::isfinite(gap_);
}

// ---------------------------------------------------------------------------------------------
// Starting points.

void IpmSolver::initial_point_cold() {
  // Regularized least squares with s = z = 1 in the barrier weights (w = 1 + δ per side):
  //   [P̄ + ρI  Āᵀ; Ā  −W] [x; y] = [−q̄; r],  r_i = b̄_i (equality), W_i (ū_i/w_u + l̄_i/w_l)
  // then z_u = (Ā x − ū)/w_u, z_l = (l̄ − Ā x)/w_l, s = −z, shifted into the positive orthant
  // and centred (s z = μ per side, z − s preserved).
  for (int i = 0; i < m_; ++i) {
    su_[i] = zu_[i] = has_u_[i] ? 1.0 : 0.0;
    sl_[i] = zl_[i] = has_l_[i] ? 1.0 : 0.0;
  }
  set_kkt_diagonal();
  int retries = 0;
  while (!factor_kkt() && retries < settings_.max_factor_retries) {
    ++info_ipm_.factor_retries;
    rho_ *= 100.0;
    delta_ *= 100.0;
    ++retries;
    set_kkt_diagonal();
  }
  for (int j = 0; j < n_; ++j) rhs_[j] = -q_s_[j];
  for (int i = 0; i < m_; ++i) {
    double r = 0.0;
    if (row_type_[i] == RowType::equality) {
      r = b_s_[i];
    } else if (row_type_[i] == RowType::inequality) {
      double t = 0.0;
      if (has_u_[i]) t += u_s_[i] / wu_[i];
      if (has_l_[i]) t += l_s_[i] / wl_[i];
      r = W_[i] * t;
    }
    rhs_[n_ + i] = r;
  }
  solve_kkt();
  x_ = sol_.head(n_);
  const int* a_outer = A_scaled_.outerIndexPtr();
  const int* a_inner = A_scaled_.innerIndexPtr();
  const double* a_val = A_scaled_.valuePtr();
  Ax_.setZero();
  for (int j = 0; j < n_; ++j) {
    for (int p = a_outer[j]; p < a_outer[j + 1]; ++p) Ax_[a_inner[p]] += a_val[p] * x_[j];
  }
  double shift_s = 0.0, shift_z = 0.0;
  for (int i = 0; i < m_; ++i) {
    y_[i] = row_type_[i] == RowType::equality ? sol_[n_ + i] : 0.0;
    if (has_u_[i]) {
      zu_[i] = (Ax_[i] - u_s_[i]) / wu_[i];
      su_[i] = -zu_[i];
      shift_s = std::max(shift_s, -su_[i]);
      shift_z = std::max(shift_z, -zu_[i]);
    }
    if (has_l_[i]) {
      zl_[i] = (l_s_[i] - Ax_[i]) / wl_[i];
      sl_[i] = -zl_[i];
      shift_s = std::max(shift_s, -sl_[i]);
      shift_z = std::max(shift_z, -zl_[i]);
    }
  }
  if (n_sides_ > 0) {
    for (int i = 0; i < m_; ++i) {
      if (has_u_[i]) {
        su_[i] += shift_s;
        zu_[i] += shift_z;
      }
      if (has_l_[i]) {
        sl_[i] += shift_s;
        zl_[i] += shift_z;
      }
    }
    const double mu0 = std::max(complementarity(), 1e-10);
    for (int i = 0; i < m_; ++i) {
      if (has_u_[i]) centre(zu_[i] - shift_z, mu0, su_[i], zu_[i]);
      if (has_l_[i]) centre(zl_[i] - shift_z, mu0, sl_[i], zl_[i]);
    }
  }
  for (int i = 0; i < m_; ++i) {
    if (row_type_[i] == RowType::inequality) y_[i] = zu_[i] - zl_[i];
  }
}

void IpmSolver::initial_point_warm(bool explicit_start) {
  // x, y from the previous solution (or the given pair); per side the signed slack σ and the
  // multiplier estimate ζ = max(±y, 0) are centred to s z = μ_w with z − s = ζ − σ.
  if (explicit_start) {
    for (int j = 0; j < n_; ++j) x_[j] = warm_x_[j] / D_[j];
    for (int i = 0; i < m_; ++i) y_[i] = c_ * warm_y_[i] / E_[i];
  }
  const int* a_outer = A_scaled_.outerIndexPtr();
  const int* a_inner = A_scaled_.innerIndexPtr();
  const double* a_val = A_scaled_.valuePtr();
  Ax_.setZero();
  for (int j = 0; j < n_; ++j) {
    for (int p = a_outer[j]; p < a_outer[j + 1]; ++p) Ax_[a_inner[p]] += a_val[p] * x_[j];
  }
  const double mu_w = settings_.warm_start_mu;
  for (int i = 0; i < m_; ++i) {
    zu_[i] = zl_[i] = su_[i] = sl_[i] = 0.0;
    if (row_type_[i] == RowType::free_row) y_[i] = 0.0;
    if (row_type_[i] != RowType::inequality) continue;
    if (has_u_[i]) centre(std::max(y_[i], 0.0) - (u_s_[i] - Ax_[i]), mu_w, su_[i], zu_[i]);
    if (has_l_[i]) centre(std::max(-y_[i], 0.0) - (Ax_[i] - l_s_[i]), mu_w, sl_[i], zl_[i]);
    y_[i] = zu_[i] - zl_[i];
  }
}

// ---------------------------------------------------------------------------------------------
// Infeasibility.

bool IpmSolver::primal_infeasible() {
  if (m_ == 0) return false;
  // δy = y − λ (equality rows), (z_u − ν_u) − (z_l − ν_l) (inequality rows), in original units,
  // projected on the polar of the recession cone of [l, u].
  double norm = 0.0, support = 0.0;
  for (int i = 0; i < m_; ++i) {
    double d = 0.0;
    if (row_type_[i] == RowType::equality) d = y_[i] - lam_[i];
    if (row_type_[i] == RowType::inequality) d = (zu_[i] - nuu_[i]) - (zl_[i] - nul_[i]);
    d *= E_[i] / c_;
    if (qp_.u[i] >= kInfinity) d = std::min(d, 0.0);
    if (qp_.l[i] <= -kInfinity) d = std::max(d, 0.0);
    cert_y_[i] = d;
    norm = std::max(norm, std::abs(d));
    if (d > 0.0) support += qp_.u[i] * d;
    if (d < 0.0) support += qp_.l[i] * d;
  }
  if (!(norm > 0.0) || !std::isfinite(norm)) return false;
  return farkas_test(qp_.A, cert_y_, support, settings_.eps_prim_inf * norm, cert_Aty_);
}

bool IpmSolver::dual_infeasible() {
  // δx = x − ξ in original units: P δx ≈ 0, qᵀ δx < 0, A δx in the recession cone of [l, u].
  double norm = 0.0, qdx = 0.0;
  for (int j = 0; j < n_; ++j) {
    cert_x_[j] = D_[j] * (x_[j] - xi_[j]);
    norm = std::max(norm, std::abs(cert_x_[j]));
    qdx += qp_.q[j] * cert_x_[j];
  }
  if (!(norm > 0.0) || !std::isfinite(norm)) return false;
  return unbounded_ray_test(qp_.P, qp_.A, qp_.l, qp_.u, cert_x_, qdx, settings_.eps_dual_inf * norm, cert_Px_,
                            cert_Ax_);
}

// ---------------------------------------------------------------------------------------------
// Solve.

void IpmSolver::record_iteration(int iteration, double alpha_p, double alpha_d) {
  IterationRecord r;
  r.iteration = iteration;
  r.primal_residual = res_.primal;
  r.dual_residual = res_.dual;
  r.gap = gap_;
  r.mu = mu_;
  r.rho = rho_;
  r.step = alpha_p;
  r.dual_step = alpha_d;
  record(r);
}

void IpmSolver::finish(SolveStatus status, int iterations) {
  evaluate_termination();  // x, y, residuals of the returned iterate in the original units
  result_.x = xu_;
  result_.y = yu_;
  result_.objective = qp_.objective(xu_);
  result_.primal_residual = res_.primal;
  result_.dual_residual = res_.dual;
  clear_certificates();
  if (status == SolveStatus::primal_infeasible) {
    result_.primal_infeasibility_certificate = cert_y_ / cert_y_.lpNorm<Eigen::Infinity>();
  }
  if (status == SolveStatus::dual_infeasible) {
    result_.dual_infeasibility_certificate = cert_x_ / cert_x_.lpNorm<Eigen::Infinity>();
  }
  info_ipm_.mu = mu_;
  info_ipm_.rho = rho_;
  info_ipm_.delta = delta_;
  end_solve(status, iterations);
}

const QpResult& IpmSolver::solve() {
  info_ipm_ = IpmInfo{};
  const SolveStatus refused = begin_solve();
  if (refused != SolveStatus::unsolved) return end_early(refused);
  Loop loop;
  start(loop);
  while (!stop_before_step(loop)) {
    ++loop.iter;
    // Keep multipliers off zero; let ρ, δ go below the floor once when progress stalls there.
    for (int i = 0; i < m_; ++i) {
      if (has_u_[i] && zu_[i] < kMultiplierFloor) zu_[i] += kMultiplierFloor;
      if (has_l_[i] && zl_[i] < kMultiplierFloor) zl_[i] += kMultiplierFloor;
    }
    if (reg_floor_ > settings_.reg_finetune_limit && ((no_primal_update_ > kStallCount && rho_ <= reg_floor_) ||
                                                      (no_dual_update_ > kStallCount && delta_ <= reg_floor_))) {
      reg_floor_ = settings_.reg_finetune_limit;
    }
    if (!factor_with_retries()) {
      loop.status = SolveStatus::unsolved;
      break;
    }
    compute_regularized_residuals();
    predictor_corrector(loop);
    const double mu_prev = mu_;
    take_step(loop);
    update_proximal(loop, mu_prev);
  }
  finish(loop.status, loop.iter);
  return result_;
}

void IpmSolver::start(Loop& loop) {
  rho_ = settings_.rho_init;
  delta_ = settings_.delta_init;
  reg_floor_ = settings_.reg_limit;
  no_primal_update_ = no_dual_update_ = 0;
  if (warm_pending_) {
    initial_point_warm(true);
    warm_pending_ = false;
  } else if (settings_.warm_start && have_solution_) {
    initial_point_warm(false);
  } else {
    initial_point_cold();
  }
  xi_ = x_;
  lam_ = y_;
  nul_ = zl_;
  nuu_ = zu_;
  mu_ = complementarity();
  compute_scaled_residuals();
  loop.prev_prim = prim_nr_;
  loop.prev_dual = dual_nr_;
  loop.best_measure = std::numeric_limits<double>::infinity();
}

bool IpmSolver::stop_before_step(Loop& loop) {
  const int iter = loop.iter;
  const bool terminated = evaluate_termination();
  if (recording()) record_iteration(iter, loop.alpha_p, loop.alpha_d);
  if (terminated) {
    loop.status = SolveStatus::solved;
    return true;
  }
  if (termination_measure() < 0.9 * loop.best_measure) {
    loop.best_measure = termination_measure();
    loop.best_iter = iter;
  }
  // Stalled at rounding level: polishing may finish what the iteration cannot.
  if (settings_.polish && loop.polish_attempts < kPolishMaxAttempts && mu_ < settings_.eps_abs &&
      iter - loop.best_iter >= kPolishStallIterations) {
    ++loop.polish_attempts;
    ++info_ipm_.polish_attempts;
    loop.best_iter = iter;
    if (polish(true)) {
      info_ipm_.polished = true;
      mark("polished");
      loop.status = SolveStatus::solved;
      return true;
    }
    mark("polish");
  }
  if (no_dual_update_ > kStallCount && primal_infeasible()) {
    loop.status = SolveStatus::primal_infeasible;
    return true;
  }
  if (no_primal_update_ > kStallCount && dual_infeasible()) {
    loop.status = SolveStatus::dual_infeasible;
    return true;
  }
  if (iter >= settings_.max_iter || time_limit_reached(settings_.time_limit)) {
    loop.status = iter >= settings_.max_iter ? SolveStatus::max_iterations : SolveStatus::time_limit;
    if (settings_.polish) {
      ++info_ipm_.polish_attempts;
      info_ipm_.polished = polish(false);
      if (info_ipm_.polished && evaluate_termination()) loop.status = SolveStatus::solved;
      mark(info_ipm_.polished ? "polished" : "polish");
    }
    return true;
  }
  return false;
}

bool IpmSolver::factor_with_retries() {
  set_kkt_diagonal();
  bool factored = factor_kkt();
  for (int retry = 0; !factored && retry < settings_.max_factor_retries; ++retry) {
    ++info_ipm_.factor_retries;
    rho_ *= 100.0;
    delta_ *= 100.0;
    reg_floor_ = std::min(10.0 * reg_floor_, settings_.eps_abs > 0.0 ? settings_.eps_abs : 1e-8);
    set_kkt_diagonal();
    factored = factor_kkt();
  }
  return factored;
}

void IpmSolver::predictor_corrector(Loop& loop) {
  const double tau = settings_.step_fraction;
  double& alpha_p = loop.alpha_p;
  double& alpha_d = loop.alpha_d;
  alpha_p = 1.0;
  alpha_d = 1.0;
  if (n_sides_ == 0) {
    newton_direction(0.0, false);
    return;
  }
  // Predictor (affine scaling, target 0), then σ = (μ_aff / μ)³ and the corrector.
  newton_direction(0.0, false);
  max_steps(alpha_p, alpha_d);
  alpha_p *= tau;
  alpha_d *= tau;
  double mu_aff = 0.0;
  for (int i = 0; i < m_; ++i) {
    if (has_u_[i]) mu_aff += (su_[i] + alpha_p * dsu_[i]) * (zu_[i] + alpha_d * dzu_[i]);
    if (has_l_[i]) mu_aff += (sl_[i] + alpha_p * dsl_[i]) * (zl_[i] + alpha_d * dzl_[i]);
    corr_u_[i] = dsu_[i] * dzu_[i];
    corr_l_[i] = dsl_[i] * dzl_[i];
  }
  mu_aff /= n_sides_;
  double sigma = mu_ > 0.0 ? std::clamp(mu_aff / mu_, 0.0, 1.0) : 0.0;
  sigma = sigma * sigma * sigma;
  newton_direction(sigma * mu_, true);
  max_steps(alpha_p, alpha_d);
  alpha_p *= tau;
  alpha_d *= tau;
}

void IpmSolver::take_step(const Loop& loop) {
  const double alpha_p = loop.alpha_p, alpha_d = loop.alpha_d;
  x_.noalias() += alpha_p * dx_;
  for (int i = 0; i < m_; ++i) {
    if (row_type_[i] == RowType::equality) {
      y_[i] += alpha_d * dy_[i];
    } else if (row_type_[i] == RowType::inequality) {
      su_[i] += alpha_p * dsu_[i];
      sl_[i] += alpha_p * dsl_[i];
      zu_[i] += alpha_d * dzu_[i];
      zl_[i] += alpha_d * dzl_[i];
      y_[i] = zu_[i] - zl_[i];
    }
  }
  mu_ = complementarity();
  compute_scaled_residuals();
}

void IpmSolver::update_proximal(Loop& loop, double mu_prev) {
  // Proximal centres follow the iterate when its residual fell by 5 % (or meets the
  // tolerance); ρ and δ shrink with μ (by 10× per step without inequalities).
  const double mu_rate = mu_prev > 0.0 ? std::max(0.0, (mu_prev - mu_) / mu_prev) : 0.0;
  const bool ineq = n_sides_ > 0;
  if (dual_nr_ < 0.95 * loop.prev_dual || dual_nr_ < settings_.eps_abs) {
    xi_ = x_;
    rho_ = std::max(reg_floor_, (ineq ? 1.0 - mu_rate : 0.1) * rho_);
  } else {
    ++no_primal_update_;
    rho_ = std::max(reg_floor_, (ineq ? 1.0 - 0.666 * mu_rate : 0.5) * rho_);
  }
  if (prim_nr_ < 0.95 * loop.prev_prim || prim_nr_ < settings_.eps_abs) {
    lam_ = y_;
    nul_ = zl_;
    nuu_ = zu_;
    delta_ = std::max(reg_floor_, (ineq ? 1.0 - mu_rate : 0.1) * delta_);
  } else {
    ++no_dual_update_;
    delta_ = std::max(reg_floor_, (ineq ? 1.0 - 0.666 * mu_rate : 0.5) * delta_);
  }
  loop.prev_prim = prim_nr_;
  loop.prev_dual = dual_nr_;
}

}  // namespace mpc::detail::ipm
