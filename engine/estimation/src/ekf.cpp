// Extended Kalman filter (Joseph-form update as the linear filter).
#include "mpc/estimation/ekf.hpp"

#include "kalman_common.hpp"
#include "mpc/common/error.hpp"

namespace mpc {

using kalman_detail::joseph_correct;
using kalman_detail::require_size;
using kalman_detail::require_spd;

ExtendedKalmanFilter::ExtendedKalmanFilter(std::shared_ptr<DiscreteModel> f, std::shared_ptr<MeasurementModel> h,
                                           Eigen::MatrixXd Q, Eigen::MatrixXd R, const GateSettings& gate)
    : f_(std::move(f)), h_(std::move(h)), Q_(std::move(Q)), R_(std::move(R)) {
  if (!f_ || !h_) throw InputError("estimator.model", "EKF needs a dynamics and a measurement model");
  nx_ = f_->nx();
  nu_ = f_->nu();
  ny_ = h_->ny();
  if (h_->nx() != nx_)
    throw InputError("estimator.measurement",
                     "measurement model has " + std::to_string(h_->nx()) + " states, dynamics " + std::to_string(nx_));
  require_size(Q_, nx_, nx_, "estimator.Q");
  require_size(R_, ny_, ny_, "estimator.R");
  require_spd(Q_, "estimator.Q", true);
  require_spd(R_, "estimator.R", false);
  gate_ = MeasurementGate(gate, ny_);
  x_ = Eigen::VectorXd::Zero(nx_);
  xtmp_ = x_;
  yhat_ = Eigen::VectorXd::Zero(ny_);
  innov_ = yhat_;
  sinv_nu_ = yhat_;
  I_ = Eigen::MatrixXd::Identity(nx_, nx_);
  P_ = I_;
  F_ = I_;
  tmp_ = I_;
  IKH_ = I_;
  Fu_ = Eigen::MatrixXd::Zero(nx_, nu_);
  Hx_ = Eigen::MatrixXd::Zero(ny_, nx_);
  K_ = Eigen::MatrixXd::Zero(nx_, ny_);
  Kt_ = Eigen::MatrixXd::Zero(ny_, nx_);
  PHt_ = K_;
  KR_ = K_;
  S_ = Eigen::MatrixXd::Identity(ny_, ny_);
  llt_.compute(S_);  // sizes the factor's storage (LLT(size) leaves its info unset: UB when copied)
}

void ExtendedKalmanFilter::reset(const Eigen::VectorXd& x0, const Eigen::MatrixXd& P0) {
  if (x0.size() != nx_)
    throw InputError("estimator.x0", "expected " + std::to_string(nx_) + " entries, got " + std::to_string(x0.size()));
  require_size(P0, nx_, nx_, "estimator.P0");
  x_ = x0;
  P_ = P0;
  gate_.reset();
}

void ExtendedKalmanFilter::predict(const Eigen::Ref<const Eigen::VectorXd>& u) {
  f_->jacobians(x_, u, F_, Fu_);
  f_->step(x_, u, xtmp_);
  x_ = xtmp_;
  tmp_.noalias() = F_ * P_;
  P_.noalias() = tmp_ * F_.transpose();
  P_ += Q_;
}

bool ExtendedKalmanFilter::update(const Eigen::Ref<const Eigen::VectorXd>& y) {
  GateVerdict v = gate_.screen(y);
  if (v == GateVerdict::accepted) {
    h_->measure(x_, yhat_);
    h_->jacobian(x_, Hx_);
    innov_ = y - yhat_;
    PHt_.noalias() = P_ * Hx_.transpose();
    S_.noalias() = Hx_ * PHt_;
    S_ += R_;
    llt_.compute(S_);
    sinv_nu_ = innov_;
    llt_.solveInPlace(sinv_nu_);
    v = gate_.screen_innovation(innov_.dot(sinv_nu_));
  }
  gate_.record(v, y);
  if (v != GateVerdict::accepted) return false;
  joseph_correct(x_, P_, Hx_, R_, innov_, llt_, PHt_, Kt_, K_, IKH_, KR_, tmp_, I_);
  return true;
}

}  // namespace mpc
