// The closed-loop simulator (see simulator.hpp for one control period step by step).
#include "mpc/sim/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>

#include "mpc/common/error.hpp"

namespace mpc {

std::vector<SubsystemIndices> subsystem_indices(const Plant& plant) {
  std::vector<SubsystemIndices> out;
  for (const Plant::Subsystem& s : plant.subsystems()) out.push_back({s.name, s.states, s.inputs});
  return out;
}

Eigen::VectorXd vector_or_fill(const std::vector<double>& v, int n, double fill) {
  if (v.empty()) return Eigen::VectorXd::Constant(n, fill);
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

namespace {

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

Simulator::Simulator(const Scenario& scenario)
    : scenario_(scenario),
      controller_(scenario.problem, make_solver(scenario.solver, &scenario.problem), scenario.fallback),
      reference_(make_scenario_reference(scenario)) {
  const SimulationConfig& sc = scenario_.simulation;
  const MpcProblem& p = scenario_.problem;
  const Plant& plant = *scenario_.plant;
  const int nx = p.nx(), nu = p.nu(), N = p.horizon;
  const double dt = p.model.dt;
  check_plant(plant, p);

  if (scenario_.decoupled) {
    const SolverConfig solver = scenario_.solver;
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

  const double steps = sc.duration / dt;  // sessions are held to RunLimits::max_steps when read
  if (!(steps >= 0.5 && steps < 2.0e9))
    throw InputError("simulation.duration",
                     "expected between 1 and 2e9 control steps of controller.dt, got " + std::to_string(steps));
  planned_steps_ = static_cast<int>(std::llround(steps));
  const std::vector<std::string> out_names = plant.output_names();
  trace_.resize(planned_steps_, nx, nu, N, static_cast<int>(out_names.size()));
  trace_.state_names = scenario_.robot->state_names;
  trace_.input_names = scenario_.robot->input_names;
  trace_.output_names = out_names;
  trace_.output_units = plant.output_units();
  trace_.output_units.resize(out_names.size());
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

  const DisturbanceConfig& d = sc.disturbance;
  input_offset_ = vector_or_fill(d.input_offset, nu, 0.0);
  input_std_ = vector_or_fill(d.input_std, nu, 0.0);
  state_std_ = vector_or_fill(d.state_std, nx, 0.0);
  if (input_offset_.size() != nu)
    throw InputError("simulation.disturbance.input_offset", "expected one entry per input");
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
  rk4_.integrate_steps([&](double ts, const Eigen::Ref<const Eigen::VectorXd>& x,
                           Eigen::Ref<Eigen::VectorXd> xdot) { plant.dynamics(ts, x, u_dist_, xdot); },
                       t, h, steps, x_);
}

void Simulator::integrate_sim_state(double t, double h, int steps) {
  const Plant& plant = *scenario_.plant;
  rk4_.integrate_steps([&](double ts, const Eigen::Ref<const Eigen::VectorXd>& x,
                           Eigen::Ref<Eigen::VectorXd> xdot) { plant.sim_dynamics(ts, x, act_, xdot); },
                       t, h, steps, xs_);
}

const Trace& Simulator::run() { return run(RunControl{}); }

const Trace& Simulator::run(const RunControl& rc) {
  if (trace_.steps() != planned_steps_)  // an earlier run was stopped early
    trace_.resize(planned_steps_, trace_.nx, trace_.nu, trace_.horizon, trace_.n_out);
  start_run();
  const double dt = scenario_.problem.model.dt;
  for (int k = 0; k < trace_.steps(); ++k) {
    const double t = k * dt;
    const bool dropped = sense_and_estimate(k);
    const StepInfo& info = control(t);
    disturb_input();
    record(k, t, info, dropped);
    advance_plant(t);
    if (trace_.n_out > 0) trace_.outputs.col(k) = out_;
    add_process_noise();
    if (rc.progress_every > 0 && (k + 1) % rc.progress_every == 0 && rc.progress) rc.progress(k + 1, planned_steps_);
    if (rc.stop && rc.stop->load(std::memory_order_relaxed)) {
      trace_.keep_first(k + 1);
      break;
    }
  }
  return trace_;
}

void Simulator::start_run() {
  const std::uint64_t seed = scenario_.simulation.seed;
  disturbance_rng_ = GaussianRng(seed);
  sensor_rng_ = GaussianRng(seed ^ 0x9E3779B97F4A7C15ull);
  controller_.reset();
  if (decoupled_) decoupled_->reset();
  if (Estimator* est = estimator_.estimator.get()) est->reset(estimator_.x0, estimator_.P0);
  x_ = scenario_.x0;
  if (use_sim_state_) scenario_.plant->sim_state(x_, xs_);
}

bool Simulator::sense_and_estimate(int k) {
  Estimator* est = estimator_.estimator.get();
  if (!est) {
    x_hat_ = x_;
    return false;
  }
  for (int i = 0; i < estimator_.ny(); ++i)
    y_(i) = x_(estimator_.measured[static_cast<std::size_t>(i)]) + estimator_.noise_std(i) * sensor_rng_.normal();
  if (k > 0) est->predict(u_);
  const bool dropped = !est->update(y_);
  x_hat_ = est->estimate();
  return dropped;
}

const StepInfo& Simulator::control(double t) {
  const MpcProblem& p = scenario_.problem;
  sample_window(*reference_, t, p.model.dt, x_ref_win_, u_ref_win_);
  const StepInfo& info =
      decoupled_ ? decoupled_->step(x_hat_, x_ref_win_, u_ref_win_) : controller_.step(x_hat_, x_ref_win_, u_ref_win_);
  const Eigen::VectorXd& u0 = decoupled_ ? decoupled_->u0() : controller_.u0();
  // Actuator saturation: the plant never sees a command beyond the input bounds.
  u_ = u0.cwiseMax(p.u_min).cwiseMin(p.u_max);
  return info;
}

void Simulator::disturb_input() {
  u_dist_ = u_ + input_offset_;
  if (has_input_noise_)
    for (int i = 0; i < scenario_.problem.nu(); ++i) u_dist_(i) += input_std_(i) * disturbance_rng_.normal();
}

void Simulator::record(int k, double t, const StepInfo& info, bool dropped) {
  const MpcProblem& p = scenario_.problem;
  const int nx = p.nx(), nu = p.nu(), N = p.horizon;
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
}

void Simulator::advance_plant(double t) {
  const LinearModel& md = scenario_.problem.model;
  const Plant& plant = *scenario_.plant;
  const double dt = md.dt;
  const bool has_outputs = trace_.n_out > 0;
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
    x_ = xs_.head(md.nx());
    return;
  }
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

void Simulator::add_process_noise() {
  if (!has_state_noise_) return;
  const int nx = scenario_.problem.nx();
  for (int i = 0; i < nx; ++i) x_(i) += state_std_(i) * disturbance_rng_.normal();
  if (use_sim_state_) xs_.head(nx) = x_;
}

}  // namespace mpc
