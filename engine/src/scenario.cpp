#include "mpc/scenario.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

#include "mpc/error.hpp"
#include "mpc/log.hpp"

namespace mpc {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kRk4Substeps = 10;  // plant integration steps per control period (nonlinear plant)

Eigen::VectorXd bound_vector(const std::vector<double>& v, int n, double fill) {
  if (v.empty()) return Eigen::VectorXd::Constant(n, fill);
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

}  // namespace

Scenario build_scenario(const Session& session) {
  Scenario s;
  s.session = session;
  s.robot = &ModelRegistry::builtin().get(session.model, "model.name");
  s.parameters = s.robot->default_parameters();
  for (const auto& [name, value] : session.parameters) s.parameters.set(name, value);
  s.plant = s.robot->make_plant(s.parameters);
  s.continuous = s.plant->linearize();
  s.continuous.state_names = s.robot->state_names;
  s.continuous.input_names = s.robot->input_names;

  const ControllerConfig& c = session.controller;
  const int nx = s.robot->nx(), nu = s.robot->nu();
  MpcProblem& p = s.problem;
  p.model = discretize_zoh(s.continuous, c.dt);
  p.horizon = c.horizon;
  p.Q = c.Q;
  p.QN = c.QN;
  p.R = c.R;
  p.x_min = bound_vector(c.state_min, nx, -kInf);
  p.x_max = bound_vector(c.state_max, nx, kInf);
  p.u_min = bound_vector(c.input_min, nu, -kInf);
  p.u_max = bound_vector(c.input_max, nu, kInf);
  p.validate();

  const auto& x0 = session.simulation.initial_state;
  if (!x0.empty() && static_cast<int>(x0.size()) != nx)
    throw InputError("simulation.initial_state", "expected " + std::to_string(nx) + " entries, got " +
                                                     std::to_string(x0.size()));
  s.x0 = x0.empty() ? Eigen::VectorXd::Zero(nx) : bound_vector(x0, nx, 0.0);
  if (session.simulation.plant != "linear" && session.simulation.plant != "nonlinear")
    throw InputError("simulation.plant", "expected 'linear' or 'nonlinear', got '" + session.simulation.plant + "'");
  if (!(session.simulation.duration > 0))
    throw InputError("simulation.duration", "must be > 0");

  s.unconstrained_radius = unconstrained_spectral_radius(p);
  if (s.unconstrained_radius >= 1.0) {
    char buf[320];
    std::snprintf(buf, sizeof buf,
                  "the unconstrained MPC loop has spectral radius %.4f >= 1: it diverges even with no "
                  "constraint active. Raise the terminal weight QN (a QN smaller than Q is a known cause) "
                  "or lengthen the horizon.",
                  s.unconstrained_radius);
    s.warnings.emplace_back(buf);
  }
  if ((p.QN - p.Q).diagonal().minCoeff() < 0)
    s.warnings.emplace_back("QN has a diagonal entry below Q's: a terminal weight smaller than the stage weight "
                            "often destabilises short horizons.");
  for (const auto& w : s.warnings) log_warning(w);
  return s;
}

Simulator::Simulator(const Scenario& scenario)
    : scenario_(scenario),
      controller_(scenario.problem, make_solver(scenario.session.controller.solver, &scenario.problem)),
      reference_(make_reference(scenario.session.reference, scenario.robot->state_names, scenario.robot->nu())) {
  const int nx = scenario_.problem.nx(), nu = scenario_.problem.nu(), N = scenario_.problem.horizon;
  const double dt = scenario_.problem.model.dt;
  const int steps = static_cast<int>(std::llround(scenario_.session.simulation.duration / dt));
  trace_.resize(steps, nx, nu, N);
  trace_.state_names = scenario_.robot->state_names;
  trace_.input_names = scenario_.robot->input_names;
  trace_.dt = dt;
  x_ref_win_.resize(nx, N + 1);
  u_ref_win_.resize(nu, N);
  x_.resize(nx);
  x_next_.resize(nx);
  u_.resize(nu);
  for (auto* v : {&k1_, &k2_, &k3_, &k4_, &tmp_}) v->resize(nx);
  u_op_ = scenario_.plant->operating_input();
}

const Trace& Simulator::run() {
  const MpcProblem& p = scenario_.problem;
  const LinearModel& md = p.model;
  const Plant& plant = *scenario_.plant;
  const bool nonlinear = scenario_.session.simulation.plant == "nonlinear";
  const double dt = md.dt;
  const int nx = p.nx(), nu = p.nu(), N = p.horizon;
  controller_.reset();
  x_ = scenario_.x0;
  for (int k = 0; k < trace_.steps(); ++k) {
    const double t = k * dt;
    sample_window(*reference_, t, dt, x_ref_win_, u_ref_win_);
    u_ref_win_.colwise() += u_op_;  // input reference relative to the operating point (hover thrust)
    const StepInfo& info = controller_.step(x_, x_ref_win_, u_ref_win_);
    // Actuator saturation: the plant never sees an input beyond its bounds.
    u_ = controller_.u0().cwiseMax(p.u_min).cwiseMin(p.u_max);

    trace_.t(k) = t;
    trace_.x.col(k) = x_;
    trace_.x_hat.col(k) = x_;
    trace_.x_ref.col(k) = x_ref_win_.col(0);
    trace_.u.col(k) = u_;
    trace_.pred_x.col(k) = Eigen::Map<const Eigen::VectorXd>(controller_.predicted_states().data(), nx * (N + 1));
    trace_.pred_u.col(k) = Eigen::Map<const Eigen::VectorXd>(controller_.predicted_inputs().data(), nu * N);
    trace_.status[k] = info.status;
    trace_.iterations(k) = info.iterations;
    trace_.solve_us(k) = info.solve_time * 1e6;
    trace_.fallback[k] = info.fallback ? 1 : 0;

    if (nonlinear) {
      // Classical RK4 on the model's continuous dynamics, input held over the period.
      const double h = dt / kRk4Substeps;
      for (int s = 0; s < kRk4Substeps; ++s) {
        const double ts = t + s * h;
        plant.dynamics(ts, x_, u_, k1_);
        tmp_ = x_ + 0.5 * h * k1_;
        plant.dynamics(ts + 0.5 * h, tmp_, u_, k2_);
        tmp_ = x_ + 0.5 * h * k2_;
        plant.dynamics(ts + 0.5 * h, tmp_, u_, k3_);
        tmp_ = x_ + h * k3_;
        plant.dynamics(ts + h, tmp_, u_, k4_);
        x_ += (h / 6.0) * (k1_ + 2.0 * k2_ + 2.0 * k3_ + k4_);
      }
    } else {
      x_next_.noalias() = md.A * x_;
      x_next_.noalias() += md.B * u_;
      x_next_ += md.c;
      x_.swap(x_next_);
    }
  }
  return trace_;
}

RunResult run_session(const Session& session) {
  const Scenario scenario = build_scenario(session);
  Simulator sim(scenario);
  RunResult r;
  r.trace = sim.run();
  r.metrics = compute_metrics(r.trace, scenario.problem);
  return r;
}

}  // namespace mpc
