// Tilt KF and the complementary filter (Figure 3).
#include "mpc/estimation/tilt.hpp"

#include <cmath>
#include <numbers>

#include "mpc/common/error.hpp"

namespace mpc {

double tilt_from_accel(double a_x, double a_z) { return std::atan2(a_x, a_z); }

namespace {

KalmanModel tilt_model(double dt, const TiltNoise& n) {
  if (!(dt > 0.0)) throw InputError("estimator.dt", "must be > 0, got " + std::to_string(dt));
  if (!(n.gyro_std > 0.0) || !(n.bias_walk_std >= 0.0) || !(n.angle_std > 0.0))
    throw InputError("estimator.tilt", "gyro_std and angle_std must be > 0, bias_walk_std >= 0");
  KalmanModel m;
  m.A = Eigen::Matrix2d{{1.0, -dt}, {0.0, 1.0}};
  m.B = Eigen::Vector2d(dt, 0.0);
  m.H = Eigen::RowVector2d(1.0, 0.0);
  m.Q = Eigen::Vector2d(n.gyro_std * n.gyro_std * dt * dt, n.bias_walk_std * n.bias_walk_std * dt).asDiagonal();
  m.R = Eigen::MatrixXd::Constant(1, 1, n.angle_std * n.angle_std);
  return m;
}

GateSettings innovation_part(const GateSettings& g) {
  GateSettings s;
  s.chi2_probability = g.chi2_probability;
  return s;
}

GateSettings raw_part(GateSettings g) {
  g.chi2_probability = 0.0;
  return g;
}

}  // namespace

TiltKalmanFilter::TiltKalmanFilter(double dt, const TiltNoise& noise, const GateSettings& gate)
    : kf_(tilt_model(dt, noise), innovation_part(gate)), raw_gate_(raw_part(gate), 2), angle_(1) {}

void TiltKalmanFilter::reset(const Eigen::VectorXd& x0, const Eigen::MatrixXd& P0) {
  kf_.reset(x0, P0);
  raw_gate_.reset();
}

void TiltKalmanFilter::predict(const Eigen::Ref<const Eigen::VectorXd>& u) { kf_.predict(u); }

bool TiltKalmanFilter::update(const Eigen::Ref<const Eigen::VectorXd>& y) {
  if (y.size() != 2)
    throw InputError("estimator.y", "tilt filter expects [a_x, a_z], got " + std::to_string(y.size()) + " entries");
  const GateVerdict v = raw_gate_.screen(y);
  raw_gate_.record(v, y);
  if (v != GateVerdict::accepted) return false;
  // θ_acc near the estimate (no 2π jump in the innovation).
  double a = tilt_from_accel(y(0), y(1));
  const double th = kf_.estimate()(0);
  a = th + std::remainder(a - th, 2.0 * std::numbers::pi);
  angle_(0) = a;
  return kf_.update(angle_);
}

ComplementaryFilter::ComplementaryFilter(double dt, double alpha, const GateSettings& gate)
    : dt_(dt), alpha_(alpha), gate_(raw_part(gate), 2), x_(Eigen::VectorXd::Zero(1)) {
  if (!(dt > 0.0)) throw InputError("estimator.dt", "must be > 0, got " + std::to_string(dt));
  if (!(alpha >= 0.0 && alpha <= 1.0))
    throw InputError("estimator.alpha", "must be in [0, 1], got " + std::to_string(alpha));
  if (gate.chi2_probability != 0.0)
    throw InputError("gate.chi2_probability", "the complementary filter has no innovation covariance; use 0");
}

void ComplementaryFilter::reset(const Eigen::VectorXd& x0, const Eigen::MatrixXd&) {
  if (x0.size() != 1) throw InputError("estimator.x0", "expected 1 entry, got " + std::to_string(x0.size()));
  x_ = x0;
  gate_.reset();
}

void ComplementaryFilter::predict(const Eigen::Ref<const Eigen::VectorXd>& u) { x_(0) += u(0) * dt_; }

bool ComplementaryFilter::update(const Eigen::Ref<const Eigen::VectorXd>& y) {
  const GateVerdict v = gate_.screen(y);
  gate_.record(v, y);
  if (v != GateVerdict::accepted) return false;
  const double th = x_(0);
  const double a = th + std::remainder(tilt_from_accel(y(0), y(1)) - th, 2.0 * std::numbers::pi);
  x_(0) = alpha_ * th + (1.0 - alpha_) * a;
  return true;
}

}  // namespace mpc
