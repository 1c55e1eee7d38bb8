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
//
// Two numeric methods share the symbolic analysis. Simplicial: L is formed one row at a time
// (up-looking), each row costing its own nonzeros; best for the small, very sparse KKT systems
// of MPC problems. Supernodal: columns of L with nested patterns are grouped into supernodes
// (relaxed: a few explicit zeros are admitted to make them wider) stored as dense column-major
// blocks; the left-looking updates between supernodes and the factorization inside each one are
// dense matrix products, which run many times faster per flop when the fill is large.
// Method::automatic picks supernodal when the predicted work (Σ_j |L_{*j}|²) is large and the
// columns of L are long on average.
#include <vector>

#include "mpc/linalg/sparse.hpp"

namespace mpc {

class SparseLdl {
 public:
  enum class Ordering {
    amd,      ///< approximate minimum degree (Eigen::AMDOrdering) on the pattern of K + Kᵀ
    natural,  ///< Π = I
  };

  enum class Method {
    automatic,   ///< supernodal when the work and mean column count pass the thresholds below
    simplicial,  ///< up-looking, one row of L at a time
    supernodal,  ///< left-looking over relaxed supernodes with dense blocks
  };
  /// Method::automatic chooses supernodal when the predicted work Σ_j |L_{*j}|² is at least
  /// kSupernodalWork and the work-weighted mean column count Σ_j |L_{*j}|² / nnz(L) at least
  /// kSupernodalColumn. Banded MPC KKT systems (mean count ~ 2 nx + nu) stay simplicial: their
  /// supernodes are too narrow for the dense products to pay off.
  static constexpr double kSupernodalWork = 2e6;
  static constexpr double kSupernodalColumn = 100.0;

  /// Numeric method for the following analyze() calls (default automatic).
  void set_method(Method method) { requested_method_ = method; }
  /// Method chosen by the last analyze() (simplicial or supernodal).
  Method method() const { return method_; }
  /// Number of supernodes (0 with the simplicial method).
  int supernodes() const { return static_cast<int>(sn_first_.empty() ? 0 : sn_first_.size() - 1); }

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
  int nnz_l() const { return nnz_l_; }
  /// Number of positive / negative pivots of the last factor(). For a symmetric K these are
  /// its numbers of positive / negative eigenvalues (Sylvester's law of inertia).
  int positive_pivots() const { return positive_pivots_; }
  int negative_pivots() const { return negative_pivots_; }
  /// D in pivot order (n).
  const std::vector<double>& d() const { return d_; }
  /// perm[k] = index in K of the k-th pivot.
  const std::vector<int>& permutation() const { return perm_; }

 private:
  /// The symbolic analysis for perm_: the steps below, then the buffers of the chosen method.
  void analyze_with_permutation(const SparseMatrix& K_upper);
  /// iperm_ and the pattern of C = Π K Πᵀ (upper), with k_to_c_.
  void permute_pattern(const SparseMatrix& K_upper);
  /// parent_ (the elimination tree of C); returns the column counts of L (strictly lower).
  std::vector<int> elimination_tree();
  /// nnz_l_ and method_ (requested, or chosen by the predicted work for automatic).
  void choose_method(const std::vector<int>& counts);
  /// L's column pointers from the counts and the simplicial workspaces.
  void analyze_simplicial(const std::vector<int>& counts);
  void release_simplicial();  ///< frees L and the simplicial workspaces
  void release_supernodal();  ///< frees the blocks and the supernodal workspaces
  /// Supernode partition, row structures and the map of C's values into the blocks, from the
  /// elimination tree and column counts of L: the four steps below.
  void analyze_supernodal(const std::vector<int>& counts);
  /// sn_first_ (fundamental supernodes merged while their blocks stay dense enough), super_of_.
  void partition_supernodes(const std::vector<int>& counts);
  /// sn_row_ptr_, sn_val_ptr_ and sn_rows_: each supernode's columns, then its last column's rows.
  void supernode_rows(const std::vector<int>& counts);
  /// sn_k_ptr_, sn_k_dest_, sn_k_src_: where factor_supernodal() copies each value of K.
  void map_values_to_supernodes();
  /// The blocks and the workspaces of factor_supernodal(), sized by a dry run of its updates.
  void size_supernodal_workspace();
  bool factor_simplicial();
  /// Left-looking over the supernodes: assemble, update from descendants, factor, queue.
  bool factor_supernodal(const double* K_values);
  /// Block of supernode s = its columns of C (lower part); sn_relmap_ = its local rows.
  void assemble_supernode(int s, const double* K_values);
  /// L_{R,J} −= L_{R,d} D_d L_{J,d}ᵀ for every descendant d queued for s (then queued onward).
  void update_from_descendants(int s);
  /// Dense LDLᵀ of supernode s's block in panels; false on a zero or non-finite pivot.
  bool factor_supernode(int s);
  /// Queues supernode d to update the supernode of its local row p next (sn_next_row_[d] = p);
  /// none when p is past its rows.
  void queue_update(int d, int p);
  void solve_supernodal(double* x) const;

  int n_ = 0;
  bool analyzed_ = false;
  bool factored_ = false;
  int positive_pivots_ = 0;
  int negative_pivots_ = 0;
  int nnz_l_ = 0;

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
  std::vector<int> parent_;       ///< n, etree parent, −1 at a root
  std::vector<int> l_outer_;      ///< n + 1, from the column counts
  std::vector<int> l_rows_;       ///< nnz(L)
  std::vector<double> l_values_;  ///< nnz(L)
  std::vector<double> d_;         ///< n
  std::vector<double> d_inv_;     ///< n, 1 / d_ after a successful factorization

  // Workspaces of factor() / solve_in_place(), sized at analysis.
  std::vector<double> work_y_;   ///< n, dense row k of L D being formed
  std::vector<int> work_flag_;   ///< n, last row that visited a node
  std::vector<int> work_stack_;  ///< n, row pattern of L in topological order
  std::vector<int> work_fill_;   ///< n, entries stored so far per column of L
  std::vector<double> work_x_;   ///< n, permuted right-hand side

  Method requested_method_ = Method::automatic;
  Method method_ = Method::simplicial;
  // Supernodal factor: supernode s has the columns [sn_first_[s], sn_first_[s + 1]) and the rows
  // sn_rows_[sn_row_ptr_[s] .. sn_row_ptr_[s + 1]) (its own columns first, ascending); its block
  // (rows x columns, column-major, lower trapezoid used) starts at sn_values_[sn_val_ptr_[s]].
  std::vector<int> sn_first_;            ///< S + 1
  std::vector<int> sn_row_ptr_;          ///< S + 1
  std::vector<int> sn_rows_;             ///< Σ rows
  std::vector<std::size_t> sn_val_ptr_;  ///< S + 1
  std::vector<double> sn_values_;        ///< Σ rows x columns
  std::vector<int> super_of_;            ///< n, supernode of a column
  // Values of K by supernode: entries sn_k_ptr_[s] .. sn_k_ptr_[s + 1] copy value sn_k_src_[e]
  // of K to sn_values_[sn_k_dest_[e]].
  std::vector<int> sn_k_ptr_;           ///< S + 1
  std::vector<std::size_t> sn_k_dest_;  ///< nnz(K)
  std::vector<int> sn_k_src_;           ///< nnz(K)
  // Workspaces of factor_supernodal(), sized at analysis.
  std::vector<int> sn_head_;       ///< S, first descendant waiting to update a supernode (−1: none)
  std::vector<int> sn_link_;       ///< S, next descendant in the same list
  std::vector<int> sn_next_row_;   ///< S, first row of a supernode not yet used in updates
  std::vector<int> sn_relmap_;     ///< n, row of the current supernode → local row
  std::vector<int> sn_rowmap_;     ///< max rows, local rows in s of a descendant's rows
  std::vector<double> sn_update_;  ///< dense update block of one descendant
  std::vector<double> sn_coef_;    ///< (max supernode width) x 4, scaled rows of B in the products
};

}  // namespace mpc
