// Small dense kernels for the solvers' hot paths (internal header): matrix-vector products,
// triangular products and solves, a rank-k update and a Cholesky factor on column-major
// storage with a leading dimension, for the sizes of MPC stages (a few to ~100 rows).
//
// At these sizes the general BLAS-style kernels spend more time dispatching and packing than
// computing; these are loops on GCC/Clang vector types (four doubles: one AVX register, two SSE
// ones without AVX; eight with AVX-512) whose bodies are in dense_kernels.inc. They are compiled
// once per instruction-set variant in dense_kernels.cpp: "generic" (the build's own flags: the
// x86-64 baseline unless MPCSTUDIO_NATIVE), on x86-64 also "avx2" (AVX2/FMA, four-lane) and
// "avx512" (AVX-512F/VL/DQ/BW: eight-row vectors, eight-column passes, the diagonal blocks'
// inverses in potrf_l / trsv_*). The widest one the CPU and OS support is chosen once per
// process, on first use; the environment variable MPCSTUDIO_KERNELS=generic|avx2|avx512 caps
// it (auto or unset: the widest). The functions below forward to the chosen variant through a
// table of function pointers (one load and an indirect call: no measurable cost, see README).
//
// Triangular routines read only the lower triangle of L, but the column blocks also touch the
// strict upper triangle of each 4 x 4 diagonal block: it must hold zeros (they keep it so).
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <cstddef>
#include <span>
#include <type_traits>

namespace mpc::detail {

using Idx = Eigen::Index;
static_assert(std::is_same_v<Idx, std::ptrdiff_t>, "the dense kernels take std::ptrdiff_t indices");

/// How a kernel stores its result C: C = R, C += R or C −= R.
enum class Store { assign, add, sub };

/// The "avx512" variant's potrf_l can also keep the inverse of each diagonal 8 x 8 block of L
/// (`inv_blocks`), which turns the diagonal blocks of trsv_ln / trsv_lt into products instead
/// of substitutions (no dependency chain from one entry to the next): per block of eight
/// columns kInvBlock doubles, L11⁻¹ then (L11⁻¹)ᵀ, each 8 x 8 column-major, zero beyond the
/// block's columns. The other variants neither write nor read them (DenseKernels::inv_blocks).
inline constexpr Eigen::Index kInvBlock = 128;
/// Doubles of inv_blocks for a factor of n columns.
inline constexpr Eigen::Index inv_blocks_size(Eigen::Index n) { return (n + 7) / 8 * kInvBlock; }

/// One variant's entry points; [s] is the Store (assign, add, sub), gemm_nt's [s][lower].
struct DenseKernels {
  using Mv = void (*)(Idx m, Idx n, const double* a, Idx lda, const double* x, double* y);
  using Tr = void (*)(Idx n, const double* l, Idx ldl, const double* x, double* y);
  using Gemm = void (*)(Idx m, Idx n, Idx K, const double* a, Idx lda, const double* b, Idx bc, Idx bk, double* c,
                        Idx ldc);
  using Trmm = void (*)(Idx m, Idx n, const double* a, Idx lda, const double* l, Idx ldl, double* c, Idx ldc);
  using Trsv = void (*)(Idx n, const double* l, Idx ldl, double* x, const double* inv_diag, const double* inv_blocks);
  using Potrf = bool (*)(Idx m, Idx ncols, double* w, Idx ldw, const double* M, Idx ldm, Idx K, double* inv_diag,
                         double* inv_blocks);

  const char* name = nullptr;  ///< "generic", "avx2" or "avx512"
  bool inv_blocks = false;     ///< potrf_l writes inv_blocks and trsv_* read them
  Mv gemv_n[3] = {}, gemv_t[3] = {};
  Tr trmv_ln[3] = {}, trmv_lt[3] = {};
  Gemm gemm_nt[3][2] = {};
  Trmm trmm_rl = nullptr;
  Trsv trsv_ln = nullptr, trsv_lt = nullptr;
  Potrf potrf_l = nullptr;
};

/// The variants compiled into this build that this CPU and OS can run, narrowest ("generic")
/// first.
std::span<const DenseKernels* const> dense_kernel_variants();
/// The variant MPCSTUDIO_KERNELS = `request` selects: the widest of dense_kernel_variants() not
/// wider than the one named ("generic", "avx2", "avx512"); nullptr, "" or "auto": the widest.
/// nullptr for a value it does not know.
const DenseKernels* dense_kernels_for(const char* request);

/// The chosen variant (nullptr until the first use).
extern constinit std::atomic<const DenseKernels*> g_dense_kernels;
/// Chooses the variant from MPCSTUDIO_KERNELS (an unknown value: a warning, then the widest)
/// and stores it in g_dense_kernels.
const DenseKernels& choose_dense_kernels() noexcept;

/// The variant in use.
inline const DenseKernels& dense_kernels() noexcept {
  const DenseKernels* k = g_dense_kernels.load(std::memory_order_relaxed);
  if (__builtin_expect(k != nullptr, 1)) return *k;
  return choose_dense_kernels();
}

/// y[0:m] (S)= A[0:m, 0:n] x for a column-major A (lda): rows of y in registers over all columns
/// (with AVX-512: up to 32 rows per pass, the last rows by masked loads and stores).
template <Store S>
inline void gemv_n(Idx m, Idx n, const double* a, Idx lda, const double* x, double* y) {
  dense_kernels().gemv_n[static_cast<int>(S)](m, n, a, lda, x, y);
}

/// y[0:n] (S)= A[0:m, 0:n]ᵀ x: one dot product per column, in two vectors of partial sums per
/// column and four columns per pass.
template <Store S>
inline void gemv_t(Idx m, Idx n, const double* a, Idx lda, const double* x, double* y) {
  dense_kernels().gemv_t[static_cast<int>(S)](m, n, a, lda, x, y);
}

/// y[0:n] (S)= L x, L lower triangular n x n (column blocks of four from their diagonal).
template <Store S>
inline void trmv_ln(Idx n, const double* l, Idx ldl, const double* x, double* y) {
  dense_kernels().trmv_ln[static_cast<int>(S)](n, l, ldl, x, y);
}

/// y[0:n] (S)= Lᵀ x, L lower triangular n x n.
template <Store S>
inline void trmv_lt(Idx n, const double* l, Idx ldl, const double* x, double* y) {
  dense_kernels().trmv_lt[static_cast<int>(S)](n, l, ldl, x, y);
}

/// C[0:m, 0:n] (S)= A[0:m, 0:K] · Bᵀ, B(c, k) = b[c·bc + k·bk] (any strides: B can be a row
/// block, a column block or the transpose of either), in column blocks of four (eight with
/// AVX-512). With `Lower`, C is the lower triangle of a square block (rows of column block j
/// start at j; only the entries C(i, c) with i ≥ c are stored).
template <Store S, bool Lower = false>
inline void gemm_nt(Idx m, Idx n, Idx K, const double* a, Idx lda, const double* b, Idx bc, Idx bk, double* c,
                    Idx ldc) {
  dense_kernels().gemm_nt[static_cast<int>(S)][Lower ? 1 : 0](m, n, K, a, lda, b, bc, bk, c, ldc);
}

/// C[0:m, 0:n] = A[0:m, 0:n] · L for a lower-triangular n x n L whose strict upper triangle
/// holds zeros (it is read): column block j of C takes the columns j.. of A.
inline void trmm_rl(Idx m, Idx n, const double* a, Idx lda, const double* l, Idx ldl, double* c, Idx ldc) {
  dense_kernels().trmm_rl(m, n, a, lda, l, ldl, c, ldc);
}

/// x ← L⁻¹ x (forward substitution), L lower triangular n x n with a nonzero diagonal; with
/// inv_diag (1 / L(i, i), as potrf_l can write it) multiplications replace the divisions, which
/// are on the substitution's dependency chain; with inv_blocks (potrf_l's, "avx512" only) the
/// diagonal blocks are products with their inverses (2–3x faster at n = 8..40, measured).
inline void trsv_ln(Idx n, const double* l, Idx ldl, double* x, const double* inv_diag = nullptr,
                    const double* inv_blocks = nullptr) {
  dense_kernels().trsv_ln(n, l, ldl, x, inv_diag, inv_blocks);
}

/// x ← L⁻ᵀ x (backward substitution), L lower triangular n x n with a nonzero diagonal;
/// inv_diag and inv_blocks as for trsv_ln.
inline void trsv_lt(Idx n, const double* l, Idx ldl, double* x, const double* inv_diag = nullptr,
                    const double* inv_blocks = nullptr) {
  dense_kernels().trsv_lt(n, l, ldl, x, inv_diag, inv_blocks);
}

/// In-place Cholesky factor of the first `ncols` columns of the symmetric m x m matrix
/// W + M Mᵀ (W: lower triangle, ld; M: m x K column-major, ldm; K = 0: W alone): on return
/// W[:, 0:ncols] holds the first columns of L with W + M Mᵀ = L Lᵀ (ncols = m: the whole factor;
/// ncols < m: L_11 and L_21 = (W + M Mᵀ)_21 L_11⁻ᵀ, W_22 untouched — it does not get M Mᵀ).
/// Left-looking in column blocks, the rank update fused into each block's update. False (W
/// partly overwritten) at a pivot that is not positive (or NaN). The strict upper triangle is
/// neither read nor written. inv_diag (optional, ncols entries): 1 / L(j, j); inv_blocks
/// (optional, inv_blocks_size(ncols) doubles, written by "avx512" only): see kInvBlock.
inline bool potrf_l(Idx m, Idx ncols, double* w, Idx ldw, const double* M = nullptr, Idx ldm = 0, Idx K = 0,
                    double* inv_diag = nullptr, double* inv_blocks = nullptr) {
  return dense_kernels().potrf_l(m, ncols, w, ldw, M, ldm, K, inv_diag, inv_blocks);
}

/// y = M x (accumulate: y += M x) for a column-major M (r x c).
inline void mv(const Eigen::MatrixXd& M, const double* x, double* y, bool accumulate = false) {
  if (accumulate) {
    gemv_n<Store::add>(M.rows(), M.cols(), M.data(), M.rows(), x, y);
  } else {
    gemv_n<Store::assign>(M.rows(), M.cols(), M.data(), M.rows(), x, y);
  }
}

}  // namespace mpc::detail
