// ADMM QP solver, the OSQP algorithm (Stellato, Banjac, Goulart, Bemporad, Boyd 2020):
//   minimize ½ xᵀ P x + qᵀ x  subject to  A x = z,  l ≤ z ≤ u
// Rows with both bounds infinite constrain nothing: they are dropped at setup and the
// iteration runs on the m_k kept rows (their y is 0 in the result).
// One iteration, with per-row step sizes ρ_i (R = diag(ρ)), σ > 0 and relaxation α ∈ (0, 2):
//   [P + σI   Aᵀ  ] [x̃ₖ₊₁]   [σ xₖ − q       ]
//   [A      −R⁻¹  ] [νₖ₊₁] = [zₖ − R⁻¹ yₖ    ]          (one LDLᵀ solve)
// (with the MPC stage layout and stages of stage_solver_min_block variables or more, one solve of
// the reduced, block-tridiagonal P̄ + σI + Āᵀ R Ā by its block Cholesky factor: stage_kkt.hpp)
//   z̃ₖ₊₁ = zₖ + R⁻¹ (νₖ₊₁ − yₖ)
//   xₖ₊₁ = α x̃ₖ₊₁ + (1 − α) xₖ
//   zₖ₊₁ = Π_[l,u](α z̃ₖ₊₁ + (1 − α) zₖ + R⁻¹ yₖ)
//   yₖ₊₁ = yₖ + R (α z̃ₖ₊₁ + (1 − α) zₖ − zₖ₊₁)
// Termination (every check_interval iterations, and after the first one of a warm start),
// with ‖·‖ = ‖·‖∞:
//   ‖A x − z‖ ≤ ε_abs + ε_rel max(‖A x‖, ‖z‖)
//   ‖P x + q + Aᵀ y‖ ≤ ε_abs + ε_rel max(‖P x‖, ‖Aᵀ y‖, ‖q‖)
// Infeasibility from the successive differences δy = yₖ₊₁ − yₖ, δx = xₖ₊₁ − xₖ:
//   primal: ‖Aᵀ δy‖ ≤ ε_pinf ‖δy‖ and uᵀ max(δy, 0) + lᵀ min(δy, 0) ≤ −ε_pinf ‖δy‖
//   dual:   ‖P δx‖ ≤ ε_dinf ‖δx‖, qᵀ δx ≤ −ε_dinf ‖δx‖, (A δx)_i within ±ε_dinf ‖δx‖ on finite sides
// The iterations run on the Ruiz-equilibrated problem (P̄ = c D P D, q̄ = c D q, Ā = E A D,
// [l̄, ū] = E [l, u], with x = D x̄, z = E⁻¹ z̄, y = E ȳ / c); residuals, tolerances,
// infeasibility tests and results use the original units.
//
// Solves that end within their first kLongSolveChecks checks (a warm start near the answer)
// run plain ADMM: acceleration and polishing attempts start after them.
//
// Statuses at the iteration or time limit: solved_inaccurate if both residuals are within
// 10× their tolerances, else max_iterations / time_limit.
//
// Shifted warm start (made with the MPC stage layout, settings.shift_warm_start): when the
// previous solution is reused after update_q/update_bounds, it is also moved one stage
// earlier (q_k ← q_{k+1}, u_k ← u_{k+1}, each row block's y ← the next block's; the last
// input and multipliers kept, q_N ← A q_N + B u_{N−1} + c), the previous plan seen from the
// next sampling instant. That fits a plan moving in absolute time (a tracked reference); a
// loop at rest keeps a plan shaped by the time to go, which the unshifted point fits. The
// solve starts from whichever of the two has the smaller scaled residual
// max(‖Ā x̄ − Π(Ā x̄)‖∞, ‖P̄ x̄ + q̄ + Āᵀ ȳ‖∞).
#include <algorithm>
#include <cmath>
#include <utility>

#include "admm_solver.hpp"

namespace mpc::detail::admm {

namespace {

/// max(0, max_i |v_i| over the entries that are numbers): what a loop r = std::max(r, |v_i|) from
/// r = 0 gives, NaN entries included, as a vectorized reduction (a loop's is not, without
/// reassociation). No allocation.
template <typename Derived>
double max_abs(const Eigen::ArrayBase<Derived>& v) {
  return v.size() == 0 ? 0.0 : std::max(0.0, v.abs().template maxCoeff<Eigen::PropagateNumbers>());
}

/// The z and y steps of one iteration (the file comment) from ν: z̃ = z + R⁻¹ (ν − y), its
/// relaxation z_r = α z̃ + (1 − α) z, z ← Π_[l,u](z_r + R⁻¹ y), y ← y + R (z_r − z). The arrays
/// are distinct (restrict): the loop over seven of them is vectorized, where the compiler's
/// runtime alias checks do not cover that many and the loop stayed scalar. No allocation.
inline void update_zy(int m, double alpha, const double* __restrict nu, const double* __restrict rho,
                      const double* __restrict rho_inv, const double* __restrict l, const double* __restrict u,
                      double* __restrict z, double* __restrict y) {
  for (int i = 0; i < m; ++i) {
    const double z_tilde = z[i] + rho_inv[i] * (nu[i] - y[i]);
    const double z_relaxed = alpha * z_tilde + (1.0 - alpha) * z[i];
    const double zi = std::clamp(z_relaxed + rho_inv[i] * y[i], l[i], u[i]);
    y[i] += rho[i] * (z_relaxed - zi);
    z[i] = zi;
  }
}

/// δy (original units: E (y − y_prev) / c) on the polar of the recession cone of [l, u] (no
/// positive part where u is infinite, no negative part where l is infinite), and each row's term
/// of uᵀ max(δy, 0) + lᵀ min(δy, 0). Distinct arrays (restrict): vectorized. No allocation.
inline void polar_difference(int m, double c, const double* __restrict e, const double* __restrict y,
                             const double* __restrict y_prev, const double* __restrict l, const double* __restrict u,
                             double* __restrict dy, double* __restrict support) {
  for (int i = 0; i < m; ++i) {
    double d = e[i] * (y[i] - y_prev[i]) / c;
    if (u[i] >= kInfinity) d = std::min(d, 0.0);
    if (l[i] <= -kInfinity) d = std::max(d, 0.0);
    dy[i] = d;
    support[i] = d > 0.0 ? u[i] * d : (d < 0.0 ? l[i] * d : 0.0);
  }
}

}  // namespace

void AdmmSolver::kkt_solve() {
  if (!use_stage_) {
    kkt_.solve_in_place(rhs_);
    return;
  }
  stage_kkt_.reduced_solve(rho_vec_.data(), rhs_.data());
}

void AdmmSolver::scaled_products(const Eigen::VectorXd& xs, const Eigen::VectorXd& ys, Eigen::VectorXd& Ax,
                                 Eigen::VectorXd& Aty) {
  if (use_stage_) {
    stage_kkt_.multiply(xs.data(), ys.data(), Ax.data(), Aty.data());
  } else {
    multiply_both(A_scaled_, xs, ys, Ax, Aty);
  }
}

void AdmmSolver::unscaled_products(const Eigen::VectorXd& xs, const Eigen::VectorXd& ys, const Eigen::VectorXd& xu,
                                   const Eigen::VectorXd& yu, Eigen::VectorXd& Ax, Eigen::VectorXd& Aty) {
  if (!use_stage_) {
    multiply_both(Ak_, xu, yu, Ax, Aty);
    return;
  }
  stage_kkt_.multiply(xs.data(), ys.data(), Ax.data(), Aty.data());
  Ax.array() *= E_inv_.array();
  Aty.array() *= D_inv_.array() * (1.0 / c_);
}

void AdmmSolver::compute_residuals() {
  // Iterates in the original units: x = D x̄, z = E⁻¹ z̄, y = E ȳ / c.
  xu_ = D_.cwiseProduct(x_);
  zu_ = E_inv_.cwiseProduct(z_);
  yu_ = (1.0 / c_) * E_.cwiseProduct(y_);
  unscaled_products(x_, y_, xu_, yu_, Ax_, Aty_);
  symmetric_upper_multiply(qp_.P, xu_, Px_);
  res_ = detail::kkt_residuals(Ax_, zu_, Px_, qp_.q, Aty_, norm_q_);
}

double AdmmSolver::residual_ratio() const { return res_.ratio(settings_.eps_abs, settings_.eps_rel); }

bool AdmmSolver::converged(double factor) const { return res_.within(settings_.eps_abs, settings_.eps_rel, factor); }

bool AdmmSolver::primal_infeasible() {
  if (mk_ == 0) return false;
  // δy projected onto the polar of the recession cone of [l, u]: no positive part where u is
  // infinite, no negative part where l is infinite.
  polar_difference(mk_, c_, E_.data(), y_.data(), y_prev_.data(), lk_.data(), uk_.data(), dy_.data(),
                   dy_support_.data());
  const double norm_dy = max_abs(dy_.array());
  const double support = dy_support_.sum();  // uᵀ max(δy, 0) + lᵀ min(δy, 0)
  if (!(norm_dy > kDivisionFloor)) return false;
  return detail::farkas_test(Ak_, dy_, support, settings_.eps_prim_inf * norm_dy, Atdy_);
}

bool AdmmSolver::dual_infeasible() {
  dx_.array() = D_.array() * (x_.array() - x_prev_.array());
  const double norm_dx = max_abs(dx_.array());
  const double q_dx = qp_.q.dot(dx_);
  if (!(norm_dx > kDivisionFloor)) return false;
  return detail::unbounded_ray_test(qp_.P, Ak_, lk_, uk_, dx_, q_dx, settings_.eps_dual_inf * norm_dx, Pdx_, Adx_);
}

bool AdmmSolver::adapt_rho() {
  if (mk_ == 0) return false;
  // Residuals and norms of the scaled problem, where ρ acts: Ā x̄ = E A x, z̄,
  // P̄ x̄ = c D P x, Āᵀ ȳ = c D Aᵀ y, q̄ (whole-vector reductions: vectorized).
  const auto ax = E_.array() * Ax_.array();
  const auto px = (c_ * D_.array()) * Px_.array();
  const auto aty = (c_ * D_.array()) * Aty_.array();
  const double prim = max_abs(ax - z_.array());
  const double norm_Ax = max_abs(ax);
  const double norm_z = max_abs(z_.array());
  const double dual = max_abs(px + aty + q_scaled_.array());
  const double norm_Px = max_abs(px);
  const double norm_Aty = max_abs(aty);
  const double norm_q = max_abs(q_scaled_.array());
  const double prim_rel = prim / (std::max(norm_Ax, norm_z) + kDivisionFloor);
  const double dual_rel = dual / (std::max({norm_Px, norm_Aty, norm_q}) + kDivisionFloor);
  double rho_new = rho_ * std::sqrt(prim_rel / (dual_rel + kDivisionFloor));
  if (!std::isfinite(rho_new)) return false;
  rho_new = std::clamp(rho_new, kRhoMin, kRhoMax);
  const double tol = settings_.adaptive_rho_tolerance;
  if (rho_new <= tol * rho_ && rho_new * tol >= rho_) return false;
  const double rho_old = rho_;
  rho_ = rho_new;
  set_rho_vector();
  factor();
  if (!factor_ok_) {
    // Quasi-definiteness holds for every ρ > 0 in exact arithmetic; keep the old ρ if rounding
    // says otherwise.
    rho_ = rho_old;
    set_rho_vector();
    factor();
    return false;
  }
  ++info_admm_.rho_updates;
  return true;
}

void AdmmSolver::shifted_start() {
  // Previous result (original units, all rows) moved one stage earlier; the last input and
  // multipliers stay, the last state follows the model: q_N ← A q_N + B u_{N−1} + c.
  const SparseLayout& L = layout_;
  const int nx = L.nx, nu = L.nu, N = L.N;
  const Eigen::VectorXd& xp = result_.x;
  const Eigen::VectorXd& yp = result_.y;
  shift_x_ = xp;
  shift_y_ = yp;
  for (int k = 0; k < N; ++k) shift_x_.segment(L.state(k), nx) = xp.segment(L.state(k + 1), nx);
  for (int k = 0; k + 1 < N; ++k) shift_x_.segment(L.input(k), nu) = xp.segment(L.input(k + 1), nu);
  for (int i = 0; i < nx; ++i) {
    double v = model_.c[i];
    for (int j = 0; j < nx; ++j) v += model_.A(i, j) * xp[L.state(N) + j];
    for (int j = 0; j < nu; ++j) v += model_.B(i, j) * xp[L.input(N - 1) + j];
    shift_x_[L.state(N) + i] = v;
  }
  // Row block b (b = 0: q_0 = x̂; b = k + 1: dynamics of step k) takes block b + 1's y.
  for (int b = 0; b < N; ++b) shift_y_.segment(b * nx, nx) = yp.segment((b + 1) * nx, nx);
  for (int k = 1; k < N; ++k) {
    shift_y_.segment(L.state_bound_row(k), nx) = yp.segment(L.state_bound_row(k + 1), nx);
  }
  for (int k = 0; k + 1 < N; ++k) {
    shift_y_.segment(L.input_bound_row(k), nu) = yp.segment(L.input_bound_row(k + 1), nu);
  }
  x_ = shift_x_.cwiseProduct(D_inv_);
  for (int i = 0; i < mk_; ++i) y_[i] = c_ * shift_y_[kept_[i]] * E_inv_[i];
}

double AdmmSolver::start_residual() {
  scaled_products(x_, y_, Adx_, Atdy_);
  z_ = Adx_.cwiseMax(l_scaled_).cwiseMin(u_scaled_);
  symmetric_upper_multiply(P_scaled_, x_, Pdx_);
  const double prim = mk_ == 0 ? 0.0 : (Adx_ - z_).lpNorm<Eigen::Infinity>();
  const double dual = n_ == 0 ? 0.0 : (Pdx_ + q_scaled_ + Atdy_).lpNorm<Eigen::Infinity>();
  return std::max(prim, dual);
}

void AdmmSolver::record_iteration(int iteration) {
  IterationRecord r;
  r.iteration = iteration;
  r.primal_residual = res_.primal;
  r.dual_residual = res_.dual;
  r.rho = rho_;
  record(r);
}

void AdmmSolver::finish(SolveStatus status, int iterations) {
  result_.x = xu_;
  result_.y.setZero();
  for (int i = 0; i < mk_; ++i) result_.y[kept_[i]] = yu_[i];
  result_.objective = qp_.objective(xu_);
  result_.primal_residual = res_.primal;
  result_.dual_residual = res_.dual;
  clear_certificates();
  if (status == SolveStatus::primal_infeasible) {
    const double s = 1.0 / dy_.lpNorm<Eigen::Infinity>();
    for (int i = 0; i < mk_; ++i) result_.primal_infeasibility_certificate[kept_[i]] = s * dy_[i];
  }
  if (status == SolveStatus::dual_infeasible) {
    result_.dual_infeasibility_certificate = dx_ / dx_.lpNorm<Eigen::Infinity>();
  }
  end_solve(status, iterations);
}

const QpResult& AdmmSolver::solve() {
  info_admm_ = AdmmInfo{};
  info_admm_.kept_rows = mk_;
  const bool updated = data_updated_;
  data_updated_ = false;
  const SolveStatus refused = begin_solve();
  if (refused != SolveStatus::unsolved) return end_early(refused);
  if (!factor_ok_) return end_early(factor_status());

  Loop loop;
  loop.warm = choose_start(updated);
  // Solves that end within their first checks (a warm start near the answer) run plain ADMM:
  // the acceleration and the final polishing attempt start with a longer solve.
  loop.long_solve = kLongSolveChecks * settings_.check_interval;
  loop.anderson = settings_.anderson_memory > 0 && mk_ + n_ > 0;
  if (loop.anderson) anderson_reset();
  aa_mile_ratio_ = kInfinity;
  aa_mile_iter_ = 0;
  if (loop.anderson) {
    x_start_ = x_;
    z_start_ = z_;
    y_start_ = y_;
  }
  have_guess_ = false;
  have_tried_ = false;
  iterate(loop);
  conclude(loop);
  info_admm_.rho = rho_;
  info_admm_.stage_solver = use_stage_;
  info_admm_.polish_stage = polish_by_stage_;
  finish(loop.status, loop.iter);
  return result_;
}

bool AdmmSolver::choose_start(bool data_updated) {
  // z = Π(A x) for every start (start_residual).
  const bool warm = warm_pending_ || (settings_.warm_start && have_solution_);
  if (warm_pending_) {
    x_ = warm_x_.cwiseProduct(D_inv_);
    for (int i = 0; i < mk_; ++i) y_[i] = c_ * warm_y_[kept_[i]] * E_inv_[i];
    warm_pending_ = false;
    start_residual();
  } else if (warm) {
    const double r_plain = start_residual();
    if (data_updated && settings_.shift_warm_start && has_layout_ && layout_.n() == n_ && layout_.m() == m_ &&
        layout_.N >= 1) {
      // The shifted plan fits a reference moving in absolute time; the plan as it is fits a
      // loop at rest (its shape follows the time to go). Take the one that starts closer.
      x_prev_ = x_;
      y_prev_ = y_;
      z_prev_ = z_;
      shifted_start();
      if (start_residual() < r_plain) {
        info_admm_.shifted_start = true;
      } else {
        x_.swap(x_prev_);
        y_.swap(y_prev_);
        z_.swap(z_prev_);
      }
    }
  }
  if (!warm) {
    x_.setZero();
    z_.setZero();
    y_.setZero();
  }
  return warm;
}

void AdmmSolver::iterate(Loop& loop) {
  const int max_iter = settings_.max_iter;
  while (loop.iter < max_iter) {
    const int iter = ++loop.iter;
    // A warm start is often already converged: its first iteration is checked too.
    const bool check = iter % settings_.check_interval == 0 || iter == max_iter || (loop.warm && iter == 1);
    const bool adapt = settings_.adaptive_rho && iter % settings_.adaptive_rho_interval == 0;
    // Previous iterates are needed only by the infeasibility tests at a check.
    if (check) {
      x_prev_ = x_;
      y_prev_ = y_;
    }
    admm_step(loop.anderson);
    loop.residuals_current = false;
    if (check || adapt || recording()) {
      compute_residuals();
      loop.residuals_current = true;
    }
    if (recording()) record_iteration(iter);
    if (check && check_iterate(loop)) break;
    if (time_limit_reached(settings_.time_limit)) {
      loop.status = SolveStatus::time_limit;
      break;
    }
    if (loop.anderson && check && iter - aa_mile_iter_ >= kAndersonStallIterations) anderson_progress(loop);
    // A new ρ changes the map: the acceleration starts a new history from the plain iterate.
    if (adapt && iter < max_iter && adapt_rho()) {
      mark("rho");
      if (loop.anderson) anderson_reset();
    } else if (loop.anderson && iter >= loop.long_solve) {
      anderson_step();
    }
  }
}

void AdmmSolver::admm_step(bool anderson) {
  const int n = n_;
  const int m = mk_;
  const double sigma = settings_.sigma;
  const double alpha = settings_.alpha;
  const double* q = q_scaled_.data();
  const double* l = l_scaled_.data();
  const double* u = u_scaled_.data();
  const double* rho = rho_vec_.data();
  const double* rho_inv = rho_inv_.data();
  double* x = x_.data();
  double* z = z_.data();
  double* y = y_.data();
  double* rhs = rhs_.data();
  if (anderson) {  // the state the step starts from, s = (x̄, z̄, R⁻¹ȳ)
    aa_s_.head(n) = x_;
    aa_s_.segment(n, m) = z_;
    aa_s_.tail(m) = rho_inv_.cwiseProduct(y_);
  }
  // Right-hand side [σ xₖ − q; zₖ − R⁻¹ yₖ], then [x̃; ν] = K⁻¹ rhs.
  for (int j = 0; j < n; ++j) rhs[j] = sigma * x[j] - q[j];
  for (int i = 0; i < m; ++i) rhs[n + i] = z[i] - rho_inv[i] * y[i];
  kkt_solve();

  for (int j = 0; j < n; ++j) x[j] = alpha * rhs[j] + (1.0 - alpha) * x[j];
  update_zy(m, alpha, rhs + n, rho, rho_inv, l, u, z, y);
}

bool AdmmSolver::check_iterate(Loop& loop) {
  if (converged()) {
    loop.status = SolveStatus::solved;
    return true;
  }
  if (early_polish_due(loop)) {
    ++loop.early_attempts;
    active_tried_ = active_;
    have_tried_ = true;
    info_admm_.polish_attempted = true;
    if (polish(true)) {
      info_admm_.polished = true;
      mark("polished");
      loop.status = SolveStatus::solved;
      return true;
    }
    mark("polish");
  }
  if (primal_infeasible()) {
    loop.status = SolveStatus::primal_infeasible;
    return true;
  }
  if (dual_infeasible()) {
    loop.status = SolveStatus::dual_infeasible;
    return true;
  }
  return false;
}

bool AdmmSolver::early_polish_due(const Loop& loop) {
  // In a long solve once the residuals are near the tolerances and the guessed active set
  // repeats; in a short one (a warm start) whenever the guess has the active rows of the cached
  // polishing factorization, which makes the attempt one solve with refinement (a loop whose
  // active set holds is solved exactly at its first check).
  if (!settings_.early_polish || loop.early_attempts >= settings_.early_polish_max) return false;
  bool attempt = false;
  if (loop.iter >= loop.long_solve) {
    attempt = converged(settings_.early_polish_factor) && guess_active_set();
  } else {
    // A warm start's first check: its guessed set (often the last step's with a few rows
    // changed) is tried with corrections even if that needs a factorization.
    const bool first = settings_.warm_polish && loop.warm && loop.iter == 1;
    if (first || polish_cached_) {
      guess_active_set();
      attempt = first || polish_cache_hit();
    }
  }
  return attempt && !(have_tried_ && active_ == active_tried_);
}

void AdmmSolver::anderson_progress(Loop& loop) {
  // The residuals over their tolerances must shrink by kAndersonProgress within
  // kAndersonStallIterations, else the solve restarts as plain ADMM (on an infeasible problem
  // they stall, and the infeasibility tests need plain iterates).
  const double r = residual_ratio();
  if (r > kAndersonProgress * aa_mile_ratio_) {
    loop.anderson = false;
    mark("restart");
    x_ = x_start_;  // plain ADMM from the start: its path, its infeasibility detection
    z_ = z_start_;
    y_ = y_start_;
  } else {
    aa_mile_ratio_ = r;
    aa_mile_iter_ = loop.iter;
  }
}

void AdmmSolver::conclude(Loop& loop) {
  SolveStatus& status = loop.status;
  if (status == SolveStatus::unsolved) status = SolveStatus::max_iterations;
  if (!loop.residuals_current) compute_residuals();
  if ((status == SolveStatus::max_iterations || status == SolveStatus::time_limit) && converged(kInaccurateFactor)) {
    status = SolveStatus::solved_inaccurate;
  }
  if (settings_.early_polish && !info_admm_.polished && (loop.iter > loop.long_solve || polish_cached_) &&
      (status == SolveStatus::solved || status == SolveStatus::solved_inaccurate)) {
    // The converged iterate's active set, unless it was just tried: an exact KKT point on it
    // that meets the tolerances replaces the ADMM point (its objective is exact). A short
    // solve tries it only when the cached factorization fits (no factorization to pay).
    guess_active_set();
    if ((loop.iter > loop.long_solve || polish_cache_hit()) && !(have_tried_ && active_ == active_tried_)) {
      info_admm_.polish_attempted = true;
      if (polish(true)) {
        info_admm_.polished = true;
        status = SolveStatus::solved;
      }
      mark(info_admm_.polished ? "polished" : "polish");
    }
  }
  if (settings_.polish && !info_admm_.polished &&
      (status == SolveStatus::solved || status == SolveStatus::solved_inaccurate)) {
    info_admm_.polish_attempted = true;
    info_admm_.polished = polish();
    if (info_admm_.polished) status = SolveStatus::solved;
    mark(info_admm_.polished ? "polished" : "polish");
  }
}

}  // namespace mpc::detail::admm
