// Sparse LDLᵀ: ordering, symbolic analysis (elimination tree, column counts of L) and an
// up-looking numeric factorization that forms L one row at a time:
//   row k of L D solves  L_{0:k,0:k} (D lₖ) = c_{0:k,k},   d_k = c_kk − Σ_j l_kj² d_j
// The nonzeros of row k of L are the nodes on the elimination-tree paths from the nonzero rows
// of column k of C (upper part) up to k, so each row costs only its own nonzeros.
// When the fill is large, a supernodal left-looking factorization replaces it: supernode s
// (columns J, rows R ⊇ J, dense block L_{R,J}) first receives from every earlier supernode d
// with rows in J the update  L_{R,J} −= L_{R,d} D_d L_{J,d}ᵀ  (a dense product, scattered
// through the row map of R), then is factored densely in column blocks of kPanel.
#include "mpc/linalg/ldl.hpp"

#include <Eigen/OrderingMethods>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include "mpc/common/error.hpp"

namespace mpc {

namespace {

void check_upper_pattern(const SparseMatrix& K) {
  if (K.rows() != K.cols()) {
    throw InputError("ldl.K", "must be square, got " + std::to_string(K.rows()) + " x " + std::to_string(K.cols()));
  }
  if (!K.isCompressed()) throw InputError("ldl.K", "must be compressed");
  const int* outer = K.outerIndexPtr();
  const int* inner = K.innerIndexPtr();
  for (int j = 0; j < K.cols(); ++j) {
    for (int p = outer[j]; p < outer[j + 1]; ++p) {
      if (inner[p] > j) {
        throw InputError("ldl.K", "must be upper triangular: entry (" + std::to_string(inner[p]) + ", " +
                                      std::to_string(j) + ") is below the diagonal");
      }
      if (p > outer[j] && inner[p] <= inner[p - 1]) {
        throw InputError("ldl.K", "row indices of column " + std::to_string(j) + " are not sorted and unique");
      }
    }
  }
}

/// Column blocks of the dense factorization inside a supernode.
constexpr int kPanel = 32;
/// Cache blocking of rank_update(): rows and inner dimension per block.
constexpr int kBlockM = 132;
constexpr int kBlockK = 128;

// Without AVX, GCC notes that four-double vectors are passed and returned in memory (-Wpsabi);
// the functions that take or return them have internal linkage: no call crosses an ABI boundary.
#pragma GCC diagnostic ignored "-Wpsabi"
/// Four doubles, a SIMD register where the target has one (GCC/Clang vector extension).
typedef double Vec4 __attribute__((vector_size(32)));

inline Vec4 load4(const double* p) {
  Vec4 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void sub_store4(double* p, Vec4 v, bool assign) {
  Vec4 c;
  if (assign) {
    c = -v;
  } else {
    std::memcpy(&c, p, sizeof c);
    c -= v;
  }
  std::memcpy(p, &c, sizeof c);
}

/// C −= A diag(d) Bᵀ (assign: C = −A diag(d) Bᵀ), all column-major: C is m x n (leading
/// dimension ldc), A is m x k (lda), B is n x k (ldb), d has k ≥ 1 entries. coef: 4 kBlockK
/// doubles. Blocked over rows and k so that a kBlockM x kBlockK block of A stays in cache while
/// every group of 4 columns of C is updated from it, with a 12 x 4 block of C in registers.
void rank_update(int m, int n, int k, const double* A, int lda, const double* B, int ldb, const double* d, double* C,
                 int ldc, bool assign, double* coef) {
  for (int p0 = 0; p0 < k; p0 += kBlockK) {
    const int p1 = std::min(k, p0 + kBlockK);
    const bool first = assign && p0 == 0;
    for (int i0 = 0; i0 < m; i0 += kBlockM) {
      const int i1 = std::min(m, i0 + kBlockM);
      for (int j0 = 0; j0 < n; j0 += 4) {
        const int nj = std::min(4, n - j0);
        for (int p = p0; p < p1; ++p) {
          double* c = coef + 4 * (p - p0);
          for (int jj = 0; jj < 4; ++jj) {
            c[jj] = jj < nj ? B[j0 + jj + static_cast<std::size_t>(p) * ldb] * d[p] : 0.0;
          }
        }
        double* cols[4];
        for (int jj = 0; jj < 4; ++jj) cols[jj] = C + static_cast<std::size_t>(j0 + std::min(jj, nj - 1)) * ldc;
        int i = i0;
        for (; i + 12 <= i1; i += 12) {
          Vec4 a00 = {}, a01 = {}, a02 = {}, a10 = {}, a11 = {}, a12 = {};
          Vec4 a20 = {}, a21 = {}, a22 = {}, a30 = {}, a31 = {}, a32 = {};
          const double* a = A + i + static_cast<std::size_t>(p0) * lda;
          const double* c = coef;
          for (int p = p0; p < p1; ++p, a += lda, c += 4) {
            const Vec4 x0 = load4(a);
            const Vec4 x1 = load4(a + 4);
            const Vec4 x2 = load4(a + 8);
            const double b0 = c[0], b1 = c[1], b2 = c[2], b3 = c[3];
            a00 += x0 * b0;
            a01 += x1 * b0;
            a02 += x2 * b0;
            a10 += x0 * b1;
            a11 += x1 * b1;
            a12 += x2 * b1;
            a20 += x0 * b2;
            a21 += x1 * b2;
            a22 += x2 * b2;
            a30 += x0 * b3;
            a31 += x1 * b3;
            a32 += x2 * b3;
          }
          // Columns beyond n alias the last one; they are stored first so the real one wins.
          if (nj > 3) {
            sub_store4(cols[3] + i, a30, first);
            sub_store4(cols[3] + i + 4, a31, first);
            sub_store4(cols[3] + i + 8, a32, first);
          }
          if (nj > 2) {
            sub_store4(cols[2] + i, a20, first);
            sub_store4(cols[2] + i + 4, a21, first);
            sub_store4(cols[2] + i + 8, a22, first);
          }
          if (nj > 1) {
            sub_store4(cols[1] + i, a10, first);
            sub_store4(cols[1] + i + 4, a11, first);
            sub_store4(cols[1] + i + 8, a12, first);
          }
          sub_store4(cols[0] + i, a00, first);
          sub_store4(cols[0] + i + 4, a01, first);
          sub_store4(cols[0] + i + 8, a02, first);
        }
        for (; i + 4 <= i1; i += 4) {
          Vec4 a0 = {}, a1 = {}, a2 = {}, a3 = {};
          const double* a = A + i + static_cast<std::size_t>(p0) * lda;
          const double* c = coef;
          for (int p = p0; p < p1; ++p, a += lda, c += 4) {
            const Vec4 x0 = load4(a);
            a0 += x0 * c[0];
            a1 += x0 * c[1];
            a2 += x0 * c[2];
            a3 += x0 * c[3];
          }
          if (nj > 3) sub_store4(cols[3] + i, a3, first);
          if (nj > 2) sub_store4(cols[2] + i, a2, first);
          if (nj > 1) sub_store4(cols[1] + i, a1, first);
          sub_store4(cols[0] + i, a0, first);
        }
        for (; i < i1; ++i) {
          double s[4] = {0.0, 0.0, 0.0, 0.0};
          for (int p = p0; p < p1; ++p) {
            const double x = A[i + static_cast<std::size_t>(p) * lda];
            const double* c = coef + 4 * (p - p0);
            for (int jj = 0; jj < 4; ++jj) s[jj] += x * c[jj];
          }
          for (int jj = 0; jj < nj; ++jj) cols[jj][i] = first ? -s[jj] : cols[jj][i] - s[jj];
        }
      }
    }
  }
}

}  // namespace

void SparseLdl::analyze(const SparseMatrix& K_upper, Ordering ordering) {
  check_upper_pattern(K_upper);
  const int n = static_cast<int>(K_upper.cols());
  perm_.assign(static_cast<std::size_t>(n), 0);
  if (ordering == Ordering::amd && n > 0) {
    // AMD on the symmetric pattern: perm.indices()[k] is the index in K of the k-th pivot.
    Eigen::AMDOrdering<int> amd;
    Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> perm;
    amd(K_upper.selfadjointView<Eigen::Upper>(), perm);
    for (int k = 0; k < n; ++k) perm_[static_cast<std::size_t>(k)] = perm.indices()[k];
  } else {
    for (int k = 0; k < n; ++k) perm_[static_cast<std::size_t>(k)] = k;
  }
  analyze_with_permutation(K_upper);
}

void SparseLdl::analyze(const SparseMatrix& K_upper, const std::vector<int>& perm) {
  check_upper_pattern(K_upper);
  const int n = static_cast<int>(K_upper.cols());
  if (static_cast<int>(perm.size()) != n) {
    throw InputError("ldl.perm", "expected " + std::to_string(n) + " entries, got " + std::to_string(perm.size()));
  }
  std::vector<char> seen(static_cast<std::size_t>(n), 0);
  for (int v : perm) {
    if (v < 0 || v >= n || seen[static_cast<std::size_t>(v)]) {
      throw InputError("ldl.perm", "is not a permutation of 0.." + std::to_string(n - 1));
    }
    seen[static_cast<std::size_t>(v)] = 1;
  }
  perm_ = perm;
  analyze_with_permutation(K_upper);
}

void SparseLdl::analyze_with_permutation(const SparseMatrix& K) {
  const auto un = static_cast<std::size_t>(K.cols());
  n_ = static_cast<int>(K.cols());
  analyzed_ = false;
  factored_ = false;
  positive_pivots_ = negative_pivots_ = 0;
  k_outer_.assign(K.outerIndexPtr(), K.outerIndexPtr() + n_ + 1);
  k_inner_.assign(K.innerIndexPtr(), K.innerIndexPtr() + K.nonZeros());
  permute_pattern(K);
  const std::vector<int> counts = elimination_tree();
  choose_method(counts);
  d_.assign(un, 0.0);
  d_inv_.assign(un, 0.0);
  work_x_.assign(un, 0.0);
  sn_first_.clear();
  if (method_ == Method::supernodal) {
    release_simplicial();
    analyze_supernodal(counts);
  } else {
    release_supernodal();
    analyze_simplicial(counts);
  }
  analyzed_ = true;
}

void SparseLdl::permute_pattern(const SparseMatrix& K) {
  const int n = n_;
  const int nnz = static_cast<int>(K.nonZeros());
  const auto un = static_cast<std::size_t>(n);
  const int* k_outer = K.outerIndexPtr();
  const int* k_inner = K.innerIndexPtr();
  iperm_.assign(un, 0);
  for (int k = 0; k < n; ++k) iperm_[static_cast<std::size_t>(perm_[static_cast<std::size_t>(k)])] = k;

  // C = Π K Πᵀ (upper): entry (i, j) of K, i ≤ j, lands at (min, max) of (iperm i, iperm j).
  c_outer_.assign(un + 1, 0);
  for (int j = 0; j < n; ++j) {
    for (int p = k_outer[j]; p < k_outer[j + 1]; ++p) {
      const int ci = iperm_[static_cast<std::size_t>(k_inner[p])];
      const int cj = iperm_[static_cast<std::size_t>(j)];
      ++c_outer_[static_cast<std::size_t>(std::max(ci, cj)) + 1];
    }
  }
  for (int j = 0; j < n; ++j) c_outer_[static_cast<std::size_t>(j) + 1] += c_outer_[static_cast<std::size_t>(j)];
  c_inner_.assign(static_cast<std::size_t>(nnz), 0);
  c_values_.assign(static_cast<std::size_t>(nnz), 0.0);
  k_to_c_.assign(static_cast<std::size_t>(nnz), 0);
  std::vector<int> next(c_outer_.begin(), c_outer_.end() - 1);
  for (int j = 0; j < n; ++j) {
    for (int p = k_outer[j]; p < k_outer[j + 1]; ++p) {
      const int ci = iperm_[static_cast<std::size_t>(k_inner[p])];
      const int cj = iperm_[static_cast<std::size_t>(j)];
      const int col = std::max(ci, cj);
      const int slot = next[static_cast<std::size_t>(col)]++;
      c_inner_[static_cast<std::size_t>(slot)] = std::min(ci, cj);
      k_to_c_[static_cast<std::size_t>(p)] = slot;
    }
  }
}

std::vector<int> SparseLdl::elimination_tree() {
  // Row k of L has a nonzero in every column met on the tree paths from the rows i < k of
  // column k of C up to k; each path stops at the first node already visited for this row.
  const int n = n_;
  const auto un = static_cast<std::size_t>(n);
  parent_.assign(un, -1);
  work_flag_.assign(un, -1);
  std::vector<int> counts(un, 0);
  for (int k = 0; k < n; ++k) {
    work_flag_[static_cast<std::size_t>(k)] = k;
    for (int p = c_outer_[static_cast<std::size_t>(k)]; p < c_outer_[static_cast<std::size_t>(k) + 1]; ++p) {
      int i = c_inner_[static_cast<std::size_t>(p)];
      while (i < k && work_flag_[static_cast<std::size_t>(i)] != k) {
        if (parent_[static_cast<std::size_t>(i)] == -1) parent_[static_cast<std::size_t>(i)] = k;
        ++counts[static_cast<std::size_t>(i)];
        work_flag_[static_cast<std::size_t>(i)] = k;
        i = parent_[static_cast<std::size_t>(i)];
      }
    }
  }
  return counts;
}

void SparseLdl::choose_method(const std::vector<int>& counts) {
  double work = 0.0;
  long long total = 0;
  for (const int count : counts) {
    const double c = count;
    work += c * c;
    total += count;
  }
  nnz_l_ = static_cast<int>(total);
  method_ = requested_method_;
  if (method_ == Method::automatic) {
    const bool large = work >= kSupernodalWork && work >= kSupernodalColumn * static_cast<double>(total);
    method_ = large ? Method::supernodal : Method::simplicial;
  }
}

void SparseLdl::analyze_simplicial(const std::vector<int>& counts) {
  const auto un = static_cast<std::size_t>(n_);
  l_outer_.assign(un + 1, 0);
  for (std::size_t j = 0; j < un; ++j) l_outer_[j + 1] = l_outer_[j] + counts[j];
  const auto nnz_l = static_cast<std::size_t>(l_outer_[un]);
  l_rows_.assign(nnz_l, 0);
  l_values_.assign(nnz_l, 0.0);
  work_y_.assign(un, 0.0);
  work_stack_.assign(un, 0);
  work_fill_.assign(un, 0);
}

void SparseLdl::release_simplicial() {
  l_outer_.clear();
  l_rows_.clear();
  l_values_.clear();
  work_y_.clear();
  work_stack_.clear();
  work_fill_.clear();
}

void SparseLdl::release_supernodal() {
  sn_row_ptr_.clear();
  sn_rows_.clear();
  sn_val_ptr_.clear();
  sn_values_.clear();
  super_of_.clear();
  sn_k_ptr_.clear();
  sn_k_dest_.clear();
  sn_k_src_.clear();
  sn_rowmap_.clear();
  sn_head_.clear();
  sn_link_.clear();
  sn_next_row_.clear();
  sn_relmap_.clear();
  sn_update_.clear();
  sn_coef_.clear();
}

void SparseLdl::analyze_supernodal(const std::vector<int>& counts) {
  partition_supernodes(counts);
  supernode_rows(counts);
  map_values_to_supernodes();
  size_supernodal_workspace();
}

namespace {

/// Fundamental supernodes, as the first column of each and n at the end: column j joins column
/// j − 1 when j is its parent and |L_{*,j−1}| = |L_{*,j}| + 1, i.e. struct(j − 1) = {j} ∪ struct(j).
std::vector<int> fundamental_supernodes(const std::vector<int>& parent, const std::vector<int>& counts) {
  const int n = static_cast<int>(counts.size());
  std::vector<int> first;
  for (int j = 0; j < n; ++j) {
    const auto uj = static_cast<std::size_t>(j);
    if (j == 0 || !(parent[uj - 1] == j && counts[uj - 1] == counts[uj] + 1)) first.push_back(j);
  }
  first.push_back(n);
  return first;
}

}  // namespace

void SparseLdl::partition_supernodes(const std::vector<int>& counts) {
  const int n = n_;
  auto cnt = [&](int j) { return counts[static_cast<std::size_t>(j)]; };
  const std::vector<int> first = fundamental_supernodes(parent_, counts);

  // Relaxed amalgamation: a group [f, l) absorbs the next supernode [l, t) when l is the parent
  // of column l − 1 (then struct(l − 1) ⊆ [l, t) ∪ struct(t − 1)) and the explicit zeros of the
  // merged block, Σ_j (t − j + |struct(t − 1)|) − Σ_j (|L_{*j}| + 1), stay few.
  sn_first_.assign(1, 0);
  if (n > 0) {
    int gf = 0;
    double gtrue = 0.0;
    for (int j = first[0]; j < first[1]; ++j) gtrue += cnt(j) + 1;
    for (std::size_t t = 1; t + 1 < first.size(); ++t) {
      const int tf = first[t];
      const int tl = first[t + 1];
      double ttrue = 0.0;
      for (int j = tf; j < tl; ++j) ttrue += cnt(j) + 1;
      if (parent_[static_cast<std::size_t>(tf - 1)] == tf) {
        const double w = tl - gf;
        const double slots = 0.5 * w * (w + 1.0) + w * cnt(tl - 1);
        const double zeros = (slots - gtrue - ttrue) / slots;
        if (w <= 4 || (w <= 16 && zeros < 0.8) || (w <= 48 && zeros < 0.1) || zeros < 0.05) {
          gtrue += ttrue;
          continue;
        }
      }
      sn_first_.push_back(tf);
      gf = tf;
      gtrue = ttrue;
    }
    sn_first_.push_back(n);
  }
  super_of_.assign(static_cast<std::size_t>(n), 0);
  for (int s = 0; s < supernodes(); ++s) {
    for (int j = sn_first_[static_cast<std::size_t>(s)]; j < sn_first_[static_cast<std::size_t>(s) + 1]; ++j) {
      super_of_[static_cast<std::size_t>(j)] = s;
    }
  }
}

void SparseLdl::supernode_rows(const std::vector<int>& counts) {
  const int n = n_;
  const int S = supernodes();
  const auto uS = static_cast<std::size_t>(S);
  sn_row_ptr_.assign(uS + 1, 0);
  sn_val_ptr_.assign(uS + 1, 0);
  for (std::size_t us = 0; us < uS; ++us) {
    const int w = sn_first_[us + 1] - sn_first_[us];
    const int nr = w + counts[static_cast<std::size_t>(sn_first_[us + 1] - 1)];
    sn_row_ptr_[us + 1] = sn_row_ptr_[us] + nr;
    sn_val_ptr_[us + 1] = sn_val_ptr_[us] + static_cast<std::size_t>(nr) * static_cast<std::size_t>(w);
  }
  sn_rows_.assign(static_cast<std::size_t>(sn_row_ptr_[uS]), 0);
  std::vector<int> next(uS, 0);
  for (std::size_t us = 0; us < uS; ++us) {
    int pos = sn_row_ptr_[us];
    for (int j = sn_first_[us]; j < sn_first_[us + 1]; ++j) sn_rows_[static_cast<std::size_t>(pos++)] = j;
    next[us] = pos;
  }
  // The row-pattern walk of elimination_tree() again: row k visits exactly the columns j < k
  // with L_kj ≠ 0, in increasing k, so each supernode's last column collects its rows in order.
  work_flag_.assign(static_cast<std::size_t>(n), -1);
  for (int k = 0; k < n; ++k) {
    work_flag_[static_cast<std::size_t>(k)] = k;
    for (int p = c_outer_[static_cast<std::size_t>(k)]; p < c_outer_[static_cast<std::size_t>(k) + 1]; ++p) {
      int i = c_inner_[static_cast<std::size_t>(p)];
      while (i < k && work_flag_[static_cast<std::size_t>(i)] != k) {
        work_flag_[static_cast<std::size_t>(i)] = k;
        const int s = super_of_[static_cast<std::size_t>(i)];
        if (i == sn_first_[static_cast<std::size_t>(s) + 1] - 1) {
          sn_rows_[static_cast<std::size_t>(next[static_cast<std::size_t>(s)]++)] = k;
        }
        i = parent_[static_cast<std::size_t>(i)];
      }
    }
  }
}

void SparseLdl::map_values_to_supernodes() {
  const int n = n_;
  const auto uS = static_cast<std::size_t>(supernodes());
  // Where each value of C lands: entry (i, k) of C, i ≤ k, is L-block entry (k, i).
  const std::size_t nnz = k_to_c_.size();
  std::vector<std::size_t> c_to_sn(nnz, 0);
  for (int k = 0; k < n; ++k) {
    for (int p = c_outer_[static_cast<std::size_t>(k)]; p < c_outer_[static_cast<std::size_t>(k) + 1]; ++p) {
      const int i = c_inner_[static_cast<std::size_t>(p)];
      const int s = super_of_[static_cast<std::size_t>(i)];
      const auto us = static_cast<std::size_t>(s);
      const int* rb = sn_rows_.data() + sn_row_ptr_[us];
      const int* re = sn_rows_.data() + sn_row_ptr_[us + 1];
      const auto row = static_cast<std::size_t>(std::lower_bound(rb, re, k) - rb);
      const auto nr = static_cast<std::size_t>(re - rb);
      c_to_sn[static_cast<std::size_t>(p)] = sn_val_ptr_[us] + static_cast<std::size_t>(i - sn_first_[us]) * nr + row;
    }
  }
  // Values of K grouped by supernode (the one of their column in C's lower part).
  sn_k_ptr_.assign(uS + 1, 0);
  std::vector<int> owner(nnz, 0);
  for (std::size_t p = 0; p < nnz; ++p) {
    const auto slot = static_cast<std::size_t>(k_to_c_[p]);
    const int dest_s = static_cast<int>(std::upper_bound(sn_val_ptr_.begin(), sn_val_ptr_.end(), c_to_sn[slot]) -
                                        sn_val_ptr_.begin()) -
                       1;
    owner[p] = dest_s;
    ++sn_k_ptr_[static_cast<std::size_t>(dest_s) + 1];
  }
  for (std::size_t s = 0; s < uS; ++s) sn_k_ptr_[s + 1] += sn_k_ptr_[s];
  sn_k_dest_.assign(nnz, 0);
  sn_k_src_.assign(nnz, 0);
  std::vector<int> fillp(sn_k_ptr_.begin(), sn_k_ptr_.end() - 1);
  for (std::size_t p = 0; p < nnz; ++p) {
    const auto e = static_cast<std::size_t>(fillp[static_cast<std::size_t>(owner[p])]++);
    sn_k_dest_[e] = c_to_sn[static_cast<std::size_t>(k_to_c_[p])];
    sn_k_src_[e] = static_cast<int>(p);
  }
}

void SparseLdl::size_supernodal_workspace() {
  const int S = supernodes();
  const auto uS = static_cast<std::size_t>(S);
  // Largest descendant update block, by a dry run of the update lists of factor_supernodal().
  sn_head_.assign(uS, -1);
  sn_link_.assign(uS, -1);
  sn_next_row_.assign(uS, 0);
  std::size_t max_update = 1;
  for (int s = 0; s < S; ++s) {
    const auto us = static_cast<std::size_t>(s);
    const int l = sn_first_[us + 1];
    int d = sn_head_[us];
    sn_head_[us] = -1;
    while (d >= 0) {
      const auto ud = static_cast<std::size_t>(d);
      const int dn = sn_link_[ud];
      const int* rd = sn_rows_.data() + sn_row_ptr_[ud];
      const int nrd = sn_row_ptr_[ud + 1] - sn_row_ptr_[ud];
      const int p = sn_next_row_[ud];
      int q = p;
      while (q < nrd && rd[q] < l) ++q;
      max_update = std::max(max_update, static_cast<std::size_t>(nrd - p) * static_cast<std::size_t>(q - p));
      queue_update(d, q);
      d = dn;
    }
    queue_update(s, l - sn_first_[us]);
  }
  sn_values_.assign(sn_val_ptr_[uS], 0.0);
  sn_relmap_.assign(static_cast<std::size_t>(n_), 0);
  int max_rows = 1;
  for (std::size_t us = 0; us < uS; ++us) max_rows = std::max(max_rows, sn_row_ptr_[us + 1] - sn_row_ptr_[us]);
  sn_rowmap_.assign(static_cast<std::size_t>(max_rows), 0);
  sn_update_.assign(max_update, 0.0);
  sn_coef_.assign(4 * static_cast<std::size_t>(kBlockK), 0.0);
}

bool SparseLdl::same_pattern(const SparseMatrix& K_upper) const {
  if (!analyzed_ || K_upper.rows() != n_ || K_upper.cols() != n_ || !K_upper.isCompressed()) return false;
  if (static_cast<std::size_t>(K_upper.nonZeros()) != k_inner_.size()) return false;
  return std::equal(k_outer_.begin(), k_outer_.end(), K_upper.outerIndexPtr()) &&
         std::equal(k_inner_.begin(), k_inner_.end(), K_upper.innerIndexPtr());
}

bool SparseLdl::factor(const SparseMatrix& K_upper) {
  if (!analyzed_ || K_upper.cols() != n_ || static_cast<std::size_t>(K_upper.nonZeros()) != k_inner_.size()) {
    factored_ = false;
    return false;
  }
  return factor(K_upper.valuePtr());
}

bool SparseLdl::factor(const double* K_values) {
  factored_ = false;
  positive_pivots_ = negative_pivots_ = 0;
  if (!analyzed_) return false;
  if (method_ == Method::supernodal) {
    factored_ = factor_supernodal(K_values);
  } else {
    for (std::size_t p = 0; p < k_to_c_.size(); ++p) c_values_[k_to_c_[p]] = K_values[p];
    factored_ = factor_simplicial();
  }
  // The solves multiply by D⁻¹ (a division per entry would dominate small solves).
  if (factored_) {
    for (int j = 0; j < n_; ++j) d_inv_[static_cast<std::size_t>(j)] = 1.0 / d_[static_cast<std::size_t>(j)];
  }
  return factored_;
}

bool SparseLdl::factor_simplicial() {
  const int n = n_;
  double* y = work_y_.data();
  int* flag = work_flag_.data();
  int* stack = work_stack_.data();
  int* fill = work_fill_.data();
  const int* parent = parent_.data();
  const int* l_outer = l_outer_.data();
  int* l_rows = l_rows_.data();
  double* l_values = l_values_.data();
  double* d = d_.data();
  const int* c_outer = c_outer_.data();
  const int* c_inner = c_inner_.data();
  const double* c_values = c_values_.data();

  for (int k = 0; k < n; ++k) {
    fill[k] = 0;
    flag[k] = k;
    y[k] = 0.0;
    // Scatter column k of C into y and collect the pattern of row k of L on the stack
    // [top, n) in topological order (every node before its etree ancestors).
    int top = n;
    for (int p = c_outer[k]; p < c_outer[k + 1]; ++p) {
      int i = c_inner[p];
      y[i] += c_values[p];
      int len = 0;
      while (i < k && flag[i] != k) {
        stack[len++] = i;
        flag[i] = k;
        i = parent[i];
      }
      while (len > 0) stack[--top] = stack[--len];
    }
    // d_k = y_k − Σ_j l_kj y_j; column j of L gains l_kj = y_j / d_j.
    double dk = y[k];
    y[k] = 0.0;
    for (; top < n; ++top) {
      const int j = stack[top];
      const double yj = y[j];
      y[j] = 0.0;
      const int end = l_outer[j] + fill[j];
      for (int p = l_outer[j]; p < end; ++p) y[l_rows[p]] -= l_values[p] * yj;
      const double lkj = yj / d[j];
      dk -= lkj * yj;
      l_rows[end] = k;
      l_values[end] = lkj;
      ++fill[j];
    }
    if (dk == 0.0 || !std::isfinite(dk)) return false;
    d[k] = dk;
    if (dk > 0.0) {
      ++positive_pivots_;
    } else {
      ++negative_pivots_;
    }
  }
  return true;
}

bool SparseLdl::factor_supernodal(const double* K_values) {
  std::fill(sn_head_.begin(), sn_head_.end(), -1);
  for (int s = 0; s < supernodes(); ++s) {
    assemble_supernode(s, K_values);
    update_from_descendants(s);
    if (!factor_supernode(s)) return false;
    queue_update(s, sn_first_[static_cast<std::size_t>(s) + 1] - sn_first_[static_cast<std::size_t>(s)]);
  }
  return true;
}

void SparseLdl::queue_update(int d, int p) {
  sn_next_row_[static_cast<std::size_t>(d)] = p;
  const int row_begin = sn_row_ptr_[static_cast<std::size_t>(d)];
  if (p < sn_row_ptr_[static_cast<std::size_t>(d) + 1] - row_begin) {
    const auto t = static_cast<std::size_t>(
        super_of_[static_cast<std::size_t>(sn_rows_[static_cast<std::size_t>(row_begin + p)])]);
    sn_link_[static_cast<std::size_t>(d)] = sn_head_[t];
    sn_head_[t] = d;
  }
}

void SparseLdl::assemble_supernode(int s, const double* K_values) {
  double* values = sn_values_.data();
  const int* R = sn_rows_.data() + sn_row_ptr_[static_cast<std::size_t>(s)];
  const int nr = sn_row_ptr_[static_cast<std::size_t>(s) + 1] - sn_row_ptr_[static_cast<std::size_t>(s)];
  for (int i = 0; i < nr; ++i) sn_relmap_[static_cast<std::size_t>(R[i])] = i;
  std::fill(values + sn_val_ptr_[static_cast<std::size_t>(s)], values + sn_val_ptr_[static_cast<std::size_t>(s) + 1],
            0.0);
  for (int e = sn_k_ptr_[static_cast<std::size_t>(s)]; e < sn_k_ptr_[static_cast<std::size_t>(s) + 1]; ++e) {
    values[sn_k_dest_[static_cast<std::size_t>(e)]] = K_values[sn_k_src_[static_cast<std::size_t>(e)]];
  }
}

void SparseLdl::update_from_descendants(int s) {
  double* values = sn_values_.data();
  int* head = sn_head_.data();
  const int* link = sn_link_.data();
  const int* relmap = sn_relmap_.data();
  int* rowmap = sn_rowmap_.data();
  double* update = sn_update_.data();
  double* coef = sn_coef_.data();
  const double* dv = d_.data();
  const int* rows = sn_rows_.data();
  const int f = sn_first_[static_cast<std::size_t>(s)];
  const int l = sn_first_[static_cast<std::size_t>(s) + 1];
  const int nr = sn_row_ptr_[static_cast<std::size_t>(s) + 1] - sn_row_ptr_[static_cast<std::size_t>(s)];
  double* Ls = values + sn_val_ptr_[static_cast<std::size_t>(s)];
  // Rows p..q−1 of descendant d lie in [f, l).
  int d = head[s];
  head[s] = -1;
  while (d >= 0) {
    const int dn = link[d];
    const int fd = sn_first_[static_cast<std::size_t>(d)];
    const int wd = sn_first_[static_cast<std::size_t>(d) + 1] - fd;
    const int* Rd = rows + sn_row_ptr_[static_cast<std::size_t>(d)];
    const int nrd = sn_row_ptr_[static_cast<std::size_t>(d) + 1] - sn_row_ptr_[static_cast<std::size_t>(d)];
    const double* Ld = values + sn_val_ptr_[static_cast<std::size_t>(d)];
    const int p = sn_next_row_[static_cast<std::size_t>(d)];
    int q = p;
    while (q < nrd && Rd[q] < l) ++q;
    const int mr = nrd - p;
    const int nc = q - p;
    // Rows p.. of d are increasing, so they land on consecutive rows (columns) of s exactly
    // when the first and last are mr − 1 (nc − 1) apart: then update the block in place.
    const int r0 = relmap[Rd[p]];
    if (relmap[Rd[nrd - 1]] - r0 == mr - 1 && Rd[q - 1] - Rd[p] == nc - 1) {
      rank_update(mr, nc, wd, Ld + p, nrd, Ld + p, nrd, dv + fd, Ls + static_cast<std::size_t>(Rd[p] - f) * nr + r0, nr,
                  false, coef);
    } else {
      rank_update(mr, nc, wd, Ld + p, nrd, Ld + p, nrd, dv + fd, update, mr, true, coef);
      for (int ii = 0; ii < mr; ++ii) rowmap[ii] = relmap[Rd[p + ii]];
      for (int jj = 0; jj < nc; ++jj) {
        double* col = Ls + static_cast<std::size_t>(Rd[p + jj] - f) * nr;
        const double* u = update + static_cast<std::size_t>(jj) * mr;
        for (int ii = jj; ii < mr; ++ii) col[rowmap[ii]] += u[ii];
      }
    }
    queue_update(d, q);
    d = dn;
  }
}

bool SparseLdl::factor_supernode(int s) {
  double* coef = sn_coef_.data();
  double* dv = d_.data();
  const int f = sn_first_[static_cast<std::size_t>(s)];
  const int w = sn_first_[static_cast<std::size_t>(s) + 1] - f;
  const int nr = sn_row_ptr_[static_cast<std::size_t>(s) + 1] - sn_row_ptr_[static_cast<std::size_t>(s)];
  double* Ls = sn_values_.data() + sn_val_ptr_[static_cast<std::size_t>(s)];
  // kPanel columns at a time: the panel first receives the earlier columns of s (one product),
  // then is factored column by column.
  for (int c0 = 0; c0 < w; c0 += kPanel) {
    const int c1 = std::min(w, c0 + kPanel);
    if (c0 > 0) {
      rank_update(nr - c0, c1 - c0, c0, Ls + c0, nr, Ls + c0, nr, dv + f, Ls + c0 + static_cast<std::size_t>(c0) * nr,
                  nr, false, coef);
    }
    for (int c = c0; c < c1; ++c) {
      double* col = Ls + static_cast<std::size_t>(c) * nr;
      for (int pc = c0; pc < c; ++pc) {
        const double* lp = Ls + static_cast<std::size_t>(pc) * nr;
        const double a = lp[c] * dv[f + pc];
        for (int i = c; i < nr; ++i) col[i] -= a * lp[i];
      }
      const double dc = col[c];
      if (dc == 0.0 || !std::isfinite(dc)) return false;
      dv[f + c] = dc;
      if (dc > 0.0) {
        ++positive_pivots_;
      } else {
        ++negative_pivots_;
      }
      const double inv = 1.0 / dc;
      for (int i = c + 1; i < nr; ++i) col[i] *= inv;
    }
  }
  return true;
}

void SparseLdl::solve_supernodal(double* x) const {
  const int S = supernodes();
  const int* rows = sn_rows_.data();
  const double* values = sn_values_.data();
  // L w = x, column by column inside each block.
  for (int s = 0; s < S; ++s) {
    const int f = sn_first_[static_cast<std::size_t>(s)];
    const int w = sn_first_[static_cast<std::size_t>(s) + 1] - f;
    const int* R = rows + sn_row_ptr_[static_cast<std::size_t>(s)];
    const int nr = sn_row_ptr_[static_cast<std::size_t>(s) + 1] - sn_row_ptr_[static_cast<std::size_t>(s)];
    const double* Ls = values + sn_val_ptr_[static_cast<std::size_t>(s)];
    for (int c = 0; c < w; ++c) {
      const double xc = x[f + c];
      const double* col = Ls + static_cast<std::size_t>(c) * nr;
      for (int i = c + 1; i < w; ++i) x[f + i] -= col[i] * xc;
      for (int i = w; i < nr; ++i) x[R[i]] -= col[i] * xc;
    }
  }
  for (int j = 0; j < n_; ++j) x[j] *= d_inv_[static_cast<std::size_t>(j)];
  // Lᵀ v = w, in reverse.
  for (int s = S - 1; s >= 0; --s) {
    const int f = sn_first_[static_cast<std::size_t>(s)];
    const int w = sn_first_[static_cast<std::size_t>(s) + 1] - f;
    const int* R = rows + sn_row_ptr_[static_cast<std::size_t>(s)];
    const int nr = sn_row_ptr_[static_cast<std::size_t>(s) + 1] - sn_row_ptr_[static_cast<std::size_t>(s)];
    const double* Ls = values + sn_val_ptr_[static_cast<std::size_t>(s)];
    for (int c = w - 1; c >= 0; --c) {
      const double* col = Ls + static_cast<std::size_t>(c) * nr;
      double xc = x[f + c];
      for (int i = c + 1; i < w; ++i) xc -= col[i] * x[f + i];
      for (int i = w; i < nr; ++i) xc -= col[i] * x[R[i]];
      x[f + c] = xc;
    }
  }
}

void SparseLdl::solve_in_place(Eigen::Ref<Eigen::VectorXd> b) {
  const int n = n_;
  double* x = work_x_.data();
  const int* l_outer = l_outer_.data();
  const int* l_rows = l_rows_.data();
  const double* l_values = l_values_.data();
  // x = Π b; L w = x; w ← D⁻¹ w; Lᵀ v = w; b = Πᵀ v.
  for (int k = 0; k < n; ++k) x[k] = b[perm_[static_cast<std::size_t>(k)]];
  if (method_ == Method::supernodal) {
    solve_supernodal(x);
    for (int k = 0; k < n; ++k) b[perm_[static_cast<std::size_t>(k)]] = x[k];
    return;
  }
  for (int j = 0; j < n; ++j) {
    const double xj = x[j];
    for (int p = l_outer[j]; p < l_outer[j + 1]; ++p) x[l_rows[p]] -= l_values[p] * xj;
  }
  // w ← D⁻¹ w folded into the backward sweep: column j of L holds rows > j only.
  const double* d_inv = d_inv_.data();
  for (int j = n - 1; j >= 0; --j) {
    // Four partial sums: the dot product is otherwise one chain of dependent adds.
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
    int p = l_outer[j];
    const int end = l_outer[j + 1];
    for (; p + 4 <= end; p += 4) {
      s0 += l_values[p] * x[l_rows[p]];
      s1 += l_values[p + 1] * x[l_rows[p + 1]];
      s2 += l_values[p + 2] * x[l_rows[p + 2]];
      s3 += l_values[p + 3] * x[l_rows[p + 3]];
    }
    for (; p < end; ++p) s0 += l_values[p] * x[l_rows[p]];
    x[j] = x[j] * d_inv[j] - ((s0 + s1) + (s2 + s3));
  }
  for (int k = 0; k < n; ++k) b[perm_[static_cast<std::size_t>(k)]] = x[k];
}

}  // namespace mpc
