// The active-set solver allocates nothing after setup: update_q, update_bounds and solve (hot,
// cold, with working-set changes, infeasible, at the iteration limit), and the controller step.
#include <catch2/catch.hpp>

#include "../session_fixtures.hpp"
#include "alloc_counter.hpp"
#include "mpc/qp/condensed.hpp"
#include "mpc/session/build_scenario.hpp"
#include "mpc/solvers/active_set.hpp"

using namespace mpc;

TEST_CASE("Active-set update_q, update_bounds and solve allocate nothing", "[alloc][active-set]") {
  const Scenario sc = build_scenario(test::tumbller_sine_session());
  const MpcProblem& p = sc.problem;
  const int nx = p.nx(), nu = p.nu(), N = p.horizon;
  QpBuilder b(p);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(nx);
  Eigen::MatrixXd xr = Eigen::MatrixXd::Zero(nx, N + 1), ur = Eigen::MatrixXd::Zero(nu, N);
  xr.row(0).setConstant(0.5);
  b.update(x, xr, ur);
  ActiveSetSettings cold_settings;
  cold_settings.hot_start = false;
  ActiveSetSettings capped;
  capped.max_iter = 1;
  auto hot = make_active_set_solver(p);
  auto cold = make_active_set_solver(p, cold_settings);
  auto cap = make_active_set_solver(p, capped);
  REQUIRE(hot->setup(b.qp()) == SolveStatus::unsolved);
  REQUIRE(cold->setup(b.qp()) == SolveStatus::unsolved);
  REQUIRE(cap->setup(b.qp()) == SolveStatus::unsolved);
  const Eigen::VectorXd y0 = Eigen::VectorXd::Zero(b.layout().m());

  SolveStatus s_hot = SolveStatus::unsolved, s_cold = SolveStatus::unsolved, s_cap = SolveStatus::unsolved,
              s_inf = SolveStatus::unsolved, s_back = SolveStatus::unsolved;
  int changes = 0;
  std::size_t allocations = 0;
  {
    test::AllocationCounter c;
    for (int k = 0; k < 20; ++k) {
      x(0) = -0.8 + 0.08 * k;  // moves the active set
      b.update(x, xr, ur);
      hot->update_q(b.q());
      hot->update_bounds(b.l(), b.u());
      s_hot = hot->solve().status;
      changes += hot->result().iterations;
      cold->update_q(b.q());
      cold->update_bounds(b.l(), b.u());
      s_cold = cold->solve().status;
      cap->update_q(b.q());
      cap->update_bounds(b.l(), b.u());
      s_cap = cap->solve().status;
    }
    x(1) = 5.0;  // infeasible
    b.update(x, xr, ur);
    hot->update_q(b.q());
    hot->update_bounds(b.l(), b.u());
    s_inf = hot->solve().status;
    x(1) = 0.0;
    b.update(x, xr, ur);
    hot->update_q(b.q());
    hot->update_bounds(b.l(), b.u());
    hot->warm_start(hot->result().x, y0);
    s_back = hot->solve().status;
    allocations = c.count();
  }
  CHECK(allocations == 0);
  CHECK(s_hot == SolveStatus::solved);
  CHECK(s_cold == SolveStatus::solved);
  CHECK(s_cap == SolveStatus::max_iterations);
  CHECK(s_inf == SolveStatus::primal_infeasible);
  CHECK(s_back == SolveStatus::solved);
  CHECK(changes > 0);
}

TEST_CASE("CondensedQp updates and expand allocate nothing", "[alloc][condensed]") {
  const Scenario sc = build_scenario(test::tumbller_sine_session());
  const MpcProblem& p = sc.problem;
  QpBuilder b(p);
  CondensedQp cqp(p);
  Eigen::VectorXd x0 = Eigen::VectorXd::Constant(p.nx(), 0.1);
  const Eigen::MatrixXd xr = Eigen::MatrixXd::Constant(p.nx(), p.horizon + 1, 0.2);
  const Eigen::MatrixXd ur = Eigen::MatrixXd::Zero(p.nu(), p.horizon);
  b.update(x0, xr, ur);
  Eigen::VectorXd l = b.l(), u = b.u();
  Eigen::VectorXd x_sparse(b.layout().n());
  bool ok = true;
  std::size_t allocations = 0;
  {
    test::AllocationCounter c;
    cqp.update(x0, xr, ur);
    ok = cqp.update_from_sparse(b.q(), l, u);
    l(p.nx()) = u(p.nx()) = 0.01;  // a changed dynamics offset: the affine part is recomputed
    ok = ok && cqp.update_bounds_from_sparse(l, u);
    cqp.expand(cqp.g(), x_sparse);
    allocations = c.count();
  }
  CHECK(allocations == 0);
  CHECK(ok);
}

TEST_CASE("MpcController::step with the active-set solver allocates nothing", "[alloc][active-set]") {
  const Scenario sc = build_scenario(test::tumbller_sine_session());
  MpcController ctl(sc.problem, make_active_set_solver(sc.problem));
  const int nx = sc.problem.nx(), nu = sc.problem.nu(), N = sc.problem.horizon;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(nx);
  Eigen::MatrixXd xr = Eigen::MatrixXd::Zero(nx, N + 1), ur = Eigen::MatrixXd::Zero(nu, N);
  xr.row(0).setConstant(0.4);
  Eigen::VectorXd x_next(nx);
  ctl.step(x, xr, ur);
  test::AllocationCounter c;
  for (int k = 0; k < 50; ++k) {
    // Closed loop on the model itself.
    x_next.noalias() = sc.problem.model.A * x;
    x_next.noalias() += sc.problem.model.B * ctl.u0();
    x_next += sc.problem.model.c;
    x.swap(x_next);
    ctl.step(x, xr, ur);
  }
  CHECK(c.count() == 0);
  CHECK(is_success(ctl.last_step().status));
}
