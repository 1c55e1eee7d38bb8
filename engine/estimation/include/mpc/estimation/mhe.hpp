#pragma once
// Moving horizon estimation (eq. 35–38) solved as a QP through mpc::QpSolver, linear or by
// Gauss–Newton for nonlinear dynamics.
#include <Eigen/Dense>
#include <memory>
#include <string>
#include <vector>

#include "mpc/estimation/discrete_model.hpp"
#include "mpc/estimation/estimator.hpp"
#include "mpc/qp/qp.hpp"
#include "mpc/solvers/solver_factory.hpp"

namespace mpc {

/// How the process noise w_k enters the window dynamics:
///   additive: x_{k+1} = f(x_k, u_k) + w_k           (nw = nx)
///   input:    x_{k+1} = f(x_k, u_k + w_k)           (nw = nu; linearized through ∂f/∂u)
enum class MheNoise { additive, input };

/// Window measurement y_k = Σ_{j=0}^{S−1} C[j] x_{k−j} (each C[j]: ny x nx): S = 1 is the
/// usual y = C x; S = 3 lets an acceleration be measured "in terms of the position" as the
/// second difference (p_k − 2 p_{k−1} + p_{k−2}) / dt². A channel whose stencil reaches
/// before the window's first state is left out at those first window positions.
struct MheMeasurement {
  std::vector<Eigen::MatrixXd> C;
};

struct MheSettings {
  int horizon = 10;   ///< N ≥ 1: N transitions, N+1 states and samples in the window
  Eigen::MatrixXd Q;  ///< nw x nw process noise covariance (SPD): weight Q⁻¹ on w_k
  Eigen::MatrixXd R;  ///< ny x ny measurement noise covariance (SPD): weight R⁻¹
  /// nx x nx constant arrival-cost covariance P_x (weight P_x⁻¹ on x_0 − x̃_0) once the window
  /// slides; empty = the P0 given to reset(). Until the window is full, position 0 is the
  /// reset time and carries the prior (x0, P0⁻¹): the estimator is then full-information.
  Eigen::MatrixXd arrival_covariance;
  Eigen::VectorXd x_min, x_max;  ///< nx, state bounds on every window state (empty = none)
  MheNoise noise = MheNoise::additive;
  /// Gauss–Newton iterations per update for nonlinear models (≥ 1; linear models use 1).
  int gauss_newton_iterations = 1;
  SolverConfig solver;  ///< QP solver and its settings
  /// Range and rate checks (the MHE has no innovation covariance: chi2_probability must be 0).
  GateSettings gate;
  /// Messages naming bad fields ("estimator.mhe.Q: expected 2 x 2, got 3 x 3"); empty if valid.
  std::vector<std::string> validate(int nx, int nu, int ny) const;
};

/// Moving horizon estimator, eq. 35–38:
///   min ‖x_0 − x̃_0‖²_{P_x⁻¹} + Σ_{k=0}^{N} ‖y_k − Σ_j C_j x_{k−j}‖²_{R⁻¹} + Σ_{k=0}^{N−1} ‖w_k‖²_{Q⁻¹}
///   s.t. x_{k+1} = F_k x_k + G_k w_k + d_k (the model, linearized for nonlinear f),
///        x_min ≤ x_k ≤ x_max.
/// QP variables z = [x_0..x_N, w_0..w_{N−1}]: (N+1) nx + N nw (3-state differential drive with
/// input noise: 5N + 3, the 33/43/53 of Table III). Rows: N nx dynamics equalities, then
/// (N+1) nx state-bound rows. P (upper, banded: stencil coupling) and A are built once with
/// fixed dense blocks; for a linear model with every sample present only q (y, x̃_0) and l, u
/// (B u_k + c, bounds) change per step. Missing or gated samples zero their weight (P values,
/// same pattern); nonlinear models re-linearize (A values) and call update_matrices.
/// Arrival cost: x̃_0 for the slid window is the previous solution's estimate of its second
/// state (the smoothed prior), weight constant (MheSettings::arrival_covariance).
/// Warm start: the previous primal/dual solution shifted one sample.
class MovingHorizonEstimator : public Estimator {
 public:
  /// Throws InputError("estimator.mhe.<field>") on bad settings or sizes.
  MovingHorizonEstimator(std::shared_ptr<DiscreteModel> model, MheMeasurement measurement, MheSettings settings);
  int nx() const override { return nx_; }
  int ny() const override { return ny_; }
  void reset(const Eigen::VectorXd& x0, const Eigen::MatrixXd& P0) override;
  /// Stores u and extends (or slides) the window; the new last state is f(x̂, u).
  void predict(const Eigen::Ref<const Eigen::VectorXd>& u) override;
  /// Gates y, stores it at the newest window position and solves the window QP.
  bool update(const Eigen::Ref<const Eigen::VectorXd>& y) override;
  const Eigen::VectorXd& estimate() const override { return x_hat_; }
  int dropped() const override { return gate_.dropped(); }

  int horizon() const { return N_; }
  int num_variables() const { return n_; }    ///< (N+1) nx + N nw
  int num_constraints() const { return m_; }  ///< N nx + (N+1) nx
  int window_size() const { return count_; }  ///< states in the window now (1..N+1)
  /// nx x (N+1), the window estimate (columns ≥ window_size() are extrapolation).
  const Eigen::MatrixXd& window_states() const { return X_; }
  const Eigen::MatrixXd& window_noise() const { return W_; }  ///< nw x N
  /// ‖Δz‖∞ of each Gauss–Newton iteration of the last update.
  const std::vector<double>& gauss_newton_steps() const { return gn_steps_; }
  int last_iterations() const { return last_iterations_; }  ///< QP iterations, summed over GN
  int failed_solves() const { return failed_solves_; }
  int matrix_updates() const { return matrix_updates_; }  ///< update_matrices calls so far
  const Qp& qp() const { return qp_; }

 private:
  // Construction, in order.
  void check_inputs();              // model, measurement sizes, settings; sets nx_, nu_, ny_
  void compute_weights();           // depth_, Rinv_ per window position, Qinv_, Pinv0_, Pinv_arrival_
  void build_hessian_pattern();     // qp_.P: banded state blocks, Q⁻¹ per w_k
  void build_constraint_pattern();  // qp_.A: dynamics and bound rows, fx_pos_, g_pos_; q, l, u sized
  void allocate_window();           // window data and workspace
  void setup_solver();              // the first QP, the solver and its setup
  // Per update.
  void assemble_hessian();  // P values from weights and the measurement mask
  void linearize_window();  // A values and d_k around X_, W_
  void fill_vectors();      // q, l, u
  bool solve_window();

  std::shared_ptr<DiscreteModel> model_;
  MheMeasurement meas_;
  MheSettings s_;
  int nx_, nu_, nw_, ny_, N_, S_, n_, m_;
  std::vector<int> depth_;  // ny, stencil depth of each channel
  Eigen::MatrixXd Rinv_, Qinv_, Pinv0_, Pinv_arrival_;
  std::unique_ptr<QpSolver> solver_;
  SolveStatus setup_status_ = SolveStatus::unsolved;
  Qp qp_;
  MeasurementGate gate_;
  // Value positions in qp_.A of −F_k(i, j) and −G_k(i, j), column-major per k.
  std::vector<int> fx_pos_, g_pos_;
  std::vector<int> p_row_;  // per value of qp_.P: row (column is implied by the CSC loop)
  Eigen::MatrixXd Hd_;      // (N+1) nx square, dense state part of P
  Eigen::MatrixXd Wk_;      // ny x ny, masked weight of one sample
  Eigen::MatrixXd CW_;      // nx x ny
  Eigen::VectorXd d_;       // nx x N flattened affine terms
  // Window data, position 0 = oldest.
  Eigen::MatrixXd X_, W_, U_, Y_;          // nx x (N+1), nw x N, nu x N, ny x (N+1)
  std::vector<char> have_y_, mask_built_;  // N+1, measurement present / mask P was built with
  bool arrival_built_ = false, built_once_ = false;
  bool slid_ = false;  // window has slid at least once since reset
  int count_ = 1;
  Eigen::VectorXd x_prior_, x_hat_;
  Eigen::VectorXd z_warm_, y_warm_, z_prev_;
  Eigen::MatrixXd Fx_, Fu_;
  Eigen::VectorXd fx_, ww_;
  std::vector<double> gn_steps_;
  int last_iterations_ = 0, failed_solves_ = 0, matrix_updates_ = 0;
  bool solution_valid_ = false;
};

}  // namespace mpc
