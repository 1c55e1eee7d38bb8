// ADMM polishing: an equality-constrained KKT solve on a guessed active set.
//
// Polishing (settings.polish), on a solved result: the active set is guessed from ȳ
// (lower-active ȳ_i < −δ, upper-active ȳ_i > δ, equality rows always), and
//   [P̄ + δI   Ā_actᵀ] [x̄]   [−q̄   ]
//   [Ā_act    −δI   ] [ȳ_act] = [b_act]     (b = l̄ or ū of the active side; inactive ȳ_i = 0)
// is solved with polish_refine_iter steps of iterative refinement against the unregularised
// matrix. It uses the pattern of the ADMM KKT matrix (inactive rows decoupled with zero
// entries and a −1 pivot), so it allocates nothing. The polished point is taken only if its
// residuals are no larger than ADMM's (or below 1e-10) and its y has the active sides' signs.
//
// Early polishing (settings.early_polish): at a check within early_polish_factor × the
// tolerances, the active set is guessed as OSQP's polishing does (lower-active
// z̄_i − l̄_i < −ȳ_i, upper-active ū_i − z̄_i < ȳ_i, equality rows always); when the guess equals
// the previous check's and was not tried yet, the KKT system above is solved on it. A point that
// meets the termination tolerances (with its own norms) and whose y has the active sides' signs
// is an exact KKT point up to the tolerances: it ends the solve (polished, exact objective).
// ADMM's slow tail on binding MPC problems (many active boxes) is cut off where the active set
// has settled. One more attempt is made on the converged iterate's set.
// A rejected early point (a residual above its tolerance or a multiplier of the wrong sign)
// gets up to polish_corrections primal-dual active-set steps: active rows with the wrong sign
// leave, inactive rows the point violates join on the violated side, and the system is solved
// again; an ADMM point at 1e-4 often guesses a weakly active box wrongly, and the step repairs it.
// The correction rounds decide on the unrefined solve; the set that needs no more correction is
// solved again with refinement on its factorization (an attempt on the cached factorization
// refines at once). With warm_polish a warm-started solve also tries its first check's guess
// this way when that needs a factorization: a closed loop whose active set moves by a few rows
// per step is solved by a few corrections from the previous step's set.
// The polishing matrix depends only on which rows are active, so its factorization is kept
// across solves until the matrices change; an attempt on the same rows costs one solve with
// refinement. A short (warm-started) solve therefore tries polishing at each of its checks and
// at its end whenever the guessed rows are the cached ones: a closed loop whose active set
// holds ends each step on an exact KKT point for about the price of a few KKT solves.
#include <algorithm>
#include <cmath>

#include "admm_solver.hpp"

namespace mpc::detail::admm {

namespace {

/// out_i = v_i on the active rows (active_i ≠ 0), else 0. Distinct arrays (restrict): a loop
/// over members with a signed char array among them stays scalar. No allocation.
inline void active_part(int m, const signed char* __restrict active, const double* __restrict v,
                        double* __restrict out) {
  for (int i = 0; i < m; ++i) out[i] = active[i] != 0 ? v[i] : 0.0;
}

}  // namespace

bool AdmmSolver::guess_active_set() {
  // Distinct arrays (restrict): a store into a signed char array may alias anything, and a loop
  // over the members would reload their data pointers after each one.
  const RowType* __restrict type = row_type_.data();
  const double* __restrict y = y_.data();
  const double* __restrict z = z_.data();
  const double* __restrict l = l_scaled_.data();
  const double* __restrict u = u_scaled_.data();
  signed char* __restrict active = active_.data();
  signed char* __restrict prev = active_prev_.data();
  const int m = mk_;
  bool same = have_guess_;
  for (int i = 0; i < m; ++i) {
    signed char a = 0;
    if (type[i] == RowType::equality) {
      a = y[i] >= 0.0 ? 1 : -1;
    } else if (l[i] > -kInfinity && z[i] - l[i] < -y[i]) {
      a = -1;
    } else if (u[i] < kInfinity && u[i] - z[i] < y[i]) {
      a = 1;
    }
    active[i] = a;
    if (type[i] != RowType::equality && prev[i] != a) same = false;
    prev[i] = a;
  }
  have_guess_ = true;
  return same;
}

bool AdmmSolver::polish_cache_hit() const {
  if (!polish_cached_) return false;
  const signed char* __restrict active = active_.data();
  const char* __restrict rows = polish_rows_.data();
  const int m = mk_;
  int differs = 0;  // no early exit: the loop is vectorized
  for (int i = 0; i < m; ++i) differs |= (active[i] != 0) != (rows[i] != 0);
  return !differs;
}

bool AdmmSolver::polish(bool early) {
  // The correction rounds decide on the unrefined point (off by O(δ)); the set that needs no
  // correction is solved again with refinement, on the same (cached) factorization. An attempt
  // on the cached factorization (the active rows of an earlier solve, likely right) refines at
  // once.
  int corrections = 0;
  bool refine = !early || settings_.polish_corrections == 0 || polish_cache_hit();
  for (;;) {
    const bool strict = early && corrections < settings_.polish_corrections;
    const PolishOutcome outcome = polish_once(early, strict, refine || !strict ? settings_.polish_refine_iter : 0);
    if (outcome == PolishOutcome::accepted) return true;
    if (outcome == PolishOutcome::failed || !strict) return false;
    const bool changed = correct_active_set();
    if (!changed) {
      if (!refine) {  // the same rows, refined
        refine = true;
        continue;
      }
      // Nothing to correct: the point stands or falls by the tolerances.
      if (outcome != PolishOutcome::inexact) return false;
      take_polished();
      return true;
    }
    refine = false;
    ++corrections;
    ++info_admm_.polish_corrections;
  }
}

bool AdmmSolver::correct_active_set() {
  // (Distinct arrays, restrict: a store into active_ could alias the members' arrays.)
  bool changed = false;
  const double* __restrict l = lk_.data();
  const double* __restrict u = uk_.data();
  const double* __restrict y = pol_y_.data();
  const double* __restrict ax = pol_Ax_.data();
  signed char* __restrict active = active_.data();
  const int m = mk_;
  for (int i = 0; i < m; ++i) {
    if (l[i] == u[i]) continue;
    signed char a = active[i];
    if (a < 0 && y[i] > 0.0)
      a = 0;
    else if (a > 0 && y[i] < 0.0)
      a = 0;
    else if (a == 0 && ax[i] > u[i])
      a = 1;
    else if (a == 0 && ax[i] < l[i])
      a = -1;
    changed = changed || a != active[i];
    active[i] = a;
  }
  return changed;
}

void AdmmSolver::set_polish_rows() {
  polish_by_stage_ = use_stage_ && (settings_.polish || settings_.early_polish);
  for (int i = 0; polish_by_stage_ && i < mk_; ++i) {
    const int entries = stage_kkt_.row_ptr()[i + 1] - stage_kkt_.row_ptr()[i];
    if (row_type_[i] != RowType::equality && entries != 1) polish_by_stage_ = false;
  }
  polish_cached_ = false;
  // The iteration's row classes (set_stage_rows): polishing weighs the equality class only.
  if (polish_by_stage_) polish_stage_.set_rows(A_scaled_, row_class_.data());
}

void AdmmSolver::polish_solve(Eigen::VectorXd& v) {
  if (!polish_by_stage_) {
    polish_ldl_.solve_in_place(v);
    return;
  }
  // K̂ [x; y] = [r_x; r_y]: y_act = (Ā_act x − r_act) / δ, inactive rows −y_i = r_i.
  polish_stage_.reduced_solve(polish_weight_.data(), v.data());
}

AdmmSolver::PolishOutcome AdmmSolver::polish_once(bool early, bool strict, int refine_iter) {
  if (!early) guess_active_set_from_y();
  set_polish_rhs();
  if (!factor_polish()) return PolishOutcome::failed;
  solve_polish(refine_iter);
  return judge_polished(early, strict);
}

void AdmmSolver::guess_active_set_from_y() {
  const double delta = settings_.polish_delta;
  for (int i = 0; i < mk_; ++i) {
    signed char a = 0;
    if (row_type_[i] == RowType::equality) {
      a = y_[i] >= 0.0 ? 1 : -1;
    } else if (y_[i] < -delta && l_scaled_[i] > -kInfinity) {
      a = -1;
    } else if (y_[i] > delta && u_scaled_[i] < kInfinity) {
      a = 1;
    }
    active_[i] = a;
  }
}

void AdmmSolver::set_polish_rhs() {
  // (Distinct arrays, restrict: the loops over signed char and double members stay scalar.)
  const signed char* __restrict active = active_.data();
  const double* __restrict l = l_scaled_.data();
  const double* __restrict u = u_scaled_.data();
  double* __restrict b = pol_b_.data();
  const int m = mk_;
  for (int i = 0; i < m; ++i) b[i] = active[i] < 0 ? l[i] : (active[i] > 0 ? u[i] : 0.0);
}

bool AdmmSolver::factor_polish() {
  if (polish_cache_hit()) {
    ++info_admm_.polish_reuses;
    return true;
  }
  polish_cached_ = false;
  ++info_admm_.polish_factorizations;
  if (!(polish_by_stage_ ? factor_polish_stage() : factor_polish_ldl())) return false;
  const signed char* __restrict active = active_.data();
  char* __restrict rows = polish_rows_.data();
  const int m = mk_;
  for (int i = 0; i < m; ++i) rows[i] = active[i] != 0 ? 1 : 0;
  polish_cached_ = true;
  return true;
}

bool AdmmSolver::factor_polish_stage() {
  const int m = mk_;
  const double delta = settings_.polish_delta;
  polish_diag_.setZero();
  {
    const signed char* __restrict active = active_.data();
    double* __restrict weight = polish_weight_.data();
    for (int i = 0; i < m; ++i) weight[i] = active[i] != 0 ? 1.0 / delta : 0.0;
  }
  for (int i = 0; i < m; ++i) {
    if (active_[i] == 0 || row_type_[i] == RowType::equality) continue;
    const int q = stage_kkt_.row_ptr()[i];
    const double a = A_scaled_.valuePtr()[stage_kkt_.row_pos()[q]];
    polish_diag_[stage_kkt_.row_col()[q]] += a * a / delta;
  }
  return polish_stage_.factor(P_scaled_, delta, class_weights(0.0, 1.0 / delta, 0.0), polish_diag_.data());
}

bool AdmmSolver::factor_polish_ldl() {
  // K̂ = [P̄ + δI, Ā_actᵀ; Ā_act, −δI] on K's pattern; inactive rows: zero entries, −1 pivot.
  const int n = n_;
  const int m = mk_;
  const double delta = settings_.polish_delta;
  const double* k_values = K_.values();
  std::copy(k_values, k_values + K_.K.nonZeros(), polish_values_.begin());
  for (int j = 0; j < n; ++j) polish_values_[K_.diag[j]] += delta - settings_.sigma;
  const int* a_outer = A_scaled_.outerIndexPtr();
  const int* a_inner = A_scaled_.innerIndexPtr();
  for (int j = 0; j < n; ++j) {
    for (int p = a_outer[j]; p < a_outer[j + 1]; ++p) {
      if (active_[a_inner[p]] == 0) polish_values_[K_.a_slot[p]] = 0.0;
    }
  }
  for (int i = 0; i < m; ++i) polish_values_[K_.diag[n + i]] = active_[i] != 0 ? -delta : -1.0;
  if (!polish_ldl_.factor(polish_values_.data())) return false;
  return polish_ldl_.positive_pivots() == n && polish_ldl_.negative_pivots() == m;
}

void AdmmSolver::solve_polish(int refine_iter) {
  const int n = n_;
  const int m = mk_;
  // Solve, then refine against K = [P̄, Ā_actᵀ; Ā_act, 0] (inactive rows: −ȳ_i = 0):
  //   sol ← sol + K̂⁻¹ (rhs − K sol).
  pol_sol_.head(n) = -q_scaled_;
  pol_sol_.tail(m) = pol_b_;
  polish_solve(pol_sol_);
  // Refinement stops early once the residual is at rounding level (one pass usually: the
  // regularization error after the first solve is O(δ), after one refinement O(δ²)) and far
  // below the absolute tolerance (the duality gap of a polished point follows the refinement).
  const double refine_floor = std::min(kPolishRefineStop * std::max({1.0, inf_norm(q_scaled_), inf_norm(pol_b_)}),
                                       kPolishRefineTolerance * settings_.eps_abs);
  for (int it = 0; it < refine_iter; ++it) {
    pol_xs_ = pol_sol_.head(n);
    active_part(m, active_.data(), pol_sol_.data() + n, pol_ys_.data());
    symmetric_upper_multiply(P_scaled_, pol_xs_, pol_Px_);
    scaled_products(pol_xs_, pol_ys_, pol_Ax_, pol_Aty_);
    pol_res_.head(n) = -q_scaled_ - pol_Px_ - pol_Aty_;
    {
      const signed char* __restrict active = active_.data();
      const double* __restrict b = pol_b_.data();
      const double* __restrict ax = pol_Ax_.data();
      const double* __restrict sol = pol_sol_.data() + n;
      double* __restrict res = pol_res_.data() + n;
      for (int i = 0; i < m; ++i) res[i] = active[i] != 0 ? b[i] - ax[i] : sol[i];
    }
    if (inf_norm(pol_res_) <= refine_floor) break;
    polish_solve(pol_res_);
    pol_sol_ += pol_res_;
  }
  pol_xs_ = pol_sol_.head(n);
  active_part(m, active_.data(), pol_sol_.data() + n, pol_ys_.data());
}

AdmmSolver::PolishOutcome AdmmSolver::judge_polished(bool early, bool strict) {
  // Residuals in the original units: r_p = ‖A x − Π(A x)‖∞, r_d = ‖P x + q + Aᵀ y‖∞.
  pol_x_ = D_.cwiseProduct(pol_xs_);
  pol_y_ = (1.0 / c_) * E_.cwiseProduct(pol_ys_);
  unscaled_products(pol_xs_, pol_ys_, pol_x_, pol_y_, pol_Ax_, pol_Aty_);
  pol_z_ = pol_Ax_.cwiseMax(lk_).cwiseMin(uk_);
  symmetric_upper_multiply(qp_.P, pol_x_, pol_Px_);
  pol_res_kkt_ = kkt_residuals(pol_Ax_, pol_z_, pol_Px_, qp_.q, pol_Aty_, norm_q_);
  const double prim = pol_res_kkt_.primal, dual = pol_res_kkt_.dual;
  if (!std::isfinite(prim) || !std::isfinite(dual)) return PolishOutcome::failed;
  bool exact = true;
  if (early) {
    if (prim > pol_res_kkt_.primal_tolerance(settings_.eps_abs, settings_.eps_rel) ||
        dual > pol_res_kkt_.dual_tolerance(settings_.eps_abs, settings_.eps_rel)) {
      return PolishOutcome::rejected;
    }
    exact = prim <= kPolishExact * (1.0 + std::max(pol_res_kkt_.norm_Ax, pol_res_kkt_.norm_z));
  } else if (prim > std::max(res_.primal, kPolishAcceptFloor) || dual > std::max(res_.dual, kPolishAcceptFloor)) {
    return PolishOutcome::rejected;
  }
  // y must have the sign of its active side (rows with l < u).
  // (Every row tested, no early exit, quiet comparisons: the loop is vectorized.)
  const double sign_tol = kPolishSignTolerance * std::max(1.0, inf_norm(pol_y_));
  {
    const signed char* __restrict active = active_.data();
    const double* __restrict l = lk_.data();
    const double* __restrict u = uk_.data();
    const double* __restrict y = pol_y_.data();
    const int m = mk_;
    int wrong = 0;
    for (int i = 0; i < m; ++i) {
      const int lower = active[i]<0, upper = active[i]> 0;
      wrong |= ((lower & std::isgreater(y[i], sign_tol)) | (upper & std::isless(y[i], -sign_tol))) & (l[i] != u[i]);
    }
    if (wrong) return PolishOutcome::rejected;
  }
  if (strict && !exact) return PolishOutcome::inexact;
  take_polished();
  return PolishOutcome::accepted;
}

void AdmmSolver::take_polished() {
  xu_ = pol_x_;
  yu_ = pol_y_;
  zu_ = pol_z_;
  Ax_ = pol_Ax_;
  Px_ = pol_Px_;
  Aty_ = pol_Aty_;
  res_.primal = pol_res_kkt_.primal;
  res_.dual = pol_res_kkt_.dual;
  x_ = pol_xs_;
  y_ = pol_ys_;
  z_ = E_.cwiseProduct(pol_z_);
}

}  // namespace mpc::detail::admm
