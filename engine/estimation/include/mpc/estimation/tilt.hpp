#pragma once
// Tilt estimation from a gyro and an accelerometer (Figure 3): the tilt Kalman filter with a
// gyro-bias state and the complementary filter it is compared with.
#include <Eigen/Dense>

#include "mpc/estimation/estimator.hpp"
#include "mpc/estimation/kalman.hpp"

namespace mpc {

/// Accelerometer tilt angle θ_acc = atan2(a_x, a_z) [rad] (any consistent units for a).
double tilt_from_accel(double a_x, double a_z);

struct TiltNoise {
  double gyro_std = 0.01;       ///< [rad/s] gyro white noise standard deviation
  double bias_walk_std = 1e-4;  ///< [rad/s/√s] gyro bias random walk
  double angle_std = 0.05;      ///< [rad] noise of the accelerometer angle
};

/// Tilt KF: state [θ, b] (angle [rad], gyro bias [rad/s]); input u = [ω_gyro] is the process
/// model: θ_{k+1} = θ_k + dt (ω_gyro − b_k), b_{k+1} = b_k, so A = [1 −dt; 0 1], B = [dt; 0],
/// Q = diag(gyro_std² dt², bias_walk_std² dt). Measurement y = [a_x, a_z] (raw accelerometer,
/// the gate's range/rate checks apply to these), converted to θ_acc = atan2(a_x, a_z) with
/// R = angle_std²; a chi-square gate (if set) tests the angle innovation (1 dof).
class TiltKalmanFilter : public Estimator {
 public:
  TiltKalmanFilter(double dt, const TiltNoise& noise = {}, const GateSettings& gate = {});
  int nx() const override { return 2; }
  int ny() const override { return 2; }
  void reset(const Eigen::VectorXd& x0, const Eigen::MatrixXd& P0) override;
  void predict(const Eigen::Ref<const Eigen::VectorXd>& u) override;
  bool update(const Eigen::Ref<const Eigen::VectorXd>& y) override;
  const Eigen::VectorXd& estimate() const override { return kf_.estimate(); }
  const Eigen::MatrixXd* covariance() const override { return kf_.covariance(); }
  int dropped() const override { return raw_gate_.dropped() + kf_.dropped(); }

 private:
  KalmanFilter kf_;
  MeasurementGate raw_gate_;
  Eigen::VectorXd angle_;  // 1
};

/// Complementary filter: θ ← α (θ + ω dt) + (1 − α) θ_acc. predict(u = [ω]) integrates the
/// gyro, update(y = [a_x, a_z]) blends in atan2(a_x, a_z). State [θ]. Gate: range/rate only.
class ComplementaryFilter : public Estimator {
 public:
  ComplementaryFilter(double dt, double alpha = 0.98, const GateSettings& gate = {});
  int nx() const override { return 1; }
  int ny() const override { return 2; }
  void reset(const Eigen::VectorXd& x0, const Eigen::MatrixXd& P0) override;
  void predict(const Eigen::Ref<const Eigen::VectorXd>& u) override;
  bool update(const Eigen::Ref<const Eigen::VectorXd>& y) override;
  const Eigen::VectorXd& estimate() const override { return x_; }
  int dropped() const override { return gate_.dropped(); }
  double alpha() const { return alpha_; }

 private:
  double dt_, alpha_;
  MeasurementGate gate_;
  Eigen::VectorXd x_;
};

}  // namespace mpc
