#pragma once
// State estimators behind one interface (paper sec. VI): linear Kalman filter with Joseph-form
// covariance update, the kinematic KF of eq. 27–34, a steady-state KF (gain from the filter
// DARE), the tilt KF and the complementary filter it is compared with (Figure 3), an EKF for
// nonlinear discrete models, and moving horizon estimation (eq. 35–38) solved as a QP through
// mpc::QpSolver, linear or by Gauss–Newton for nonlinear dynamics. Measurement gating (range,
// rate, Mahalanobis chi-square) drops corrupt samples and counts them.
//
// Protocol, one sample period of a simulator or a log:  predict(u_{k-1});  update(y_k);
// then estimate() is x̂_{k|k}. After reset() the first sample is taken by update() alone.
// After construction, predict() and update() allocate nothing.
#include <Eigen/Dense>
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "mpc/linalg/riccati_equations.hpp"
#include "mpc/qp/qp.hpp"
#include "mpc/solvers/solver_factory.hpp"

namespace mpc {

class Plant;

class Estimator {
 public:
  virtual ~Estimator() = default;
  virtual int nx() const = 0;
  virtual int ny() const = 0;
  /// Initial estimate x0 (nx) with covariance P0 (nx x nx, SPD); clears the drop counters.
  virtual void reset(const Eigen::VectorXd& x0, const Eigen::MatrixXd& P0) = 0;
  /// Advances the estimate one sample period with input u (the estimator's input vector).
  virtual void predict(const Eigen::Ref<const Eigen::VectorXd>& u) = 0;
  /// Corrects with measurement y (ny). Returns false if the sample was gated out (dropped).
  virtual bool update(const Eigen::Ref<const Eigen::VectorXd>& y) = 0;
  virtual const Eigen::VectorXd& estimate() const = 0;
  virtual const Eigen::MatrixXd* covariance() const { return nullptr; }
  /// Samples dropped by gating since reset().
  virtual int dropped() const = 0;
};

// ---------------------------------------------------------------------------------------------
// [SECTION] Measurement gating (gating.cpp)

/// Upper quantile of the chi-square distribution: x with P(χ²_dof ≤ x) = p (dof ≥ 1, 0 < p < 1).
/// Bisection on the regularized lower incomplete gamma function P(dof/2, x/2).
double chi2_quantile(int dof, double p);
/// Regularized lower incomplete gamma P(a, x) = γ(a, x) / Γ(a) (series / continued fraction).
double regularized_gamma_p(double a, double x);

struct GateSettings {
  Eigen::VectorXd y_min;       ///< ny, per-channel lower limit (empty = no range check; −inf ok)
  Eigen::VectorXd y_max;       ///< ny, per-channel upper limit (empty = no range check; +inf ok)
  Eigen::VectorXd max_rate;    ///< ny, [unit/s] largest |y − y_prev| / dt (empty = no rate check)
  double dt = 0.0;             ///< [s] sample period for the rate check (> 0 if max_rate is set)
  /// Mahalanobis gate on the innovation: reject if νᵀS⁻¹ν > chi2_quantile(ny, p); 0 = off.
  /// Needs an estimator with an innovation covariance (KF, EKF, tilt KF), not MHE.
  double chi2_probability = 0.0;
  /// One message per bad field ("gate.y_min: expected 2 entries, got 3"); empty if valid.
  std::vector<std::string> validate(int ny) const;
};

enum class GateVerdict { accepted, non_finite, out_of_range, too_fast, innovation };
const char* to_string(GateVerdict v);

/// Counts per reason. A non-finite entry (NaN from a log) drops the whole sample.
struct GateCounts {
  int non_finite = 0, out_of_range = 0, too_fast = 0, innovation = 0;
  int total() const { return non_finite + out_of_range + too_fast + innovation; }
};

/// Screens samples one at a time. The rate check compares with the last accepted sample over
/// the time since it (dt times the number of samples seen since), so one corrupt sample does
/// not also reject the next good one.
class MeasurementGate {
 public:
  MeasurementGate() = default;  ///< only non-finite samples are dropped
  /// Throws InputError naming the field ("gate.max_rate") if the settings are invalid.
  MeasurementGate(const GateSettings& settings, int ny);
  /// Non-finite, range and rate checks of one new sample. No allocation.
  GateVerdict screen(const Eigen::Ref<const Eigen::VectorXd>& y);
  /// Mahalanobis check of d² = νᵀS⁻¹ν (accepted when the gate is off).
  GateVerdict screen_innovation(double d2) const;
  /// Record the outcome of the sample last screened: accepted ones become the rate reference.
  void record(GateVerdict v, const Eigen::Ref<const Eigen::VectorXd>& y);
  bool uses_innovation() const { return threshold_ > 0.0; }
  double threshold() const { return threshold_; }  ///< chi-square gate on d² (0 = off)
  const GateCounts& counts() const { return counts_; }
  int dropped() const { return counts_.total(); }
  void reset();  ///< counters and rate reference

 private:
  GateSettings s_;
  double threshold_ = 0.0;
  GateCounts counts_;
  Eigen::VectorXd y_last_;   ///< ny, last accepted sample
  bool have_last_ = false;
  int since_last_ = 0;       ///< samples screened since the last accepted one
};

// ---------------------------------------------------------------------------------------------
// [SECTION] Linear Kalman filters (kalman.cpp)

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
  const Eigen::MatrixXd& gain() const { return K_; }             ///< nx x ny, of the last update
  const Eigen::VectorXd& innovation() const { return nu_; }      ///< ny, of the last update
  const Eigen::MatrixXd& innovation_covariance() const { return S_; }  ///< ny x ny
  double nis() const { return nis_; }  ///< νᵀS⁻¹ν of the last screened sample
  const MeasurementGate& gate() const { return gate_; }

 private:
  KalmanModel m_;
  MeasurementGate gate_;
  Eigen::VectorXd x_, xtmp_, nu_, sinv_nu_;      // nx, nx, ny, ny
  Eigen::MatrixXd P_, tmp_, K_, Kt_, PHt_, S_, IKH_, KR_;
  Eigen::MatrixXd I_;                             // nx x nx identity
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
  Eigen::MatrixXd S_;                      // ny x ny, H P_prior Hᵀ + R
  Eigen::LLT<Eigen::MatrixXd> s_llt_;
  Eigen::VectorXd x_, xtmp_, nu_, sinv_nu_;
};

// ---------------------------------------------------------------------------------------------
// [SECTION] Tilt estimation (kalman.cpp): Figure 3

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

// ---------------------------------------------------------------------------------------------
// [SECTION] Nonlinear models, EKF (kalman.cpp)

/// Discrete-time dynamics x_{k+1} = f(x_k, u_k) with Jacobians. Implementations keep their
/// own workspace (hence non-const); step() and jacobians() allocate nothing.
class DiscreteModel {
 public:
  virtual ~DiscreteModel() = default;
  virtual int nx() const = 0;
  virtual int nu() const = 0;
  virtual void step(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                    Eigen::Ref<Eigen::VectorXd> x_next) = 0;
  /// Fx = ∂f/∂x (nx x nx), Fu = ∂f/∂u (nx x nu) at (x, u).
  virtual void jacobians(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                         Eigen::Ref<Eigen::MatrixXd> Fx, Eigen::Ref<Eigen::MatrixXd> Fu) = 0;
  /// True if f is affine (Jacobians constant): MHE then never re-linearizes.
  virtual bool is_linear() const { return false; }
};

/// x_{k+1} = A x_k + B u_k + c.
class LinearDiscreteModel final : public DiscreteModel {
 public:
  LinearDiscreteModel(Eigen::MatrixXd A, Eigen::MatrixXd B, Eigen::VectorXd c = {});
  int nx() const override { return static_cast<int>(A_.rows()); }
  int nu() const override { return static_cast<int>(B_.cols()); }
  void step(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
            Eigen::Ref<Eigen::VectorXd> x_next) override;
  void jacobians(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                 Eigen::Ref<Eigen::MatrixXd> Fx, Eigen::Ref<Eigen::MatrixXd> Fu) override;
  bool is_linear() const override { return true; }

 private:
  Eigen::MatrixXd A_, B_;
  Eigen::VectorXd c_;
};

/// A continuous mpc::Plant discretized over dt with the input held (zero-order hold):
/// classical RK4 with `substeps` steps (method rk4) or one forward-Euler step x + dt f(x, u)
/// (method euler, the paper's eq. 39 form). Jacobians are central finite differences of this
/// discrete map (step h), so they match what step() computes, not the continuous A, B.
class PlantDiscretization final : public DiscreteModel {
 public:
  enum class Method { euler, rk4 };
  PlantDiscretization(std::shared_ptr<const Plant> plant, double dt, Method method = Method::rk4, int substeps = 1,
                      double h = 1e-6);
  int nx() const override { return nx_; }
  int nu() const override { return nu_; }
  void step(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
            Eigen::Ref<Eigen::VectorXd> x_next) override;
  void jacobians(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                 Eigen::Ref<Eigen::MatrixXd> Fx, Eigen::Ref<Eigen::MatrixXd> Fu) override;

 private:
  std::shared_ptr<const Plant> plant_;
  double dt_;
  Method method_;
  int substeps_, nx_, nu_;
  double h_;
  Eigen::VectorXd k1_, k2_, k3_, k4_, tmp_, xp_, xm_, up_, um_, fp_, fm_;
};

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

// ---------------------------------------------------------------------------------------------
// [SECTION] Moving horizon estimation (mhe.cpp)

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
  int horizon = 10;             ///< N ≥ 1: N transitions, N+1 states and samples in the window
  Eigen::MatrixXd Q;            ///< nw x nw process noise covariance (SPD): weight Q⁻¹ on w_k
  Eigen::MatrixXd R;            ///< ny x ny measurement noise covariance (SPD): weight R⁻¹
  /// nx x nx constant arrival-cost covariance P_x (weight P_x⁻¹ on x_0 − x̃_0) once the window
  /// slides; empty = the P0 given to reset(). Until the window is full, position 0 is the
  /// reset time and carries the prior (x0, P0⁻¹): the estimator is then full-information.
  Eigen::MatrixXd arrival_covariance;
  Eigen::VectorXd x_min, x_max;  ///< nx, state bounds on every window state (empty = none)
  MheNoise noise = MheNoise::additive;
  /// Gauss–Newton iterations per update for nonlinear models (≥ 1; linear models use 1).
  int gauss_newton_iterations = 1;
  SolverConfig solver;          ///< QP solver and its settings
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
  int num_variables() const { return n_; }     ///< (N+1) nx + N nw
  int num_constraints() const { return m_; }   ///< N nx + (N+1) nx
  int window_size() const { return count_; }   ///< states in the window now (1..N+1)
  /// nx x (N+1), the window estimate (columns ≥ window_size() are extrapolation).
  const Eigen::MatrixXd& window_states() const { return X_; }
  const Eigen::MatrixXd& window_noise() const { return W_; }  ///< nw x N
  /// ‖Δz‖∞ of each Gauss–Newton iteration of the last update.
  const std::vector<double>& gauss_newton_steps() const { return gn_steps_; }
  int last_iterations() const { return last_iterations_; }  ///< QP iterations, summed over GN
  int failed_solves() const { return failed_solves_; }
  int matrix_updates() const { return matrix_updates_; }    ///< update_matrices calls so far
  const Qp& qp() const { return qp_; }

 private:
  void assemble_hessian();     // P values from weights and the measurement mask
  void linearize_window();     // A values and d_k around X_, W_
  void fill_vectors();         // q, l, u
  bool solve_window();

  std::shared_ptr<DiscreteModel> model_;
  MheMeasurement meas_;
  MheSettings s_;
  int nx_, nu_, nw_, ny_, N_, S_, n_, m_;
  std::vector<int> depth_;     // ny, stencil depth of each channel
  Eigen::MatrixXd Rinv_, Qinv_, Pinv0_, Pinv_arrival_;
  std::unique_ptr<QpSolver> solver_;
  SolveStatus setup_status_ = SolveStatus::unsolved;
  Qp qp_;
  MeasurementGate gate_;
  // Value positions in qp_.A of −F_k(i, j) and −G_k(i, j), column-major per k.
  std::vector<int> fx_pos_, g_pos_;
  std::vector<int> p_row_;     // per value of qp_.P: row (column is implied by the CSC loop)
  Eigen::MatrixXd Hd_;         // (N+1) nx square, dense state part of P
  Eigen::MatrixXd Wk_;         // ny x ny, masked weight of one sample
  Eigen::MatrixXd CW_;         // nx x ny
  Eigen::VectorXd d_;          // nx x N flattened affine terms
  // Window data, position 0 = oldest.
  Eigen::MatrixXd X_, W_, U_, Y_;  // nx x (N+1), nw x N, nu x N, ny x (N+1)
  std::vector<char> have_y_, mask_built_;  // N+1, measurement present / mask P was built with
  bool arrival_built_ = false, built_once_ = false;
  bool slid_ = false;                      // window has slid at least once since reset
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
