// Closed-loop simulator: inner loops, disturbances and seeds, the estimator in the loop, the pd
// fallback, decoupled subsystems, plant outputs.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <sstream>

#include "mpc/common/error.hpp"
#include "mpc/session/build_scenario.hpp"
#include "session_fixtures.hpp"
#include "test_helpers.hpp"

using namespace mpc;
using Catch::Matchers::Contains;

namespace {

/// A Tumbller-sized plant (the linearized cart-pole, continuous) behind a discrete inner loop that
/// records every call: inner_control every 2 ms with actuator = gain · command, saturated to
/// ±limit; one extra simulation state integrates the actuator (xs(4)' = a), reported as an output.
class RecordingPlant final : public Plant {
 public:
  RecordingPlant(ContinuousModel cm, double gain, double limit, double period = 0.002)
      : cm_(std::move(cm)), gain_(gain), limit_(limit), period_(period) {}
  int nx() const override { return 4; }
  int nu() const override { return 1; }
  void dynamics(double, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                Eigen::Ref<Eigen::VectorXd> xdot) const override {
    ++dynamics_calls;
    xdot.noalias() = cm_.A * x;
    xdot.noalias() += cm_.B * u;
    xdot += cm_.c;
  }
  ContinuousModel linearize() const override { return cm_; }
  int sim_nx() const override { return 5; }
  double inner_period() const override { return period_; }
  void sim_state(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> xs) const override {
    xs.head(4) = x;
    xs(4) = 0.0;
  }
  void inner_control(double t, const Eigen::Ref<const Eigen::VectorXd>&,
                     const Eigen::Ref<const Eigen::VectorXd>& command,
                     Eigen::Ref<Eigen::VectorXd> actuator) const override {
    inner_times.push_back(t);
    inner_commands.push_back(command(0));
    sim_calls_per_update.push_back(0);
    actuator(0) = gain_ * command(0);
  }
  Eigen::VectorXd actuator_min() const override { return Eigen::VectorXd::Constant(1, -limit_); }
  Eigen::VectorXd actuator_max() const override { return Eigen::VectorXd::Constant(1, limit_); }
  void sim_dynamics(double, const Eigen::Ref<const Eigen::VectorXd>& xs, const Eigen::Ref<const Eigen::VectorXd>& a,
                    Eigen::Ref<Eigen::VectorXd> xsdot) const override {
    sim_actuator.push_back(a(0));
    if (!sim_calls_per_update.empty()) ++sim_calls_per_update.back();
    xsdot.head(4).noalias() = cm_.A * xs.head(4);
    xsdot.head(4).noalias() += cm_.B * a;
    xsdot.head(4) += cm_.c;
    xsdot(4) = a(0);
  }
  std::vector<std::string> output_names() const override { return {"actuator_integral"}; }
  void outputs(double, const Eigen::Ref<const Eigen::VectorXd>& xs, const Eigen::Ref<const Eigen::VectorXd>&,
               Eigen::Ref<Eigen::VectorXd> out) const override {
    out(0) = xs(4);
  }

  mutable std::vector<double> inner_times, inner_commands, sim_actuator;
  mutable std::vector<int> sim_calls_per_update;
  mutable long dynamics_calls = 0;

 private:
  ContinuousModel cm_;
  double gain_, limit_, period_;
};

/// Wraps a plant and declares subsystems for it.
class SubsystemPlant final : public Plant {
 public:
  SubsystemPlant(std::shared_ptr<const Plant> inner, std::vector<Subsystem> subs)
      : inner_(std::move(inner)), subs_(std::move(subs)) {}
  int nx() const override { return inner_->nx(); }
  int nu() const override { return inner_->nu(); }
  void dynamics(double t, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                Eigen::Ref<Eigen::VectorXd> xdot) const override {
    inner_->dynamics(t, x, u, xdot);
  }
  ContinuousModel linearize() const override { return inner_->linearize(); }
  Eigen::VectorXd operating_input() const override { return inner_->operating_input(); }
  std::vector<Subsystem> subsystems() const override { return subs_; }

 private:
  std::shared_ptr<const Plant> inner_;
  std::vector<Subsystem> subs_;
};

/// The quadrotor's hover model splits into the x plane (x, vx, theta; theta_cmd), the y plane
/// (y, vy, phi; phi_cmd) and the vertical axis (z, vz; T).
std::vector<Plant::Subsystem> quadrotor_planes() {
  return {{"x plane", {0, 3, 7}, {1}}, {"y plane", {1, 4, 6}, {0}}, {"vertical", {2, 5}, {2}}};
}

Session short_tumbller(double duration) {
  Session s = test::tumbller_sine_session();
  s.simulation.duration = duration;
  return s;
}

template <class F>
void check_input_error(F&& f, const std::string& where, const std::string& fragment) {
  try {
    f();
  } catch (const InputError& e) {
    INFO(e.what());
    CHECK(e.where() == where);
    CHECK_THAT(e.what(), Contains(fragment));
    return;
  }
  FAIL("expected an InputError at " << where);
}

/// u = −K x with P from the Riccati recursion iterated to its fixed point (independent of the
/// doubling in lqr_gain).
Eigen::MatrixXd riccati_iteration_gain(const LinearModel& m, const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R) {
  Eigen::MatrixXd P = Q;
  Eigen::MatrixXd K;
  for (int it = 0; it < 20000; ++it) {
    const Eigen::MatrixXd S = R + m.B.transpose() * P * m.B;
    K = S.ldlt().solve(m.B.transpose() * P * m.A);
    const Eigen::MatrixXd Pn = Q + m.A.transpose() * P * (m.A - m.B * K);
    const double change = (Pn - P).cwiseAbs().maxCoeff();
    P = 0.5 * (Pn + Pn.transpose());
    if (change < 1e-13 * (1 + P.cwiseAbs().maxCoeff())) break;
  }
  return K;
}

}  // namespace

// [SECTION] Inner loop

TEST_CASE("the inner loop runs dt / inner_period times per control step, command held, actuator saturated",
          "[simulator][inner-loop]") {
  Session s = short_tumbller(0.5);
  s.simulation.plant = "nonlinear";
  s.simulation.initial_state = {0.3, 0, 0, 0};  // far from the reference: large commands at first
  Scenario sc = build_scenario(s);
  const double gain = 2.0, limit = 0.25;
  auto plant = std::make_shared<RecordingPlant>(sc.continuous, gain, limit);
  sc.plant = plant;
  Simulator sim(sc);
  REQUIRE(sim.inner_updates() == 5);  // 0.01 s / 0.002 s
  const Trace& tr = sim.run();
  const int steps = tr.steps();
  REQUIRE(steps == 50);
  REQUIRE(plant->inner_times.size() == static_cast<std::size_t>(5 * steps));
  CHECK(plant->dynamics_calls == 0);  // the discrete inner loop, not the ideal continuous one
  bool saturated = false;
  std::size_t a = 0;
  for (int k = 0; k < steps; ++k) {
    for (int i = 0; i < 5; ++i) {
      const std::size_t c = static_cast<std::size_t>(5 * k + i);
      CHECK(plant->inner_times[c] == Approx(0.01 * k + 0.002 * i).margin(1e-12));
      CHECK(plant->inner_commands[c] == tr.u(0, k));  // zero-order hold of the MPC command
      // substeps 10 over 5 inner periods: 2 RK4 steps (8 evaluations) per inner period, all
      // with the actuator computed at the update, saturated.
      REQUIRE(plant->sim_calls_per_update[c] == 8);
      const double expected = std::clamp(gain * tr.u(0, k), -limit, limit);
      saturated = saturated || std::abs(gain * tr.u(0, k)) > limit;
      for (int j = 0; j < 8; ++j, ++a) CHECK(plant->sim_actuator[a] == expected);
    }
  }
  CHECK(saturated);
  // The extra simulation state integrates the applied actuator: the output records it.
  REQUIRE(tr.n_out == 1);
  REQUIRE(tr.output_names == std::vector<std::string>{"actuator_integral"});
  double integral = 0.0;
  for (int k = 0; k < steps; ++k) {
    CHECK(tr.outputs(0, k) == Approx(integral).margin(1e-12));
    integral += 0.01 * std::clamp(gain * tr.u(0, k), -limit, limit);
  }
  std::ostringstream csv;
  tr.write_csv(csv);
  CHECK_THAT(csv.str(), Contains(",u.F,out.actuator_integral,status"));
}

TEST_CASE("with inner_loop false the ideal continuous inner loop (Plant::dynamics) is integrated",
          "[simulator][inner-loop]") {
  Session s = short_tumbller(0.2);
  s.simulation.plant = "nonlinear";
  s.simulation.inner_loop = false;
  s.simulation.substeps = 4;
  Scenario sc = build_scenario(s);
  auto plant = std::make_shared<RecordingPlant>(sc.continuous, 2.0, 0.25);
  sc.plant = plant;
  Simulator sim(sc);
  CHECK(sim.inner_updates() == 0);
  sim.run();
  CHECK(plant->sim_actuator.empty());
  CHECK(plant->dynamics_calls == 20 * 4 * 4);  // steps x substeps x RK4 stages
  // Outputs still evaluate the inner law once per step for the record.
  CHECK(plant->inner_times.size() == 20);
}

TEST_CASE("an inner period that does not divide the control period is refused", "[simulator][inner-loop]") {
  Session s = short_tumbller(0.2);
  s.controller.dt = 0.013;
  s.simulation.plant = "nonlinear";
  Scenario sc = build_scenario(s);
  sc.plant = std::make_shared<RecordingPlant>(sc.continuous, 1.0, 1.0);
  check_input_error([&] { Simulator sim(sc); }, "controller.dt",
                    "controller.dt: 0.013 s is not a multiple of the model's inner-loop period 0.002 s");
  CHECK(inner_updates_per_period(*sc.plant, 0.01) == 5);
  CHECK(inner_updates_per_period(*sc.plant, 0.002) == 1);
  CHECK_THROWS_AS(inner_updates_per_period(*sc.plant, 0.001), InputError);
  // With the ideal inner loop the period does not matter.
  sc.simulation.inner_loop = false;
  CHECK_NOTHROW(Simulator(sc));
}

// [SECTION] Disturbances and seeds

TEST_CASE("runs with noise are bit-for-bit reproducible for a seed and differ for another", "[simulator][noise]") {
  Session s = short_tumbller(2.0);
  s.controller.solver.name = "active-set";  // exact solves: a re-run differs only by round-off
  s.simulation.disturbance.input_std = {0.05};
  s.simulation.disturbance.state_std = {1e-4, 1e-3, 1e-4, 1e-3};
  s.estimator.kind = "kf";
  s.estimator.measured = {"x", "theta"};
  s.estimator.measurement_noise = {0.005, 0.005};
  const Scenario sc = build_scenario(s);
  Simulator a(sc), b(sc);
  const Trace ta = a.run();
  const Trace tb = b.run();
  CHECK(ta.x == tb.x);
  CHECK(ta.x_hat == tb.x_hat);
  CHECK(ta.u == tb.u);
  // Re-running the same simulator draws the same noise again; only the solver's carried-over
  // warm start differs (another noise realisation moves x by more than 1e-3, see below).
  const Trace ta2 = a.run();
  CHECK((ta2.x - ta.x).cwiseAbs().maxCoeff() < 1e-9);

  Session other = s;
  other.simulation.seed = 2;
  Simulator c(build_scenario(other));
  const Trace& tc = c.run();
  CHECK((tc.x - ta.x).cwiseAbs().maxCoeff() > 1e-3);

  // Without any disturbance the noise-free run differs from both (the noise acts).
  Simulator d(build_scenario(short_tumbller(2.0)));
  CHECK((d.run().x - ta.x).cwiseAbs().maxCoeff() > 1e-6);
}

TEST_CASE("a constant input offset leaves the steady-state error the linear loop predicts", "[simulator][noise]") {
  Session s = short_tumbller(30.0);
  s.reference = ReferenceConfig{};          // constant zero reference
  s.controller.solver.name = "active-set";  // exact solves: the loop is the linear MPC law
  const double d = 0.05;                    // [N] on the cart
  s.simulation.disturbance.input_offset = {d};
  const Scenario sc = build_scenario(s);
  Simulator sim(sc);
  const Trace& tr = sim.run();
  const int last = tr.steps() - 1;

  // The unconstrained MPC law u = −K x̂ (zero reference), read off the controller column by column.
  const MpcProblem& p = sc.problem;
  MpcController probe(p, make_solver(s.controller.solver, &p));
  const int nx = p.nx(), N = p.horizon;
  Eigen::MatrixXd K(1, nx);
  const Eigen::MatrixXd xr = Eigen::MatrixXd::Zero(nx, N + 1), ur = Eigen::MatrixXd::Zero(1, N);
  for (int i = 0; i < nx; ++i) {
    probe.reset();
    const Eigen::VectorXd e = 1e-4 * Eigen::VectorXd::Unit(nx, i);
    probe.step(e, xr, ur);
    K(0, i) = -probe.u0()(0) / 1e-4;
  }
  // Fixed point of x⁺ = A x + B (d − K x):  (I − A + B K) x = B d.
  const Eigen::MatrixXd M = Eigen::MatrixXd::Identity(nx, nx) - p.model.A + p.model.B * K;
  const Eigen::VectorXd x_ss = M.lu().solve(p.model.B * d);
  INFO("x_ss = " << x_ss.transpose() << ", x(end) = " << tr.x.col(last).transpose());
  CHECK(std::abs(x_ss(0)) > 1e-3);  // a real offset: the MPC has no integral action
  CHECK(tr.x(0, last) == Approx(x_ss(0)).epsilon(1e-3));
  CHECK(std::abs(tr.x(1, last)) < 1e-6);             // at rest
  CHECK(std::abs(tr.x(2, last)) < 1e-6);             // upright
  CHECK(tr.u(0, last) == Approx(-d).epsilon(1e-4));  // the command cancels the offset: net force zero
  // The opposite offset mirrors the error.
  Session neg = s;
  neg.simulation.disturbance.input_offset = {-d};
  Simulator sim_neg(build_scenario(neg));
  CHECK(sim_neg.run().x(0, last) == Approx(-tr.x(0, last)).epsilon(1e-6));
}

// [SECTION] Estimator in the loop

TEST_CASE("a Kalman filter in the loop estimates the Tumbller's measured states below the sensor noise",
          "[simulator][estimator]") {
  Session s = short_tumbller(10.0);
  s.estimator.kind = "kf";
  s.estimator.measured = {"x", "theta"};
  const double sigma = 0.01;
  s.estimator.measurement_noise = {sigma, sigma};
  s.estimator.process_noise = {1e-4, 1e-3, 1e-4, 1e-3};
  s.simulation.disturbance.state_std = {1e-4, 1e-3, 1e-4, 1e-3};
  const RunResult r = run_session(s);
  const Metrics& m = r.metrics;
  INFO(metrics_table(m));
  CHECK(m.estimation_rmse(0) < sigma);  // x
  CHECK(m.estimation_rmse(2) < sigma);  // theta
  CHECK(m.estimation_rmse(0) > 1e-5);   // the controller really sees an estimate
  CHECK(m.dropped_samples == 0);
  CHECK(m.failed_solves == 0);
  CHECK(m.rmse(0) < 0.05);  // still tracks the sine
  CHECK_THAT(metrics_to_json(m), Contains("\"estimation_rmse\"") && Contains("\"dropped_samples\": 0"));
  // The trace's x̂ is what the controller used: its predicted horizon starts there.
  for (int k : {0, 100, 999}) CHECK((r.trace.predicted_states(k).col(0) - r.trace.x_hat.col(k)).norm() < 1e-3);
}

TEST_CASE("without an estimator x̂ is the true state and the estimation error is zero", "[simulator][estimator]") {
  const RunResult r = run_session(short_tumbller(1.0));
  CHECK(r.trace.x_hat == r.trace.x);
  CHECK(r.metrics.estimation_rmse.cwiseAbs().maxCoeff() == 0.0);
  CHECK(r.metrics.dropped_samples == 0);
}

TEST_CASE("a gated estimator counts the samples it drops", "[simulator][estimator]") {
  Session s = short_tumbller(2.0);
  s.estimator.kind = "kf";
  s.estimator.measured = {"x"};
  // The filter believes the sensor is 100 times better than it is: the chi-square gate rejects
  // most samples.
  s.estimator.measurement_noise = {1e-4};
  s.estimator.gate_probability = 0.99;
  s.simulation.disturbance.state_std = {1e-2, 0, 0, 0};
  const RunResult r = run_session(s);
  int marked = 0;
  for (int k = 0; k < r.trace.steps(); ++k) marked += r.trace.dropped[static_cast<std::size_t>(k)];
  CHECK(marked > 0);
  CHECK(r.metrics.dropped_samples == marked);
}

// [SECTION] Fallback

TEST_CASE("the pd fallback applies u_ref − K (x̂ − r), clamped, on every failed solve", "[simulator][fallback]") {
  Session s = short_tumbller(3.0);
  s.controller.solver.admm.max_iter = 1;
  s.controller.solver.admm.check_interval = 1;
  s.controller.solver.admm.warm_start = false;
  s.controller.fallback.kind = "pd";
  const Scenario sc = build_scenario(s);
  const MpcProblem& p = sc.problem;

  // The default gain is the LQR gain of the MPC model: it matches the Riccati recursion and
  // stabilises A − B K.
  REQUIRE(sc.fallback.K.rows() == 1);
  REQUIRE(sc.fallback.K.cols() == 4);
  const Eigen::MatrixXd K_iter = riccati_iteration_gain(p.model, p.Q, p.R);
  CHECK((sc.fallback.K - K_iter).cwiseAbs().maxCoeff() < 1e-6 * (1 + K_iter.cwiseAbs().maxCoeff()));
  const Eigen::MatrixXd Acl = p.model.A - p.model.B * sc.fallback.K;
  CHECK(Acl.eigenvalues().cwiseAbs().maxCoeff() < 1.0);

  Simulator sim(sc);
  const Trace& tr = sim.run();
  const Metrics m = compute_metrics(tr, p);
  int marked = 0;
  for (int k = 0; k < tr.steps(); ++k) {
    if (!tr.fallback[k]) continue;
    ++marked;
    CHECK(!is_success(tr.status[k]));
    const double u_pd = -(sc.fallback.K * (tr.x_hat.col(k) - tr.x_ref.col(k)))(0);
    CHECK(tr.u(0, k) == Approx(std::clamp(u_pd, p.u_min(0), p.u_max(0))).margin(1e-12));
  }
  CHECK(marked == tr.steps());  // one ADMM iteration never converges
  CHECK(m.fallbacks == marked);
  CHECK(m.failed_solves == marked);
  CHECK(m.max_abs_u(0) <= 1.0);
  INFO(metrics_table(m));
  CHECK(m.rmse(0) < 0.1);  // the LQR baseline keeps the robot up and roughly on the sine
  CHECK(std::abs(tr.x(2, tr.steps() - 1)) < 0.2);

  // An explicit gain is used as given (here a quarter of the LQR gain).
  Session given = s;
  given.controller.fallback.gain = 0.25 * sc.fallback.K;
  const Scenario sc2 = build_scenario(given);
  CHECK(sc2.fallback.K == given.controller.fallback.gain);
  Simulator sim2(sc2);
  const Trace& tr2 = sim2.run();
  for (int k = 0; k < 20; ++k) {
    REQUIRE(tr2.fallback[k]);
    const double u_pd = -(given.controller.fallback.gain * (tr2.x_hat.col(k) - tr2.x_ref.col(k)))(0);
    CHECK(tr2.u(0, k) == Approx(std::clamp(u_pd, -1.0, 1.0)).margin(1e-12));
  }
}

TEST_CASE("the hold fallback keeps shifting the last plan", "[simulator][fallback]") {
  const Scenario sc = build_scenario(short_tumbller(0.1));
  MpcController ctl(sc.problem, make_solver(sc.solver, &sc.problem));
  CHECK(ctl.fallback_law().kind == FallbackLaw::Kind::hold);
  FallbackLaw bad;
  bad.kind = FallbackLaw::Kind::pd;
  bad.K = Eigen::MatrixXd::Zero(2, 4);
  check_input_error([&] { MpcController c(sc.problem, make_solver(sc.solver), bad); }, "controller.fallback.gain",
                    "expected a 1x4 matrix (one row per input), got a 2x4 matrix");
}

TEST_CASE("lqr_gain refuses a singular R and names the gain to give instead", "[simulator][fallback]") {
  Session s = short_tumbller(0.1);
  s.controller.R = Eigen::MatrixXd::Zero(1, 1);
  s.controller.fallback.kind = "pd";
  check_input_error([&] { build_scenario(s); }, "controller.fallback.gain", "R positive definite");
  s.controller.fallback.gain = Eigen::MatrixXd::Constant(1, 4, -1.0);
  CHECK_NOTHROW(build_scenario(s));
}

// [SECTION] Decoupled subsystems

TEST_CASE("decoupled MPCs on the quadrotor's planes give the coupled MPC's trajectory", "[simulator][decoupled]") {
  Session s = load_session(test::source_path("sessions/drone_step.yaml"));
  s.simulation.plant = "linear";
  s.simulation.duration = 4.0;
  s.controller.solver.name = "active-set";  // exact: both runs solve their QPs to machine precision
  const Scenario coupled = build_scenario(s);
  Scenario split = coupled;
  split.decoupled = true;
  split.plant = std::make_shared<SubsystemPlant>(coupled.plant, quadrotor_planes());

  Simulator a(coupled), b(split);
  REQUIRE(a.decoupled() == nullptr);
  REQUIRE(b.decoupled() != nullptr);
  REQUIRE(b.decoupled()->parts() == 3);
  CHECK(b.decoupled()->sub_problem(0).problem.nx() == 3);
  CHECK(b.decoupled()->sub_problem(2).problem.nu() == 1);
  const Trace& ta = a.run();
  const Trace& tb = b.run();
  CHECK((ta.x - tb.x).cwiseAbs().maxCoeff() < 1e-7);
  CHECK((ta.u - tb.u).cwiseAbs().maxCoeff() < 1e-7);
  CHECK((ta.pred_x - tb.pred_x).cwiseAbs().maxCoeff() < 1e-6);
  CHECK((ta.pred_u - tb.pred_u).cwiseAbs().maxCoeff() < 1e-6);
  CHECK(ta.x.row(0).maxCoeff() > 0.9);  // the step in x happened
  const Metrics mb = compute_metrics(tb, split.problem);
  CHECK(mb.failed_solves == 0);
  CHECK(compute_metrics(ta, coupled.problem).failed_solves == 0);

  // Active-set iterations are working-set changes (adds + drops), each solve hot-started from the
  // last step's working set, which holds exactly the constraints at their bounds (one exactly on
  // a bound outside the set is a coincidence of measure zero). A plan input that reaches a bound
  // at step k from strictly inside at step k - 1 (same stage), or leaves one, is added or dropped
  // at step k: at least one change, coupled or decoupled.
  const MpcProblem& p = coupled.problem;
  auto on_bound = [&](double u, int i) {
    return std::abs(u - p.u_min(i)) <= 1e-9 * std::max(1.0, std::abs(p.u_min(i))) ||
           std::abs(u - p.u_max(i)) <= 1e-9 * std::max(1.0, std::abs(p.u_max(i)));
  };
  auto inside = [&](double u, int i) { return u - p.u_min(i) > 1e-6 && p.u_max(i) - u > 1e-6; };
  auto bound_changes = [&](const Trace& tr, int k) {
    const auto prev = tr.predicted_inputs(k - 1), cur = tr.predicted_inputs(k);
    for (int j = 0; j < p.horizon; ++j)
      for (int i = 0; i < p.nu(); ++i) {
        if (inside(prev(i, j), i) && on_bound(cur(i, j), i)) return true;
        if (on_bound(prev(i, j), i) && inside(cur(i, j), i)) return true;
      }
    return false;
  };
  int changing = 0;
  for (int k = 1; k < tb.steps(); ++k) {
    CAPTURE(k, ta.iterations(k), tb.iterations(k));
    if (bound_changes(ta, k)) CHECK(ta.iterations(k) >= 1);
    if (bound_changes(tb, k)) {
      CHECK(tb.iterations(k) >= 1);
      ++changing;
    }
  }
  CHECK(changing > 0);  // the step in x drives planned inputs onto their bounds and off again

  // A decoupled step's iterations are its parts' summed. The parts' last solves are the last
  // step's: rerun the split loop to end at the last step with changes and compare there.
  int k_last = -1;
  for (int k = 0; k < tb.steps(); ++k)
    if (tb.iterations(k) > 0) k_last = k;
  REQUIRE(k_last >= 0);
  Scenario upto = split;
  upto.simulation.duration = (k_last + 1) * s.controller.dt;
  Simulator c(upto);
  const Trace& tc = c.run();
  REQUIRE(tc.steps() == k_last + 1);
  CHECK(tc.iterations == tb.iterations.head(k_last + 1));
  int parts_sum = 0;
  for (int i = 0; i < c.decoupled()->parts(); ++i) parts_sum += c.decoupled()->part(i).last_step().iterations;
  CHECK(tc.iterations(k_last) == parts_sum);
}

TEST_CASE("controller.decoupled is refused for coupled or undeclared subsystems", "[simulator][decoupled]") {
  Session s = load_session(test::source_path("sessions/drone_step.yaml"));
  s.simulation.duration = 0.2;
  s.controller.decoupled = true;
  check_input_error([&] { build_scenario(s); }, "controller.decoupled", "declares no decoupled subsystems");

  s.controller.decoupled = false;
  const Scenario base = build_scenario(s);
  Scenario sc = base;
  sc.decoupled = true;
  // phi and theta swapped between the planes: A couples x to theta.
  sc.plant = std::make_shared<SubsystemPlant>(
      base.plant, std::vector<Plant::Subsystem>{{"x", {0, 3, 6}, {1}}, {"y", {1, 4, 7}, {0}}, {"z", {2, 5}, {2}}});
  check_input_error([&] { Simulator sim(sc); }, "controller.decoupled",
                    "the model's subsystems are coupled through A(");
  // Weights that couple the planes.
  sc = base;
  sc.decoupled = true;
  sc.plant = std::make_shared<SubsystemPlant>(base.plant, quadrotor_planes());
  sc.problem.Q(0, 1) = sc.problem.Q(1, 0) = 1.0;
  check_input_error([&] { Simulator sim(sc); }, "controller.decoupled",
                    "Q(0,1) = 1 couples the subsystems 'x plane' and 'y plane'");
  // Not a partition.
  sc = base;
  sc.decoupled = true;
  sc.plant = std::make_shared<SubsystemPlant>(
      base.plant, std::vector<Plant::Subsystem>{{"x plane", {0, 3, 7}, {1}}, {"y plane", {1, 4, 6}, {0}}});
  check_input_error([&] { Simulator sim(sc); }, "controller.decoupled", "state 2 belongs to none");
}
