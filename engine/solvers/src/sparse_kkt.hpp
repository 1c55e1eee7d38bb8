#pragma once
// What the sparse solvers (ADMM, interior point) share about the QP's KKT conditions: the
// pattern of their quasi-definite KKT matrix, the products A x, Aᵀ y, the residuals of the
// termination test and the infeasibility tests. Internal to the solvers room.
#include <algorithm>
#include <vector>

#include "mpc/qp/qp.hpp"

namespace mpc::detail {

/// How a row of A constrains A x: not at all (both bounds infinite), by an interval, or to a value.
enum class RowType : signed char { free_row, inequality, equality };

/// The quasi-definite KKT matrix of the sparse solvers, upper triangle, compressed,
///   K = [P + D_x   Aᵀ  ]     (n + m) x (n + m), D_x and D_z diagonal:
///       [A        −D_z ]
/// column j < n holds the strictly upper entries of P's column j, then the diagonal; column
/// n + i holds row i of A, then the diagonal. Its values start at zero; the slots say where each
/// entry of P and A goes.
struct KktMatrix {
  SparseMatrix K;
  SparseMatrix P_block;          ///< n x n, the leading block of K (its values are a prefix of K's)
  std::vector<int> p_slot;       ///< nnz(P): value index in K (K's diagonal for a diagonal entry)
  std::vector<char> p_diagonal;  ///< nnz(P): the entry is on P's diagonal
  std::vector<int> a_slot;       ///< nnz(A): value index in K
  std::vector<int> diag;         ///< n + m: value index of K's diagonal entries
  double* values() { return K.valuePtr(); }
  /// The pattern from P (upper triangle) and A, both compressed. Allocates.
  void build(const SparseMatrix& P_upper, const SparseMatrix& A);
};

/// The residuals of the termination test and the norms in its tolerances (‖·‖∞, original units):
///   ‖A x − z‖ ≤ ε_abs + ε_rel max(‖A x‖, ‖z‖),  ‖P x + q + Aᵀ y‖ ≤ ε_abs + ε_rel max(‖P x‖, ‖Aᵀ y‖, ‖q‖).
struct KktResiduals {
  double primal = 0.0, dual = 0.0;
  double norm_Ax = 0.0, norm_z = 0.0, norm_Px = 0.0, norm_Aty = 0.0, norm_q = 0.0;
  double primal_tolerance(double eps_abs, double eps_rel) const {
    return eps_abs + eps_rel * std::max(norm_Ax, norm_z);
  }
  double dual_tolerance(double eps_abs, double eps_rel) const {
    return eps_abs + eps_rel * std::max({norm_Px, norm_Aty, norm_q});
  }
  /// Both residuals within factor × their tolerances.
  bool within(double eps_abs, double eps_rel, double factor = 1.0) const {
    return primal <= factor * primal_tolerance(eps_abs, eps_rel) && dual <= factor * dual_tolerance(eps_abs, eps_rel);
  }
  /// max(primal / its tolerance, dual / its tolerance).
  double ratio(double eps_abs, double eps_rel) const {
    return std::max(primal / primal_tolerance(eps_abs, eps_rel), dual / dual_tolerance(eps_abs, eps_rel));
  }
};

/// y = M x and w = Mᵀ v for a CSC M in one pass over its entries. No allocation.
void multiply_both(const SparseMatrix& M, const Eigen::VectorXd& x, const Eigen::VectorXd& v, Eigen::VectorXd& y,
                   Eigen::VectorXd& w);

/// The residuals of (x, z, y) from A x, z, P x, q, Aᵀ y, with ‖q‖∞ = norm_q given. No allocation.
KktResiduals kkt_residuals(const Eigen::VectorXd& Ax, const Eigen::VectorXd& z, const Eigen::VectorXd& Px,
                           const Eigen::VectorXd& q, const Eigen::VectorXd& Aty, double norm_q);

/// The primal infeasibility (Farkas) test on δy (m, original units, on the polar of the
/// recession cone of [l, u]) with support σ = uᵀδy⁺ + lᵀδy⁻ and tolerance ε (the relative
/// tolerance times ‖δy‖∞): σ < −ε and ‖Aᵀδy‖∞ ≤ ε. Atdy gets Aᵀδy up to the first entry beyond
/// ε. No allocation.
bool farkas_test(const SparseMatrix& A, const Eigen::VectorXd& dy, double support, double eps, Eigen::VectorXd& Atdy);

/// The dual infeasibility test on a ray δx (n, original units) with qᵀδx = q_dx and tolerance ε
/// (the relative tolerance times ‖δx‖∞): qᵀδx < −ε, ‖P δx‖∞ ≤ ε and A δx in the recession cone
/// of [l, u] (≤ ε where u is finite, ≥ −ε where l is). Pdx, Adx get P δx and A δx as far as the
/// test got. No allocation.
bool unbounded_ray_test(const SparseMatrix& P_upper, const SparseMatrix& A, const Eigen::VectorXd& l,
                        const Eigen::VectorXd& u, const Eigen::VectorXd& dx, double q_dx, double eps,
                        Eigen::VectorXd& Pdx, Eigen::VectorXd& Adx);

}  // namespace mpc::detail
