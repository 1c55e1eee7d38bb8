#pragma once
// Linear(ized) models and their discretization.
#include <Eigen/Dense>
#include <string>
#include <vector>

namespace mpc {

/// Continuous-time affine model  x' = A x + B u + c.
struct ContinuousModel {
  Eigen::MatrixXd A;                     ///< nx x nx
  Eigen::MatrixXd B;                     ///< nx x nu
  Eigen::VectorXd c;                     ///< nx (affine term; zero if empty)
  std::vector<std::string> state_names;  ///< nx (optional)
  std::vector<std::string> input_names;  ///< nu (optional)
  int nx() const { return static_cast<int>(A.rows()); }
  int nu() const { return static_cast<int>(B.cols()); }
};

/// Discrete-time affine model  x[k+1] = A x[k] + B u[k] + c, sample time dt [s].
struct LinearModel {
  Eigen::MatrixXd A;                     ///< nx x nx
  Eigen::MatrixXd B;                     ///< nx x nu
  Eigen::VectorXd c;                     ///< nx (always sized; zero when the model has no affine term)
  double dt = 0.0;                       ///< sample time [s]
  std::vector<std::string> state_names;  ///< nx
  std::vector<std::string> input_names;  ///< nu
  int nx() const { return static_cast<int>(A.rows()); }
  int nu() const { return static_cast<int>(B.cols()); }
  /// Throws InputError naming the inconsistent field.
  void validate() const;
};

/// Zero-order-hold discretization, exact for piecewise-constant input:
///   expm([[A, B, c], [0, 0, 0]] * dt) = [[Ad, Bd, cd], [0, I, 0]].
LinearModel discretize_zoh(const ContinuousModel& m, double dt);

/// Forward Euler: Ad = I + A dt, Bd = B dt, cd = c dt (for comparison and tests).
LinearModel discretize_euler(const ContinuousModel& m, double dt);

/// Matrix exponential (scaling and squaring with a Pade(13) approximant).
Eigen::MatrixXd expm(const Eigen::MatrixXd& M);

}  // namespace mpc
