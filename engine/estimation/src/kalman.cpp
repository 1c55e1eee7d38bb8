// Linear Kalman filters: time-varying (Joseph form), kinematic (eq. 27–34), steady state (filter
// DARE by doubling).
#include "mpc/estimation/kalman.hpp"

#include "kalman_common.hpp"
#include "mpc/common/error.hpp"

namespace mpc {

using kalman_detail::dims;
using kalman_detail::joseph_correct;
using kalman_detail::require_size;
using kalman_detail::require_spd;

void KalmanModel::validate() const {
  const Eigen::Index n = A.rows();
  if (n < 1) throw InputError("estimator.A", "must have at least one state");
  require_size(A, n, n, "estimator.A");
  if (B.rows() != n && !(B.size() == 0))
    throw InputError("estimator.B", "expected " + std::to_string(n) + " rows, got " + std::to_string(B.rows()));
  if (c.size() != 0 && c.size() != n)
    throw InputError("estimator.c", "expected " + std::to_string(n) + " entries, got " + std::to_string(c.size()));
  if (H.cols() != n || H.rows() < 1)
    throw InputError("estimator.H", "expected ny x " + std::to_string(n) + ", got " + dims(H.rows(), H.cols()));
  require_size(Q, n, n, "estimator.Q");
  require_size(R, H.rows(), H.rows(), "estimator.R");
  require_spd(Q, "estimator.Q", true);
  require_spd(R, "estimator.R", false);
}

KalmanFilter::KalmanFilter(KalmanModel model, const GateSettings& gate) : m_(std::move(model)) {
  if (m_.B.size() == 0) m_.B = Eigen::MatrixXd::Zero(m_.A.rows(), 0);
  if (m_.c.size() == 0) m_.c = Eigen::VectorXd::Zero(m_.A.rows());
  m_.validate();
  gate_ = MeasurementGate(gate, m_.ny());
  const int n = m_.nx(), p = m_.ny();
  x_ = Eigen::VectorXd::Zero(n);
  xtmp_ = x_;
  nu_ = Eigen::VectorXd::Zero(p);
  sinv_nu_ = nu_;
  P_ = Eigen::MatrixXd::Identity(n, n);
  tmp_ = P_;
  I_ = P_;
  IKH_ = P_;
  K_ = Eigen::MatrixXd::Zero(n, p);
  Kt_ = Eigen::MatrixXd::Zero(p, n);
  PHt_ = K_;
  KR_ = K_;
  S_ = Eigen::MatrixXd::Identity(p, p);
  llt_.compute(S_);  // sizes the factor's storage (LLT(size) leaves its info unset: UB when copied)
}

void KalmanFilter::reset(const Eigen::VectorXd& x0, const Eigen::MatrixXd& P0) {
  if (x0.size() != nx())
    throw InputError("estimator.x0", "expected " + std::to_string(nx()) + " entries, got " + std::to_string(x0.size()));
  require_size(P0, nx(), nx(), "estimator.P0");
  x_ = x0;
  P_ = P0;
  gate_.reset();
  nis_ = 0.0;
}

void KalmanFilter::predict(const Eigen::Ref<const Eigen::VectorXd>& u) {
  xtmp_.noalias() = m_.A * x_;
  if (m_.nu() > 0) xtmp_.noalias() += m_.B * u;
  x_ = xtmp_ + m_.c;
  tmp_.noalias() = m_.A * P_;
  P_.noalias() = tmp_ * m_.A.transpose();
  P_ += m_.Q;
}

bool KalmanFilter::update(const Eigen::Ref<const Eigen::VectorXd>& y) {
  GateVerdict v = gate_.screen(y);
  if (v == GateVerdict::accepted) {
    nu_ = y;
    nu_.noalias() -= m_.H * x_;
    PHt_.noalias() = P_ * m_.H.transpose();
    S_.noalias() = m_.H * PHt_;
    S_ += m_.R;
    llt_.compute(S_);
    sinv_nu_ = nu_;
    llt_.solveInPlace(sinv_nu_);
    nis_ = nu_.dot(sinv_nu_);
    v = gate_.screen_innovation(nis_);
  }
  gate_.record(v, y);
  if (v != GateVerdict::accepted) return false;
  joseph_correct(x_, P_, m_.H, m_.R, nu_, llt_, PHt_, Kt_, K_, IKH_, KR_, tmp_, I_);
  return true;
}

KalmanFilter make_kinematic_kf(double dt, int dims_, double q, double r_pos, double r_acc, const GateSettings& gate) {
  if (!(dt > 0.0)) throw InputError("estimator.dt", "must be > 0, got " + std::to_string(dt));
  if (dims_ < 1) throw InputError("estimator.dims", "must be >= 1, got " + std::to_string(dims_));
  if (!(q >= 0.0)) throw InputError("estimator.q", "must be >= 0, got " + std::to_string(q));
  if (!(r_pos > 0.0)) throw InputError("estimator.r_pos", "must be > 0, got " + std::to_string(r_pos));
  if (!(r_acc > 0.0)) throw InputError("estimator.r_acc", "must be > 0, got " + std::to_string(r_acc));
  const int d = dims_, n = 3 * d;
  Eigen::Matrix3d a1, q1;
  a1 << 1, dt, 0.5 * dt * dt, 0, 1, dt, 0, 0, 1;  // eq. 28 per axis
  const double t2 = dt * dt, t3 = t2 * dt, t4 = t3 * dt, t5 = t4 * dt;
  q1 << t5 / 20, t4 / 8, t3 / 6, t4 / 8, t3 / 3, t2 / 2, t3 / 6, t2 / 2, dt;
  KalmanModel m;
  m.A = Eigen::MatrixXd::Zero(n, n);
  m.Q = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < d; ++k) {
        m.A(i * d + k, j * d + k) = a1(i, j);
        m.Q(i * d + k, j * d + k) = q * q1(i, j);
      }
  m.B = Eigen::MatrixXd::Zero(n, 0);
  m.H = Eigen::MatrixXd::Zero(2 * d, n);  // eq. 29: position, then acceleration
  for (int k = 0; k < d; ++k) {
    m.H(k, k) = 1.0;
    m.H(d + k, 2 * d + k) = 1.0;
  }
  m.R = Eigen::MatrixXd::Zero(2 * d, 2 * d);
  m.R.diagonal().head(d).setConstant(r_pos * r_pos);
  m.R.diagonal().tail(d).setConstant(r_acc * r_acc);
  return KalmanFilter(std::move(m), gate);
}

// Steady-state KF

SteadyStateKalmanFilter::SteadyStateKalmanFilter(KalmanModel model, const GateSettings& gate) : m_(std::move(model)) {
  if (m_.B.size() == 0) m_.B = Eigen::MatrixXd::Zero(m_.A.rows(), 0);
  if (m_.c.size() == 0) m_.c = Eigen::VectorXd::Zero(m_.A.rows());
  m_.validate();
  gate_ = MeasurementGate(gate, m_.ny());
  dare_ = solve_filter_dare(m_.A, m_.H, m_.Q, m_.R);
  if (!dare_.converged || !dare_.P_prior.allFinite())
    throw InputError("estimator.dare", "the filter Riccati equation did not converge ((A, H) must be detectable)");
  S_ = m_.H * dare_.P_prior * m_.H.transpose() + m_.R;
  s_llt_.compute(S_);
  x_ = Eigen::VectorXd::Zero(m_.nx());
  xtmp_ = x_;
  nu_ = Eigen::VectorXd::Zero(m_.ny());
  sinv_nu_ = nu_;
}

void SteadyStateKalmanFilter::reset(const Eigen::VectorXd& x0, const Eigen::MatrixXd&) {
  if (x0.size() != nx())
    throw InputError("estimator.x0", "expected " + std::to_string(nx()) + " entries, got " + std::to_string(x0.size()));
  x_ = x0;
  gate_.reset();
}

void SteadyStateKalmanFilter::predict(const Eigen::Ref<const Eigen::VectorXd>& u) {
  xtmp_.noalias() = m_.A * x_;
  if (m_.nu() > 0) xtmp_.noalias() += m_.B * u;
  x_ = xtmp_ + m_.c;
}

bool SteadyStateKalmanFilter::update(const Eigen::Ref<const Eigen::VectorXd>& y) {
  GateVerdict v = gate_.screen(y);
  if (v == GateVerdict::accepted) {
    nu_ = y;
    nu_.noalias() -= m_.H * x_;
    sinv_nu_ = nu_;
    s_llt_.solveInPlace(sinv_nu_);
    v = gate_.screen_innovation(nu_.dot(sinv_nu_));
  }
  gate_.record(v, y);
  if (v != GateVerdict::accepted) return false;
  x_.noalias() += dare_.K * nu_;
  return true;
}

}  // namespace mpc
