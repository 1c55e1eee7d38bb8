// A session resolved against the shipped models (see build_scenario.hpp).
#include "mpc/session/build_scenario.hpp"

#include <limits>

#include "mpc/common/error.hpp"
#include "mpc/common/log.hpp"
#include "mpc/linalg/riccati_equations.hpp"
#include "scenario_warnings.hpp"

namespace mpc {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// The fallback the session asks for; pd without a gain takes the LQR gain of the MPC model.
FallbackLaw fallback_law(const FallbackConfig& f, const MpcProblem& p) {
  FallbackLaw law;
  if (f.kind != "pd") return law;
  law.kind = FallbackLaw::Kind::pd;
  law.K = f.gain.size() > 0 ? f.gain : lqr_gain(p.model.A, p.model.B, p.Q, p.R);
  return law;
}

/// QN: dare — the stabilizing solution of the DARE of the MPC's model with Q and R.
Eigen::MatrixXd dare_terminal_weight(const MpcProblem& p) {
  const DareSolution dare = solve_dare(p.model.A, p.model.B, p.Q, p.R);
  if (!dare.converged || !dare.X.allFinite()) {
    throw InputError("controller.QN",
                     "dare: the Riccati equation of the model with Q and R has no stabilizing solution after " +
                         std::to_string(dare.iterations) +
                         " iterations (an unstable mode no input reaches, or one Q does not see); give QN as weights");
  }
  return 0.5 * (dare.X + dare.X.transpose());
}

/// The discrete model the MPC plans on: a discrete-time model as given, else the continuous
/// linearization (kept in `continuous`) discretized by the model's method at dt.
LinearModel mpc_model(const Plant& plant, const RobotModel& robot, double dt, ContinuousModel& continuous) {
  LinearModel d;
  if (const LinearModel* given = plant.discrete_model()) {
    d = *given;
  } else {
    continuous = plant.linearize();
    d = discretize(continuous, dt, parse_discretization(robot.discretization, "model.discretization"));
  }
  d.state_names = robot.state_names;
  d.input_names = robot.input_names;
  continuous.state_names = robot.state_names;
  continuous.input_names = robot.input_names;
  return d;
}

}  // namespace

Scenario build_scenario(const Session& session) {
  Scenario s;
  s.name = session.name;
  s.model = session.model;
  s.robot = session_model(session);
  s.parameters = s.robot->default_parameters();
  for (const auto& [name, value] : session.parameters) s.parameters.set(name, value);
  s.plant = s.robot->make_plant(s.parameters);

  const ControllerConfig& c = session.controller;
  const int nx = s.robot->nx(), nu = s.robot->nu();
  MpcProblem& p = s.problem;
  p.model = mpc_model(*s.plant, *s.robot, c.dt, s.continuous);
  p.horizon = c.horizon;
  p.Q = c.Q;
  p.R = c.R;
  p.QN = c.QN_dare ? dare_terminal_weight(p) : c.QN;
  p.x_min = vector_or_fill(c.state_min, nx, -kInf);
  p.x_max = vector_or_fill(c.state_max, nx, kInf);
  p.u_min = vector_or_fill(c.input_min, nu, -kInf);
  p.u_max = vector_or_fill(c.input_max, nu, kInf);
  p.validate();

  const auto& x0 = session.simulation.initial_state;
  if (!x0.empty() && static_cast<int>(x0.size()) != nx)
    throw InputError("simulation.initial_state",
                     "expected " + std::to_string(nx) + " entries, got " + std::to_string(x0.size()));
  s.x0 = x0.empty() ? Eigen::VectorXd::Zero(nx) : vector_or_fill(x0, nx, 0.0);
  if (session.simulation.plant != "linear" && session.simulation.plant != "nonlinear")
    throw InputError("simulation.plant", "expected 'linear' or 'nonlinear', got '" + session.simulation.plant + "'");
  if (!(session.simulation.duration > 0)) throw InputError("simulation.duration", "must be > 0");

  if (session.simulation.plant == "nonlinear" && session.simulation.inner_loop)
    inner_updates_per_period(*s.plant, c.dt);                         // throws for a period that does not divide dt
  if (c.decoupled) decouple_problem(p, subsystem_indices(*s.plant));  // throws when coupled
  s.solver = c.solver;
  s.fallback = fallback_law(c.fallback, p);
  s.decoupled = c.decoupled;
  s.reference = session.reference;
  s.source_dir = session.source_dir;
  s.estimator = session.estimator;
  s.simulation = session.simulation;

  s.unconstrained_radius = unconstrained_spectral_radius(p);
  add_tuning_warnings(s);
  for (const auto& w : s.warnings) log_warning(w);
  return s;
}

RunResult run_session(const Session& session, const RunControl& control) {
  const Scenario scenario = build_scenario(session);
  Simulator sim(scenario);
  RunResult r;
  r.trace = sim.run(control);
  r.stopped = r.trace.steps() < sim.planned_steps();
  r.metrics = compute_metrics(r.trace, scenario.problem);
  return r;
}

}  // namespace mpc
