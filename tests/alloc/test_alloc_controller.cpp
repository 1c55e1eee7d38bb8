// The controller step and a whole closed-loop re-run allocate nothing after setup.
#include <catch2/catch.hpp>

#include "../session_fixtures.hpp"
#include "alloc_counter.hpp"
#include "mpc/scenario.hpp"

using namespace mpc;

TEST_CASE("MpcController::step allocates nothing after setup", "[alloc][controller]") {
  const Scenario sc = build_scenario(test::tumbller_sine_session());
  MpcController ctl(sc.problem, make_solver(sc.session.controller.solver));
  const int nx = sc.problem.nx(), nu = sc.problem.nu(), N = sc.problem.horizon;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(nx);
  Eigen::MatrixXd xr = Eigen::MatrixXd::Zero(nx, N + 1), ur = Eigen::MatrixXd::Zero(nu, N);
  xr.row(0).setConstant(0.2);
  ctl.step(x, xr, ur);  // first step (cold)
  test::AllocationCounter c;
  for (int k = 0; k < 50; ++k) {
    x(0) += 0.001;
    x(2) = 0.01 * std::sin(k);
    ctl.step(x, xr, ur);
  }
  CHECK(c.count() == 0);
  CHECK(is_success(ctl.last_step().status));
}

TEST_CASE("Simulator::run re-simulates without allocating", "[alloc][sim]") {
  Session s = test::tumbller_sine_session();
  s.simulation.duration = 2.0;
  const Scenario sc = build_scenario(s);
  Simulator sim(sc);
  sim.run();
  test::AllocationCounter c;
  const Trace& tr = sim.run();
  CHECK(c.count() == 0);
  CHECK(tr.steps() == 200);
}

TEST_CASE("Simulator::run with the nonlinear plant allocates nothing", "[alloc][sim]") {
  Session s = test::tumbller_sine_session();
  s.simulation.duration = 1.0;
  s.simulation.plant = "nonlinear";
  const Scenario sc = build_scenario(s);
  Simulator sim(sc);
  sim.run();
  test::AllocationCounter c;
  sim.run();
  CHECK(c.count() == 0);
}

#include "mpc/integrator.hpp"

TEST_CASE("integrators allocate nothing per call", "[alloc][integrator]") {
  const double w = 3.0;
  const OdeRhs f = [&](double, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> d) {
    d(0) = x(1);
    d(1) = -w * w * x(0);
  };
  Rk4 rk4(2);
  Rk45 rk45(2);
  Eigen::VectorXd x(2);
  x << 1, 0;
  rk45.integrate(f, 0, 0.1, x);
  test::AllocationCounter c;
  rk4.integrate(f, 0, 0.1, x, 10);
  for (int k = 1; k < 20; ++k) rk45.integrate(f, 0.1 * k, 0.1 * (k + 1), x);
  CHECK(c.count() == 0);
}
