#pragma once
// The differential drive's kinematics (paper eq. 39), the one definition the robot model and
// the estimator benchmarks share: state x = [x, y, θ] ([m, m, rad]), input u = [v, ω] ([m/s, rad/s]).
#include <Eigen/Dense>

namespace mpc {

/// ẋ = v cos θ, ẏ = v sin θ, θ̇ = ω.
void diffdrive_kinematics(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                          Eigen::Ref<Eigen::VectorXd> xdot);

/// Its Jacobians: fx = ∂f/∂x = [0 0 −v sin θ; 0 0 v cos θ; 0 0 0] (3 x 3),
/// fu = ∂f/∂u = [cos θ 0; sin θ 0; 0 1] (3 x 2).
void diffdrive_jacobians(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                         Eigen::Ref<Eigen::MatrixXd> fx, Eigen::Ref<Eigen::MatrixXd> fu);

}  // namespace mpc
