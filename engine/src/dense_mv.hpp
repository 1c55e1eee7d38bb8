// Small dense kernels for the solvers' hot paths (internal header): matrix-vector products,
// triangular products and solves, a rank-k update and a Cholesky factor on column-major
// storage with a leading dimension, for the sizes of MPC stages (a few to ~100 rows).
//
// At these sizes the general BLAS-style kernels spend more time dispatching and packing than
// computing; these are inlined loops on GCC/Clang vector types (four doubles: one AVX register,
// two SSE ones without AVX): row blocks of 12, 8 or 4 accumulated in registers over the whole
// inner dimension, up to four columns per pass, the last 1..3 rows by an overlapping block.
//
// Triangular routines read only the lower triangle of L, but the column blocks also touch the
// strict upper triangle of each 4 x 4 diagonal block: it must hold zeros (they keep it so).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <type_traits>

namespace mpc::detail {

using Idx = Eigen::Index;

/// How a kernel stores its result C: C = R, C += R or C −= R.
enum class Store { assign, add, sub };

template <Store S>
inline void store(double& c, double r) {
  if constexpr (S == Store::assign) {
    c = r;
  } else if constexpr (S == Store::add) {
    c += r;
  } else {
    c -= r;
  }
}

/// Four doubles as one vector register (AVX; two SSE registers or scalars elsewhere), loaded
/// and stored unaligned from double arrays.
typedef double V4 __attribute__((vector_size(32)));
typedef double V4u __attribute__((vector_size(32), aligned(8), may_alias));
inline V4 load4(const double* p) { return *reinterpret_cast<const V4u*>(p); }
inline void store4(double* p, V4 v) { *reinterpret_cast<V4u*>(p) = v; }

/// One product A · Bᵀ of the kernels below: A[0:m, 0:K] column-major (lda) and
/// B(c, k) = b[c·bc + k·bk] (any strides: B can be a row block, a column block or the transpose
/// of either). K = 0: no term.
struct NtTerm {
  const double* a = nullptr;
  Idx lda = 0;
  const double* b = nullptr;
  Idx bc = 0, bk = 0, K = 0;
};

/// acc[c][v] ±= A[i + 4v .. i + 4v + 4, :] · B(c, :)ᵀ over the whole inner dimension.
template <int NV, int NC, bool Minus>
inline void nt_accumulate(V4 (&acc)[NC][NV], Idx i, const NtTerm& t) {
  const double* __restrict ak = t.a + i;
  const double* __restrict bk = t.b;
  for (Idx k = 0; k < t.K; ++k, ak += t.lda, bk += t.bk) {
    V4 av[NV];
    for (int v = 0; v < NV; ++v) av[v] = load4(ak + 4 * v);
    for (int cc = 0; cc < NC; ++cc) {
      const double bv = bk[cc * t.bc];
      for (int v = 0; v < NV; ++v) {
        if constexpr (Minus) {
          acc[cc][v] -= av[v] * bv;
        } else {
          acc[cc][v] += av[v] * bv;
        }
      }
    }
  }
}

/// Rows [i, i + 4·NV) of C[:, 0:NC] (S)= A₁ B₁ᵀ − A₂ B₂ᵀ (see below): NV·NC vector accumulators
/// over the whole inner dimensions. With lane0 > 0 (NV = 1) only rows i + lane0.. are stored:
/// the last rows of a block whose other rows were computed already.
template <int NV, int NC, Store S, bool Lower>
inline void gemm_nt_rows(Idx i, const NtTerm& t1, const NtTerm& t2, double* __restrict c, Idx ldc, int lane0 = 0) {
  V4 acc[NC][NV];
  for (int cc = 0; cc < NC; ++cc)
    for (int v = 0; v < NV; ++v) acc[cc][v] = V4{0.0, 0.0, 0.0, 0.0};
  nt_accumulate<NV, NC, false>(acc, i, t1);
  nt_accumulate<NV, NC, true>(acc, i, t2);
  for (int cc = 0; cc < NC; ++cc) {
    for (int v = 0; v < NV; ++v) {
      double* cp = c + i + 4 * v + cc * ldc;
      if ((!Lower || i + 4 * v >= cc) && lane0 == 0) {
        if constexpr (S == Store::assign) {
          store4(cp, acc[cc][v]);
        } else if constexpr (S == Store::add) {
          store4(cp, load4(cp) + acc[cc][v]);
        } else {
          store4(cp, load4(cp) - acc[cc][v]);
        }
      } else {
        for (int r = lane0; r < 4; ++r) {
          if (!Lower || i + 4 * v + r >= cc) store<S>(cp[r], acc[cc][v][r]);
        }
      }
    }
  }
}

/// C[0:m, 0:NC] (S)= A₁ B₁ᵀ − A₂ B₂ᵀ, NC ≤ 4 columns, m rows of each A. With `lower`, only
/// the entries C(i, c) with i ≥ c are stored (the diagonal block of a symmetric or triangular
/// result).
template <int NC, Store S, bool Lower>
inline void gemm_nt(Idx m, const NtTerm& t1, const NtTerm& t2, double* __restrict c, Idx ldc) {
  Idx i = 0;
  if constexpr (NC == 1) {  // a matrix-vector product: four accumulators need 16 rows
    for (; i + 16 <= m; i += 16) gemm_nt_rows<4, NC, S, Lower>(i, t1, t2, c, ldc);
  }
  if constexpr (NC >= 3) {  // twelve rows: 12 accumulators (16 spill, measured)
    for (; i + 12 <= m; i += 12) gemm_nt_rows<3, NC, S, Lower>(i, t1, t2, c, ldc);
  }
  for (; i + 8 <= m; i += 8) gemm_nt_rows<2, NC, S, Lower>(i, t1, t2, c, ldc);
  if (i + 4 <= m) {
    gemm_nt_rows<1, NC, S, Lower>(i, t1, t2, c, ldc);
    i += 4;
  }
  if (i < m && m >= 4) {  // last 1..3 rows: the last four rows, storing the new ones
    gemm_nt_rows<1, NC, S, Lower>(m - 4, t1, t2, c, ldc, static_cast<int>(4 - (m - i)));
  } else if (i < m) {  // fewer than four rows
    const Idx rem = m - i;
    double acc[NC][3] = {};
    for (const NtTerm* t : {&t1, &t2}) {
      const double sign = t == &t1 ? 1.0 : -1.0;
      for (Idx k = 0; k < t->K; ++k) {
        const double* ak = t->a + i + k * t->lda;
        for (int cc = 0; cc < NC; ++cc) {
          const double bv = sign * t->b[cc * t->bc + k * t->bk];
          for (Idx r = 0; r < rem; ++r) acc[cc][r] += ak[r] * bv;
        }
      }
    }
    for (int cc = 0; cc < NC; ++cc) {
      for (Idx r = 0; r < rem; ++r) {
        if (!Lower || i + r >= cc) store<S>(c[i + r + cc * ldc], acc[cc][r]);
      }
    }
  }
}

/// C[0:m, 0:NC] (S)= A[0:m, 0:K] · Bᵀ with B(c, k) = b[c·bc + k·bk] (one term).
template <int NC, Store S, bool Lower>
inline void gemm_nt(Idx m, Idx K, const double* a, Idx lda, const double* b, Idx bc, Idx bk, double* c, Idx ldc) {
  gemm_nt<NC, S, Lower>(m, NtTerm{a, lda, b, bc, bk, K}, NtTerm{}, c, ldc);
}

/// C[0:m, 0:NC] (S)= A₁ B₁ᵀ − A₂ B₂ᵀ for a runtime NC in 1..4.
template <Store S, bool Lower>
inline void gemm_nt_cols(Idx nc, Idx m, const NtTerm& t1, const NtTerm& t2, double* c, Idx ldc) {
  switch (nc) {
    case 4: gemm_nt<4, S, Lower>(m, t1, t2, c, ldc); break;
    case 3: gemm_nt<3, S, Lower>(m, t1, t2, c, ldc); break;
    case 2: gemm_nt<2, S, Lower>(m, t1, t2, c, ldc); break;
    case 1: gemm_nt<1, S, Lower>(m, t1, t2, c, ldc); break;
    default: break;
  }
}

/// C[0:m, 0:n] (S)= A[0:m, 0:K] · Bᵀ, B(c, k) = b[c·bc + k·bk], in column blocks of four. With
/// `lower`, C is the lower triangle of a square block (rows of column block j start at j).
template <Store S, bool Lower = false>
inline void gemm_nt(Idx m, Idx n, Idx K, const double* a, Idx lda, const double* b, Idx bc, Idx bk, double* c, Idx ldc) {
  for (Idx j = 0; j < n; j += 4) {
    const Idx r0 = Lower ? j : 0;
    gemm_nt_cols<S, Lower>(std::min<Idx>(4, n - j), m - r0, NtTerm{a + r0, lda, b + j * bc, bc, bk, K}, NtTerm{},
                           c + r0 + j * ldc, ldc);
  }
}

/// y[0:m] (S)= A[0:m, 0:n] x for a column-major A (lda): rows of y in registers over all columns.
template <Store S>
inline void gemv_n(Idx m, Idx n, const double* __restrict a, Idx lda, const double* __restrict x, double* __restrict y) {
  gemm_nt<1, S, false>(m, n, a, lda, x, 0, 1, y, 1);
}

/// y[0:n] (S)= A[0:m, 0:n]ᵀ x: one dot product per column, in eight partial sums per column and
/// four columns per pass.
template <Store S>
inline void gemv_t(Idx m, Idx n, const double* __restrict a, Idx lda, const double* __restrict x, double* __restrict y) {
  const Idx m8 = m - m % 8, m4 = m - m % 4;
  Idx j = 0;
  auto cols = [&](auto nc_tag) {
    constexpr int NC = decltype(nc_tag)::value;
    V4 acc[NC][2];
    for (int cc = 0; cc < NC; ++cc) acc[cc][0] = acc[cc][1] = V4{0.0, 0.0, 0.0, 0.0};
    const double* col = a + j * lda;
    Idx i = 0;
    for (; i < m8; i += 8) {
      const V4 x0 = load4(x + i), x1 = load4(x + i + 4);
      for (int cc = 0; cc < NC; ++cc) {
        acc[cc][0] += load4(col + cc * lda + i) * x0;
        acc[cc][1] += load4(col + cc * lda + i + 4) * x1;
      }
    }
    if (i < m4) {
      const V4 x0 = load4(x + i);
      for (int cc = 0; cc < NC; ++cc) acc[cc][0] += load4(col + cc * lda + i) * x0;
      i += 4;
    }
    for (int cc = 0; cc < NC; ++cc) {
      double t = 0.0;
      for (Idx r = i; r < m; ++r) t += col[cc * lda + r] * x[r];
      const V4 v = acc[cc][0] + acc[cc][1];
      store<S>(y[j + cc], ((v[0] + v[1]) + (v[2] + v[3])) + t);
    }
  };
  for (; j + 4 <= n; j += 4) cols(std::integral_constant<int, 4>{});
  for (; j < n; ++j) cols(std::integral_constant<int, 1>{});
}

/// y[0:n] (S)= L x, L lower triangular n x n (column blocks of four from their diagonal).
template <Store S>
inline void trmv_ln(Idx n, const double* __restrict l, Idx ldl, const double* __restrict x, double* __restrict y) {
  if constexpr (S == Store::assign) {
    for (Idx i = 0; i < n; ++i) y[i] = 0.0;
  }
  constexpr Store acc = S == Store::sub ? Store::sub : Store::add;
  for (Idx j = 0; j < n; j += 4) {
    const Idx nb = std::min<Idx>(4, n - j);
    gemv_n<acc>(n - j, nb, l + j + j * ldl, ldl, x + j, y + j);
  }
}

/// y[0:n] (S)= Lᵀ x, L lower triangular n x n.
template <Store S>
inline void trmv_lt(Idx n, const double* __restrict l, Idx ldl, const double* __restrict x, double* __restrict y) {
  for (Idx j = 0; j < n; j += 4) {
    const Idx nb = std::min<Idx>(4, n - j);
    gemv_t<S>(n - j, nb, l + j + j * ldl, ldl, x + j, y + j);
  }
}

/// x ← L⁻¹ x (forward substitution), L lower triangular n x n with a nonzero diagonal.
inline void trsv_ln(Idx n, const double* __restrict l, Idx ldl, double* __restrict x) {
  for (Idx j = 0; j < n; j += 4) {
    const Idx nb = std::min<Idx>(4, n - j);
    for (Idx c = 0; c < nb; ++c) {
      const double* col = l + (j + c) * ldl;
      x[j + c] /= col[j + c];
      for (Idx r = c + 1; r < nb; ++r) x[j + r] -= col[j + r] * x[j + c];
    }
    if (j + nb < n) gemv_n<Store::sub>(n - j - nb, nb, l + (j + nb) + j * ldl, ldl, x + j, x + j + nb);
  }
}

/// x ← L⁻ᵀ x (backward substitution), L lower triangular n x n with a nonzero diagonal.
inline void trsv_lt(Idx n, const double* __restrict l, Idx ldl, double* __restrict x) {
  Idx j = n - n % 4;
  if (j == n) j -= 4;
  for (; j >= 0; j -= 4) {
    const Idx nb = std::min<Idx>(4, n - j);
    if (j + nb < n) gemv_t<Store::sub>(n - j - nb, nb, l + (j + nb) + j * ldl, ldl, x + j + nb, x + j);
    for (Idx c = nb - 1; c >= 0; --c) {
      const double* col = l + (j + c) * ldl;
      double s = x[j + c];
      for (Idx r = c + 1; r < nb; ++r) s -= col[j + r] * x[j + r];
      x[j + c] = s / col[j + c];
    }
  }
}

/// In-place Cholesky factor of the first `ncols` columns of the symmetric m x m matrix
/// W + M Mᵀ (W: lower triangle, ld; M: m x K column-major, ldm; K = 0: W alone): on return
/// W[:, 0:ncols] holds the first columns of L with W + M Mᵀ = L Lᵀ (ncols = m: the whole factor;
/// ncols < m: L_11 and L_21 = (W + M Mᵀ)_21 L_11⁻ᵀ, W_22 untouched — it does not get M Mᵀ).
/// Left-looking in column blocks of four, the rank update fused into each block's update.
/// False (W partly overwritten) at a pivot that is not positive (or NaN). The strict upper
/// triangle is neither read nor written.
inline bool potrf_l(Idx m, Idx ncols, double* w, Idx ldw, const double* M = nullptr, Idx ldm = 0, Idx K = 0) {
  for (Idx j = 0; j < ncols; j += 4) {
    const Idx nb = std::min<Idx>(4, ncols - j);
    double* wj = w + j + j * ldw;  // W[j, j]
    // W[j:, j:j+nb] += M[j:, :] M[j:j+nb, :]ᵀ − L[j:, 0:j] L[j:j+nb, 0:j]ᵀ (lower part of the
    // diagonal block).
    const NtTerm rank{M + j, ldm, M + j, 1, ldm, K};
    const NtTerm left{w + j, ldw, w + j, 1, ldw, j};
    gemm_nt_cols<Store::add, true>(nb, m - j, rank, left, wj, ldw);
    // Factor the block's columns (right-looking inside the block).
    for (Idx c = 0; c < nb; ++c) {
      double* col = wj + c * ldw;  // column j + c from row j
      const double d = col[c];
      if (!(d > 0.0)) return false;
      const double s = std::sqrt(d), inv = 1.0 / s;
      col[c] = s;
      for (Idx i = c + 1; i < m - j; ++i) col[i] *= inv;
      for (Idx c2 = c + 1; c2 < nb; ++c2) {
        double* col2 = wj + c2 * ldw;
        const double f = col[c2];
        for (Idx i = c2; i < m - j; ++i) col2[i] -= col[i] * f;
      }
    }
  }
  return true;
}

/// y = M x (accumulate: y += M x) for a column-major M (r x c).
inline void mv(const Eigen::MatrixXd& M, const double* __restrict x, double* __restrict y, bool accumulate = false) {
  if (accumulate) {
    gemv_n<Store::add>(M.rows(), M.cols(), M.data(), M.rows(), x, y);
  } else {
    gemv_n<Store::assign>(M.rows(), M.cols(), M.data(), M.rows(), x, y);
  }
}

}  // namespace mpc::detail
