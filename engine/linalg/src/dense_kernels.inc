// The bodies of the small dense kernels (see dense_mv.hpp for what they compute and why),
// included by dense_kernels.cpp once per instruction-set variant, each time inside its own
// namespace: raw double pointers and GCC/Clang vector types only, no Eigen and no includes, so
// nothing here is shared between the variants' objects.
//
// Before the include: Idx, Store and kInvBlock are visible, and MPC_DENSE_AVX512 is 1 for the
// AVX-512 variant (inside a target region that enables AVX-512F/VL/DQ/BW, with <immintrin.h>
// included) or 0 (four-lane vectors: two SSE registers on the x86-64 baseline, one AVX register
// in the AVX2/FMA variant, NEON pairs on aarch64).
//
// Row blocks of up to three vectors accumulated in registers over the whole inner dimension, up
// to kCols columns per pass (eight with AVX-512, else four), the last rows by an overlapping
// block.
//
// Triangular routines read only the lower triangle of L, but the column blocks also touch the
// strict upper triangle of each 4 x 4 diagonal block: it must hold zeros (they keep it so).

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
/// and stored unaligned from double arrays; eight (one AVX-512 register) in the AVX-512
/// variant, whose row kernels use eight-row vectors (twice the throughput per instruction,
/// measured) and keep the four-row ones for blocks of fewer than eight rows.
typedef double V4 __attribute__((vector_size(32)));
typedef double V4u __attribute__((vector_size(32), aligned(8), may_alias));
typedef double V8 __attribute__((vector_size(64)));
typedef double V8u __attribute__((vector_size(64), aligned(8), may_alias));
inline V4 load4(const double* p) { return *reinterpret_cast<const V4u*>(p); }
inline void store4(double* p, V4 v) { *reinterpret_cast<V4u*>(p) = v; }

#if MPC_DENSE_AVX512
inline constexpr int kLanes = 8;  ///< widest vector the row kernels use
#else
inline constexpr int kLanes = 4;
#endif

/// Columns per pass of the blocked kernels (gemm_nt over n columns, potrf_l's column blocks):
/// eight with AVX-512 (3 x 8 accumulators fit its 32 registers; about twice the flop rate of
/// four columns at 24 x 24 x 20, measured), four otherwise (sixteen registers).
inline constexpr int kCols = kLanes == 8 ? 8 : 4;

/// W doubles (W = 4 or 8) as one vector type.
template <int W>
using Vec = std::conditional_t<W == 8, V8, V4>;
template <int W>
inline Vec<W> loadv(const double* p) {
  if constexpr (W == 8) {
    return *reinterpret_cast<const V8u*>(p);
  } else {
    return load4(p);
  }
}
template <int W>
inline void storev(double* p, Vec<W> v) {
  if constexpr (W == 8) {
    *reinterpret_cast<V8u*>(p) = v;
  } else {
    store4(p, v);
  }
}

/// One product A · Bᵀ of the kernels below: A[0:m, 0:K] column-major (lda) and
/// B(c, k) = b[c·bc + k·bk] (any strides: B can be a row block, a column block or the transpose
/// of either). K = 0: no term.
struct NtTerm {
  const double* a = nullptr;
  Idx lda = 0;
  const double* b = nullptr;
  Idx bc = 0, bk = 0, K = 0;
};

/// acc[c][v] ±= A[i + W·v .. i + W·v + W, :] · B(c, :)ᵀ over the whole inner dimension.
/// Always inlined, so that the accumulators stay in registers: with every variant in one
/// file GCC's inliner otherwise gives up on it and the loop runs through memory (generic
/// gemv_n 4x slower at n = 8..20, the AVX-512 one 1.3x, measured).
template <int W, int NV, int NC, bool Minus>
[[gnu::always_inline]] inline void nt_accumulate(Vec<W> (&acc)[NC][NV], Idx i, const NtTerm& t) {
  const double* __restrict ak = t.a + i;
  const double* __restrict bk = t.b;
  for (Idx k = 0; k < t.K; ++k, ak += t.lda, bk += t.bk) {
    Vec<W> av[NV];
    for (int v = 0; v < NV; ++v) av[v] = loadv<W>(ak + W * v);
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

/// Rows [i, i + W·NV) of C[:, 0:NC] (S)= A₁ B₁ᵀ − A₂ B₂ᵀ (see below): NV·NC vector accumulators
/// of W lanes over the whole inner dimensions. With lane0 > 0 (NV = 1) only rows i + lane0..
/// are stored: the last rows of a block whose other rows were computed already.
template <int W, int NV, int NC, Store S, bool Lower>
inline void gemm_nt_rows(Idx i, const NtTerm& t1, const NtTerm& t2, double* __restrict c, Idx ldc, int lane0 = 0) {
  Vec<W> acc[NC][NV];
  for (int cc = 0; cc < NC; ++cc)
    for (int v = 0; v < NV; ++v) acc[cc][v] = Vec<W>{};
  nt_accumulate<W, NV, NC, false>(acc, i, t1);
  nt_accumulate<W, NV, NC, true>(acc, i, t2);
  for (int cc = 0; cc < NC; ++cc) {
    for (int v = 0; v < NV; ++v) {
      double* cp = c + i + W * v + cc * ldc;
      if ((!Lower || i + W * v >= cc) && lane0 == 0) {
        if constexpr (S == Store::assign) {
          storev<W>(cp, acc[cc][v]);
        } else if constexpr (S == Store::add) {
          storev<W>(cp, loadv<W>(cp) + acc[cc][v]);
        } else {
          storev<W>(cp, loadv<W>(cp) - acc[cc][v]);
        }
      } else {
#if MPC_DENSE_AVX512
        if constexpr (W == 8) {  // the rows from lane0 (and on the diagonal block, from row cc)
          const int first = std::max<int>(lane0, Lower ? static_cast<int>(cc - (i + W * v)) : 0);
          if (first < W) {
            const __mmask8 keep = static_cast<__mmask8>(0xFFu << first);
            V8 r = acc[cc][v];
            if constexpr (S == Store::add) r = loadv<8>(cp) + r;
            if constexpr (S == Store::sub) r = loadv<8>(cp) - r;
            _mm512_mask_storeu_pd(cp, keep, r);
          }
          continue;
        }
#endif
        for (int r = lane0; r < W; ++r) {
          if (!Lower || i + W * v + r >= cc) store<S>(cp[r], acc[cc][v][r]);
        }
      }
    }
  }
}

/// C[0:m, 0:NC] (S)= A₁ B₁ᵀ − A₂ B₂ᵀ, NC ≤ kCols columns, m rows of each A. With `lower`, only
/// the entries C(i, c) with i ≥ c are stored (the diagonal block of a symmetric or triangular
/// result). Row blocks of three, two and one vectors (NC = 1: four), the last rows by an
/// overlapping one-vector block (rows computed twice, stored once); fewer rows than one vector
/// of kLanes: four-lane blocks, then scalars below four rows.
template <int NC, Store S, bool Lower>
inline void gemm_nt(Idx m, const NtTerm& t1, const NtTerm& t2, double* __restrict c, Idx ldc) {
  Idx i = 0;
  if constexpr (kLanes == 8) {
    if (m >= 8) {
      if constexpr (NC == 1) {  // a matrix-vector product: four accumulators
        for (; i + 32 <= m; i += 32) gemm_nt_rows<8, 4, NC, S, Lower>(i, t1, t2, c, ldc);
      }
      if constexpr (NC >= 3) {
        for (; i + 24 <= m; i += 24) gemm_nt_rows<8, 3, NC, S, Lower>(i, t1, t2, c, ldc);
      }
      for (; i + 16 <= m; i += 16) gemm_nt_rows<8, 2, NC, S, Lower>(i, t1, t2, c, ldc);
      if (i + 8 <= m) {
        gemm_nt_rows<8, 1, NC, S, Lower>(i, t1, t2, c, ldc);
        i += 8;
      }
      if (i < m) gemm_nt_rows<8, 1, NC, S, Lower>(m - 8, t1, t2, c, ldc, static_cast<int>(8 - (m - i)));
      return;
    }
  }
  if constexpr (NC == 1) {  // a matrix-vector product: four accumulators need 16 rows
    for (; i + 16 <= m; i += 16) gemm_nt_rows<4, 4, NC, S, Lower>(i, t1, t2, c, ldc);
  }
  if constexpr (NC >= 3) {  // twelve rows: 12 accumulators (16 spill, measured)
    for (; i + 12 <= m; i += 12) gemm_nt_rows<4, 3, NC, S, Lower>(i, t1, t2, c, ldc);
  }
  for (; i + 8 <= m; i += 8) gemm_nt_rows<4, 2, NC, S, Lower>(i, t1, t2, c, ldc);
  if (i + 4 <= m) {
    gemm_nt_rows<4, 1, NC, S, Lower>(i, t1, t2, c, ldc);
    i += 4;
  }
  if (i < m && m >= 4) {  // last 1..3 rows: the last four rows, storing the new ones
    gemm_nt_rows<4, 1, NC, S, Lower>(m - 4, t1, t2, c, ldc, static_cast<int>(4 - (m - i)));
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

/// C[0:m, 0:NC] (S)= A₁ B₁ᵀ − A₂ B₂ᵀ for a runtime NC in 1..kCols.
template <Store S, bool Lower>
inline void gemm_nt_cols(Idx nc, Idx m, const NtTerm& t1, const NtTerm& t2, double* c, Idx ldc) {
  switch (nc) {
#if MPC_DENSE_AVX512
    case 8: gemm_nt<8, S, Lower>(m, t1, t2, c, ldc); break;
    case 7: gemm_nt<7, S, Lower>(m, t1, t2, c, ldc); break;
    case 6: gemm_nt<6, S, Lower>(m, t1, t2, c, ldc); break;
    case 5: gemm_nt<5, S, Lower>(m, t1, t2, c, ldc); break;
#endif
    case 4: gemm_nt<4, S, Lower>(m, t1, t2, c, ldc); break;
    case 3: gemm_nt<3, S, Lower>(m, t1, t2, c, ldc); break;
    case 2: gemm_nt<2, S, Lower>(m, t1, t2, c, ldc); break;
    case 1: gemm_nt<1, S, Lower>(m, t1, t2, c, ldc); break;
    default: break;
  }
}

/// C[0:m, 0:n] (S)= A[0:m, 0:K] · Bᵀ, B(c, k) = b[c·bc + k·bk], in column blocks of kCols.
/// With `lower`, C is the lower triangle of a square block (rows of column block j start at j).
template <Store S, bool Lower = false>
inline void gemm_nt(Idx m, Idx n, Idx K, const double* a, Idx lda, const double* b, Idx bc, Idx bk, double* c, Idx ldc) {
  for (Idx j = 0; j < n; j += kCols) {
    const Idx r0 = Lower ? j : 0;
    gemm_nt_cols<S, Lower>(std::min<Idx>(kCols, n - j), m - r0, NtTerm{a + r0, lda, b + j * bc, bc, bk, K}, NtTerm{},
                           c + r0 + j * ldc, ldc);
  }
}

#if MPC_DENSE_AVX512
/// Rows [i, i + 8·NV) of y (S)= A x, the last vector's rows masked by `last` (rows past m are
/// neither read nor written): two sets of accumulators (even and odd columns) halve the FMA
/// dependency chain.
template <int NV, Store S>
inline void gemv_n_rows(Idx i, __mmask8 last, Idx n, const double* __restrict a, Idx lda, const double* __restrict x,
                        double* __restrict y) {
  V8 acc0[NV], acc1[NV];
  for (int v = 0; v < NV; ++v) acc0[v] = acc1[v] = V8{};
  auto column = [&](const double* col, V8 (&acc)[NV], double xk) {
    for (int v = 0; v < NV; ++v) {
      const V8 av = v == NV - 1 ? V8(_mm512_maskz_loadu_pd(last, col + 8 * v)) : loadv<8>(col + 8 * v);
      acc[v] += av * xk;
    }
  };
  const double* col = a + i;
  Idx k = 0;
  for (; k + 2 <= n; k += 2, col += 2 * lda) {
    column(col, acc0, x[k]);
    column(col + lda, acc1, x[k + 1]);
  }
  if (k < n) column(col, acc0, x[k]);
  for (int v = 0; v < NV; ++v) {
    double* yp = y + i + 8 * v;
    const __mmask8 keep = v == NV - 1 ? last : static_cast<__mmask8>(0xFF);
    V8 r = acc0[v] + acc1[v];
    if constexpr (S == Store::add) r = V8(_mm512_maskz_loadu_pd(keep, yp)) + r;
    if constexpr (S == Store::sub) r = V8(_mm512_maskz_loadu_pd(keep, yp)) - r;
    _mm512_mask_storeu_pd(yp, keep, r);
  }
}
#endif

/// y[0:m] (S)= A[0:m, 0:n] x for a column-major A (lda): rows of y in registers over all columns
/// (with AVX-512: up to 32 rows per pass, the last rows by masked loads and stores).
template <Store S>
inline void gemv_n(Idx m, Idx n, const double* __restrict a, Idx lda, const double* __restrict x, double* __restrict y) {
#if MPC_DENSE_AVX512
  for (Idx i = 0; i < m; i += 32) {
    const Idx rows = std::min<Idx>(32, m - i);
    const int tail = static_cast<int>(rows % 8);
    const __mmask8 last = static_cast<__mmask8>(tail == 0 ? 0xFFu : (1u << tail) - 1u);
    switch ((rows + 7) / 8) {
      case 4: gemv_n_rows<4, S>(i, last, n, a, lda, x, y); break;
      case 3: gemv_n_rows<3, S>(i, last, n, a, lda, x, y); break;
      case 2: gemv_n_rows<2, S>(i, last, n, a, lda, x, y); break;
      default: gemv_n_rows<1, S>(i, last, n, a, lda, x, y); break;
    }
  }
#else
  gemm_nt<1, S, false>(m, n, a, lda, x, 0, 1, y, 1);
#endif
}

/// y[0:n] (S)= A[0:m, 0:n]ᵀ x: one dot product per column, in two vectors of partial sums per
/// column and four columns per pass. With AVX-512: sixteen rows per step, the last 1..15 rows by
/// (masked) loads of zeros past the end, and the four columns' partial sums reduced together
/// into one four-lane vector (a per-column horizontal sum costs more than the products at these
/// sizes). Elsewhere: eight rows per step, then four, then scalars.
template <Store S>
inline void gemv_t(Idx m, Idx n, const double* __restrict a, Idx lda, const double* __restrict x, double* __restrict y) {
#if MPC_DENSE_AVX512
  const Idx m16 = m - m % 16;
  const int rem = static_cast<int>(m - m16);
  const __mmask8 k0 = static_cast<__mmask8>(rem >= 8 ? 0xFFu : (1u << rem) - 1u);
  const __mmask8 k1 = static_cast<__mmask8>(rem > 8 ? (1u << (rem - 8)) - 1u : 0u);
  const V8 xt0 = _mm512_maskz_loadu_pd(k0, x + m16), xt1 = _mm512_maskz_loadu_pd(k1, x + m16 + 8);
  auto column = [&](const double* col) {
    V8 s0 = _mm512_maskz_loadu_pd(k0, col + m16) * xt0;
    V8 s1 = _mm512_maskz_loadu_pd(k1, col + m16 + 8) * xt1;
    for (Idx i = 0; i < m16; i += 16) {
      s0 += loadv<8>(col + i) * loadv<8>(x + i);
      s1 += loadv<8>(col + i + 8) * loadv<8>(x + i + 8);
    }
    const V8 t = s0 + s1;
    return V4(_mm512_castpd512_pd256(t)) + V4(_mm512_extractf64x4_pd(t, 1));
  };
  Idx j = 0;
  for (; j + 4 <= n; j += 4) {
    const double* col = a + j * lda;
    const V4 c0 = column(col), c1 = column(col + lda), c2 = column(col + 2 * lda), c3 = column(col + 3 * lda);
    // [Σc0, Σc1, Σc2, Σc3]: pairwise sums within 128-bit halves, then the two halves.
    const __m256d h01 = _mm256_hadd_pd(c0, c1), h23 = _mm256_hadd_pd(c2, c3);
    const V4 r = V4(_mm256_permute2f128_pd(h01, h23, 0x20)) + V4(_mm256_permute2f128_pd(h01, h23, 0x31));
    if constexpr (S == Store::assign) {
      store4(y + j, r);
    } else if constexpr (S == Store::add) {
      store4(y + j, load4(y + j) + r);
    } else {
      store4(y + j, load4(y + j) - r);
    }
  }
  for (; j < n; ++j) {
    const V4 c = column(a + j * lda);
    store<S>(y[j], (c[0] + c[1]) + (c[2] + c[3]));
  }
#else  // four lanes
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
#endif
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

#if MPC_DENSE_AVX512
/// x[0:nb] ← B x[0:nb] for one matrix of an inv_blocks entry (B 8 x 8 column-major, nb ≤ 8):
/// the diagonal-block step of trsv_ln / trsv_lt, two accumulators over the columns.
inline void inv_block_product(Idx nb, const double* __restrict b, double* __restrict x) {
  V8 a0{}, a1{};
  for (Idx c = 0; c < nb; c += 2) {
    a0 += loadv<8>(b + 8 * c) * x[c];
    if (c + 1 < nb) a1 += loadv<8>(b + 8 * (c + 1)) * x[c + 1];
  }
  _mm512_mask_storeu_pd(x, static_cast<__mmask8>(nb >= 8 ? 0xFFu : (1u << nb) - 1u), a0 + a1);
}
#endif

/// x ← L⁻¹ x (forward substitution), L lower triangular n x n with a nonzero diagonal; with
/// inv_diag (1 / L(i, i), as potrf_l can write it) multiplications replace the divisions, which
/// are on the substitution's dependency chain; with inv_blocks (potrf_l's, AVX-512) the diagonal
/// blocks are products with their inverses (2–3x faster at n = 8..40, measured).
inline void trsv_ln(Idx n, const double* __restrict l, Idx ldl, double* __restrict x,
                    const double* __restrict inv_diag = nullptr,
                    [[maybe_unused]] const double* __restrict inv_blocks = nullptr) {
#if MPC_DENSE_AVX512
  if (inv_blocks) {  // blocks of eight: x_b ← L_bb⁻¹ x_b (a product), then the rows below
    for (Idx j = 0; j < n; j += 8, inv_blocks += kInvBlock) {
      const Idx nb = std::min<Idx>(8, n - j);
      inv_block_product(nb, inv_blocks, x + j);
      if (j + nb < n) gemv_n<Store::sub>(n - j - nb, nb, l + (j + nb) + j * ldl, ldl, x + j, x + j + nb);
    }
    return;
  }
#endif
  for (Idx j = 0; j < n; j += 4) {
    const Idx nb = std::min<Idx>(4, n - j);
    for (Idx c = 0; c < nb; ++c) {
      const double* col = l + (j + c) * ldl;
      if (inv_diag) {
        x[j + c] *= inv_diag[j + c];
      } else {
        x[j + c] /= col[j + c];
      }
      for (Idx r = c + 1; r < nb; ++r) x[j + r] -= col[j + r] * x[j + c];
    }
    if (j + nb < n) gemv_n<Store::sub>(n - j - nb, nb, l + (j + nb) + j * ldl, ldl, x + j, x + j + nb);
  }
}

/// x ← L⁻ᵀ x (backward substitution), L lower triangular n x n with a nonzero diagonal;
/// inv_diag and inv_blocks as for trsv_ln.
inline void trsv_lt(Idx n, const double* __restrict l, Idx ldl, double* __restrict x,
                    const double* __restrict inv_diag = nullptr,
                    [[maybe_unused]] const double* __restrict inv_blocks = nullptr) {
#if MPC_DENSE_AVX512
  if (inv_blocks) {  // blocks of eight from the last: the rows below, then x_b ← L_bb⁻ᵀ x_b
    for (Idx j = n > 0 ? (n - 1) / 8 * 8 : -8; j >= 0; j -= 8) {
      const Idx nb = std::min<Idx>(8, n - j);
      if (j + nb < n) gemv_t<Store::sub>(n - j - nb, nb, l + (j + nb) + j * ldl, ldl, x + j + nb, x + j);
      inv_block_product(nb, inv_blocks + j / 8 * kInvBlock + 64, x + j);  // (L_bb⁻¹)ᵀ
    }
    return;
  }
#endif
  Idx j = n - n % 4;
  if (j == n) j -= 4;
  for (; j >= 0; j -= 4) {
    const Idx nb = std::min<Idx>(4, n - j);
    if (j + nb < n) gemv_t<Store::sub>(n - j - nb, nb, l + (j + nb) + j * ldl, ldl, x + j + nb, x + j);
    for (Idx c = nb - 1; c >= 0; --c) {
      const double* col = l + (j + c) * ldl;
      double s = x[j + c];
      for (Idx r = c + 1; r < nb; ++r) s -= col[j + r] * x[j + r];
      x[j + c] = inv_diag ? s * inv_diag[j + c] : s / col[j + c];
    }
  }
}

#if MPC_DENSE_AVX512
/// The in-block step of potrf_l with AVX-512: factors a panel of nb ≤ 8 columns and mm ≥ nb
/// rows (column-major, ld; its update already applied) in place, in registers. The 8 x 8
/// diagonal block is one vector per column (lanes = rows): right-looking with the unscaled
/// column and 1 / d, as in the scalar loop below; each further block of eight rows is then one
/// vector per column solved against it (L_21 = W_21 L_11⁻ᵀ: a forward substitution over the
/// columns with the diagonal block's entries broadcast). Replaces the scalar loop's short
/// variable-length passes over memory (panel factor nx + nu = 30 / 60: −12 / −8 %, measured).
/// Lanes above the diagonal are loaded as zeros and never stored. False at a pivot that is not
/// positive (or NaN).
inline bool potrf_panel8(Idx mm, Idx nb, double* __restrict p, Idx ld, double* __restrict inv_diag,
                         double* __restrict inv_block) {
  const unsigned rows0 = mm >= 8 ? 0xFFu : (1u << mm) - 1u;
  V8 X[8];
  double iv[8] = {};  // entries nb.. are neither set nor read (zero: GCC cannot tell)
#pragma GCC unroll 8
  for (int c = 0; c < 8; ++c) {
    X[c] = c < nb ? V8(_mm512_maskz_loadu_pd(static_cast<__mmask8>(rows0 & (0xFFu << c)), p + c * ld)) : V8{};
  }
#pragma GCC unroll 8
  for (int c = 0; c < 8; ++c) {
    if (c < nb) {
      const double d = X[c][c];
      if (!(d > 0.0)) return false;
      const double id = 1.0 / d;
#pragma GCC unroll 8
      for (int c2 = c + 1; c2 < 8; ++c2) {
        if (c2 < nb) X[c2] -= X[c] * (X[c][c2] * id);
      }
      const double s = std::sqrt(d);
      iv[c] = s * id;
      X[c] *= iv[c];
      X[c][c] = s;
    }
  }
#pragma GCC unroll 8
  for (int c = 0; c < 8; ++c) {
    if (c < nb) {
      _mm512_mask_storeu_pd(p + c * ld, static_cast<__mmask8>(rows0 & (0xFFu << c)), X[c]);
      if (inv_diag) inv_diag[c] = iv[c];
    }
  }
  if (inv_block) {
    // Rows of L11⁻¹ by forward substitution on the identity, one vector per row (lanes =
    // columns): Y_i = (e_i − Σ_{l<i} L(i, l) Y_l) / L(i, i); stored as the columns of
    // (L11⁻¹)ᵀ, then transposed into L11⁻¹.
    double* __restrict yt = inv_block + 64;
    V8 Y[8];
#pragma GCC unroll 8
    for (int i = 0; i < 8; ++i) {
      V8 acc{};
      if (i < nb) {
        acc[i] = 1.0;
#pragma GCC unroll 8
        for (int l = 0; l < i; ++l) acc -= Y[l] * p[i + l * ld];
        acc *= iv[i];
      }
      Y[i] = acc;
      storev<8>(yt + 8 * i, acc);
    }
    for (int c = 0; c < 8; ++c) {
      for (int r = 0; r < 8; ++r) inv_block[8 * c + r] = yt[8 * r + c];
    }
  }
  for (Idx r = 8; r < mm; r += 8) {
    const __mmask8 rows = mm - r >= 8 ? static_cast<__mmask8>(0xFF) : static_cast<__mmask8>((1u << (mm - r)) - 1u);
    V8 Y[8];
#pragma GCC unroll 8
    for (int c = 0; c < 8; ++c) Y[c] = c < nb ? V8(_mm512_maskz_loadu_pd(rows, p + r + c * ld)) : V8{};
#pragma GCC unroll 8
    for (int c = 0; c < 8; ++c) {
      if (c < nb) {
        Y[c] *= iv[c];
#pragma GCC unroll 8
        for (int c2 = c + 1; c2 < 8; ++c2) {
          if (c2 < nb) Y[c2] -= Y[c] * X[c][c2];
        }
      }
    }
#pragma GCC unroll 8
    for (int c = 0; c < 8; ++c) {
      if (c < nb) _mm512_mask_storeu_pd(p + r + c * ld, rows, Y[c]);
    }
  }
  return true;
}
#endif

/// In-place Cholesky factor of the first `ncols` columns of the symmetric m x m matrix
/// W + M Mᵀ (W: lower triangle, ld; M: m x K column-major, ldm; K = 0: W alone): on return
/// W[:, 0:ncols] holds the first columns of L with W + M Mᵀ = L Lᵀ (ncols = m: the whole factor;
/// ncols < m: L_11 and L_21 = (W + M Mᵀ)_21 L_11⁻ᵀ, W_22 untouched — it does not get M Mᵀ).
/// Left-looking in column blocks of kCols, the rank update fused into each block's update.
/// False (W partly overwritten) at a pivot that is not positive (or NaN). The strict upper
/// triangle is neither read nor written. inv_diag (optional, ncols entries): 1 / L(j, j);
/// inv_blocks (optional, inv_blocks_size(ncols) doubles, AVX-512 only): see kInvBlock.
inline bool potrf_l(Idx m, Idx ncols, double* w, Idx ldw, const double* M = nullptr, Idx ldm = 0, Idx K = 0,
                    double* inv_diag = nullptr, [[maybe_unused]] double* inv_blocks = nullptr) {
  for (Idx j = 0; j < ncols; j += kCols) {
    const Idx nb = std::min<Idx>(kCols, ncols - j);
    double* wj = w + j + j * ldw;  // W[j, j]
    // W[j:, j:j+nb] += M[j:, :] M[j:j+nb, :]ᵀ − L[j:, 0:j] L[j:j+nb, 0:j]ᵀ (lower part of the
    // diagonal block).
    const NtTerm rank{M + j, ldm, M + j, 1, ldm, K};
    const NtTerm left{w + j, ldw, w + j, 1, ldw, j};
    gemm_nt_cols<Store::add, true>(nb, m - j, rank, left, wj, ldw);
#if MPC_DENSE_AVX512
    if (!potrf_panel8(m - j, nb, wj, ldw, inv_diag ? inv_diag + j : nullptr,
                      inv_blocks ? inv_blocks + j / 8 * kInvBlock : nullptr)) {
      return false;
    }
#else
    // Factor the block's columns, right-looking inside the block. The later columns are
    // updated with the unscaled column and 1 / d (W_c2 −= W_c W(c2, c) / d, which equals
    // L_c L(c2, c)): the chain from one pivot to the next is then one division and an FMA, and
    // the square root and the column's scaling by 1 / √d = √d / d run beside it.
    for (Idx c = 0; c < nb; ++c) {
      double* col = wj + c * ldw;  // column j + c from row j
      const double d = col[c];
      if (!(d > 0.0)) return false;
      const double id = 1.0 / d;
      for (Idx c2 = c + 1; c2 < nb; ++c2) {
        double* col2 = wj + c2 * ldw;
        const double f = col[c2] * id;
        for (Idx i = c2; i < m - j; ++i) col2[i] -= col[i] * f;
      }
      const double s = std::sqrt(d), inv = s * id;
      col[c] = s;
      if (inv_diag) inv_diag[j + c] = inv;
      for (Idx i = c + 1; i < m - j; ++i) col[i] *= inv;
    }
#endif
  }
  return true;
}

/// C[0:m, 0:n] = A[0:m, 0:n] · L for a lower-triangular n x n L whose strict upper triangle
/// holds zeros (it is read): column block j of C takes the columns j.. of A.
inline void trmm_rl(Idx m, Idx n, const double* a, Idx lda, const double* l, Idx ldl, double* c, Idx ldc) {
  for (Idx j = 0; j < n; j += kCols) {
    const Idx nb = std::min<Idx>(kCols, n - j);
    // B(cc, k) = L(j + k, j + cc): the columns j.. of L from their diagonal.
    const NtTerm t{a + j * lda, lda, l + j + j * ldl, ldl, 1, n - j};
    gemm_nt_cols<Store::assign, false>(nb, m, t, NtTerm{}, c + j * ldc, ldc);
  }
}

/// This variant's entry points.
inline constexpr DenseKernels table(const char* name) {
  DenseKernels k{};
  k.name = name;
  k.inv_blocks = MPC_DENSE_AVX512 != 0;
  k.gemv_n[0] = &gemv_n<Store::assign>;
  k.gemv_n[1] = &gemv_n<Store::add>;
  k.gemv_n[2] = &gemv_n<Store::sub>;
  k.gemv_t[0] = &gemv_t<Store::assign>;
  k.gemv_t[1] = &gemv_t<Store::add>;
  k.gemv_t[2] = &gemv_t<Store::sub>;
  k.trmv_ln[0] = &trmv_ln<Store::assign>;
  k.trmv_ln[1] = &trmv_ln<Store::add>;
  k.trmv_ln[2] = &trmv_ln<Store::sub>;
  k.trmv_lt[0] = &trmv_lt<Store::assign>;
  k.trmv_lt[1] = &trmv_lt<Store::add>;
  k.trmv_lt[2] = &trmv_lt<Store::sub>;
  k.gemm_nt[0][0] = &gemm_nt<Store::assign, false>;
  k.gemm_nt[1][0] = &gemm_nt<Store::add, false>;
  k.gemm_nt[2][0] = &gemm_nt<Store::sub, false>;
  k.gemm_nt[0][1] = &gemm_nt<Store::assign, true>;
  k.gemm_nt[1][1] = &gemm_nt<Store::add, true>;
  k.gemm_nt[2][1] = &gemm_nt<Store::sub, true>;
  k.trmm_rl = &trmm_rl;
  k.trsv_ln = &trsv_ln;
  k.trsv_lt = &trsv_lt;
  k.potrf_l = &potrf_l;
  return k;
}
