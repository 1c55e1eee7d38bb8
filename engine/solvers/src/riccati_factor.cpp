// The Riccati recursions of the Newton system (the method at riccati_iteration.cpp): the
// square-root form on the small dense kernels of dense_mv.hpp for general stage shapes, the
// classic form (Joseph) on unrolled fixed-size products for the compile-time shapes and as the
// fallback for a semidefinite cost-to-go; and the backward / forward LQ sweeps on either.
#include <algorithm>

#include "riccati_solver.hpp"

namespace mpc::detail::riccati {

template <int NX, int NU, int MaxX, int MaxU>
bool RiccatiSolver<NX, NU, MaxX, MaxU>::factor_d() {
  pr_valid_ = false;
  // The compile-time stage shapes (the shipped robots) are fastest with the classic recursion's
  // unrolled fixed-size products; every other shape with the square-root form, which needs
  // about half the flops ([B A]ᵀ L triangular, a rank update and one Cholesky factor).
  if constexpr (kFixed) {
    sqrt_ = false;
  } else {
    sqrt_ = factor_sqrt();
    if (sqrt_) return true;
  }
  return factor_classic();
}

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::stage_start(int k) {
  // Diagonal weights: zeros (a whole-matrix fill, vectorized) and the diagonal. Otherwise the
  // lower triangles of R and Q column by column over contiguous segments (Eigen's triangular
  // assignment is not vectorized). The D_q part only for k ≥ 1 (q_0 is fixed).
  const Idx nx = nx_, nu = nu_, nw = nu_ + nx_;
  Stage& s = stage_[k];
  const auto& D = dt_l_;
  const double dq = k >= 1 ? 1.0 : 0.0;
  if (s.diagonal) {
    s.W.setZero();
    auto d = s.W.diagonal();
    if (k < N_) d.head(nu) = us(h_diag_, k) + us(D, k);
    d.tail(nx) = xs(h_diag_, k) + dq * xs(D, k);
    return;
  }
  const Idx ldw = s.W.outerStride();
  double* __restrict w = s.W.data();
  const double* __restrict r = s.R.data();
  const double* __restrict q = s.Q.data();
  for (Idx c = 0; k < N_ && c < nu; ++c) {  // (stage N has no input block)
    double* __restrict wc = w + c * ldw;
    for (Idx i = c; i < nu; ++i) wc[i] = r[i + c * nu];
    for (Idx i = nu; i < nw; ++i) wc[i] = 0.0;
    wc[c] += D[ui(k) + c];
  }
  for (Idx c = 0; c < nx; ++c) {
    double* __restrict wc = w + (nu + c) * ldw + nu;
    for (Idx i = c; i < nx; ++i) wc[i] = q[i + c * nx];
    wc[c] += dq * D[xi(k) + c];
  }
}

template <int NX, int NU, int MaxX, int MaxU>
bool RiccatiSolver<NX, NU, MaxX, MaxU>::factor_sqrt() {
  using detail::Store;
  using Eigen::Lower;
  const Idx nx = nx_, nu = nu_, nw = nu_ + nx_;
  const int N = N_;
  {
    Stage& s = stage_[N];
    stage_start(N);
    if (!detail::potrf_l(nx, nx, &s.W(nu, nu), s.W.outerStride())) return false;
  }
  for (int k = N - 1; k >= 0; --k) {
    Stage& s = stage_[k];
    const Idx ldw = s.W.outerStride(), ldl = stage_[k + 1].W.outerStride();
    const double* Ln = &stage_[k + 1].W(nu, nu);  // L_{k+1}, lower (its strict upper triangle is 0)
    // M = [B A]ᵀ L_{k+1} (L is lower triangular).
    detail::trmm_rl(nw, nx, s.BAt.data(), nw, Ln, ldl, M_.data(), nw);
    // W_k = blkdiag(R̃, Q̃) + M Mᵀ (lower triangle only), then its Cholesky factor in place.
    stage_start(k);
    if (k >= 1) {
      // The rank update fused into the factorization's column blocks.
      if (!detail::potrf_l(nw, nw, s.W.data(), ldw, M_.data(), nw, nx, s.W_inv.data())) return false;
    } else {
      // At k = 0 only L_u and L_xu: q_0 is fixed, P_0 is only needed as W_xx − L_xu L_xuᵀ (for
      // dπ_0), never factored, but W_xx needs its rank update.
      detail::gemm_nt<Store::add, true>(nw, nw, nx, M_.data(), nw, M_.data(), 1, nw, s.W.data(), ldw);
      if (!detail::potrf_l(nw, nu, s.W.data(), ldw, nullptr, 0, 0, s.W_inv.data())) return false;
    }
  }
  return true;
}

template <int NX, int NU, int MaxX, int MaxU>
bool RiccatiSolver<NX, NU, MaxX, MaxU>::factor_classic() {
  const int N = N_;
  const auto& D = dt_l_;
  {
    Stage& s = stage_[N];
    s.P = s.Q;
    s.P.diagonal() += xs(D, N);
  }
  for (int k = N - 1; k >= 0; --k) {
    Stage& s = stage_[k];
    const MatXX& Pn = stage_[k + 1].P;
    PB_.noalias() = mul(Pn, s.B);
    Rt_ = s.R;
    Rt_.diagonal() += us(D, k);
    Huu_ = Rt_;
    Huu_.noalias() += mul(s.B.transpose(), PB_);
    s.H.compute(Huu_);
    if (s.H.info() != Eigen::Success) return false;
    s.K.noalias() = mul(PB_.transpose(), s.A);
    s.H.solveInPlace(s.K);
    // Joseph form P_k = Q̃_k + (A − B K)ᵀ P_{k+1} (A − B K) + Kᵀ R̃_k K: equal to
    // Q̃ + AᵀPA − (BᵀPA)ᵀK, but a sum of PSD terms, so P stays PSD when D grows huge.
    Acl_ = s.A;
    Acl_.noalias() -= mul(s.B, s.K);
    PA_.noalias() = mul(Pn, Acl_);
    Psym_ = s.Q;
    if (k >= 1) Psym_.diagonal() += xs(D, k);
    Psym_.noalias() += mul(Acl_.transpose(), PA_);
    Hux_.noalias() = mul(Rt_, s.K);
    Psym_.noalias() += mul(s.K.transpose(), Hux_);
    s.P = 0.5 * (Psym_ + Psym_.transpose());
  }
  return true;
}

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::lq_solve_sqrt() {
  using detail::Store;
  const Idx nx = nx_, nu = nu_, nw = nu_ + nx_;
  const int N = N_;
  // Backward sweep: p_N = g_N; w = P_{k+1} b_k + p_{k+1} (b_k = −r_e,k+1, P = L_x L_xᵀ);
  // l = [g_u; g_q] + [B A]ᵀ w; ℓ_u = L_u⁻¹ l_u (kept in dz's u_k); p_k = l_q − L_xu ℓ_u.
  if (!pr_valid_) {
    for (int k = N - 1; k >= 0; --k) {
      const Idx ldl = stage_[k + 1].W.outerStride();
      const double* Ln = &stage_[k + 1].W(nu, nu);
      detail::trmv_lt<Store::assign>(nx, Ln, ldl, &r_e_[xi(k + 1)], w2_.data());
      detail::trmv_ln<Store::assign>(nx, Ln, ldl, w2_.data(), &pr_[xi(k + 1)]);
    }
    pr_valid_ = true;
  }
  xs(p_, N) = xs(grad_, N);
  for (int k = N - 1; k >= 0; --k) {
    const Stage& s = stage_[k];
    const Idx ldw = s.W.outerStride();
    w_ = xs(p_, k + 1) - xs(pr_, k + 1);
    // l = [g_u; g_q] + [B A]ᵀ w straight into dz's u_k and p_k (no stage-vector copies).
    double* lu = &dz_[ui(k)];
    double* p = &p_[xi(k)];
    for (Idx i = 0; i < nu; ++i) lu[i] = grad_[ui(k) + i];
    for (Idx i = 0; i < nx; ++i) p[i] = grad_[xi(k) + i];
    detail::gemv_n<Store::add>(nu, nx, s.BAt.data(), nw, w_.data(), lu);
    detail::gemv_n<Store::add>(nx, nx, s.BAt.data() + nu, nw, w_.data(), p);
    detail::trsv_ln(nu, s.W.data(), ldw, lu, s.W_inv.data());     // ℓ_u = L_u⁻¹ l_u
    detail::gemv_n<Store::sub>(nx, nu, &s.W(nu, 0), ldw, lu, p);  // − L_xu ℓ_u
  }
  // Forward sweep: dq_0 = −r_e,0; du_k = −L_u⁻ᵀ (L_xuᵀ dq_k + ℓ_u); dq_{k+1} = A dq_k + B du_k − r_e,k+1.
  dz_.head(nx) = -r_e_.head(nx);
  for (int k = 0; k < N; ++k) {
    const Stage& s = stage_[k];
    const Idx ldw = s.W.outerStride();
    double* du = &dz_[ui(k)];  // holds ℓ_u from the backward sweep
    detail::gemv_t<Store::add>(nx, nu, &s.W(nu, 0), ldw, &dz_[xi(k)], du);
    detail::trsv_lt(nu, s.W.data(), ldw, du, s.W_inv.data());
    for (Idx i = 0; i < nu; ++i) du[i] = -du[i];
    auto dq = xs(dz_, k + 1);
    dq = -xs(r_e_, k + 1);
    lw_.head(nu) = us(dz_, k);
    lw_.tail(nx) = xs(dz_, k);
    detail::gemv_t<Store::add>(nw, nx, s.BAt.data(), nw, lw_.data(), dq.data());  // + [B A] [du; dq]
  }
  // dπ_k = −(P_k dq_k + p_k): P_k = L_x L_xᵀ (k ≥ 1), P_0 = W_xx − L_xu L_xuᵀ.
  for (int k = 0; k <= N; ++k) {
    const Stage& s = stage_[k];
    const Idx ldw = s.W.outerStride();
    auto d = xs(dpi_, k);
    d = -xs(p_, k);
    if (k >= 1) {
      detail::trmv_lt<Store::assign>(nx, &s.W(nu, nu), ldw, &dz_[xi(k)], w2_.data());
      detail::trmv_ln<Store::sub>(nx, &s.W(nu, nu), ldw, w2_.data(), d.data());
    } else {
      const auto Lx = s.W.template bottomRightCorner<NX, NX>(nx, nx);
      d.noalias() -= Lx.template selfadjointView<Eigen::Lower>() * xs(dz_, k);
      detail::gemv_t<Store::assign>(nx, nu, &s.W(nu, 0), ldw, &dz_[xi(k)], vu_.data());
      detail::gemv_n<Store::add>(nx, nu, &s.W(nu, 0), ldw, vu_.data(), d.data());
    }
  }
}

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::lq_solve_classic() {
  const int nx = nx_, N = N_;
  // Backward sweep: p_N = g_N; w = P_{k+1} b_k + p_{k+1} with b_k = −r_e,k+1;
  // h_u = g_u + B_kᵀ w; p_k = g_x + A_kᵀ w − K_kᵀ h_u; the input feedforward H_k⁻¹ h_u goes to dz.
  xs(p_, N) = xs(grad_, N);
  for (int k = N - 1; k >= 0; --k) {
    const Stage& s = stage_[k];
    w_ = xs(p_, k + 1);
    w_.noalias() -= mul(stage_[k + 1].P, xs(r_e_, k + 1));
    hu_ = us(grad_, k);
    hu_.noalias() += mul(s.B.transpose(), w_);
    auto p = xs(p_, k);
    p = xs(grad_, k);
    p.noalias() += mul(s.A.transpose(), w_);
    p.noalias() -= mul(s.K.transpose(), hu_);
    s.H.solveInPlace(hu_);
    us(dz_, k) = hu_;
  }
  // Forward sweep: dq_0 = −r_e,0; du_k = −K_k dq_k − H_k⁻¹ h_u; dq_{k+1} = A_k dq_k + B_k du_k − r_e,k+1.
  dz_.head(nx) = -r_e_.head(nx);
  for (int k = 0; k < N; ++k) {
    const Stage& s = stage_[k];
    auto du = us(dz_, k);
    vu_ = -du;
    vu_.noalias() -= mul(s.K, xs(dz_, k));
    du = vu_;
    auto dq = xs(dz_, k + 1);
    dq = -xs(r_e_, k + 1);
    dq.noalias() += mul(s.A, xs(dz_, k));
    dq.noalias() += mul(s.B, du);
  }
  // dπ_k = −(P_k dq_k + p_k).
  for (int k = 0; k <= N; ++k) {
    auto d = xs(dpi_, k);
    d = -xs(p_, k);
    d.noalias() -= mul(stage_[k].P, xs(dz_, k));
  }
}

MPC_RICCATI_INSTANTIATE

}  // namespace mpc::detail::riccati
