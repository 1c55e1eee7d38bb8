// validate_session: the values and sizes of a Session against its model, with errors that
// name the key path. parse_session calls it after reading; sessions built in code call it
// directly.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "mpc/common/error.hpp"
#include "mpc/common/text.hpp"
#include "mpc/model/robot_model.hpp"
#include "mpc/session/limits.hpp"
#include "mpc/session/session.hpp"
#include "mpc/sim/loop_estimator.hpp"
#include "session_yaml.hpp"

namespace mpc {

using namespace session_yaml;

namespace {

/// Every name is a state of the model, listed once.
void check_state_names(const std::vector<std::string>& names, const std::string& path, const RobotModel& robot) {
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::string& name = names[i];
    if (std::find(robot.state_names.begin(), robot.state_names.end(), name) == robot.state_names.end()) {
      throw InputError(index_path(path, i), "unknown state '" + name + "'; expected one of " + join(robot.state_names));
    }
    if (std::find(names.begin(), names.begin() + static_cast<std::ptrdiff_t>(i), name) !=
        names.begin() + static_cast<std::ptrdiff_t>(i)) {
      throw InputError(index_path(path, i), "state '" + name + "' is listed twice; list it once");
    }
  }
}

}  // namespace

void session_yaml::check_measured(const std::vector<std::string>& measured, const RobotModel& robot) {
  check_state_names(measured, "estimator.measured", robot);
}

namespace {

void check_weight_size(double v, const std::string& at) {
  const double max = run_limits().max_weight;
  if (std::abs(v) > max) {
    throw InputError(at, format_number(v) + " is above the largest weight a double-precision QP can hold (" +
                             format_text("%g", max) + "); scale all the weights down by the same factor");
  }
}

/// A finite value above RunLimits::max_value (e.g. an initial state of 1e300) is refused; `what`
/// says whose value it is ("state x").
void check_value_size(double v, const std::string& at, const std::string& what) {
  const double max = run_limits().max_value;
  if (std::isfinite(v) && std::abs(v) > max) {
    throw InputError(at, format_number(v) + " (" + what +
                             ") is beyond what a closed loop can reach or its cost can hold (|value| <= " +
                             format_text("%g", max) + "); check the units");
  }
}

void check_magnitude(const std::vector<double>& v, const std::string& path, const std::vector<std::string>& names,
                     const std::string& what) {
  for (std::size_t i = 0; i < v.size() && i < names.size(); ++i)
    check_value_size(v[i], index_path(path, i), what + " " + names[i]);
}

void check_weight(const Eigen::MatrixXd& w, const std::string& path, const std::vector<std::string>& names,
                  const std::string& what) {
  const auto n = static_cast<Eigen::Index>(names.size());
  if (w.rows() != n || w.cols() != n) {
    throw InputError(path, "expected " + weight_hint(names.size(), names, what) + ", got a " +
                               std::to_string(w.rows()) + "x" + std::to_string(w.cols()) + " matrix");
  }
  bool diagonal = true;
  for (Eigen::Index i = 0; diagonal && i < n; ++i) {
    for (Eigen::Index j = 0; diagonal && j < n; ++j) diagonal = i == j || w(i, j) == 0.0;
  }
  if (diagonal) {
    for (Eigen::Index i = 0; i < n; ++i) {
      const double v = w(i, i);
      if (!std::isfinite(v) || v < 0.0) {
        throw InputError(index_path(path, static_cast<std::size_t>(i)), "weights must be finite and >= 0, got " +
                                                                            format_number(v) + " (" + what + " " +
                                                                            names[static_cast<std::size_t>(i)] + ")");
      }
      check_weight_size(v, index_path(path, static_cast<std::size_t>(i)));
    }
    return;
  }
  double scale = 1.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) {
      const double v = w(i, j);
      const std::string at = index_path(index_path(path, static_cast<std::size_t>(i)), static_cast<std::size_t>(j));
      if (!std::isfinite(v)) throw InputError(at, "weights must be finite, got " + format_number(v));
      check_weight_size(v, at);
      scale = std::max(scale, std::abs(v));
    }
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = i + 1; j < n; ++j) {
      if (std::abs(w(i, j) - w(j, i)) > 1e-12 * scale) {
        throw InputError(index_path(index_path(path, static_cast<std::size_t>(i)), static_cast<std::size_t>(j)),
                         "the matrix must be symmetric, but [" + std::to_string(i) + "][" + std::to_string(j) +
                             "] = " + format_number(w(i, j)) + " and [" + std::to_string(j) + "][" + std::to_string(i) +
                             "] = " + format_number(w(j, i)) + "; make them equal");
      }
    }
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(w, Eigen::EigenvaluesOnly);
  const double min_eig = eig.eigenvalues().minCoeff();
  if (min_eig < -1e-10 * scale) {
    throw InputError(path, "the matrix must be positive semidefinite, but its smallest eigenvalue is " +
                               format_number(min_eig) + "; raise the diagonal or shrink the off-diagonal entries");
  }
}

void check_vector(const std::vector<double>& v, const std::string& path, const std::vector<std::string>& names,
                  const std::string& what, bool allow_inf) {
  if (v.empty()) return;
  if (v.size() != names.size()) {
    throw InputError(path, "expected " + entries_hint(names.size(), names, what) + ", got " + std::to_string(v.size()));
  }
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (std::isnan(v[i]) || (!allow_inf && std::isinf(v[i]))) {
      throw InputError(index_path(path, i), std::string("expected a ") +
                                                (allow_inf ? "number or ±.inf" : "finite number") + ", got " +
                                                format_number(v[i]) + " (" + what + " " + names[i] + ")");
    }
  }
}

void check_bounds(const std::vector<double>& lo, const std::vector<double>& hi, const std::string& lo_key,
                  const std::string& hi_key, const std::vector<std::string>& names, const std::string& what) {
  const std::string base = "controller.bounds.";
  check_vector(lo, base + lo_key, names, what, true);
  check_vector(hi, base + hi_key, names, what, true);
  for (std::size_t i = 0; i < lo.size(); ++i) {
    if (lo[i] == kInf) {
      throw InputError(index_path(base + lo_key, i), "a lower bound of .inf leaves no feasible value (" + what + " " +
                                                         names[i] + "); use -.inf for no lower bound");
    }
  }
  for (std::size_t i = 0; i < hi.size(); ++i) {
    if (hi[i] == -kInf) {
      throw InputError(index_path(base + hi_key, i), "an upper bound of -.inf leaves no feasible value (" + what + " " +
                                                         names[i] + "); use .inf for no upper bound");
    }
  }
  if (lo.empty() || hi.empty()) return;
  for (std::size_t i = 0; i < lo.size(); ++i) {
    if (lo[i] > hi[i]) {
      throw InputError(index_path(base + lo_key, i), lo_key + "[" + std::to_string(i) + "] = " + format_number(lo[i]) +
                                                         " is greater than " + hi_key + "[" + std::to_string(i) +
                                                         "] = " + format_number(hi[i]) + " (" + what + " " + names[i] +
                                                         "); swap them or widen the bound");
    }
  }
}

/// SolverConfig::validate() reports "controller.solver.<solver>.<field>: message"; the session
/// key path of a setting is controller.solver.settings.<field>.
InputError solver_error(const std::string& message, const SolverConfig& solver) {
  std::string where = "controller.solver";
  std::string text = message;
  const std::size_t colon = message.find(": ");
  if (colon != std::string::npos) {
    std::string key = message.substr(0, colon);
    text = message.substr(colon + 2);
    const std::string prefix = "controller.solver.";
    if (key.rfind(prefix, 0) == 0) key = key.substr(prefix.size());
    for (const std::string& name : {solver.name, std::string("admm")}) {
      if (key.rfind(name + ".", 0) == 0) {
        key = "settings." + key.substr(name.size() + 1);
        break;
      }
    }
    where = prefix + key;
  }
  return InputError(where, text);
}

void validate_solver(const SolverConfig& solver) {
  const std::vector<std::string> problems = solver.validate();
  if (problems.empty()) {
    const std::vector<std::string> names = solver_names();
    if (std::find(names.begin(), names.end(), solver.name) != names.end()) return;
    throw InputError("controller.solver.name", "unknown solver '" + solver.name + "'; expected one of " + join(names));
  }
  InputError first = solver_error(problems.front(), solver);
  if (problems.size() == 1) throw first;
  std::vector<std::string> rest(problems.begin() + 1, problems.end());
  const std::string prefix = first.where() + ": ";
  throw InputError(first.where(),
                   std::string(first.what()).substr(prefix.size()) + " (also: " + join(rest, "; ") + ")");
}

}  // namespace

namespace {

void validate_version(const Session& s) {
  if (s.version < 1 || s.version > kSessionVersion) {
    throw InputError("version", "unsupported session version " + std::to_string(s.version) + " (this build reads " +
                                    std::to_string(kSessionVersion) + "); upgrade MPC Studio");
  }
}

/// A discrete-time model is sampled at the controller's period and simulated as it is.
void validate_discrete_model(const Session& s) {
  const double dt = s.linear_model.dt, dc = s.controller.dt;
  if (std::abs(dt - dc) > 1e-12 * std::max(dt, dc)) {
    throw InputError("model.dt", "the model's matrices are sampled at " + format_number(dt) +
                                     " s but controller.dt is " + format_number(dc) + " s; set controller.dt: " +
                                     format_number(dt) + ", or give the continuous-time model (time: continuous)");
  }
  if (s.simulation.plant == "nonlinear") {
    throw InputError("simulation.plant",
                     "a discrete-time model has no continuous dynamics to integrate; use plant: linear (the "
                     "model is stepped as it is)");
  }
}

/// The session's model after its parameter overrides: names first (with the list of valid
/// ones), then the model's own range checks; a discrete-time model's sample time against dt.
std::shared_ptr<const RobotModel> validate_model(const Session& s) {
  const std::shared_ptr<const RobotModel> model = session_model(s);
  const RobotModel& robot = *model;
  const std::vector<std::string> pnames = parameter_names(robot);
  ModelParameters params = robot.default_parameters();
  for (const auto& [name, value] : s.parameters) {
    if (std::find(pnames.begin(), pnames.end(), name) == pnames.end()) {
      throw InputError("model.parameters." + name, "unknown parameter; expected one of " + join(pnames));
    }
    if (!std::isfinite(value)) {
      throw InputError("model.parameters." + name, "expected a finite number, got " + format_number(value));
    }
    params.set(name, value);
  }
  if (!s.parameters.empty()) robot.make_plant(params);  // the model's own range checks
  if (s.model_kind == "linear" && s.linear_model.discrete) validate_discrete_model(s);
  return model;
}

/// Period, horizon, weights, bounds and solver (the fallback is checked after the reference).
void validate_controller(const ControllerConfig& c, const RobotModel& robot) {
  if (!std::isfinite(c.dt) || c.dt <= 0.0) {
    throw InputError("controller.dt", "expected a control period > 0 s, got " + format_number(c.dt));
  }
  if (c.horizon < 1) {
    throw InputError("controller.horizon", "expected an integer >= 1, got " + std::to_string(c.horizon));
  }
  check_weight(c.Q, "controller.Q", robot.state_names, "state");
  if (!c.QN_dare) check_weight(c.QN, "controller.QN", robot.state_names, "state");
  check_weight(c.R, "controller.R", robot.input_names, "input");
  check_bounds(c.state_min, c.state_max, "state_min", "state_max", robot.state_names, "state");
  check_bounds(c.input_min, c.input_max, "input_min", "input_max", robot.input_names, "input");
  validate_solver(c.solver);
}

void validate_reference(const ReferenceConfig& r, const RobotModel& robot) {
  if (r.kind.empty()) throw InputError("reference.kind", "missing; expected a reference kind such as constant or sine");
  if (!r.state.empty() &&
      std::find(robot.state_names.begin(), robot.state_names.end(), r.state) == robot.state_names.end()) {
    throw InputError("reference.state", "unknown state '" + r.state + "'; expected one of " + join(robot.state_names));
  }
  check_vector(r.base, "reference.base", robot.state_names, "state", false);
  check_magnitude(r.base, "reference.base", robot.state_names, "state");
  for (const auto& [key, value] : r.params) {
    if (std::find(kReferenceFixedKeys.begin(), kReferenceFixedKeys.end(), key) != kReferenceFixedKeys.end()) {
      throw InputError("reference." + key, "is a reserved key, not a parameter; rename the parameter");
    }
    if (key.empty()) throw InputError("reference", "a parameter has an empty name");
    if (!std::isfinite(value))
      throw InputError("reference." + key, "expected a finite number, got " + format_number(value));
    check_value_size(value, "reference." + key, "reference parameter " + key);
  }
  check_state_names(r.states, "reference.states", robot);
  for (const InputReference& in : r.inputs) {
    const std::string path = "reference.inputs." + in.input;
    if (std::find(robot.input_names.begin(), robot.input_names.end(), in.input) == robot.input_names.end())
      throw InputError(path, "unknown input '" + in.input + "'; expected one of " + join(robot.input_names));
    if (in.constant && !std::isfinite(in.value))
      throw InputError(path, "expected a finite number, got " + format_number(in.value));
  }
}

void validate_fallback(const FallbackConfig& fb, const RobotModel& robot) {
  if (std::find(kFallbackKinds.begin(), kFallbackKinds.end(), fb.kind) == kFallbackKinds.end()) {
    throw InputError("controller.fallback.kind",
                     "unknown fallback '" + fb.kind + "'; expected one of " + join(kFallbackKinds));
  }
  if (fb.gain.size() == 0) return;
  const auto nu = static_cast<Eigen::Index>(robot.input_names.size());
  const auto nx = static_cast<Eigen::Index>(robot.state_names.size());
  if (fb.gain.rows() != nu || fb.gain.cols() != nx) {
    throw InputError("controller.fallback.gain", "expected a " + std::to_string(nu) + "x" + std::to_string(nx) +
                                                     " matrix (one row per input), got a " +
                                                     std::to_string(fb.gain.rows()) + "x" +
                                                     std::to_string(fb.gain.cols()) + " matrix");
  }
  for (Eigen::Index i = 0; i < nu; ++i) {
    for (Eigen::Index j = 0; j < nx; ++j) {
      if (!std::isfinite(fb.gain(i, j))) {
        throw InputError(index_path(index_path("controller.fallback.gain", static_cast<std::size_t>(i)),
                                    static_cast<std::size_t>(j)),
                         "expected a finite number, got " + format_number(fb.gain(i, j)));
      }
    }
  }
}

/// Standard deviations are >= 0 (or > 0 when `allow_zero` is false).
void check_std(const std::vector<double>& v, const std::string& path, const std::vector<std::string>& names,
               const char* what, bool allow_zero) {
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (v[i] < 0.0 || (!allow_zero && v[i] == 0.0)) {
      throw InputError(index_path(path, i), std::string("a standard deviation must be ") +
                                                (allow_zero ? ">= 0" : "> 0") + ", got " + format_number(v[i]) + " (" +
                                                what + " " + names[i] + ")");
    }
  }
}

void validate_estimator(const EstimatorConfig& e, const RobotModel& robot) {
  if (e.kind.empty()) throw InputError("estimator.kind", "missing; expected an estimator kind such as none");
  const std::vector<std::string> kinds = estimator_kinds();
  if (std::find(kinds.begin(), kinds.end(), e.kind) == kinds.end()) {
    throw InputError("estimator.kind", "unknown estimator '" + e.kind + "'; expected one of " + join(kinds));
  }
  check_measured(e.measured, robot);
  const std::vector<std::string> ynames = measured_names(e, robot);
  check_vector(e.measurement_noise, "estimator.measurement_noise", ynames, "measured state", false);
  check_vector(e.process_noise, "estimator.process_noise", robot.state_names, "state", false);
  check_vector(e.initial_std, "estimator.initial_std", robot.state_names, "state", false);
  check_vector(e.initial_error, "estimator.initial_error", robot.state_names, "state", false);
  check_std(e.measurement_noise, "estimator.measurement_noise", ynames, "measured state", false);
  check_std(e.process_noise, "estimator.process_noise", robot.state_names, "state", true);
  check_std(e.initial_std, "estimator.initial_std", robot.state_names, "state", false);
  if (e.horizon < 1) {
    throw InputError("estimator.horizon",
                     "expected an integer >= 1 (the MHE window), got " + std::to_string(e.horizon));
  }
  if (!(e.gate_probability >= 0.0 && e.gate_probability < 1.0)) {
    throw InputError("estimator.gate_probability", "expected a probability in [0, 1) (0 = no gate, e.g. 0.999), got " +
                                                       format_number(e.gate_probability));
  }
  if (e.log.time.empty()) throw InputError("estimator.log.time", "expected the name of the logged time column");
  if (!e.log.measurement.empty() && e.log.measurement.size() != ynames.size()) {
    throw InputError("estimator.log.measurement", "expected " + entries_hint(ynames.size(), ynames, "measured state") +
                                                      ", got " + std::to_string(e.log.measurement.size()));
  }
  if (!e.log.input.empty() && e.log.input.size() != robot.input_names.size()) {
    throw InputError("estimator.log.input", "expected " +
                                                entries_hint(robot.input_names.size(), robot.input_names, "input") +
                                                ", got " + std::to_string(e.log.input.size()));
  }
}

/// R must make the QP strictly convex in the inputs: every eigenvalue clearly positive.
void check_inputs_weighted(const Eigen::MatrixXd& R, const RobotModel& robot) {
  if (R.rows() != R.cols() || R.size() == 0 || !R.allFinite()) return;  // check_weight reports those
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (R + R.transpose()));
  const double largest = eig.eigenvalues().cwiseAbs().maxCoeff();
  const double smallest = eig.eigenvalues().minCoeff();
  if (smallest > 1e-12 * largest && smallest > 1e-200) return;
  // Name the input the weakest direction lives on.
  Eigen::Index i = 0;
  eig.eigenvectors().col(0).cwiseAbs().maxCoeff(&i);
  const std::string name = robot.input_names[static_cast<std::size_t>(i)];
  if (!(largest > 1e-200))
    throw InputError("controller.R",
                     std::string(largest > 0 ? "is effectively zero (" + format_number(largest) + ")" : "is zero") +
                         ": the QP must be strictly convex in the inputs, so give every input a "
                         "weight > 0 (input " +
                         name + " has none)");
  throw InputError("controller.R", "input " + name + " is (nearly) unweighted: the smallest eigenvalue of R is " +
                                       format_number(smallest) + " against " + format_number(largest) +
                                       "; the QP must be strictly convex in the inputs, so give every input a "
                                       "weight > 0 (e.g. 1e-6 of the largest)");
}

/// The run's size against run_limits(), before anything is allocated.
void check_run_size(const Session& s, const RobotModel& robot) {
  const RunLimits& lim = run_limits();
  const double nx = robot.nx(), nu = robot.nu(), N = s.controller.horizon;
  const double variables = nx * (N + 1) + nu * N;
  if (variables > static_cast<double>(lim.max_qp_variables)) {
    throw InputError("controller.horizon", "N = " + std::to_string(s.controller.horizon) + " gives a QP of " +
                                               format_number(variables) + " variables per step; the limit is " +
                                               std::to_string(lim.max_qp_variables) + " (shorten the horizon)");
  }
  const double steps = s.simulation.duration / s.controller.dt;
  if (steps < 0.5) {
    throw InputError("simulation.duration", format_number(s.simulation.duration) +
                                                " s is shorter than one control period (controller.dt = " +
                                                format_number(s.controller.dt) + " s); make the run longer");
  }
  if (steps > static_cast<double>(lim.max_steps)) {
    throw InputError("simulation.duration", format_number(s.simulation.duration) + " s at dt " +
                                                format_number(s.controller.dt) + " s is " + format_number(steps) +
                                                " control steps; the limit is " + std::to_string(lim.max_steps) +
                                                " (shorten the run or lengthen controller.dt)");
  }
  const double per_step = 8.0 * (nx * (N + 1) + nu * N + 4 * nx + nu + 8);
  if (steps * per_step > lim.max_trace_bytes) {
    throw InputError("simulation.duration",
                     "the run's trace (" + format_number(steps) + " steps with their predicted horizons) would take " +
                         format_number(std::round(steps * per_step / 1048576.0)) + " MiB; the limit is " +
                         format_number(lim.max_trace_bytes / 1048576.0) +
                         " MiB (shorten the run, lengthen controller.dt or shorten the horizon)");
  }
  if (s.simulation.substeps > lim.max_substeps) {
    throw InputError("simulation.substeps", "expected at most " + std::to_string(lim.max_substeps) +
                                                " RK4 steps per control period, got " +
                                                std::to_string(s.simulation.substeps));
  }
}

void validate_simulation(const SimulationConfig& sim, const RobotModel& robot) {
  if (!std::isfinite(sim.duration) || sim.duration <= 0.0) {
    throw InputError("simulation.duration", "expected a duration > 0 s, got " + format_number(sim.duration));
  }
  if (std::find(kPlants.begin(), kPlants.end(), sim.plant) == kPlants.end()) {
    throw InputError("simulation.plant", "unknown plant '" + sim.plant + "'; expected one of " + join(kPlants));
  }
  check_vector(sim.initial_state, "simulation.initial_state", robot.state_names, "state", false);
  check_magnitude(sim.initial_state, "simulation.initial_state", robot.state_names, "state");
  if (sim.substeps < 1) {
    throw InputError("simulation.substeps",
                     "expected an integer >= 1 (RK4 steps per control period), got " + std::to_string(sim.substeps));
  }
  const DisturbanceConfig& d = sim.disturbance;
  check_vector(d.input_offset, "simulation.disturbance.input_offset", robot.input_names, "input", false);
  check_magnitude(d.input_offset, "simulation.disturbance.input_offset", robot.input_names, "input");
  check_vector(d.input_std, "simulation.disturbance.input_std", robot.input_names, "input", false);
  check_vector(d.state_std, "simulation.disturbance.state_std", robot.state_names, "state", false);
  check_std(d.input_std, "simulation.disturbance.input_std", robot.input_names, "input", true);
  check_std(d.state_std, "simulation.disturbance.state_std", robot.state_names, "state", true);
}

}  // namespace

void validate_session(const Session& s) {
  validate_version(s);
  const std::shared_ptr<const RobotModel> model = validate_model(s);
  const RobotModel& robot = *model;
  validate_controller(s.controller, robot);
  validate_reference(s.reference, robot);
  validate_fallback(s.controller.fallback, robot);
  validate_estimator(s.estimator, robot);
  validate_simulation(s.simulation, robot);
  check_inputs_weighted(s.controller.R, robot);
  check_run_size(s, robot);
}

const RunLimits& run_limits() {
  static const RunLimits limits;
  return limits;
}

}  // namespace mpc
