#pragma once
// Riccati equations, solved here once for the whole engine: the discrete algebraic one (LQR
// gains, terminal weights, steady-state Kalman filters), the continuous one (the ballbot's
// balancing loop), and the finite-horizon recursion (the receding-horizon law's first gain).
#include <Eigen/Dense>
#include <string>

namespace mpc {

/// Stabilizing solution of the control DARE
///   X = AᵀXA − AᵀXB (R + BᵀXB)⁻¹ BᵀXA + Q
/// by structure-preserving doubling (A₀ = A, G₀ = B R⁻¹ Bᵀ, H₀ = Q; W = I + G H,
/// A ← A W⁻¹ A, G ← G + A W⁻¹ G Aᵀ, H ← H + Aᵀ H W⁻¹ A; H → X): quadratic convergence;
/// needs R ≻ 0, (A, B) stabilizable and (A, Q^½) detectable. Sizes are the caller's to check.
struct DareSolution {
  Eigen::MatrixXd X;  ///< n x n, symmetric
  int iterations = 0;
  bool converged = false;
};
DareSolution solve_dare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                        const Eigen::MatrixXd& R, double tol = 1e-12, int max_iter = 100);

/// Infinite-horizon LQR of x⁺ = A x + B u with stage cost xᵀQx + uᵀRu, u = −K x:
///   X from solve_dare,   K = (R + BᵀXB)⁻¹ BᵀXA   (nu x nx).
struct LqrSolution {
  Eigen::MatrixXd X;  ///< nx x nx, symmetric PSD (also the DARE terminal weight QN)
  Eigen::MatrixXd K;  ///< nu x nx
  bool converged = false;
};
/// R must be positive definite (K is then finite); check `converged` and X.allFinite().
LqrSolution solve_lqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                      const Eigen::MatrixXd& R, double tol = 1e-12, int max_iter = 100);

/// First-stage gain K_0 of the finite-horizon LQR with terminal weight QN over N ≥ 1 stages, by
/// the backward recursion S_N = QN, K_k = (R + BᵀS_{k+1}B)⁺ BᵀS_{k+1}A,
/// S_k = Q + AᵀS_{k+1}(A − B K_k): the unconstrained receding-horizon law is u = −K_0 x.
Eigen::MatrixXd finite_horizon_lqr_gain(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                                        const Eigen::MatrixXd& R, const Eigen::MatrixXd& QN, int N);

/// Solution of the filter algebraic Riccati equation (the control DARE of the dual pair Aᵀ, Hᵀ)
///   P = A P Aᵀ − A P Hᵀ (H P Hᵀ + R)⁻¹ H P Aᵀ + Q   (P: a-priori steady-state covariance).
struct DareResult {
  Eigen::MatrixXd P_prior;  ///< nx x nx, steady-state a-priori covariance
  Eigen::MatrixXd P_post;   ///< nx x nx, steady-state a-posteriori covariance (I − K H) P_prior
  Eigen::MatrixXd K;        ///< nx x ny, steady-state gain P_prior Hᵀ (H P_prior Hᵀ + R)⁻¹
  int iterations = 0;
  bool converged = false;
};
/// solve_dare(Aᵀ, Hᵀ, Q, R); needs (A, H) detectable and (A, Q^½) stabilizable. Throws
/// InputError("estimator.A" / "estimator.Q" / "estimator.R") on wrong sizes or non-finite entries.
DareResult solve_filter_dare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& H, const Eigen::MatrixXd& Q,
                             const Eigen::MatrixXd& R, double tol = 1e-12, int max_iter = 100);

/// Stabilizing solution S of the CARE AᵀS + SA − S B R⁻¹ Bᵀ S + Q = 0 (Q ⪰ 0, R ≻ 0).
/// The stable invariant subspace of the Hamiltonian H = [A, −B R⁻¹ Bᵀ; −Q, −Aᵀ] is the null
/// space of sign(H) + I, so [W12; W22 + I] S = −[W11 + I; W21] with W = sign(H), computed by
/// the scaled Newton iteration Z ← (Z/c + c Z⁻¹)/2, c = |det Z|^(1/2n). Then Newton-Kleinman
/// steps (K = R⁻¹BᵀS; solve the Lyapunov equation (A − BK)ᵀS + S(A − BK) + Q + KᵀRK = 0)
/// remove the rounding of the sign iteration. Throws InputError(where) if (A, B) is not
/// stabilizable or (A, Q) not detectable (H has eigenvalues on the imaginary axis).
Eigen::MatrixXd solve_care(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                           const Eigen::MatrixXd& R, const std::string& where);

/// Residual AᵀS + SA − S B R⁻¹ Bᵀ S + Q of the CARE.
Eigen::MatrixXd care_residual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                              const Eigen::MatrixXd& R, const Eigen::MatrixXd& S);

}  // namespace mpc
