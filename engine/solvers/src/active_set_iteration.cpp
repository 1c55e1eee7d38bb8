// The dual active-set iteration (Goldfarb–Idnani) on the condensed QP, as active_set.hpp
// describes it: the working set's factorization L⁻¹ N_W = Q [R; 0] kept as J = L⁻ᵀ Q and R,
// updated by a Householder reflection when a constraint is added and Givens rotations when one
// is dropped; the equality-constrained point and multipliers of W; the most violated constraint;
// the primal-dual steps; the hot start from the previous working set.
#include <algorithm>
#include <cmath>

#include "active_set_solver.hpp"
#include "mpc/linalg/dense_mv.hpp"

namespace mpc::detail::active_set {

namespace {

/// Givens rotation [c s; −s c] with [c s; −s c] [a; b] = [ρ; 0], ρ = hypot(a, b) ≥ 0.
void givens(double a, double b, double& c, double& s, double& rho) {
  if (b == 0.0) {
    c = a >= 0.0 ? 1.0 : -1.0;
    s = 0.0;
    rho = std::abs(a);
    return;
  }
  rho = std::sqrt(a * a + b * b);  // |a|, |b| ≪ 1e150 here: no scaling needed
  const double inv = 1.0 / rho;
  c = a * inv;
  s = b * inv;
}

// Without AVX, GCC notes that four-double vectors are passed and returned in memory (-Wpsabi);
// the functions that take or return them have internal linkage: no call crosses an ABI boundary.
#pragma GCC diagnostic ignored "-Wpsabi"
// Four doubles (one AVX2 register; plain scalar code where the target has none).
typedef double Vec4 __attribute__((vector_size(32)));
inline Vec4 load4(const double* p) {
  Vec4 v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}
inline void store4(double* p, Vec4 v) { __builtin_memcpy(p, &v, sizeof v); }

/// Rows [k0, k0 + 4W) of rotate_columns_up, the moving column kept in W registers.
template <int W>
inline void rotate_up_block(double* __restrict J, int n, int k0, int lo, int hi, const double* __restrict c,
                            const double* __restrict s) {
  Vec4 carry[W];
  for (int w = 0; w < W; ++w) carry[w] = load4(J + static_cast<std::ptrdiff_t>(lo) * n + k0 + 4 * w);
  for (int j = lo; j < hi; ++j) {
    const double cj = c[j], sj = s[j];
    double* left = J + static_cast<std::ptrdiff_t>(j) * n + k0;
    const double* right = J + static_cast<std::ptrdiff_t>(j + 1) * n + k0;
    for (int w = 0; w < W; ++w) {
      const Vec4 a = carry[w], b = load4(right + 4 * w);
      store4(left + 4 * w, cj * a + sj * b);
      carry[w] = cj * b - sj * a;
    }
  }
  for (int w = 0; w < W; ++w) store4(J + static_cast<std::ptrdiff_t>(hi) * n + k0 + 4 * w, carry[w]);
}

/// Applies the rotations of columns (j, j+1) of J, j = lo, lo+1, .., hi−1 in that order,
/// [J_j J_{j+1}] ← [c_j J_j + s_j J_{j+1}, −s_j J_j + c_j J_{j+1}]. Row blocks are swept once,
/// so each element of columns lo..hi is read and written once.
void rotate_columns_up(double* __restrict J, int n, int lo, int hi, const double* __restrict c,
                       const double* __restrict s) {
  int k0 = 0;
  for (; k0 + 16 <= n; k0 += 16) rotate_up_block<4>(J, n, k0, lo, hi, c, s);
  for (; k0 + 4 <= n; k0 += 4) rotate_up_block<1>(J, n, k0, lo, hi, c, s);
  for (; k0 < n; ++k0) {
    double carry = J[static_cast<std::ptrdiff_t>(lo) * n + k0];
    for (int j = lo; j < hi; ++j) {
      const double a = carry, b = J[static_cast<std::ptrdiff_t>(j + 1) * n + k0];
      J[static_cast<std::ptrdiff_t>(j) * n + k0] = c[j] * a + s[j] * b;
      carry = c[j] * b - s[j] * a;
    }
    J[static_cast<std::ptrdiff_t>(hi) * n + k0] = carry;
  }
}

}  // namespace

void ActiveSetSolver::compute_d(int c, int side) {
  if (c < nv_) {
    d_ = J_.row(c).transpose();
  } else {
    const int len = g_len_[static_cast<std::size_t>(c - nv_)];
    d_.noalias() = J_.topRows(len).transpose() * Gt_.col(c - nv_).head(len);
  }
  if (side < 0) d_ = -d_;
}

void ActiveSetSolver::add_constraint(int c, int side, double multiplier, bool have_z) {
  // One Householder reflection P = I − β v vᵀ maps d₂ = d(q..n−1) onto α e₀,
  //   α = −sign(d_q) ‖d₂‖,  v = d₂ − α e₀,  β = 1 / (‖d₂‖ (‖d₂‖ + |d_q|)),
  // and J₂ ← J₂ P = J₂ − w vᵀ with w = β J₂ v = β (z − α J_q), z = J₂ d₂ (the primal step
  // direction, already known in an iteration): one rank-1 pass over J₂. Column q is negated
  // when α < 0 so that R's diagonal stays positive.
  const int q = nact_;
  const int m = nv_ - q;
  if (!have_z) z_.noalias() = J_.rightCols(m) * d_.tail(m);
  const double dq = d_(q);
  const double norm2 = d_.tail(m).squaredNorm();
  const double norm = std::sqrt(norm2);
  double* J = J_.data();
  const std::ptrdiff_t ld = nv_;
  double* Jq = J + static_cast<std::ptrdiff_t>(q) * ld;
  if (m > 1 && norm2 > dq * dq) {  // d₂ has entries below d_q: reflect
    const double alpha = dq >= 0.0 ? -norm : norm;
    const double beta = 1.0 / (norm * (norm + std::abs(dq)));
    double* wq = t_.data();  // scratch (t_ is rebuilt by every compute_eqp)
    for (int k = 0; k < nv_; ++k) wq[k] = beta * (z_(k) - alpha * Jq[k]);
    const double* __restrict w = wq;
    const double v0 = dq - alpha;
    for (int k = 0; k < nv_; ++k) Jq[k] -= w[k] * v0;
    const double* v = d_.data();
    for (int i = q + 1; i < nv_; ++i) {
      const double vi = v[i];
      if (vi == 0.0) continue;
      double* __restrict col = J + static_cast<std::ptrdiff_t>(i) * ld;
      for (int k = 0; k < nv_; ++k) col[k] -= w[k] * vi;
    }
    if (alpha < 0.0)
      for (int k = 0; k < nv_; ++k) Jq[k] = -Jq[k];
  } else if (dq < 0.0) {  // already e₀-aligned: keep R's diagonal positive
    for (int k = 0; k < nv_; ++k) Jq[k] = -Jq[k];
  }
  d_(q) = norm;
  R_.col(q).head(q + 1) = d_.head(q + 1);
  active_[static_cast<std::size_t>(q)] = c;
  side_[static_cast<std::size_t>(q)] = static_cast<signed char>(side);
  in_set_[static_cast<std::size_t>(c)] = static_cast<signed char>(side);
  u_(q) = multiplier;
  nact_ = q + 1;
}

void ActiveSetSolver::drop_constraint(int pos) {
  // Remove column pos of R, then zero the subdiagonal left behind with rotations of rows
  // (j, j+1), applied afterwards to J's columns j, j+1 in one sweep.
  const int q = nact_;
  in_set_[static_cast<std::size_t>(active_[static_cast<std::size_t>(pos)])] = 0;
  for (int j = pos; j + 1 < q; ++j) {
    R_.col(j).head(j + 2) = R_.col(j + 1).head(j + 2);
    active_[static_cast<std::size_t>(j)] = active_[static_cast<std::size_t>(j + 1)];
    side_[static_cast<std::size_t>(j)] = side_[static_cast<std::size_t>(j + 1)];
    u_(j) = u_(j + 1);
  }
  double* cs = rot_c_.data();
  double* sn = rot_s_.data();
  for (int j = pos; j + 1 < q; ++j) {
    double rho;
    givens(R_(j, j), R_(j + 1, j), cs[j], sn[j], rho);
    R_(j, j) = rho;
    R_(j + 1, j) = 0.0;
    for (int k = j + 1; k + 1 < q; ++k) {
      const double a = R_(j, k), b = R_(j + 1, k);
      R_(j, k) = cs[j] * a + sn[j] * b;
      R_(j + 1, k) = -sn[j] * a + cs[j] * b;
    }
  }
  if (pos + 1 < q) rotate_columns_up(J_.data(), nv_, pos, q - 1, cs, sn);
  R_.col(q - 1).setZero();
  nact_ = q - 1;
}

void ActiveSetSolver::compute_eqp() {
  // (EQP): w = Jᵀ g, v = R⁻ᵀ b_W, U = J [v; −w₂], u = R⁻¹ (v + w₁).
  const int q = nact_;
  w_.noalias() = J_.transpose() * cqp_.g();
  compute_multipliers();
  t_.tail(nv_ - q) = -w_.tail(nv_ - q);
  x_.noalias() = J_ * t_;
  gx_current_ = false;
}

void ActiveSetSolver::compute_multipliers() {
  // t₁ = v = R⁻ᵀ b_W, u = R⁻¹ (v + w₁) with w = Jᵀ g given.
  const int q = nact_;
  for (int j = 0; j < q; ++j) t_(j) = rhs(active_[static_cast<std::size_t>(j)], side_[static_cast<std::size_t>(j)]);
  if (q > 0) R_.topLeftCorner(q, q).triangularView<Eigen::Upper>().transpose().solveInPlace(t_.head(q));
  u_.head(q) = t_.head(q) + w_.head(q);
  if (q > 0) R_.topLeftCorner(q, q).triangularView<Eigen::Upper>().solveInPlace(u_.head(q));
}

void ActiveSetSolver::compute_gx() {
  // Gx = G x: either the stored rows' nonzero prefixes, or the states of q_0 = 0,
  // q_{k+1} = A q_k + B x_k picked at the general rows.
  gx_current_ = true;
  if (mg_ == 0) return;
  if (!g_by_dynamics_) {
    for (int r = 0; r < mg_; ++r) {
      const int len = g_len_[static_cast<std::size_t>(r)];
      Gx_(r) = Gt_.col(r).head(len).dot(x_.head(len));
    }
    return;
  }
  const SparseLayout& L = cqp_.layout();
  const int nx = L.nx, nu = L.nu;
  double* sim = sim_.data();
  const Eigen::MatrixXd& A = cqp_.A();
  const Eigen::MatrixXd& B = cqp_.B();
  mv(B, x_.data(), sim);  // q_1 = B x_0
  for (int k = 1; k < L.N; ++k) {
    double* next = sim + k * nx;
    mv(A, sim + (k - 1) * nx, next);        // A q_k
    mv(B, x_.data() + k * nu, next, true);  // + B x_k
  }
  for (int r = 0; r < mg_; ++r) Gx_(r) = sim[g_state_[static_cast<std::size_t>(r)]];
}

int ActiveSetSolver::most_violated(int& side, double& violation) {
  if (!gx_current_) compute_gx();
  const double tol = settings_.tolerance;
  int best = -1;
  double best_scaled = 0.0;
  violation = 0.0;
  const signed char* in_set = in_set_.data();
  // Input boxes (‖a‖ = 1).
  {
    const double* v = x_.data();
    const double* lo = cqp_.lbU().data();
    const double* hi = cqp_.ubU().data();
    for (int c = 0; c < nv_; ++c) {
      if (in_set[c] != 0) continue;
      const double below = lo[c] - v[c], above = v[c] - hi[c];
      if (below > tol && finite_lower(lo[c])) {
        if (below > best_scaled) {
          best_scaled = below;
          best = c;
          side = +1;
          violation = below;
        }
      } else if (above > tol && finite_upper(hi[c])) {
        if (above > best_scaled) {
          best_scaled = above;
          best = c;
          side = -1;
          violation = above;
        }
      }
    }
  }
  // General rows, violations scaled by 1/‖G_i‖.
  const double* v = Gx_.data();
  const double* lo = cqp_.lbA().data();
  const double* hi = cqp_.ubA().data();
  const double* inv = g_inv_norm_.data();
  for (int r = 0; r < mg_; ++r) {
    if (in_set[nv_ + r] != 0) continue;
    const double below = lo[r] - v[r], above = v[r] - hi[r];
    double viol;
    int s;
    if (below > tol && finite_lower(lo[r])) {
      viol = below;
      s = +1;
    } else if (above > tol && finite_upper(hi[r])) {
      viol = above;
      s = -1;
    } else {
      continue;
    }
    if (inv[r] == 0.0) {  // 0 ∈ [lo, hi] fails for a row with no dependence on U
      side = s;
      violation = kInf;
      return nv_ + r;
    }
    const double scaled = viol * inv[r];
    if (scaled > best_scaled) {
      best_scaled = scaled;
      best = nv_ + r;
      side = s;
      violation = viol;
    }
  }
  return best;
}

SolveStatus ActiveSetSolver::iterate(int& changes) {
  bool refined = true;  // x_, u_ come from compute_eqp for the current W
  for (;;) {
    int p_side = 0;
    double viol = 0.0;
    const int p = most_violated(p_side, viol);
    if (p < 0) {
      if (!refined) {  // recompute the point from the factorization, then check once more
        compute_eqp();
        refined = true;
        continue;
      }
      return SolveStatus::solved;
    }
    if (viol == kInf) {
      infeasible_p_ = p;
      infeasible_side_ = p_side;
      infeasible_alone_ = true;
      return SolveStatus::primal_infeasible;
    }
    refined = false;
    if (changes >= settings_.max_iter) return SolveStatus::max_iterations;
    if (time_limit_reached(settings_.time_limit)) return SolveStatus::time_limit;

    // s_p = n_pᵀ U − b_p < 0; u_plus is the multiplier p accumulates before it is added.
    double s_p = p_side > 0 ? value(p) - lower(p) : upper(p) - value(p);
    double u_plus = 0.0;
    for (;;) {
      compute_d(p, p_side);
      const int q = nact_;
      const double zn = d_.tail(nv_ - q).squaredNorm();
      const bool dependent = zn <= kDependency * d_.squaredNorm();
      if (!dependent) z_.noalias() = J_.rightCols(nv_ - q) * d_.tail(nv_ - q);
      r_.head(q) = d_.head(q);
      if (q > 0) R_.topLeftCorner(q, q).triangularView<Eigen::Upper>().solveInPlace(r_.head(q));
      // Partial step t1 (drop), full step t2 (add).
      double t1 = kInf;
      int drop = -1;
      for (int j = 0; j < q; ++j) {
        const int c = active_[static_cast<std::size_t>(j)];
        if (r_(j) <= 0.0 || is_equality(c)) continue;
        const double ratio = u_(j) / r_(j);
        if (ratio < t1 || (ratio == t1 && c < active_[static_cast<std::size_t>(drop)])) {
          t1 = ratio;
          drop = j;
        }
      }
      const double t2 = dependent ? kInf : -s_p / zn;
      if (t1 == kInf && t2 == kInf) {
        infeasible_p_ = p;
        infeasible_side_ = p_side;
        return SolveStatus::primal_infeasible;
      }
      const double t = std::min(t1, t2);
      u_.head(q) -= t * r_.head(q);
      u_plus += t;
      if (t2 < kInf) {
        x_ += t * z_;
        gx_current_ = false;
        s_p += t * zn;
      }
      ++changes;
      if (t2 <= t1) {
        add_constraint(p, p_side, u_plus, true);
        ++info_as_.adds;
        record_change(changes, viol, t, "add");
        break;
      }
      u_(drop) = 0.0;
      drop_constraint(drop);
      ++info_as_.drops;
      record_change(changes, viol, t, "drop");
      if (changes >= settings_.max_iter) return SolveStatus::max_iterations;
    }
  }
}

const QpResult& ActiveSetSolver::solve() {
  info_as_.adds = info_as_.drops = 0;
  info_as_.hot_started = false;
  infeasible_p_ = -1;
  infeasible_alone_ = false;
  const SolveStatus refused = begin_solve();
  if (refused != SolveStatus::unsolved) return end_early(refused);
  int changes = 0;
  const bool warm = warm_set_pending_;
  warm_set_pending_ = false;
  if ((!settings_.hot_start && !warm) || !have_set_) {
    reset_working_set();
  } else {
    info_as_.hot_started = nact_ > 0;
    // Drop constraints whose active side became infinite, then those with negative multipliers.
    for (int j = nact_ - 1; j >= 0; --j) {
      const int c = active_[static_cast<std::size_t>(j)];
      if (side_[static_cast<std::size_t>(j)] > 0 ? !finite_lower(lower(c)) : !finite_upper(upper(c))) {
        drop_constraint(j);
        ++changes;
        ++info_as_.drops;
        record_change(changes, IterationRecord::kNone, IterationRecord::kNone, "drop");
      }
    }
  }
  compute_eqp();
  // Drop the most negative multiplier, one at a time (the others change with each drop):
  // w = Jᵀ g follows J's rotations, so each drop costs the update and two q x q solves.
  bool dropped = false;
  while (changes < settings_.max_iter) {
    int worst = -1;
    double most = -settings_.tolerance;
    for (int j = 0; j < nact_; ++j) {
      const int c = active_[static_cast<std::size_t>(j)];
      if (u_(j) >= -settings_.tolerance || is_equality(c)) continue;
      // Multipliers of general rows compared per unit normal (u ‖G_i‖), as the violations are.
      const double inv = c < nv_ ? 1.0 : g_inv_norm_(c - nv_);
      const double sc = inv > 0.0 ? u_(j) / inv : u_(j);
      if (worst < 0 || sc < most) {
        most = sc;
        worst = j;
      }
    }
    if (worst < 0) break;
    const int q = nact_;
    drop_constraint(worst);
    for (int j = worst; j + 1 < q; ++j) {  // the rotations drop_constraint applied to J's columns
      const double a = w_(j), b = w_(j + 1);
      w_(j) = rot_c_(j) * a + rot_s_(j) * b;
      w_(j + 1) = rot_c_(j) * b - rot_s_(j) * a;
    }
    ++changes;
    ++info_as_.drops;
    record_change(changes, IterationRecord::kNone, IterationRecord::kNone, "drop");
    dropped = true;
    compute_multipliers();
  }
  if (dropped) compute_eqp();
  const SolveStatus status = iterate(changes);
  finish(status, changes);
  return result_;
}

}  // namespace mpc::detail::active_set
