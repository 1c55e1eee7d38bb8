#pragma once
// The condensed (dense, inputs-only) MPC QP and the paper's constraint-form conversions
// (eq. 24–26).
//
// Condensing. With U = [u_0; ...; u_{N-1}] (N nu) and the dynamics q_{k+1} = A q_k + B u_k + e_k
// (e_k = c for the MpcProblem), the stacked states q = [q_0; ...; q_N] are
//   q = Φ x̂ + Γ U + d,   Φ = [I; A; ...; A^N],   Γ_{k,j} = A^{k-1-j} B (j < k),
//   d_0 = 0, d_{k+1} = A d_k + e_k.
// Substituted into the sparse QP (½ xᵀ P x + qᵀ x, P = blkdiag(Q, ..., Q, QN, R, ..., R)):
//   min ½ Uᵀ H U + gᵀ U   s.t.  lbU ≤ U ≤ ubU,   lbA ≤ G U ≤ ubA
//   H = Γᵀ Q̄ Γ + R̄                                  (constant)
//   g = F_x x̂ + g_c + Γᵀ q_x + q_u,   F_x = Γᵀ Q̄ Φ,  g_c = Γᵀ Q̄ d
//   G = the rows of Γ for state components q_k,i (k ≥ 1) with a finite bound (constant)
//   lbA = x_lo,sel − Φ_sel x̂ − d_sel,   ubA = x_hi,sel − Φ_sel x̂ − d_sel
// where q_x = [q_0..q_N] and q_u are the state and input parts of the sparse linear cost
// (q_x,k = −Q r_k, q_N = −QN r_N, q_u,k = −R u_ref,k). Γᵀ v is applied by the backward
// recursion λ_N = v_N, (Γᵀ v)_k = Bᵀ λ_{k+1}, λ_k = v_k + Aᵀ λ_{k+1}, which costs
// N (nx² + nx nu) instead of a stored (N nu) x ((N+1) nx) product; everything else in a step is a
// matrix–vector product with a stored matrix.
#include <Eigen/Dense>
#include <vector>

#include "mpc/qp/mpc_problem.hpp"
#include "mpc/qp/qp.hpp"

namespace mpc {

class CondensedQp {
 public:
  /// Builds H, G and the update maps for the problem (bounds and c as given). Throws
  /// InputError if the problem is invalid. General rows are made for every state-bound row
  /// (k ≥ 1) with a finite lower or upper bound in the problem.
  explicit CondensedQp(const MpcProblem& problem);

  const SparseLayout& layout() const { return layout_; }
  const MpcProblem& problem() const { return problem_; }
  int num_variables() const { return n_; }  ///< N nu
  int num_general() const { return mg_; }   ///< number of general rows (bounded state components)

  const Eigen::MatrixXd& H() const { return H_; }         ///< n x n, symmetric positive (semi)definite
  const Eigen::MatrixXd& G() const { return G_; }         ///< mg x n
  const Eigen::VectorXd& g() const { return g_; }         ///< n (current step)
  const Eigen::VectorXd& lbU() const { return lbU_; }     ///< n
  const Eigen::VectorXd& ubU() const { return ubU_; }     ///< n
  const Eigen::VectorXd& lbA() const { return lbA_; }     ///< mg
  const Eigen::VectorXd& ubA() const { return ubA_; }     ///< mg
  const Eigen::MatrixXd& F_x() const { return Fx_; }      ///< n x nx, g's dependence on x̂
  const Eigen::MatrixXd& Phi_G() const { return PhiG_; }  ///< mg x nx, G-rows of Φ
  /// mg: the sparse-layout row (a state-bound row) each general row stands for.
  const std::vector<int>& general_rows() const { return general_rows_; }
  /// The general row of a sparse state-bound row, −1 if that row has none.
  int general_row_of(int sparse_row) const;
  const Eigen::VectorXd& x0() const { return x0_; }  ///< nx, current x̂

  /// Direct update for a step. x0: nx; x_ref: nx x (N+1); u_ref: nu x N. Allocates nothing.
  void update(const Eigen::Ref<const Eigen::VectorXd>& x0, const Eigen::Ref<const Eigen::MatrixXd>& x_ref,
              const Eigen::Ref<const Eigen::MatrixXd>& u_ref);

  /// From QpBuilder's sparse-layout vectors (x̂ = l.head(nx), the references encoded in q).
  /// Returns update_linear(q) && update_bounds_from_sparse(l, u). Allocates nothing.
  bool update_from_sparse(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& l,
                          const Eigen::Ref<const Eigen::VectorXd>& u);
  /// The sparse linear cost q (n_sparse) → g's Γᵀ q_x + q_u part. Returns false on a size
  /// mismatch or a non-finite entry (g is then left unchanged).
  bool update_linear(const Eigen::Ref<const Eigen::VectorXd>& q);
  /// Sparse-layout bounds l, u (m_sparse): x̂ from the initial-state rows, e_k from the dynamics
  /// rows (the affine part is recomputed only when they differ from the stored ones), input
  /// boxes and the state bounds of the general rows (values with |v| ≥ kInfinity are no bound).
  /// Returns false (data left unusable until a
  /// valid call) when the sizes differ, an equality row has l ≠ u, l > u somewhere, a value is
  /// NaN, or a state-bound row without a general row gets a finite bound (needs a new
  /// CondensedQp).
  bool update_bounds_from_sparse(const Eigen::Ref<const Eigen::VectorXd>& l,
                                 const Eigen::Ref<const Eigen::VectorXd>& u);

  /// States rebuilt from U: x_sparse = [q_0..q_N, u_0..u_{N-1}] with q_0 = x̂,
  /// q_{k+1} = A q_k + B u_k + e_k. U: n; x_sparse: n_sparse. Allocates nothing.
  void expand(const Eigen::Ref<const Eigen::VectorXd>& U, Eigen::Ref<Eigen::VectorXd> x_sparse) const;

  /// The dynamics matrices of the problem (nx x nx, nx x nu) and the dynamics offsets e_k
  /// in use (nx x N).
  const Eigen::MatrixXd& A() const { return problem_.model.A; }
  const Eigen::MatrixXd& B() const { return problem_.model.B; }
  const Eigen::MatrixXd& offsets() const { return e_; }

 private:
  void recompute_affine();  // g_c, d_sel from e_ (allocation free)
  void assemble_g();        // g = gq_ + F_x x̂ + g_c
  void assemble_bounds();   // lbA, ubA from x_lo,sel, x_hi,sel, x̂, d_sel

  MpcProblem problem_;
  SparseLayout layout_;
  int n_ = 0, mg_ = 0;
  Eigen::MatrixXd H_;          // n x n
  Eigen::MatrixXd G_;          // mg x n
  Eigen::MatrixXd Fx_;         // n x nx
  Eigen::MatrixXd PhiG_;       // mg x nx
  Eigen::MatrixXd e_;          // nx x N, dynamics offsets e_k
  Eigen::VectorXd gc_;         // n, Γᵀ Q̄ d
  Eigen::VectorXd dG_;         // mg, d at the general rows
  Eigen::VectorXd gq_;         // n, Γᵀ q_x + q_u
  Eigen::VectorXd gx_;         // n, F_x x̂ + g_c
  Eigen::VectorXd x0_;         // nx
  Eigen::VectorXd xlo_, xhi_;  // mg, state bounds of the general rows
  Eigen::VectorXd g_, lbU_, ubU_, lbA_, ubA_;
  std::vector<int> general_rows_;    // mg
  std::vector<int> row_to_general_;  // N nx, for the state-bound rows, −1 if none
  std::vector<int> free_rows_;       // state-bound rows without a general row
  Eigen::MatrixXd At_, Bt_;          // Aᵀ (nx x nx), Bᵀ (nu x nx)
  // Workspace.
  Eigen::VectorXd lam_, tmp_, d_;  // nx, nx, (N+1) nx
  Eigen::MatrixXd QbarD_;          // nx x (N+1): Q̄_k d_k
};

// --- Constraint forms (paper eq. 24–26) -------------------------------------------------

/// qpOASES form (eq. 24–25): lb ≤ x ≤ ub plus lbA ≤ A_g x ≤ ubA.
/// Every row of A with exactly one nonzero a_ij (an identity row when a_ij = 1; a scaled one is
/// divided through, flipping the sides when a_ij < 0) becomes a simple bound on x_j, several on
/// the same x_j intersect; every other row with a finite side is a general row. Rows with both
/// sides infinite are dropped. Infinite values are ±kInfinity.
struct BoundsPlusGeneral {
  Eigen::VectorXd lb, ub;         ///< n, simple bounds (±kInfinity where none)
  SparseMatrix A;                 ///< m_g x n, general rows
  Eigen::VectorXd lbA, ubA;       ///< m_g
  std::vector<int> general_rows;  ///< m_g, the original row of each general row
};
BoundsPlusGeneral to_bounds_plus_general(const SparseMatrix& A, const Eigen::VectorXd& l, const Eigen::VectorXd& u);

/// quadprog form (eq. 26): C x ≤ d with C = [−A_lo; A_hi], d = [−l_lo; u_hi], where A_lo are
/// the rows with a finite lower bound and A_hi those with a finite upper bound (an equality row
/// gives both).
struct OneSided {
  SparseMatrix C;               ///< m_1 x n
  Eigen::VectorXd d;            ///< m_1
  std::vector<int> source_row;  ///< m_1, the original row
  std::vector<int> sign;        ///< m_1, −1 for a lower-bound row (−a x ≤ −l), +1 for upper
};
OneSided to_one_sided(const SparseMatrix& A, const Eigen::VectorXd& l, const Eigen::VectorXd& u);

}  // namespace mpc
