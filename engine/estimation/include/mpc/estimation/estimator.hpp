#pragma once
// The interface every state estimator has (paper sec. VI), and the measurement gate they share:
// range, rate and Mahalanobis chi-square checks drop corrupt samples and count them.
// The estimators: kalman.hpp (linear, kinematic, steady state), tilt.hpp (tilt KF, complementary
// filter), ekf.hpp (extended KF on a discrete_model.hpp), mhe.hpp (moving horizon estimation).
//
// Protocol, one sample period of a simulator or a log:  predict(u_{k-1});  update(y_k);
// then estimate() is x̂_{k|k}. After reset() the first sample is taken by update() alone.
// After construction, predict() and update() allocate nothing.
#include <Eigen/Dense>
#include <string>
#include <vector>

namespace mpc {

/// A state estimator fed one input and one measurement per sample period (protocol above).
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
// Measurement gating (gating.cpp)

/// Upper quantile of the chi-square distribution: x with P(χ²_dof ≤ x) = p (dof ≥ 1, 0 < p < 1).
/// Bisection on the regularized lower incomplete gamma function P(dof/2, x/2).
double chi2_quantile(int dof, double p);
/// Regularized lower incomplete gamma P(a, x) = γ(a, x) / Γ(a) (series / continued fraction).
double regularized_gamma_p(double a, double x);

struct GateSettings {
  Eigen::VectorXd y_min;     ///< ny, per-channel lower limit (empty = no range check; −inf ok)
  Eigen::VectorXd y_max;     ///< ny, per-channel upper limit (empty = no range check; +inf ok)
  Eigen::VectorXd max_rate;  ///< ny, [unit/s] largest |y − y_prev| / dt (empty = no rate check)
  double dt = 0.0;           ///< [s] sample period for the rate check (> 0 if max_rate is set)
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
  Eigen::VectorXd y_last_;  ///< ny, last accepted sample
  bool have_last_ = false;
  int since_last_ = 0;  ///< samples screened since the last accepted one
};

}  // namespace mpc
