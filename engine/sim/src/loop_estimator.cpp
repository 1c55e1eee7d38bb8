// The session's estimator (session key `estimator:`) built for a scenario: KF on the MPC model,
// EKF on the plant's nonlinear dynamics, MHE on the MPC model. See loop_estimator.hpp.
#include "mpc/sim/loop_estimator.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "mpc/common/error.hpp"
#include "mpc/estimation/discrete_model.hpp"
#include "mpc/estimation/ekf.hpp"
#include "mpc/estimation/kalman.hpp"
#include "mpc/estimation/mhe.hpp"
#include "mpc/linalg/riccati_equations.hpp"
#include "mpc/sim/scenario.hpp"

namespace mpc {

namespace {

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& e : v) s += (s.empty() ? "" : ", ") + e;
  return s;
}

std::string num(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

/// A per-entry standard-deviation list: `n` entries (empty = `fill` each), each finite and
/// > 0 (or ≥ 0 with allow_zero). Throws InputError("estimator.<field>[i]").
Eigen::VectorXd std_list(const std::vector<double>& v, int n, double fill, const std::string& field,
                         const std::string& per, bool allow_zero) {
  if (v.empty()) return Eigen::VectorXd::Constant(n, fill);
  if (static_cast<int>(v.size()) != n)
    throw InputError("estimator." + field,
                     "expected " + std::to_string(n) + " entries (" + per + "), got " + std::to_string(v.size()));
  Eigen::VectorXd out(n);
  for (int i = 0; i < n; ++i) {
    const double x = v[static_cast<std::size_t>(i)];
    const bool ok = std::isfinite(x) && (allow_zero ? x >= 0.0 : x > 0.0);
    if (!ok)
      throw InputError(
          "estimator." + field + "[" + std::to_string(i) + "]",
          std::string("must be a finite standard deviation ") + (allow_zero ? ">= 0" : "> 0") + ", got " + num(x));
    out(i) = x;
  }
  return out;
}

/// x0 + estimator.initial_error (nx finite entries, or none).
Eigen::VectorXd initial_estimate(const EstimatorConfig& e, const Eigen::VectorXd& x0, int nx,
                                 const std::string& per_state) {
  Eigen::VectorXd x = x0;
  if (e.initial_error.empty()) return x;
  if (static_cast<int>(e.initial_error.size()) != nx)
    throw InputError("estimator.initial_error", "expected " + std::to_string(nx) + " entries (" + per_state +
                                                    "), got " + std::to_string(e.initial_error.size()));
  for (int i = 0; i < nx; ++i) {
    const double v = e.initial_error[static_cast<std::size_t>(i)];
    if (!std::isfinite(v))
      throw InputError("estimator.initial_error[" + std::to_string(i) + "]", "must be finite, got " + num(v));
    x(i) += v;
  }
  return x;
}

/// gate_probability in [0, 1) (0 for the mhe), the mhe's horizon, and estimator.log's sizes.
void check_gate_and_log(const EstimatorConfig& e, int ny, int nu, const std::string& per_meas) {
  if (!(e.gate_probability >= 0.0 && e.gate_probability < 1.0))
    throw InputError("estimator.gate_probability",
                     "must be in [0, 1) (0 = no chi-square gate; e.g. 0.999), got " + num(e.gate_probability));
  if (e.kind == "mhe" && e.gate_probability > 0.0)
    throw InputError("estimator.gate_probability",
                     "the mhe has no innovation covariance for a chi-square gate; set 0 or use kind kf or ekf");
  if (e.kind == "mhe" && e.horizon < 1)
    throw InputError("estimator.horizon",
                     "the mhe window must be >= 1 sample periods, got " + std::to_string(e.horizon));
  if (!e.log.measurement.empty() && static_cast<int>(e.log.measurement.size()) != ny)
    throw InputError("estimator.log.measurement", "expected " + std::to_string(ny) + " column names (" + per_meas +
                                                      "), got " + std::to_string(e.log.measurement.size()));
  if (!e.log.input.empty() && static_cast<int>(e.log.input.size()) != nu)
    throw InputError("estimator.log.input", "expected " + std::to_string(nu) + " column names (one per input), got " +
                                                std::to_string(e.log.input.size()));
  if (e.log.time.empty()) throw InputError("estimator.log.time", "must name the log's time column");
}

/// kf: a Kalman filter on the MPC model (A, B, c) measuring y = H x.
std::unique_ptr<Estimator> make_kf(const LinearModel& md, const LoopEstimator& le, const Eigen::MatrixXd& Q,
                                   const Eigen::MatrixXd& R) {
  KalmanModel km;
  km.A = md.A;
  km.B = md.B;
  km.c = md.c;
  km.H = le.H;
  km.Q = Q;
  km.R = R;
  return std::make_unique<KalmanFilter>(std::move(km), le.gate);
}

/// ekf: an EKF on the plant's dynamics, RK4 over the control period in simulation.substeps steps.
std::unique_ptr<Estimator> make_ekf(const Scenario& scenario, const LoopEstimator& le, const Eigen::MatrixXd& Q,
                                    const Eigen::MatrixXd& R) {
  if (!scenario.plant) throw InputError("estimator.kind", "ekf needs the scenario's plant (build_scenario)");
  const int substeps = std::max(1, scenario.simulation.substeps);
  auto f = std::make_shared<PlantDiscretization>(scenario.plant, scenario.problem.model.dt,
                                                 PlantDiscretization::Method::rk4, substeps);
  auto h = std::make_shared<LinearMeasurement>(le.H);
  return std::make_unique<ExtendedKalmanFilter>(f, h, Q, R, le.gate);
}

/// mhe: additive process noise on the MPC model, the session's solver (mhe_solver), arrival
/// covariance from the filter DARE.
std::unique_ptr<Estimator> make_mhe(const Scenario& scenario, const LoopEstimator& le, const Eigen::MatrixXd& Q,
                                    const Eigen::MatrixXd& R) {
  const LinearModel& md = scenario.problem.model;
  MheSettings ms;
  ms.horizon = scenario.estimator.horizon;
  ms.Q = Q;
  ms.R = R;
  ms.noise = MheNoise::additive;
  ms.solver = mhe_solver(scenario.solver);
  // Arrival cost once the window slides: the steady-state a-posteriori covariance of the KF
  // on the same model (the linear MHE's exact arrival cost in the unconstrained limit); the
  // reset covariance P0 if the filter DARE has no solution.
  const DareResult d = solve_filter_dare(md.A, le.H, Q, R);
  if (d.converged && d.P_post.allFinite()) ms.arrival_covariance = 0.5 * (d.P_post + d.P_post.transpose());
  auto model = std::make_shared<LinearDiscreteModel>(md.A, md.B, md.c);
  MheMeasurement mm;
  mm.C = {le.H};
  return std::make_unique<MovingHorizonEstimator>(model, std::move(mm), std::move(ms));
}

}  // namespace

std::vector<int> measured_states(const EstimatorConfig& e, const std::vector<std::string>& names, int nx) {
  std::vector<int> measured;
  if (e.measured.empty()) {
    for (int i = 0; i < nx; ++i) measured.push_back(i);
    return measured;
  }
  for (std::size_t i = 0; i < e.measured.size(); ++i) {
    int idx = -1;
    for (std::size_t j = 0; j < names.size(); ++j)
      if (names[j] == e.measured[i]) idx = static_cast<int>(j);
    const std::string where = "estimator.measured[" + std::to_string(i) + "]";
    if (idx < 0) throw InputError(where, "unknown state '" + e.measured[i] + "'; expected one of " + join(names));
    for (int prev : measured)
      if (prev == idx) throw InputError(where, "state '" + e.measured[i] + "' is listed twice");
    measured.push_back(idx);
  }
  return measured;
}

std::vector<std::string> estimator_kinds() { return {"none", "kf", "ekf", "mhe"}; }

LoopEstimator make_loop_estimator(const Scenario& scenario) {
  const EstimatorConfig& e = scenario.estimator;
  const LinearModel& md = scenario.problem.model;
  const int nx = md.nx(), nu = md.nu();
  const std::vector<std::string>& names = scenario.robot != nullptr ? scenario.robot->state_names : md.state_names;

  const auto kinds = estimator_kinds();
  if (std::find(kinds.begin(), kinds.end(), e.kind) == kinds.end())
    throw InputError("estimator.kind", "unknown estimator '" + e.kind + "'; expected one of " + join(kinds));

  LoopEstimator le;
  le.measured = measured_states(e, names, nx);
  const int ny = le.ny();
  std::string measured_names;
  for (int i : le.measured) measured_names += (measured_names.empty() ? "" : ", ") + names[static_cast<std::size_t>(i)];
  const std::string per_meas = "one per measured state: " + measured_names;
  const std::string per_state = "one per state: " + join(names);

  le.noise_std = std_list(e.measurement_noise, ny, kDefaultMeasurementNoise, "measurement_noise", per_meas, false);
  const Eigen::VectorXd q_std =
      std_list(e.process_noise, nx, kDefaultProcessNoise, "process_noise", per_state, e.kind != "mhe");
  const Eigen::VectorXd p0_std = std_list(e.initial_std, nx, kDefaultInitialStd, "initial_std", per_state, false);
  le.P0 = p0_std.array().square().matrix().asDiagonal();
  le.x0 = initial_estimate(e, scenario.x0, nx, per_state);
  check_gate_and_log(e, ny, nu, per_meas);

  le.H = Eigen::MatrixXd::Zero(ny, nx);
  for (int i = 0; i < ny; ++i) le.H(i, le.measured[static_cast<std::size_t>(i)]) = 1.0;
  le.gate.chi2_probability = e.gate_probability;
  if (e.kind == "none") return le;

  const Eigen::MatrixXd Q = q_std.array().square().matrix().asDiagonal();
  const Eigen::MatrixXd R = le.noise_std.array().square().matrix().asDiagonal();
  if (e.kind == "kf")
    le.estimator = make_kf(md, le, Q, R);
  else if (e.kind == "ekf")
    le.estimator = make_ekf(scenario, le, Q, R);
  else
    le.estimator = make_mhe(scenario, le, Q, R);
  return le;
}

SolverConfig mhe_solver(const SolverConfig& session_solver) {
  if (!solver_needs_structure(session_solver.name)) return session_solver;
  SolverConfig c;
  c.name = "ipm";
  return c;
}

}  // namespace mpc
