#include "mpc/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>

#include "mpc/error.hpp"
#include "mpc/log.hpp"

namespace mpc {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Eigen::VectorXd bound_vector(const std::vector<double>& v, int n, double fill) {
  if (v.empty()) return Eigen::VectorXd::Constant(n, fill);
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

std::vector<SubsystemIndices> subsystem_indices(const Plant& plant) {
  std::vector<SubsystemIndices> out;
  for (const Plant::Subsystem& s : plant.subsystems()) out.push_back({s.name, s.states, s.inputs});
  return out;
}

/// The pd fallback's gain: the session's, else the LQR gain of the MPC model.
Eigen::MatrixXd fallback_gain(const Session& session, const MpcProblem& p) {
  const FallbackConfig& f = session.controller.fallback;
  if (f.kind != "pd") return {};
  if (f.gain.size() > 0) return f.gain;
  return lqr_gain(p.model.A, p.model.B, p.Q, p.R);
}

void check_plant(const Plant& plant, const MpcProblem& p) {
  if (plant.nx() != p.nx() || plant.nu() != p.nu()) {
    throw InputError("model.name", "the plant has " + std::to_string(plant.nx()) + " states and " +
                                       std::to_string(plant.nu()) + " inputs, the MPC problem " +
                                       std::to_string(p.nx()) + " and " + std::to_string(p.nu()));
  }
  if (plant.sim_nx() < plant.nx()) {
    throw InputError("model.name", "the plant's simulation state (" + std::to_string(plant.sim_nx()) +
                                       " entries) is shorter than its MPC state (" + std::to_string(plant.nx()) + ")");
  }
}

}  // namespace

int inner_updates_per_period(const Plant& plant, double dt) {
  const double h = plant.inner_period();
  if (!(h > 0.0)) return 0;
  const double ratio = dt / h;
  const long long n = std::llround(ratio);
  if (n < 1 || std::abs(ratio - static_cast<double>(n)) > 1e-9 * ratio) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "%g s is not a multiple of the model's inner-loop period %g s", dt, h);
    throw InputError("controller.dt", buf);
  }
  return static_cast<int>(n);
}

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

  if (session.simulation.plant == "nonlinear" && session.simulation.inner_loop)
    inner_updates_per_period(*s.plant, c.dt);  // throws for a period that does not divide dt
  if (c.decoupled) decouple_problem(p, subsystem_indices(*s.plant));  // throws when coupled
  s.fallback_gain = fallback_gain(session, p);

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
      controller_(scenario.problem, make_solver(scenario.session.controller.solver, &scenario.problem),
                  [&] {
                    FallbackLaw f;
                    if (scenario.session.controller.fallback.kind == "pd") {
                      f.kind = FallbackLaw::Kind::pd;
                      f.K = scenario.fallback_gain.size() > 0
                                ? scenario.fallback_gain
                                : fallback_gain(scenario.session, scenario.problem);
                    }
                    return f;
                  }()),
      reference_(make_reference(scenario.session.reference, scenario.robot->state_names, scenario.robot->nu(),
                                scenario.session.source_dir)) {
  const Session& session = scenario_.session;
  const SimulationConfig& sc = session.simulation;
  const MpcProblem& p = scenario_.problem;
  const Plant& plant = *scenario_.plant;
  const int nx = p.nx(), nu = p.nu(), N = p.horizon;
  const double dt = p.model.dt;
  check_plant(plant, p);

  if (session.controller.decoupled) {
    const SolverConfig solver = session.controller.solver;
    decoupled_ = std::make_unique<DecoupledController>(
        p, decouple_problem(p, subsystem_indices(plant)),
        [&solver](const MpcProblem& sub) { return make_solver(solver, &sub); }, controller_.fallback_law());
  }

  nonlinear_ = sc.plant == "nonlinear";
  const bool hierarchical = plant.inner_period() > 0.0;
  use_sim_state_ = nonlinear_ && (!hierarchical || sc.inner_loop);
  inner_updates_ = use_sim_state_ && hierarchical ? inner_updates_per_period(plant, dt) : 0;
  if (sc.substeps < 1) throw InputError("simulation.substeps", "expected an integer >= 1");
  rk_steps_ = inner_updates_ > 0 ? std::max(1, (sc.substeps + inner_updates_ - 1) / inner_updates_) : sc.substeps;
  if (use_sim_state_ && inner_updates_ == 0 && plant.actuator_nu() != nu) {
    throw InputError("model.name", "the plant's actuator has " + std::to_string(plant.actuator_nu()) +
                                       " inputs but no inner loop maps the MPC's " + std::to_string(nu) + " onto them");
  }

  const int steps = static_cast<int>(std::llround(sc.duration / dt));
  const std::vector<std::string> out_names = plant.output_names();
  trace_.resize(steps, nx, nu, N, static_cast<int>(out_names.size()));
  trace_.state_names = scenario_.robot->state_names;
  trace_.input_names = scenario_.robot->input_names;
  trace_.output_names = out_names;
  trace_.dt = dt;
  x_ref_win_.resize(nx, N + 1);
  u_ref_win_.resize(nu, N);
  for (auto* v : {&x_, &x_next_, &x_hat_}) v->setZero(nx);
  for (auto* v : {&u_, &u_dist_}) v->setZero(nu);
  xs_.setZero(plant.sim_nx());
  act_.setZero(plant.actuator_nu());
  act_min_ = plant.actuator_min();
  act_max_ = plant.actuator_max();
  if (act_min_.size() != plant.actuator_nu() || act_max_.size() != plant.actuator_nu())
    throw InputError("model.name", "the plant's actuator bounds do not have one entry per actuator input");
  out_.setZero(static_cast<Eigen::Index>(out_names.size()));
  const int n_int = use_sim_state_ ? plant.sim_nx() : nx;
  rk4_ = Rk4(n_int);
  u_op_ = plant.operating_input();

  const DisturbanceConfig& d = sc.disturbance;
  input_offset_ = bound_vector(d.input_offset, nu, 0.0);
  input_std_ = bound_vector(d.input_std, nu, 0.0);
  state_std_ = bound_vector(d.state_std, nx, 0.0);
  if (input_offset_.size() != nu) throw InputError("simulation.disturbance.input_offset", "expected one entry per input");
  if (input_std_.size() != nu) throw InputError("simulation.disturbance.input_std", "expected one entry per input");
  if (state_std_.size() != nx) throw InputError("simulation.disturbance.state_std", "expected one entry per state");
  has_input_noise_ = input_std_.cwiseAbs().maxCoeff() > 0.0;
  has_state_noise_ = state_std_.cwiseAbs().maxCoeff() > 0.0;

  estimator_ = make_loop_estimator(scenario_);
  y_.setZero(estimator_.ny());
}

void Simulator::saturate_actuator() { act_ = act_.cwiseMax(act_min_).cwiseMin(act_max_); }

void Simulator::integrate_mpc_state(double t, double h, int steps) {
  const Plant& plant = *scenario_.plant;
  rk4_.integrate_steps(
      [&](double ts, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> xdot) {
        plant.dynamics(ts, x, u_dist_, xdot);
      },
      t, h, steps, x_);
}

void Simulator::integrate_sim_state(double t, double h, int steps) {
  const Plant& plant = *scenario_.plant;
  rk4_.integrate_steps(
      [&](double ts, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> xdot) {
        plant.sim_dynamics(ts, x, act_, xdot);
      },
      t, h, steps, xs_);
}

const Trace& Simulator::run() {
  const MpcProblem& p = scenario_.problem;
  const LinearModel& md = p.model;
  const Plant& plant = *scenario_.plant;
  const double dt = md.dt;
  const int nx = p.nx(), nu = p.nu(), N = p.horizon;
  const bool has_outputs = trace_.n_out > 0;
  const std::uint64_t seed = scenario_.session.simulation.seed;
  disturbance_rng_ = GaussianRng(seed);
  sensor_rng_ = GaussianRng(seed ^ 0x9E3779B97F4A7C15ull);
  controller_.reset();
  if (decoupled_) decoupled_->reset();
  Estimator* est = estimator_.estimator.get();
  if (est) est->reset(estimator_.x0, estimator_.P0);
  x_ = scenario_.x0;
  if (use_sim_state_) plant.sim_state(x_, xs_);
  for (int k = 0; k < trace_.steps(); ++k) {
    const double t = k * dt;
    // 1. Sensing and estimation.
    bool dropped = false;
    if (est) {
      for (int i = 0; i < estimator_.ny(); ++i)
        y_(i) = x_(estimator_.measured[static_cast<std::size_t>(i)]) + estimator_.noise_std(i) * sensor_rng_.normal();
      if (k > 0) est->predict(u_);
      dropped = !est->update(y_);
      x_hat_ = est->estimate();
    } else {
      x_hat_ = x_;
    }
    // 2. Control.
    sample_window(*reference_, t, dt, x_ref_win_, u_ref_win_);
    u_ref_win_.colwise() += u_op_;  // input reference relative to the operating point (hover thrust)
    const StepInfo& info =
        decoupled_ ? decoupled_->step(x_hat_, x_ref_win_, u_ref_win_) : controller_.step(x_hat_, x_ref_win_, u_ref_win_);
    const Eigen::VectorXd& u0 = decoupled_ ? decoupled_->u0() : controller_.u0();
    // Actuator saturation: the plant never sees a command beyond the input bounds.
    u_ = u0.cwiseMax(p.u_min).cwiseMin(p.u_max);
    // 3. Disturbances the controller does not know about.
    u_dist_ = u_ + input_offset_;
    if (has_input_noise_)
      for (int i = 0; i < nu; ++i) u_dist_(i) += input_std_(i) * disturbance_rng_.normal();

    trace_.t(k) = t;
    trace_.x.col(k) = x_;
    trace_.x_hat.col(k) = x_hat_;
    trace_.x_ref.col(k) = x_ref_win_.col(0);
    trace_.u.col(k) = u_;
    const Eigen::MatrixXd& px = decoupled_ ? decoupled_->predicted_states() : controller_.predicted_states();
    const Eigen::MatrixXd& pu = decoupled_ ? decoupled_->predicted_inputs() : controller_.predicted_inputs();
    trace_.pred_x.col(k) = Eigen::Map<const Eigen::VectorXd>(px.data(), nx * (N + 1));
    trace_.pred_u.col(k) = Eigen::Map<const Eigen::VectorXd>(pu.data(), nu * N);
    trace_.status[k] = info.status;
    trace_.iterations(k) = info.iterations;
    trace_.solve_us(k) = info.solve_time * 1e6;
    trace_.fallback[k] = info.fallback ? 1 : 0;
    trace_.dropped[k] = dropped ? 1 : 0;

    // 4. Plant over [t, t + dt).
    if (use_sim_state_) {
      if (inner_updates_ > 0) {
        const double hi = dt / inner_updates_;
        for (int i = 0; i < inner_updates_; ++i) {
          const double ti = t + i * hi;
          plant.inner_control(ti, xs_, u_dist_, act_);  // the MPC command held over the period
          saturate_actuator();
          if (i == 0 && has_outputs) plant.outputs(t, xs_, act_, out_);
          integrate_sim_state(ti, hi / rk_steps_, rk_steps_);
        }
      } else {
        act_ = u_dist_;
        saturate_actuator();
        if (has_outputs) plant.outputs(t, xs_, act_, out_);
        integrate_sim_state(t, dt / rk_steps_, rk_steps_);
      }
      x_ = xs_.head(nx);
    } else {
      if (has_outputs) {
        plant.sim_state(x_, xs_);
        if (plant.inner_period() > 0.0) {
          plant.inner_control(t, xs_, u_dist_, act_);
        } else {
          act_ = u_dist_;
        }
        saturate_actuator();
        plant.outputs(t, xs_, act_, out_);
      }
      if (nonlinear_) {
        integrate_mpc_state(t, dt / rk_steps_, rk_steps_);  // ideal continuous inner loop
      } else {
        x_next_.noalias() = md.A * x_;
        x_next_.noalias() += md.B * u_dist_;
        x_next_ += md.c;
        x_.swap(x_next_);
      }
    }
    if (has_outputs) trace_.outputs.col(k) = out_;
    // 5. Process noise.
    if (has_state_noise_) {
      for (int i = 0; i < nx; ++i) x_(i) += state_std_(i) * disturbance_rng_.normal();
      if (use_sim_state_) xs_.head(nx) = x_;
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
