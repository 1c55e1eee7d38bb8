#pragma once
// Ruiz equilibration shared by the sparse solvers (ADMM, interior point). Private to the engine.
#include "mpc/qp/qp.hpp"

namespace mpc::detail {

/// Scales the KKT matrix [P Aᵀ; A 0] towards unit column ∞-norms:
///   P̄ = c D P D, Ā = E A D, with D (n) and E (m) diagonal and c the cost scale.
/// Each of `iterations` passes sets δ_k = 1 / sqrt(‖column k‖∞) (norms below 1e-4 leave the
/// column alone, above 1e4 count as 1e4); with `scale_cost`, every pass also divides the cost by
/// max(mean_j ‖column j of P̄‖∞, ‖c D q‖∞), a zero q counting as 1.
/// P_scaled and A_scaled must have the patterns of P (upper triangle) and A; their values are
/// overwritten. work has size n + m. No allocation.
void ruiz_equilibrate(const SparseMatrix& P, const SparseMatrix& A, const Eigen::VectorXd& q, int iterations,
                      bool scale_cost, SparseMatrix& P_scaled, SparseMatrix& A_scaled, Eigen::VectorXd& D,
                      Eigen::VectorXd& E, double& c, Eigen::VectorXd& work);

}  // namespace mpc::detail
