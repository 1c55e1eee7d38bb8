// Kalman filters: linear (Joseph form), kinematic (eq. 27–34), steady state (filter DARE by
// doubling), tilt KF and complementary filter (Figure 3), EKF; discrete models for the EKF.
#include <cmath>
#include <numbers>

#include "mpc/common/error.hpp"
#include "mpc/estimation/estimator.hpp"
#include "mpc/model/robot_model.hpp"

namespace mpc {

namespace {

std::string dims(Eigen::Index r, Eigen::Index c) { return std::to_string(r) + " x " + std::to_string(c); }

void require_size(const Eigen::MatrixXd& M, Eigen::Index r, Eigen::Index c, const std::string& where) {
  if (M.rows() != r || M.cols() != c) throw InputError(where, "expected " + dims(r, c) + ", got " + dims(M.rows(), M.cols()));
  if (!M.allFinite()) throw InputError(where, "contains a non-finite entry");
}

void require_spd(const Eigen::MatrixXd& M, const std::string& where, bool semi) {
  if ((M - M.transpose()).cwiseAbs().maxCoeff() > 1e-9 * (1.0 + M.cwiseAbs().maxCoeff()))
    throw InputError(where, "must be symmetric");
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(M);
  const double lo = es.eigenvalues().minCoeff();
  if (semi ? lo < -1e-12 * (1.0 + M.cwiseAbs().maxCoeff()) : lo <= 0.0)
    throw InputError(where, std::string("must be symmetric positive ") + (semi ? "semi-definite" : "definite") +
                                ", smallest eigenvalue " + std::to_string(lo));
}

/// Joseph-form correction shared by the KF and EKF (eq. 32–33 with the stable covariance form):
///   S = H P Hᵀ + R, K = P Hᵀ S⁻¹, x += K ν, P = (I − K H) P (I − K H)ᵀ + K R Kᵀ, P ← (P + Pᵀ)/2.
/// S and its factor must already be computed (S_ and llt). No allocation.
void joseph_correct(Eigen::VectorXd& x, Eigen::MatrixXd& P, const Eigen::MatrixXd& H, const Eigen::MatrixXd& R,
                    const Eigen::VectorXd& nu, const Eigen::LLT<Eigen::MatrixXd>& llt, const Eigen::MatrixXd& PHt,
                    Eigen::MatrixXd& Kt, Eigen::MatrixXd& K, Eigen::MatrixXd& IKH, Eigen::MatrixXd& KR,
                    Eigen::MatrixXd& tmp, const Eigen::MatrixXd& I) {
  Kt = PHt.transpose();
  llt.solveInPlace(Kt);  // Kt = S⁻¹ H P = Kᵀ (S, P symmetric)
  K = Kt.transpose();
  x.noalias() += K * nu;
  IKH = I;
  IKH.noalias() -= K * H;
  tmp.noalias() = IKH * P;
  P.noalias() = tmp * IKH.transpose();
  KR.noalias() = K * R;
  P.noalias() += KR * K.transpose();
  tmp = P.transpose();
  P += tmp;
  P *= 0.5;
}

}  // namespace

// [SECTION] KalmanModel, KalmanFilter

void KalmanModel::validate() const {
  const Eigen::Index n = A.rows();
  if (n < 1) throw InputError("estimator.A", "must have at least one state");
  require_size(A, n, n, "estimator.A");
  if (B.rows() != n && !(B.size() == 0)) throw InputError("estimator.B", "expected " + std::to_string(n) + " rows, got " + std::to_string(B.rows()));
  if (c.size() != 0 && c.size() != n) throw InputError("estimator.c", "expected " + std::to_string(n) + " entries, got " + std::to_string(c.size()));
  if (H.cols() != n || H.rows() < 1) throw InputError("estimator.H", "expected ny x " + std::to_string(n) + ", got " + dims(H.rows(), H.cols()));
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
  llt_ = Eigen::LLT<Eigen::MatrixXd>(p);
  llt_.compute(S_);
}

void KalmanFilter::reset(const Eigen::VectorXd& x0, const Eigen::MatrixXd& P0) {
  if (x0.size() != nx()) throw InputError("estimator.x0", "expected " + std::to_string(nx()) + " entries, got " + std::to_string(x0.size()));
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

// [SECTION] Steady-state KF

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
  if (x0.size() != nx()) throw InputError("estimator.x0", "expected " + std::to_string(nx()) + " entries, got " + std::to_string(x0.size()));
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

// [SECTION] Tilt KF and complementary filter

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
  if (y.size() != 2) throw InputError("estimator.y", "tilt filter expects [a_x, a_z], got " + std::to_string(y.size()) + " entries");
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
  if (!(alpha >= 0.0 && alpha <= 1.0)) throw InputError("estimator.alpha", "must be in [0, 1], got " + std::to_string(alpha));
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

// [SECTION] Discrete models

LinearDiscreteModel::LinearDiscreteModel(Eigen::MatrixXd A, Eigen::MatrixXd B, Eigen::VectorXd c)
    : A_(std::move(A)), B_(std::move(B)), c_(std::move(c)) {
  if (A_.rows() != A_.cols() || A_.rows() < 1) throw InputError("estimator.model.A", "must be square and non-empty");
  if (B_.size() == 0) B_ = Eigen::MatrixXd::Zero(A_.rows(), 0);
  if (B_.rows() != A_.rows()) throw InputError("estimator.model.B", "expected " + std::to_string(A_.rows()) + " rows");
  if (c_.size() == 0) c_ = Eigen::VectorXd::Zero(A_.rows());
  if (c_.size() != A_.rows()) throw InputError("estimator.model.c", "expected " + std::to_string(A_.rows()) + " entries");
}

void LinearDiscreteModel::step(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                               Eigen::Ref<Eigen::VectorXd> x_next) {
  x_next.noalias() = A_ * x;
  if (B_.cols() > 0) x_next.noalias() += B_ * u;
  x_next += c_;
}

void LinearDiscreteModel::jacobians(const Eigen::Ref<const Eigen::VectorXd>&, const Eigen::Ref<const Eigen::VectorXd>&,
                                    Eigen::Ref<Eigen::MatrixXd> Fx, Eigen::Ref<Eigen::MatrixXd> Fu) {
  Fx = A_;
  Fu = B_;
}

PlantDiscretization::PlantDiscretization(std::shared_ptr<const Plant> plant, double dt, Method method, int substeps,
                                         double h)
    : plant_(std::move(plant)), dt_(dt), method_(method), substeps_(substeps), h_(h) {
  if (!plant_) throw InputError("estimator.model", "no plant given");
  if (!(dt > 0.0)) throw InputError("estimator.dt", "must be > 0, got " + std::to_string(dt));
  if (substeps < 1) throw InputError("estimator.substeps", "must be >= 1, got " + std::to_string(substeps));
  nx_ = plant_->nx();
  nu_ = plant_->nu();
  for (Eigen::VectorXd* v : {&k1_, &k2_, &k3_, &k4_, &tmp_, &xp_, &xm_, &fp_, &fm_}) *v = Eigen::VectorXd::Zero(nx_);
  up_ = Eigen::VectorXd::Zero(nu_);
  um_ = up_;
}

void PlantDiscretization::step(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                               Eigen::Ref<Eigen::VectorXd> x_next) {
  x_next = x;
  if (method_ == Method::euler) {
    plant_->dynamics(0.0, x, u, k1_);
    x_next += dt_ * k1_;
    return;
  }
  const double h = dt_ / substeps_;
  for (int s = 0; s < substeps_; ++s) {
    const double t = s * h;
    plant_->dynamics(t, x_next, u, k1_);
    tmp_ = x_next + 0.5 * h * k1_;
    plant_->dynamics(t + 0.5 * h, tmp_, u, k2_);
    tmp_ = x_next + 0.5 * h * k2_;
    plant_->dynamics(t + 0.5 * h, tmp_, u, k3_);
    tmp_ = x_next + h * k3_;
    plant_->dynamics(t + h, tmp_, u, k4_);
    x_next += (h / 6.0) * (k1_ + 2.0 * k2_ + 2.0 * k3_ + k4_);
  }
}

void PlantDiscretization::jacobians(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                                    Eigen::Ref<Eigen::MatrixXd> Fx, Eigen::Ref<Eigen::MatrixXd> Fu) {
  up_ = u;
  for (int j = 0; j < nx_; ++j) {
    const double hj = h_ * (1.0 + std::abs(x(j)));
    xp_ = x;
    xp_(j) += hj;
    xm_ = x;
    xm_(j) -= hj;
    step(xp_, up_, fp_);
    step(xm_, up_, fm_);
    Fx.col(j) = (fp_ - fm_) / (2.0 * hj);
  }
  for (int j = 0; j < nu_; ++j) {
    const double hj = h_ * (1.0 + std::abs(u(j)));
    up_ = u;
    up_(j) += hj;
    um_ = u;
    um_(j) -= hj;
    step(x, up_, fp_);
    step(x, um_, fm_);
    Fu.col(j) = (fp_ - fm_) / (2.0 * hj);
  }
}

// [SECTION] EKF

ExtendedKalmanFilter::ExtendedKalmanFilter(std::shared_ptr<DiscreteModel> f, std::shared_ptr<MeasurementModel> h,
                                           Eigen::MatrixXd Q, Eigen::MatrixXd R, const GateSettings& gate)
    : f_(std::move(f)), h_(std::move(h)), Q_(std::move(Q)), R_(std::move(R)) {
  if (!f_ || !h_) throw InputError("estimator.model", "EKF needs a dynamics and a measurement model");
  nx_ = f_->nx();
  nu_ = f_->nu();
  ny_ = h_->ny();
  if (h_->nx() != nx_) throw InputError("estimator.measurement", "measurement model has " + std::to_string(h_->nx()) + " states, dynamics " + std::to_string(nx_));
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
  llt_ = Eigen::LLT<Eigen::MatrixXd>(ny_);
  llt_.compute(S_);
}

void ExtendedKalmanFilter::reset(const Eigen::VectorXd& x0, const Eigen::MatrixXd& P0) {
  if (x0.size() != nx_) throw InputError("estimator.x0", "expected " + std::to_string(nx_) + " entries, got " + std::to_string(x0.size()));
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
