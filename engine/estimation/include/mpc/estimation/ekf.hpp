#pragma once
// Extended Kalman filter on a nonlinear discrete model, with its measurement model y = h(x).
#include <Eigen/Dense>
#include <memory>
#include <utility>

#include "mpc/estimation/discrete_model.hpp"
#include "mpc/estimation/estimator.hpp"

namespace mpc {

/// Measurement y = h(x) with Jacobian Hx = ∂h/∂x. No allocation.
class MeasurementModel {
 public:
  virtual ~MeasurementModel() = default;
  virtual int nx() const = 0;
  virtual int ny() const = 0;
  virtual void measure(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> y) = 0;
  virtual void jacobian(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::MatrixXd> Hx) = 0;
};

/// y = C x.
class LinearMeasurement final : public MeasurementModel {
 public:
  explicit LinearMeasurement(Eigen::MatrixXd C) : C_(std::move(C)) {}
  int nx() const override { return static_cast<int>(C_.cols()); }
  int ny() const override { return static_cast<int>(C_.rows()); }
  void measure(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> y) override {
    y.noalias() = C_ * x;
  }
  void jacobian(const Eigen::Ref<const Eigen::VectorXd>&, Eigen::Ref<Eigen::MatrixXd> Hx) override { Hx = C_; }

 private:
  Eigen::MatrixXd C_;
};

/// Extended Kalman filter: x = f(x, u), P = F P Fᵀ + Q with F = ∂f/∂x at the previous
/// estimate; ν = y − h(x), Hx = ∂h/∂x at the prediction, Joseph-form update as KalmanFilter.
/// Q (nx x nx) is additive process noise on the discrete state, R (ny x ny) measurement noise.
class ExtendedKalmanFilter : public Estimator {
 public:
  ExtendedKalmanFilter(std::shared_ptr<DiscreteModel> f, std::shared_ptr<MeasurementModel> h, Eigen::MatrixXd Q,
                       Eigen::MatrixXd R, const GateSettings& gate = {});
  int nx() const override { return nx_; }
  int ny() const override { return ny_; }
  void reset(const Eigen::VectorXd& x0, const Eigen::MatrixXd& P0) override;
  void predict(const Eigen::Ref<const Eigen::VectorXd>& u) override;
  bool update(const Eigen::Ref<const Eigen::VectorXd>& y) override;
  const Eigen::VectorXd& estimate() const override { return x_; }
  const Eigen::MatrixXd* covariance() const override { return &P_; }
  int dropped() const override { return gate_.dropped(); }

 private:
  std::shared_ptr<DiscreteModel> f_;
  std::shared_ptr<MeasurementModel> h_;
  int nx_, nu_, ny_;
  Eigen::MatrixXd Q_, R_;
  MeasurementGate gate_;
  Eigen::VectorXd x_, xtmp_, yhat_, innov_, sinv_nu_;
  Eigen::MatrixXd P_, F_, Fu_, Hx_, tmp_, K_, Kt_, PHt_, S_, IKH_, KR_, I_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
};

}  // namespace mpc
