#pragma once
// The linear MPC tracking problem (DESIGN.md §3):
//   min Σ_{k=0}^{N-1} ‖q_k − r_k‖²_Q + ‖u_k − u_ref,k‖²_R + ‖q_N − r_N‖²_QN
//   s.t. q_{k+1} = A q_k + B u_k + c, q_0 = x̂, x_min ≤ q_k ≤ x_max (k ≥ 1), u_min ≤ u_k ≤ u_max.
#include <Eigen/Dense>

#include "mpc/model/linear_model.hpp"

namespace mpc {

struct MpcProblem {
  LinearModel model;
  int horizon = 20;              ///< N ≥ 1
  Eigen::MatrixXd Q;             ///< nx x nx, symmetric PSD stage state weight
  Eigen::MatrixXd QN;            ///< nx x nx, symmetric PSD terminal weight (on q_N alone)
  Eigen::MatrixXd R;             ///< nu x nu, symmetric PSD input weight
  Eigen::VectorXd x_min, x_max;  ///< nx, state bounds on q_1..q_N (±inf allowed)
  Eigen::VectorXd u_min, u_max;  ///< nu, input bounds on u_0..u_{N-1}
  int nx() const { return model.nx(); }
  int nu() const { return model.nu(); }
  /// Throws InputError naming the field ("controller.Q", "controller.bounds.input_min").
  void validate() const;
};

/// Sizes of the sparse formulation: x = [q_0..q_N, u_0..u_{N-1}].
struct SparseLayout {
  int nx = 0, nu = 0, N = 0;
  int n() const { return (N + 1) * nx + N * nu; }
  /// Rows: (N+1) nx equalities (initial state + dynamics), then N nx state-bound rows for
  /// q_1..q_N, then N nu input-bound rows.
  int m() const { return (N + 1) * nx + N * nx + N * nu; }
  int state(int k) const { return k * nx; }                                 ///< index of q_k in x
  int input(int k) const { return (N + 1) * nx + k * nu; }                  ///< index of u_k in x
  int state_bound_row(int k) const { return (N + 1) * nx + (k - 1) * nx; }  ///< k ≥ 1
  int input_bound_row(int k) const { return (N + 1) * nx + N * nx + k * nu; }
};

/// The weights' positive semidefiniteness test (MpcProblem::validate, the solvers' stage blocks):
/// W's smallest eigenvalue ≥ −1e-9 (1 + max |W_ij|) (W symmetric). `min_eig` gets that eigenvalue.
bool weight_positive_semidefinite(const Eigen::MatrixXd& W, double* min_eig = nullptr);

/// Unconstrained closed-loop spectral radius of the receding-horizon law u = K x̂ + ...
/// (≥ 1 means the loop diverges even without active constraints: worth a warning).
double unconstrained_spectral_radius(const MpcProblem& p);

}  // namespace mpc
