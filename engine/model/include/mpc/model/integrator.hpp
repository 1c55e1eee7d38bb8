#pragma once
// ODE integrators for plant simulation: classical fixed-step RK4 and adaptive Dormand–Prince
// RK5(4) with error control (the ode45 analogue). Workspaces are sized at construction;
// integrate() allocates nothing.
#include <Eigen/Dense>
#include <functional>

namespace mpc {

/// x' = f(t, x) written into xdot. Must not allocate for the integrators to stay allocation-free
/// (a lambda capturing references fits std::function's small buffer).
using OdeRhs =
    std::function<void(double t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> xdot)>;

/// Classical 4th-order Runge–Kutta with a fixed number of steps over [t0, t1].
class Rk4 {
 public:
  explicit Rk4(int n);
  /// Advances x from t0 to t1 in `steps` equal steps.
  void integrate(const OdeRhs& f, double t0, double t1, Eigen::Ref<Eigen::VectorXd> x, int steps = 1);
  /// Advances x from t0 by `steps` steps of size h (ends at t0 + steps h).
  void integrate_steps(const OdeRhs& f, double t0, double h, int steps, Eigen::Ref<Eigen::VectorXd> x);

 private:
  Eigen::VectorXd k1_, k2_, k3_, k4_, tmp_;
};

struct Rk45Settings {
  double rtol = 1e-6;      ///< relative tolerance (> 0)
  double atol = 1e-9;      ///< absolute tolerance (> 0)
  double h_min = 1e-10;    ///< [s] smallest step before giving up (> 0)
  double h_max = 0.0;      ///< [s] largest step, 0 = the interval
  int max_steps = 100000;  ///< accepted + rejected steps per integrate() call
};

struct Rk45Stats {
  int accepted = 0, rejected = 0;
  bool ok = true;  ///< false if h fell below h_min or max_steps was hit
};

/// Dormand–Prince 5(4) with FSAL and the standard step-size controller
/// h ← h · clamp(0.9 · err^(−1/5), 0.2, 5), err = ‖(x5 − x4) / (atol + rtol · max(|x|, |x_new|))‖_rms.
class Rk45 {
 public:
  explicit Rk45(int n, const Rk45Settings& s = {});
  /// Advances x from t0 to t1 (exactly), adapting the step; the last step size carries over to
  /// the next call. Returns the statistics of this call.
  const Rk45Stats& integrate(const OdeRhs& f, double t0, double t1, Eigen::Ref<Eigen::VectorXd> x);
  void reset_step() { h_ = 0.0; }
  const Rk45Settings& settings() const { return s_; }

 private:
  Rk45Settings s_;
  Rk45Stats stats_;
  double h_ = 0.0;
  Eigen::VectorXd k_[7];
  Eigen::VectorXd y_, y5_, err_;
};

}  // namespace mpc
