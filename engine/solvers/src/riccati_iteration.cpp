// Riccati-structured Mehrotra predictor-corrector interior-point method for the stage-wise QP
//   min Σ_{k=0}^{N} ½ q_kᵀ Q_k q_k + f_kᵀ q_k + Σ_{k=0}^{N-1} ½ u_kᵀ R_k u_k + g_kᵀ u_k
//   s.t. q_0 = x̂,  q_{k+1} = A_k q_k + B_k u_k + c_k,  lb ≤ z ≤ ub  (boxes on q_1..q_N, u_0..u_{N-1})
// with z = [q_0..q_N, u_0..u_{N-1}] (the sparse layout; Q_N is the terminal weight QN).
//
// Each finite box side gets a slack and a multiplier: z − lb − t_l = 0, ub − z − t_u = 0,
// t, λ ≥ 0, λ ∘ t = σμ. With π the multipliers of the equality rows in the sparse QP's sign
// (rows q_0 and q_{k+1} − A_k q_k − B_k u_k), the residuals are
//   r_d  = H z + h + Eᵀ π − λ_l + λ_u          (stationarity, = P x + q + Aᵀ y of the sparse QP)
//   r_e  = E z − b                             (initial state and dynamics)
//   r_pl = z − lb − t_l,  r_pu = ub − z − t_u,  r_cl = λ_l ∘ t_l − σμ,  r_cu = λ_u ∘ t_u − σμ.
// Eliminating dt and dλ from the Newton system leaves the equality-constrained LQ problem
//   (H + D) dz + Eᵀ dπ = −(r_d + (r_cl + λ_l ∘ r_pl) / t_l − (r_cu + λ_u ∘ r_pu) / t_u),  E dz = −r_e,
// D = λ_l / t_l + λ_u / t_u, which one backward Riccati recursion factors:
//   P_N = Q̃_N;  H_k = R̃_k + B_kᵀ P_{k+1} B_k,  K_k = H_k⁻¹ B_kᵀ P_{k+1} A_k,
//   P_k = Q̃_k + A_kᵀ P_{k+1} A_k − (B_kᵀ P_{k+1} A_k)ᵀ K_k.
// It is computed in square-root form (about half the flops; the compile-time stage shapes of
// the shipped robots keep the classic form, whose unrolled fixed-size products are faster
// there): with P_{k+1} = L_{k+1} L_{k+1}ᵀ (L lower triangular),
//   W_k = blkdiag(R̃_k, Q̃_k) + M Mᵀ,  M = [B_k A_k]ᵀ L_{k+1}   ((nu+nx) x nx, triangular product),
//   W_k = [L_u 0; L_xu L_x] [L_u 0; L_xu L_x]ᵀ  (in-place Cholesky factor),
// so H_k = L_u L_uᵀ, B_kᵀ P_{k+1} A_k = L_u L_xuᵀ and L_x L_xᵀ = P_k (the Schur complement): no
// explicit P_k, K_k or inverse. At k = 0 only L_u, L_xu are factored (q_0 is fixed, Q_0 may be
// singular). If a Cholesky factor fails (some P_k only semidefinite: singular weights on states
// without boxes) the classic recursion above is used for that factorization; the classic one
// forms P_k in Joseph form. Two vector sweeps (backward for the affine terms p_k, forward for
// dz) solve, with dπ_k = −(P_k dq_k + p_k); square-root form: l = [g_u; g_q] + [B A]ᵀ
// (P_{k+1} b_k + p_{k+1}), ℓ_u = L_u⁻¹ l_u, p_k = l_q − L_xu ℓ_u, du_k = −L_u⁻ᵀ (L_xuᵀ dq_k + ℓ_u).
// Then dt_l = dz + r_pl, dt_u = r_pu − dz, dλ = −(r_c + λ ∘ dt) / t.
// Mehrotra: an affine step (σ = 0) gives μ_aff, σ = (μ_aff / μ)³, and the corrector uses
// r_c = λ ∘ t + dλ_aff ∘ dt_aff − σμ with the same factorization. Safeguards: σμ is floored at
// a tenth of the complementarity the termination test needs (no collapse of active slacks to
// 1e-17, which would make D too large to factor and a poor warm start); when the corrector does
// not reduce tᵀλ the plain centred step (r_c = λ ∘ t − σμ) is taken; the fraction to the
// boundary is max(step_fraction, 1 − μ), at most 1 − 1e-5.
// Polishing: riccati_polish.cpp. Termination and the infeasibility test are described at
// RiccatiSettings.
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "riccati_solver.hpp"

namespace mpc::detail::riccati {

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::initialize() {
  const int nx = nx_, N = N_;
  bool warm = false;
  if (warm_pending_) {
    z_ = warm_x_;
    pi_ = warm_y_.head(ne_);
    for (int j = nx; j < n_; ++j) {
      const double y = warm_y_[ne_ + (j - nx)];
      lam_l_[j] = std::max(-y, 0.0);
      lam_u_[j] = std::max(y, 0.0);
    }
    warm_pending_ = false;
    warm = true;
  } else if (settings_.warm_start && have_solution_) {
    // Shift by one stage in place: q_k ← q_{k+1}, u_k ← u_{k+1}, last stage repeated.
    for (int k = 0; k < N; ++k) {
      xs(z_, k) = xs(z_, k + 1);
      xs(pi_, k) = xs(pi_, k + 1);
      if (k >= 1) {
        xs(lam_l_, k) = xs(lam_l_, k + 1);
        xs(lam_u_, k) = xs(lam_u_, k + 1);
      }
    }
    for (int k = 0; k + 1 < N; ++k) {
      us(z_, k) = us(z_, k + 1);
      us(lam_l_, k) = us(lam_l_, k + 1);
      us(lam_u_, k) = us(lam_u_, k + 1);
    }
    warm = true;
  } else {
    z_.setZero();
    pi_.setZero();
  }
  xs(z_, 0) = xs(b_, 0);  // q_0 = x̂
  lam_l_.head(nx).setZero();
  lam_u_.head(nx).setZero();

  // Cold start: complementarity μ₀ = max(mu0, ‖H z₀ + h‖∞) (z₀ = (x̂, 0, ..., 0)), so the box
  // multipliers start at the scale of the cost gradient they balance.
  double mu0 = settings_.mu0;
  if (!warm) {
    w_.noalias() = mul(stage_[0].Q, xs(z_, 0));
    w_ += xs(h_, 0);
    mu0 = std::max({mu0, w_.template lpNorm<Eigen::Infinity>(), h_.tail(n_ - nx).template lpNorm<Eigen::Infinity>()});
  }
  // Slacks from the box residuals, floored; multipliers of absent sides zero.
  const double floor_t = warm ? settings_.warm_push : kColdSlackFloor;
  for (int j = nx; j < n_; ++j) {
    const double zj = z_[j];
    if (has_l_[j] != 0.0) {
      t_l_[j] = std::max(zj - lb_[j], floor_t);
      lam_l_[j] = warm ? std::max(lam_l_[j], settings_.warm_push) : mu0 / t_l_[j];
    } else {
      t_l_[j] = 1.0;
      lam_l_[j] = 0.0;
    }
    if (has_u_[j] != 0.0) {
      t_u_[j] = std::max(ub_[j] - zj, floor_t);
      lam_u_[j] = warm ? std::max(lam_u_[j], settings_.warm_push) : mu0 / t_u_[j];
    } else {
      t_u_[j] = 1.0;
      lam_u_[j] = 0.0;
    }
  }
  for (int j = 0; j < nx; ++j) t_l_[j] = t_u_[j] = 1.0;
}

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::compute_residuals() {
  stage_products();
  box_residuals();
}

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::stage_products() {
  pr_valid_ = false;
  const int nx = nx_, N = N_;
  // H z and the equality part of Aᵀ y (atp_): rows q_0 and q_{k+1} − A_k q_k − B_k u_k with
  // multipliers π. r_e = E z − b.
  r_e_.head(nx) = z_.head(nx) - b_.head(nx);
  if constexpr (kFixed) {
    for (int k = 0; k <= N; ++k) {
      const Stage& s = stage_[k];
      xs(hz_, k).noalias() = mul(s.Q, xs(z_, k));
      xs(atp_, k) = xs(pi_, k);
      if (k < N) {
        us(hz_, k).noalias() = mul(s.R, us(z_, k));
        xs(atp_, k).noalias() -= mul(s.A.transpose(), xs(pi_, k + 1));
        us(atp_, k).setZero();
        us(atp_, k).noalias() -= mul(s.B.transpose(), xs(pi_, k + 1));
        auto r = xs(r_e_, k + 1);
        r = xs(z_, k + 1) - xs(b_, k + 1);
        r.noalias() -= mul(s.A, xs(z_, k));
        r.noalias() -= mul(s.B, us(z_, k));
      }
    }
  } else {
    using detail::Store;
    const Idx nu = nu_, nw = nu_ + nx_;
    for (int k = 0; k <= N; ++k) {
      const Stage& s = stage_[k];
      if (s.diagonal) {
        xs(hz_, k) = xs(h_diag_, k).cwiseProduct(xs(z_, k));
      } else {
        detail::gemv_n<Store::assign>(nx, nx, s.Q.data(), nx, &z_[xi(k)], &hz_[xi(k)]);
      }
      xs(atp_, k) = xs(pi_, k);
      if (k < N) {
        if (s.diagonal) {
          us(hz_, k) = us(h_diag_, k).cwiseProduct(us(z_, k));
        } else {
          detail::gemv_n<Store::assign>(nu, nu, s.R.data(), nu, &z_[ui(k)], &hz_[ui(k)]);
        }
        // [B_kᵀ; A_kᵀ] π_{k+1}, one product.
        detail::gemv_n<Store::assign>(nw, nx, s.BAt.data(), nw, &pi_[xi(k + 1)], lw_.data());
        xs(atp_, k) -= lw_.tail(nx);
        us(atp_, k) = -lw_.head(nu);
        auto r = xs(r_e_, k + 1);
        r = xs(z_, k + 1) - xs(b_, k + 1);
        lw_.head(nu) = us(z_, k);
        lw_.tail(nx) = xs(z_, k);
        detail::gemv_t<Store::sub>(nw, nx, s.BAt.data(), nw, lw_.data(), r.data());  // − [B A] [u; q]
      }
    }
  }
}

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::box_residuals() {
  // Box part of Aᵀ y (y = λ_u − λ_l), r_d, box residuals and μ, as whole-vector expressions
  // (vectorized; a loop over the members' arrays is not: the compiler cannot rule out their
  // aliasing): the q_0 entries have no bounds (has = 0, λ = 0, t = 1), so they add nothing to
  // the box terms.
  const auto lam_l = lam_l_.array(), lam_u = lam_u_.array(), t_l = t_l_.array(), t_u = t_u_.array();
  aty_.array() = atp_.array() + (lam_u - lam_l);
  r_d_.array() = hz_.array() + h_.array() + aty_.array();
  r_pl_.array() = has_l_.array() * (z_.array() - lb_.array() - t_l);
  r_pu_.array() = has_u_.array() * (ub_.array() - z_.array() - t_u);
  const double comp = (lam_l * t_l + lam_u * t_u).sum();
  const double cmax = std::max({0.0, (lam_l * t_l).maxCoeff(), (lam_u * t_u).maxCoeff()});
  const double lmax = std::max({0.0, lam_l.maxCoeff(), lam_u.maxCoeff()});
  const double nd = r_d_.lpNorm<Eigen::Infinity>();
  const double nhz = hz_.lpNorm<Eigen::Infinity>();
  const double nh = h_.lpNorm<Eigen::Infinity>();
  const double np = std::max(r_pl_.lpNorm<Eigen::Infinity>(), r_pu_.lpNorm<Eigen::Infinity>());
  const double ny = (lam_u - lam_l).abs().maxCoeff();
  const double naty = aty_.lpNorm<Eigen::Infinity>();
  mu_ = n_constraints_ > 0 ? comp / n_constraints_ : 0.0;
  gap_ = comp;
  comp_max_ = cmax;
  objective_ = (z_.array() * (0.5 * hz_.array() + h_.array())).sum();
  norm_d_ = nd;
  norm_p_ = np;
  norm_e_ = r_e_.lpNorm<Eigen::Infinity>();
  norm_y_ = std::max(ny, pi_.lpNorm<Eigen::Infinity>());
  norm_aty_ = naty;
  lam_max_ = lmax;
  scale_d_ = std::max({nhz, nh, naty});
  scale_p_ = std::max(z_.lpNorm<Eigen::Infinity>(), b_.lpNorm<Eigen::Infinity>());
}

template <int NX, int NU, int MaxX, int MaxU>
bool RiccatiSolver<NX, NU, MaxX, MaxU>::converged() const {
  const double eps = settings_.eps_abs;
  const double dual_tol = eps + settings_.eps_rel * scale_d_;
  const double prim_tol = eps + settings_.eps_rel * scale_p_;
  return norm_d_ <= dual_tol && norm_e_ <= prim_tol && norm_p_ <= prim_tol &&
         comp_max_ <= eps * std::max(1.0, lam_max_) && gap_ <= settings_.eps_gap * std::max(1.0, std::abs(objective_));
}

template <int NX, int NU, int MaxX, int MaxU>
bool RiccatiSolver<NX, NU, MaxX, MaxU>::primal_infeasible() const {
  const double eps = settings_.eps_prim_inf;
  if (!(norm_y_ > 0.0) || norm_aty_ > eps * norm_y_) return false;
  // Support function of [l, u] at y: bᵀπ on the equality rows, ub max(y, 0) + lb min(y, 0) on the
  // boxes (a side without bound has zero multiplier, so the sum stays finite).
  double support = b_.dot(pi_);
  for (int j = nx_; j < n_; ++j) support += ub_[j] * lam_u_[j] - lb_[j] * lam_l_[j];
  return support <= -eps * norm_y_;
}

template <int NX, int NU, int MaxX, int MaxU>
bool RiccatiSolver<NX, NU, MaxX, MaxU>::factor() {
  // D = λ_l / t_l + λ_u / t_u, stored in dt_l_ as scratch (the Newton step overwrites it).
  // A side without a bound has t = 1 and λ = 0: its 1 / λ is taken as 0 (its steps are 0).
  inv_tl_.array() = t_l_.array().inverse();
  inv_tu_.array() = t_u_.array().inverse();
  inv_ll_.array() = has_l_.array() / (lam_l_.array() + (1.0 - has_l_.array()));
  inv_lu_.array() = has_u_.array() / (lam_u_.array() + (1.0 - has_u_.array()));
  dt_l_.array() = lam_l_.array() * inv_tl_.array() + lam_u_.array() * inv_tu_.array();  // D
  return factor_d();
}

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::keep_iterate(bool restore) {
  const std::pair<Eigen::VectorXd*, Eigen::VectorXd*> kept[] = {{&z_, &keep_z_},      {&pi_, &keep_pi_},
                                                                {&t_l_, &keep_tl_},   {&t_u_, &keep_tu_},
                                                                {&lam_l_, &keep_ll_}, {&lam_u_, &keep_lu_}};
  for (const auto& [v, k] : kept) {
    if (restore) {
      *v = *k;
    } else {
      *k = *v;
    }
  }
}

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::newton_step() {
  // LQ gradient: r_d + (r_cl + λ_l r_pl) / t_l − (r_cu + λ_u r_pu) / t_u.
  // (Whole-vector expressions: the q_0 entries have no bounds, r_p = r_c = 0 there, so the
  // gradient is r_d and the box steps are 0.)
  grad_.array() = r_d_.array() + (rc_l_.array() + lam_l_.array() * r_pl_.array()) * inv_tl_.array() -
                  (rc_u_.array() + lam_u_.array() * r_pu_.array()) * inv_tu_.array();
  if (sqrt_) {
    lq_solve_sqrt();
  } else {
    lq_solve_classic();
  }
  // Slack and multiplier steps.
  dt_l_.array() = has_l_.array() * (dz_.array() + r_pl_.array());
  dt_u_.array() = has_u_.array() * (r_pu_.array() - dz_.array());
  dlam_l_.array() = -(rc_l_.array() + lam_l_.array() * dt_l_.array()) * inv_tl_.array();
  dlam_u_.array() = -(rc_u_.array() + lam_u_.array() * dt_u_.array()) * inv_tu_.array();
}

template <int NX, int NU, int MaxX, int MaxU>
double RiccatiSolver<NX, NU, MaxX, MaxU>::max_step(double cap) const {
  // The largest α ≤ cap with t + α dt ≥ 0 and λ + α dλ ≥ 0 is 1 / max(1 / cap, −dt / t, −dλ / λ):
  // a max-reduction of products with the inverses factor() keeps (no division per component).
  const double r = (-(dt_l_.array() * inv_tl_.array()))
                       .max(-(dt_u_.array() * inv_tu_.array()))
                       .max(-(dlam_l_.array() * inv_ll_.array()))
                       .max(-(dlam_u_.array() * inv_lu_.array()))
                       .maxCoeff();
  return 1.0 / std::max(r, 1.0 / cap);
}

template <int NX, int NU, int MaxX, int MaxU>
double RiccatiSolver<NX, NU, MaxX, MaxU>::complementarity_at(double alpha) const {
  return ((lam_l_.array() + alpha * dlam_l_.array()) * (t_l_.array() + alpha * dt_l_.array()) +
          (lam_u_.array() + alpha * dlam_u_.array()) * (t_u_.array() + alpha * dt_u_.array()))
      .sum();
}

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::record_iteration(int iteration, double alpha) {
  IterationRecord r;
  r.iteration = iteration;
  r.primal_residual = std::max(norm_e_, norm_p_);
  r.dual_residual = norm_d_;
  r.gap = gap_;
  r.mu = mu_;
  r.step = alpha;
  record(r);
}

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::finish(SolveStatus status, int iterations) {
  result_.x = z_;
  result_.y.head(ne_) = pi_;
  for (int j = nx_; j < n_; ++j) result_.y[ne_ + (j - nx_)] = lam_u_[j] - lam_l_[j];
  result_.objective = objective_;
  // ‖A x − Π_[l,u](A x)‖∞: dynamics residual and box violation.
  double viol = norm_e_;
  for (int j = nx_; j < n_; ++j) {
    if (has_l_[j] != 0.0) viol = std::max(viol, lb_[j] - z_[j]);
    if (has_u_[j] != 0.0) viol = std::max(viol, z_[j] - ub_[j]);
  }
  result_.primal_residual = viol;
  result_.dual_residual = norm_d_;
  clear_certificates();
  if (status == SolveStatus::primal_infeasible && norm_y_ > 0.0) {
    result_.primal_infeasibility_certificate = result_.y / norm_y_;
  }
  info_riccati_.square_root = sqrt_;
  info_riccati_.mu = mu_;
  end_solve(status, iterations);
}

template <int NX, int NU, int MaxX, int MaxU>
const QpResult& RiccatiSolver<NX, NU, MaxX, MaxU>::solve() {
  info_riccati_ = RiccatiInfo{};
  const SolveStatus refused = begin_solve();
  if (refused != SolveStatus::unsolved) return end_early(refused);

  initialize();
  SolveStatus status = SolveStatus::unsolved;
  int iter = 0, polish_attempts = 0;
  double alpha = IterationRecord::kNone;  // of the last step
  for (;;) {
    compute_residuals();
    if (recording()) record_iteration(iter, alpha);
    if (converged()) {
      status = SolveStatus::solved;
      break;
    }
    if (!std::isfinite(norm_d_ + norm_e_ + norm_p_ + mu_) || norm_y_ > kDivergence ||
        z_.lpNorm<Eigen::Infinity>() > kDivergence) {
      // Numerical breakdown: the iterate is not trustworthy.
      status = primal_infeasible() ? SolveStatus::primal_infeasible : SolveStatus::max_iterations;
      break;
    }
    if (primal_infeasible()) {
      status = SolveStatus::primal_infeasible;
      break;
    }
    if (settings_.polish && n_constraints_ > 0 && polish_attempts < kPolishMaxAttempts &&
        try_polish(iter, polish_attempts)) {
      status = SolveStatus::solved;
      break;
    }
    if (iter >= settings_.max_iter) {
      status = SolveStatus::max_iterations;
      break;
    }
    if (time_limit_reached(settings_.time_limit)) {
      status = SolveStatus::time_limit;
      break;
    }
    if (!factor()) {
      // The weights were checked positive semidefinite at setup, so a failed first
      // factorization means the reduced Hessian is singular (PSD weights without enough
      // curvature); later it is a numerical breakdown near the boundary: keep that iterate.
      status = iter == 0 ? SolveStatus::non_convex : SolveStatus::max_iterations;
      break;
    }
    alpha = predictor_corrector();
    // The previous iterate, for the Tapia indicator (only while a polishing attempt may come).
    if (settings_.polish && polish_attempts < kPolishMaxAttempts) keep_iterate(false);
    take_step(alpha);
    ++iter;
  }
  finish(status, iter);
  return result_;
}

template <int NX, int NU, int MaxX, int MaxU>
bool RiccatiSolver<NX, NU, MaxX, MaxU>::try_polish(int iter, int& polish_attempts) {
  // The Tapia indicator against the previous iterate (kept in keep_*): on an active side the
  // slack falls faster than the multiplier.
  bool same = iter >= 1, tried = polish_attempts > 0;
  for (int j = nx_; j < n_; ++j) {
    const auto uj = static_cast<std::size_t>(j);
    const bool tu = iter >= 1 && t_u_[j] * keep_lu_[j] < lam_u_[j] * keep_tu_[j];
    const bool tl = iter >= 1 && t_l_[j] * keep_ll_[j] < lam_l_[j] * keep_tl_[j];
    const signed char g = (has_u_[j] != 0.0 && tu) ? 1 : ((has_l_[j] != 0.0 && tl) ? -1 : 0);
    same = same && g == last_guess_[uj];
    tried = tried && g == tried_guess_[uj];
    guess_[uj] = g;
    last_guess_[uj] = g;
  }
  // Also once μ is near the termination test's complementarity, without waiting for the guess
  // to repeat.
  const bool near = iter >= 1 && mu_ < kPolishNearMu * settings_.eps_abs;
  if (!(same || near) || tried) return false;
  ++polish_attempts;
  info_riccati_.polish_attempts = polish_attempts;
  tried_guess_ = guess_;
  if (polish()) {
    info_riccati_.polished = true;
    mark("polished");
    return true;
  }
  mark("polish");
  return false;
}

template <int NX, int NU, int MaxX, int MaxU>
double RiccatiSolver<NX, NU, MaxX, MaxU>::predictor_corrector() {
  if (n_constraints_ == 0) {
    rc_l_.setZero();
    rc_u_.setZero();
    newton_step();
    return 1.0;
  }
  // Fraction to the boundary, tending to 1 as μ → 0 for fast final convergence, but never
  // closer than kMinBoundaryGap (slacks must not collapse to zero).
  const double tau = std::min(std::max(settings_.step_fraction, 1.0 - mu_), 1.0 - kMinBoundaryGap);
  // Predictor (affine scaling, σ = 0).
  rc_l_.array() = lam_l_.array() * t_l_.array();
  rc_u_.array() = lam_u_.array() * t_u_.array();
  newton_step();
  const double a_aff = max_step(1.0);
  const double mu_aff = std::max(complementarity_at(a_aff) / n_constraints_, 0.0);
  const double ratio = mu_ > 0.0 ? std::min(mu_aff / mu_, 1.0) : 0.0;
  // Centring target σμ, σ = (μ_aff / μ)³, but not below a tenth of the complementarity
  // the termination test asks for: overshooting to μ ≈ 1e-14 only collapses the active
  // slacks and makes D = λ / t too large for the factorization.
  const double mu_floor = 0.1 * std::min(settings_.eps_abs * std::max(1.0, lam_max_),
                                         settings_.eps_gap * std::max(1.0, std::abs(objective_)) / n_constraints_);
  const double sigma_mu = std::max(ratio * ratio * ratio * mu_, std::min(mu_floor, mu_));
  dt_l_aff_.swap(dt_l_);
  dt_u_aff_.swap(dt_u_);
  dlam_l_aff_.swap(dlam_l_);
  dlam_u_aff_.swap(dlam_u_);
  // Corrector: r_c = λ t + dλ_aff dt_aff − σμ on the finite sides.
  rc_l_.array() = lam_l_.array() * t_l_.array() + dlam_l_aff_.array() * dt_l_aff_.array() - has_l_.array() * sigma_mu;
  rc_u_.array() = lam_u_.array() * t_u_.array() + dlam_u_aff_.array() * dt_u_aff_.array() - has_u_.array() * sigma_mu;
  newton_step();
  double alpha = std::min(1.0, tau * max_step(std::numeric_limits<double>::infinity()));
  // Safeguard: when the second-order term spoils the corrector (complementarity does not
  // fall along it), take the plain centred step r_c = λ t − σμ instead.
  if (complementarity_at(alpha) >= gap_) {
    rc_l_.array() = lam_l_.array() * t_l_.array() - has_l_.array() * sigma_mu;
    rc_u_.array() = lam_u_.array() * t_u_.array() - has_u_.array() * sigma_mu;
    newton_step();
    alpha = std::min(1.0, tau * max_step(std::numeric_limits<double>::infinity()));
  }
  return alpha;
}

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::take_step(double alpha) {
  z_ += alpha * dz_;
  pi_ += alpha * dpi_;
  t_l_ += alpha * dt_l_;
  t_u_ += alpha * dt_u_;
  lam_l_ += alpha * dlam_l_;
  lam_u_ += alpha * dlam_u_;
}

MPC_RICCATI_INSTANTIATE

}  // namespace mpc::detail::riccati
