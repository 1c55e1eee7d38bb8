#pragma once
// Stage-structured solve of the ADMM KKT system (internal to the engine).
//
// With R = diag(ρ) positive, eliminating ν from
//   [H₀  Aᵀ  ] [x̃]   [r_x]          H₀ = P + σI
//   [A  −R⁻¹ ] [ν ] = [r_z]
// leaves (H₀ + Aᵀ R A) x̃ = r_x + Aᵀ R r_z and ν = R (A x̃ − r_z). For a QP in the MPC stage
// layout (SparseLayout) whose P and rows of A couple only neighbouring stages, H = H₀ + Aᵀ R A
// is block tridiagonal over the stage blocks w_k = (q_k, u_k), k < N, and w_N = q_N, and its
// Cholesky factor is block bidiagonal:
//   L_0 L_0ᵀ = H_00,   W_k = H_{k+1,k} L_k⁻ᵀ,   L_{k+1} L_{k+1}ᵀ = H_{k+1,k+1} − W_k W_kᵀ,
// O(N (nx+nu)³) to factor and O(N (nx+nu)²) per solve, in dense blocks (the sparse LDLᵀ of
// the full KKT matrix pays indexed access on every entry of a factor of the same size).
// H_{k+1,k} is nonzero only in the leading rows of block k+1 (the state q_{k+1} is what a
// dynamics row shares with stage k), and W_k = H_{k+1,k} L_k⁻ᵀ has the same rows: both are
// stored on the c_k leading rows that carry a coupling, under the diagonal block, as one
// column-major panel [H_kk; H_{k+1,k}] of b_k + c_k rows; one partial Cholesky factor of the
// panel (the dense kernels' potrf_l) gives L_k and W_k together.
// ρ takes one value per row class (inequality, equality, free), so H = H₀ + Σ_c ρ_c G_c with
// the class Gram matrices G_c = Σ_{i ∈ c} a_i a_iᵀ kept in the block storage: a new ρ costs an
// assembly and a factorization, no pass over the rows.
// The rows of A with two or more entries are kept as dense row blocks, one per stage k: the
// rows whose first stage is k, over the columns of block k and the c_k leading ones of block
// k+1 (contiguous in stage order), so the products with A in reduced_solve are dense
// matrix-vector products; rows with one entry (the boxes) are a list.
#include <array>
#include <vector>

#include "mpc/qp/mpc_problem.hpp"
#include "mpc/qp/qp.hpp"

namespace mpc::detail {

class StageKkt {
 public:
  static constexpr int kClasses = 3;

  /// Stage blocks from `layout`; true if P (upper triangle) and A (rows, CSC) fit them: every
  /// entry of P and every pair of entries in a row of A within one stage or two neighbouring
  /// ones. Allocates (setup).
  bool analyze(const SparseLayout& layout, const SparseMatrix& P_upper, const SparseMatrix& A);
  bool analyzed() const { return analyzed_; }

  /// Class Gram matrices G_c from the values of A (pattern given to analyze()) and each row's
  /// class (0 .. kClasses−1). No allocation.
  void set_rows(const SparseMatrix& A, const int* row_class);

  /// H = P + σI + Σ_c weight[c] G_c (+ diag(d) if `diag` is given, n entries) and its block
  /// Cholesky factor; false if a pivot is not positive. P must have the pattern given to
  /// analyze(). No allocation.
  bool factor(const SparseMatrix& P_upper, double sigma, const std::array<double, kClasses>& weight,
              const double* diag = nullptr);

  /// x ← H⁻¹ x (x in the QP's variable order, size n). No allocation.
  void solve_in_place(double* x);

  /// The full KKT system [H₀ Aᵀ; A −diag(1/weight)] [x; ν] = [r_x; r_z] through the reduced one
  /// (weight: m entries ≥ 0, the ones the factor was made with; a row of weight 0 has ν_i = −r_i):
  ///   x = H⁻¹ (r_x + Aᵀ diag(weight) r_z),  ν = diag(weight) (A x − r_z).
  /// r holds [r_x; r_z] (n + m, QP order) and gets [x; ν]. No allocation.
  void reduced_solve(const double* weight, double* r);

  /// y = A x and w = Aᵀ v for the A given to set_rows (x, w: n entries; v, y: m; QP order). No
  /// allocation.
  void multiply(const double* x, const double* v, double* y, double* w);

  /// Row access to the A given to analyze(): row i's entries are p in
  /// [row_ptr()[i], row_ptr()[i+1]), in column order, at column row_col()[p] with the value
  /// A.valuePtr()[row_pos()[p]].
  const std::vector<int>& row_ptr() const { return a_row_; }
  const std::vector<int>& row_col() const { return a_col_; }
  const std::vector<int>& row_pos() const { return a_pos_; }

 private:
  // The steps of analyze(): the stage blocks and the stage order of the variables; row access to
  // A; the couplings c_k (false if P or a row of A reaches beyond neighbouring stages); the panel
  // storage; the dense row blocks (rows of two or more entries, by first stage) and the one-entry
  // rows; the value slots of P and the diagonal, and the factor's and solves' storage (m rows).
  void number_variables(const SparseLayout& layout);
  void index_rows(const SparseMatrix& A);
  bool find_couplings(const SparseMatrix& P_upper);
  void allocate_panels();
  void group_rows(const SparseMatrix& A);
  void set_value_slots(const SparseMatrix& P_upper, int m);
  int index(int stage, int row, int col) const;      ///< value index of H_kk(row, col), row ≥ col
  int sub_index(int stage, int row, int col) const;  ///< value index of H_{k+1,k}(row, col)
  /// Value index of H(i, j) for variables i, j (the lower-triangle entry), −1 if outside.
  int entry(int i, int j) const;
  /// t (stage order) ← L⁻ᵀ L⁻¹ t.
  void solve_stage_order(double* t) const;
  /// s (stage order) += Aᵀ v (v: m, row order), by the one-entry rows and the dense row blocks.
  void add_at(const double* v, double* s);
  /// y (m, row order) = A t (t: stage order).
  void a_times(const double* t, double* y);

  bool analyzed_ = false;
  int n_ = 0, N_ = 0;
  std::vector<int> stage_of_;   ///< n: stage of variable j
  std::vector<int> offset_of_;  ///< n: position of variable j in its stage block
  std::vector<int> perm_;       ///< n: variable at stage-order position p
  std::vector<int> size_;       ///< N+1: b_k, rows of block k
  std::vector<int> start_;      ///< N+1: first stage-order position of block k
  std::vector<int> coupled_;    ///< N+1: c_k, leading rows of block k+1 coupled to block k (c_N = 0)
  std::vector<int> panel_at_;   ///< N+1: value index of panel k ((b_k + c_k) x b_k, column major)
  int values_ = 0;              ///< size of one block storage

  // Row access to A: row i's entries are a_values[a_pos_[p]], columns a_col_[p], p in
  // [a_row_[i], a_row_[i+1]).
  std::vector<int> a_row_, a_col_, a_pos_;

  // Dense row blocks: block k holds rows group_rows_[group_ptr_[k] .. group_ptr_[k+1]) (r_k of
  // them) over the b_k + c_k columns from stage-order position start_[k], column major at
  // group_at_[k]; entry p of A (CSC order) lands at group_slot_[p] (−1 for one-entry rows).
  std::vector<int> group_ptr_, group_rows_, group_at_, group_slot_;
  std::vector<double> group_values_;
  std::vector<double> group_work_;  ///< sum of r_k: gathered rows
  // One-entry rows: row single_row_[s] reads stage-order position single_pos_[s] with the
  // value at A position single_apos_[s] (copied into single_val_ by set_rows).
  std::vector<int> single_row_, single_pos_, single_apos_;
  std::vector<double> single_val_;
  std::vector<int> empty_rows_;  ///< rows without entries

  std::array<std::vector<double>, kClasses> gram_;  ///< G_c in block storage
  std::vector<double> factor_;                      ///< L_k and W_k in the panels
  std::vector<double> diag_inv_;                    ///< n: 1 / diag(L) in stage order
  /// The inverses of the 8 x 8 diagonal blocks of each L_k (potrf_l's inv_blocks; with AVX-512
  /// the stage solves multiply by them), stage k's from inv_at_[k].
  std::vector<double> inv_blocks_;
  std::vector<int> inv_at_;       ///< N+1
  std::vector<int> p_slot_;       ///< nnz(P): value index of each entry of the P given to analyze()
  std::vector<int> diag_slot_;    ///< n: value index of H(j, j)
  std::vector<double> work_;      ///< n, stage-order right-hand side
  std::vector<double> work2_;     ///< n, stage-order product (multiply)
  std::vector<double> row_work_;  ///< m, row-order vector (reduced_solve)
};

}  // namespace mpc::detail
