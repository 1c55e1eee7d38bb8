#pragma once
// Linear Kalman filters: the time-varying filter with the Joseph-form covariance update, the
// kinematic KF of eq. 27–34, and the steady-state filter (gain from the filter DARE).
#include <Eigen/Dense>

#include "mpc/estimation/estimator.hpp"
#include "mpc/linalg/riccati_equations.hpp"

namespace mpc {

/// x_{k+1} = A x_k + B u_k + c + w_k,  y_k = H x_k + v_k,  w ~ N(0, Q), v ~ N(0, R).
struct KalmanModel {
  Eigen::MatrixXd A;  ///< nx x nx
  Eigen::MatrixXd B;  ///< nx x nu (nu may be 0)
  Eigen::VectorXd c;  ///< nx affine term (empty = zero)
  Eigen::MatrixXd H;  ///< ny x nx (the paper's C / H)
  Eigen::MatrixXd Q;  ///< nx x nx process noise covariance (symmetric PSD)
  Eigen::MatrixXd R;  ///< ny x ny measurement noise covariance (SPD)
  int nx() const { return static_cast<int>(A.rows()); }
  int nu() const { return static_cast<int>(B.cols()); }
  int ny() const { return static_cast<int>(H.rows()); }
  /// Throws InputError("estimator.<field>", ...) on inconsistent sizes or a non-SPD R.
  void validate() const;
};

/// Time-varying Kalman filter, eq. 30–33, with the Joseph-form covariance update
///   P = (I − K H) P (I − K H)ᵀ + K R Kᵀ,  re-symmetrized,
/// which keeps P symmetric positive definite where eq. 34's P = (I − K H) P loses it to
/// round-off with ill-conditioned R.
class KalmanFilter : public Estimator {
 public:
  explicit KalmanFilter(KalmanModel model, const GateSettings& gate = {});
  int nx() const override { return m_.nx(); }
  int ny() const override { return m_.ny(); }
  int nu() const { return m_.nu(); }
  void reset(const Eigen::VectorXd& x0, const Eigen::MatrixXd& P0) override;
  /// x = A x + B u + c, P = A P Aᵀ + Q (eq. 30–31).
  void predict(const Eigen::Ref<const Eigen::VectorXd>& u) override;
  /// ν = y − H x, S = H P Hᵀ + R, K = P Hᵀ S⁻¹ (eq. 32), x += K ν (eq. 33), Joseph P.
  bool update(const Eigen::Ref<const Eigen::VectorXd>& y) override;
  const Eigen::VectorXd& estimate() const override { return x_; }
  const Eigen::MatrixXd* covariance() const override { return &P_; }
  int dropped() const override { return gate_.dropped(); }

  const KalmanModel& model() const { return m_; }
  const Eigen::MatrixXd& gain() const { return K_; }                   ///< nx x ny, of the last update
  const Eigen::VectorXd& innovation() const { return nu_; }            ///< ny, of the last update
  const Eigen::MatrixXd& innovation_covariance() const { return S_; }  ///< ny x ny
  double nis() const { return nis_; }                                  ///< νᵀS⁻¹ν of the last screened sample
  const MeasurementGate& gate() const { return gate_; }

 private:
  KalmanModel m_;
  MeasurementGate gate_;
  Eigen::VectorXd x_, xtmp_, nu_, sinv_nu_;  // nx, nx, ny, ny
  Eigen::MatrixXd P_, tmp_, K_, Kt_, PHt_, S_, IKH_, KR_;
  Eigen::MatrixXd I_;  // nx x nx identity
  Eigen::LLT<Eigen::MatrixXd> llt_;
  double nis_ = 0.0;
};

/// Kinematic KF of eq. 27–29 for `dims` axes (2: the paper's [x, y, ẋ, ẏ, ẍ, ÿ]): state
/// [p (dims), v (dims), a (dims)], constant-acceleration A of eq. 28, H of eq. 29 measuring
/// position and acceleration (y = [p; a]). Process noise: continuous white jerk of spectral
/// density q [m²/s⁵] per axis, discretized exactly:
///   Q = q [dt⁵/20 dt⁴/8 dt³/6; dt⁴/8 dt³/3 dt²/2; dt³/6 dt²/2 dt] ⊗ I_dims.
/// r_pos [m] and r_acc [m/s²] are measurement noise standard deviations. No input (nu = 0).
KalmanFilter make_kinematic_kf(double dt, int dims = 2, double q = 1.0, double r_pos = 0.05, double r_acc = 0.5,
                               const GateSettings& gate = {});

/// Kalman filter with the constant steady-state gain of solve_filter_dare (computed once):
/// x = A x + B u + c;  x += K (y − H x). covariance() is the steady-state a-posteriori P.
/// Throws InputError("estimator.dare", ...) if the DARE does not converge.
class SteadyStateKalmanFilter : public Estimator {
 public:
  explicit SteadyStateKalmanFilter(KalmanModel model, const GateSettings& gate = {});
  int nx() const override { return m_.nx(); }
  int ny() const override { return m_.ny(); }
  void reset(const Eigen::VectorXd& x0, const Eigen::MatrixXd& P0) override;  ///< P0 unused
  void predict(const Eigen::Ref<const Eigen::VectorXd>& u) override;
  bool update(const Eigen::Ref<const Eigen::VectorXd>& y) override;
  const Eigen::VectorXd& estimate() const override { return x_; }
  const Eigen::MatrixXd* covariance() const override { return &dare_.P_post; }
  int dropped() const override { return gate_.dropped(); }
  const DareResult& dare() const { return dare_; }
  const Eigen::MatrixXd& gain() const { return dare_.K; }

 private:
  KalmanModel m_;
  MeasurementGate gate_;
  DareResult dare_;
  Eigen::MatrixXd S_;  // ny x ny, H P_prior Hᵀ + R
  Eigen::LLT<Eigen::MatrixXd> s_llt_;
  Eigen::VectorXd x_, xtmp_, nu_, sinv_nu_;
};

}  // namespace mpc
