// Sparse LDLᵀ: ordering, symbolic analysis (elimination tree, column counts of L) and an
// up-looking numeric factorization that forms L one row at a time:
//   row k of L D solves  L_{0:k,0:k} (D lₖ) = c_{0:k,k},   d_k = c_kk − Σ_j l_kj² d_j
// The nonzeros of row k of L are the nodes on the elimination-tree paths from the nonzero rows
// of column k of C (upper part) up to k, so each row costs only its own nonzeros.
#include "mpc/ldl.hpp"

#include <Eigen/OrderingMethods>
#include <algorithm>
#include <cmath>
#include <string>

#include "mpc/error.hpp"

namespace mpc {

namespace {

void check_upper_pattern(const SparseMatrix& K) {
  if (K.rows() != K.cols()) {
    throw InputError("ldl.K", "must be square, got " + std::to_string(K.rows()) + " x " +
                                  std::to_string(K.cols()));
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
  const int n = static_cast<int>(K.cols());
  const int nnz = static_cast<int>(K.nonZeros());
  const auto un = static_cast<std::size_t>(n);
  n_ = n;
  analyzed_ = false;
  factored_ = false;
  positive_pivots_ = negative_pivots_ = 0;

  const int* k_outer = K.outerIndexPtr();
  const int* k_inner = K.innerIndexPtr();
  k_outer_.assign(k_outer, k_outer + n + 1);
  k_inner_.assign(k_inner, k_inner + nnz);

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
  {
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

  // Elimination tree and column counts of L. Row k of L has a nonzero in every column met on
  // the tree paths from the rows i < k of column k of C up to k; each path stops at the first
  // node already visited for this row.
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
  l_outer_.assign(un + 1, 0);
  for (int j = 0; j < n; ++j) {
    l_outer_[static_cast<std::size_t>(j) + 1] = l_outer_[static_cast<std::size_t>(j)] + counts[static_cast<std::size_t>(j)];
  }
  const auto nnz_l = static_cast<std::size_t>(l_outer_[un]);
  l_rows_.assign(nnz_l, 0);
  l_values_.assign(nnz_l, 0.0);
  d_.assign(un, 0.0);

  work_y_.assign(un, 0.0);
  work_stack_.assign(un, 0);
  work_fill_.assign(un, 0);
  work_x_.assign(un, 0.0);
  analyzed_ = true;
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
  for (std::size_t p = 0; p < k_to_c_.size(); ++p) c_values_[k_to_c_[p]] = K_values[p];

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
  factored_ = true;
  return true;
}

void SparseLdl::solve_in_place(Eigen::Ref<Eigen::VectorXd> b) {
  const int n = n_;
  double* x = work_x_.data();
  const int* l_outer = l_outer_.data();
  const int* l_rows = l_rows_.data();
  const double* l_values = l_values_.data();
  // x = Π b; L w = x; w ← D⁻¹ w; Lᵀ v = w; b = Πᵀ v.
  for (int k = 0; k < n; ++k) x[k] = b[perm_[static_cast<std::size_t>(k)]];
  for (int j = 0; j < n; ++j) {
    const double xj = x[j];
    for (int p = l_outer[j]; p < l_outer[j + 1]; ++p) x[l_rows[p]] -= l_values[p] * xj;
  }
  for (int j = 0; j < n; ++j) x[j] /= d_[static_cast<std::size_t>(j)];
  for (int j = n - 1; j >= 0; --j) {
    double xj = x[j];
    for (int p = l_outer[j]; p < l_outer[j + 1]; ++p) xj -= l_values[p] * x[l_rows[p]];
    x[j] = xj;
  }
  for (int k = 0; k < n; ++k) b[perm_[static_cast<std::size_t>(k)]] = x[k];
}

}  // namespace mpc
