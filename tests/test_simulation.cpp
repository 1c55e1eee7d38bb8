// Closed loop: MPC controller + simulator + metrics on the Tumbller.
#include <catch2/catch.hpp>

#include "mpc/common/log.hpp"
#include "mpc/session/build_scenario.hpp"
#include "session_fixtures.hpp"

using namespace mpc;

TEST_CASE("Tumbller tracks the sine reference within bounds (linear plant)", "[sim][tumbller]") {
  const Session s = test::tumbller_sine_session();
  const Scenario sc = build_scenario(s);
  CHECK(sc.warnings.empty());
  Simulator sim(sc);
  const Trace& tr = sim.run();
  REQUIRE(tr.steps() == 1000);
  const Metrics m = compute_metrics(tr, sc.problem);
  // The reference x = 0.3 sin(0.8 t) needs peak cart acceleration 0.19 m/s², well inside
  // |F| ≤ 1 N; the other states' reference is 0, so the cart lags a little where the sine
  // is fast. Measured: RMSE 0.011 m, worst 0.055 m during the start-up transient.
  CHECK(m.rmse(0) < 0.02);
  CHECK(m.max_abs_error(0) < 0.08);
  CHECK(m.max_abs_u(0) <= 1.0 + 1e-9);
  CHECK(m.input_violations == 0);
  CHECK(m.state_violations == 0);
  CHECK(m.fallbacks == 0);
  CHECK(m.failed_solves == 0);
  // Late in the run the tracking error is small (the transient has died out).
  double late = 0;
  for (int k = 500; k < tr.steps(); ++k) late = std::max(late, std::abs(tr.x(0, k) - tr.x_ref(0, k)));
  CHECK(late < 0.01);
}

TEST_CASE("predicted horizon starts at the measured state and obeys the model", "[sim][controller]") {
  const Scenario sc = build_scenario(test::tumbller_sine_session());
  Simulator sim(sc);
  const Trace& tr = sim.run();
  const LinearModel& md = sc.problem.model;
  const double tol = 1e-3;  // ADMM eps 1e-4 on the equality rows, scaled
  for (int k : {0, 137, 500, 999}) {
    const auto X = tr.predicted_states(k);
    const auto U = tr.predicted_inputs(k);
    CHECK((X.col(0) - tr.x.col(k)).cwiseAbs().maxCoeff() < tol);
    CHECK((U.col(0) - tr.u.col(k)).cwiseAbs().maxCoeff() < tol);
    for (int j = 0; j < sc.problem.horizon; ++j) {
      const Eigen::VectorXd pred = md.A * X.col(j) + md.B * U.col(j) + md.c;
      CHECK((X.col(j + 1) - pred).cwiseAbs().maxCoeff() < tol);
    }
  }
}

TEST_CASE("the nonlinear cart-pole plant is stabilised by the linear MPC", "[sim][tumbller][nonlinear]") {
  Session s = test::tumbller_sine_session();
  s.simulation.plant = "nonlinear";
  s.simulation.initial_state = {0, 0, 0.1, 0};  // start leaning 0.1 rad
  const RunResult r = run_session(s);
  CHECK(r.metrics.rmse(0) < 0.06);
  CHECK(r.trace.x.row(2).cwiseAbs().maxCoeff() < 0.3);
  CHECK(r.metrics.fallbacks == 0);
}

TEST_CASE("the paper's printed weights (QN < Q) give an unstable unconstrained loop and a warning", "[sim][tuning]") {
  Session s = test::tumbller_sine_session();
  const Scenario good = build_scenario(s);
  CHECK(good.unconstrained_radius < 1.0);
  // eq. 40-41 as printed: QN = diag(1000, 0.1, 3, 0.1), Q = diag(10000, 1, 30, 1).
  s.controller.QN = Eigen::Vector4d(1000, 0.1, 3, 0.1).asDiagonal();
  s.controller.Q = Eigen::Vector4d(10000, 1, 30, 1).asDiagonal();
  std::vector<std::string> logged;
  set_log_sink([&](LogLevel, const std::string& m) { logged.push_back(m); });
  const Scenario bad = build_scenario(s);
  set_log_sink(nullptr);
  CHECK(bad.unconstrained_radius > 1.0);
  REQUIRE(!bad.warnings.empty());
  CHECK_THAT(bad.warnings.front(), Catch::Contains("spectral radius"));
  CHECK(logged.size() == bad.warnings.size());
}

TEST_CASE("an iteration-limited solve falls back and is counted", "[sim][controller][fallback]") {
  Session s = test::tumbller_sine_session();
  s.controller.solver.admm.max_iter = 1;
  s.controller.solver.admm.check_interval = 1;
  s.controller.solver.admm.warm_start = false;
  s.simulation.duration = 0.2;
  const RunResult r = run_session(s);
  CHECK(r.metrics.failed_solves > 0);
  CHECK(r.metrics.fallbacks == r.metrics.failed_solves);
  CHECK(r.metrics.max_abs_u(0) <= 1.0);  // the fallback input respects the bounds
  for (int k = 0; k < r.trace.steps(); ++k)
    if (r.trace.fallback[k]) CHECK(r.trace.status[k] == SolveStatus::max_iterations);
}

TEST_CASE("metrics on a hand-made trace", "[metrics]") {
  Trace tr;
  tr.resize(4, 1, 1, 1);
  tr.state_names = {"x"};
  tr.input_names = {"u"};
  tr.x << 1, 2, 3, 4;
  tr.x_ref << 1, 1, 1, 1;  // errors 0, 1, 2, 3
  tr.u << 0.5, -2, 0, 1;
  tr.status = {SolveStatus::solved, SolveStatus::solved, SolveStatus::max_iterations, SolveStatus::solved};
  tr.iterations << 10, 20, 30, 40;
  tr.solve_us << 4, 1, 3, 2;
  tr.fallback = {0, 0, 1, 0};
  MpcProblem p;
  p.x_min = Eigen::VectorXd::Constant(1, 0);
  p.x_max = Eigen::VectorXd::Constant(1, 3.5);
  p.u_min = Eigen::VectorXd::Constant(1, -1);
  p.u_max = Eigen::VectorXd::Constant(1, 1);
  const Metrics m = compute_metrics(tr, p);
  CHECK(m.rmse(0) == Approx(std::sqrt((0 + 1 + 4 + 9) / 4.0)));
  CHECK(m.max_abs_error(0) == 3);
  CHECK(m.max_abs_u(0) == 2);
  CHECK(m.state_violations == 1);
  CHECK(m.max_state_violation == Approx(0.5));
  CHECK(m.input_violations == 1);
  CHECK(m.max_input_violation == Approx(1.0));
  CHECK(m.fallbacks == 1);
  CHECK(m.failed_solves == 1);
  CHECK(m.solve_us_median == Approx(2.5));
  CHECK(m.solve_us_max == 4);
  CHECK(m.iterations_max == 40);
  const std::string j = metrics_to_json(m);
  CHECK_THAT(j, Catch::Contains("\"rmse\"") && Catch::Contains("\"x\"") && Catch::Contains("\"p99\""));
}
