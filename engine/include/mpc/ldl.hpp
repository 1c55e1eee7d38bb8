#pragma once
// Sparse LDLᵀ factorization for symmetric quasi-definite matrices (the ADMM KKT system).
//   Π K Πᵀ = L D Lᵀ,  L unit lower triangular (n x n), D diagonal (n)
// K is given as its upper triangle (diagonal included) in CSC. Quasi-definite matrices
//   K = [H  Bᵀ; B  −G],  H, G positive definite
// have such a factorization for every symmetric permutation Π, so Π is chosen only to keep L
// sparse (approximate minimum degree on the pattern of K).
//
// Lifetime: analyze() once per sparsity pattern (ordering, elimination tree, column counts;
// allocates every buffer), then factor() with the values of any matrix of that pattern and
// solve_in_place() as often as needed; neither allocates.
#include <vector>

#include "mpc/qp.hpp"

namespace mpc {

class SparseLdl {
 public:
  enum class Ordering {
    amd,      ///< approximate minimum degree (Eigen::AMDOrdering) on the pattern of K + Kᵀ
    natural,  ///< Π = I
  };

  /// Symbolic analysis of the pattern of K_upper (n x n, upper triangle, compressed, sorted
  /// row indices). Throws InputError("ldl.K") if K_upper is not square, compressed and upper.
  void analyze(const SparseMatrix& K_upper, Ordering ordering = Ordering::amd);
  /// Same with a given permutation: perm[k] = index in K of the k-th pivot (a permutation of
  /// 0..n-1). Throws InputError("ldl.perm") if it is not one.
  void analyze(const SparseMatrix& K_upper, const std::vector<int>& perm);

  /// Numeric factorization of K_upper, which must have the pattern given to analyze().
  /// Returns false on a zero or non-finite pivot (then solve_in_place() is meaningless).
  /// No allocation.
  bool factor(const SparseMatrix& K_upper);
  /// Same, from the value array of a matrix with the analyzed pattern (nnz entries in CSC
  /// order). No allocation.
  bool factor(const double* K_values);

  /// b ← K⁻¹ b for the last successful factor(). b has size n. No allocation.
  void solve_in_place(Eigen::Ref<Eigen::VectorXd> b);

  /// True if K_upper has exactly the analyzed pattern (size, column pointers, row indices).
  bool same_pattern(const SparseMatrix& K_upper) const;

  int size() const { return n_; }
  bool analyzed() const { return analyzed_; }
  bool factored() const { return factored_; }
  /// Nonzeros of L strictly below the diagonal.
  int nnz_l() const { return static_cast<int>(l_rows_.size()); }
  /// Number of positive / negative pivots of the last factor(). For a symmetric K these are
  /// its numbers of positive / negative eigenvalues (Sylvester's law of inertia).
  int positive_pivots() const { return positive_pivots_; }
  int negative_pivots() const { return negative_pivots_; }
  /// D in pivot order (n).
  const std::vector<double>& d() const { return d_; }
  /// perm[k] = index in K of the k-th pivot.
  const std::vector<int>& permutation() const { return perm_; }

 private:
  void analyze_with_permutation(const SparseMatrix& K_upper);

  int n_ = 0;
  bool analyzed_ = false;
  bool factored_ = false;
  int positive_pivots_ = 0;
  int negative_pivots_ = 0;

  // Pattern of K at analysis, to recognise it again (n + 1 and nnz(K)).
  std::vector<int> k_outer_;
  std::vector<int> k_inner_;

  std::vector<int> perm_;   ///< n, pivot k ↔ row/column perm_[k] of K
  std::vector<int> iperm_;  ///< n, inverse of perm_

  // C = Π K Πᵀ, upper triangle in CSC (n + 1, nnz(K), nnz(K)).
  std::vector<int> c_outer_;
  std::vector<int> c_inner_;
  std::vector<double> c_values_;
  std::vector<int> k_to_c_;  ///< nnz(K): value k of K goes to value k_to_c_[k] of C

  // Elimination tree of C and the factor L (CSC, strictly lower, rows in pivot order).
  std::vector<int> parent_;    ///< n, etree parent, −1 at a root
  std::vector<int> l_outer_;   ///< n + 1, from the column counts
  std::vector<int> l_rows_;    ///< nnz(L)
  std::vector<double> l_values_;  ///< nnz(L)
  std::vector<double> d_;      ///< n

  // Workspaces of factor() / solve_in_place(), sized at analysis.
  std::vector<double> work_y_;    ///< n, dense row k of L D being formed
  std::vector<int> work_flag_;    ///< n, last row that visited a node
  std::vector<int> work_stack_;   ///< n, row pattern of L in topological order
  std::vector<int> work_fill_;    ///< n, entries stored so far per column of L
  std::vector<double> work_x_;    ///< n, permuted right-hand side
};

}  // namespace mpc
