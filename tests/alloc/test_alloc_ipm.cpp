// The interior-point hot path allocates nothing after setup: vector updates, cold and warm
// solves, explicit warm starts, matrix value updates, infeasible and iteration-limit exits.
#include <catch2/catch.hpp>

#include "alloc_counter.hpp"
#include "alloc_qp.hpp"
#include "mpc/solvers/ipm.hpp"

TEST_CASE("IPM update_q, update_bounds, warm_start and solve allocate nothing", "[alloc][ipm]") {
  const mpc::Qp qp = mpc::test::small_qp(20, 15, 1, true);
  mpc::IpmSettings s;
  s.eps_abs = 1e-9;
  s.eps_rel = 0.0;
  auto cold = mpc::make_ipm_solver(s);
  s.warm_start = true;
  auto warm = mpc::make_ipm_solver(s);
  REQUIRE(cold->setup(qp) == mpc::SolveStatus::unsolved);
  REQUIRE(warm->setup(qp) == mpc::SolveStatus::unsolved);

  const Eigen::VectorXd q2 = qp.q * 0.5;
  Eigen::VectorXd l2 = qp.l;
  Eigen::VectorXd u2 = qp.u;
  l2[3] = u2[3];  // row 3 becomes an equality
  mpc::SparseMatrix P2 = qp.P;
  P2.coeffs() *= 1.5;
  const Eigen::VectorXd x0 = Eigen::VectorXd::Zero(qp.n());
  const Eigen::VectorXd y0 = Eigen::VectorXd::Zero(qp.m());

  mpc::SolveStatus st[8];
  bool matrices_ok = false;
  std::size_t allocations = 0;
  {
    mpc::test::AllocationCounter c;
    int k = 0;
    for (mpc::QpSolver* solver : {cold.get(), warm.get()}) {
      st[k++] = solver->solve().status;
      solver->update_q(q2);
      solver->update_bounds(l2, u2);
      st[k++] = solver->solve().status;
      solver->warm_start(x0, y0);
      st[k++] = solver->solve().status;
      matrices_ok = solver->update_matrices(P2, qp.A);
      solver->update_bounds(qp.l, qp.u);
      st[k++] = solver->solve().status;
    }
    allocations = c.count();
  }
  CHECK(allocations == 0);
  CHECK(matrices_ok);
  for (auto status : st) CHECK(status == mpc::SolveStatus::solved);
}

TEST_CASE("IPM infeasibility and iteration-limit exits allocate nothing", "[alloc][ipm]") {
  mpc::Qp qp;
  Eigen::MatrixXd one = Eigen::MatrixXd::Ones(1, 1);
  qp.P = one.sparseView();
  Eigen::MatrixXd A = Eigen::MatrixXd::Ones(2, 1);
  qp.A = A.sparseView();
  qp.q = Eigen::VectorXd::Zero(1);
  qp.l = Eigen::Vector2d(1.0, -mpc::kInfinity);
  qp.u = Eigen::Vector2d(mpc::kInfinity, 0.0);
  auto solver = mpc::make_ipm_solver();
  REQUIRE(solver->setup(qp) == mpc::SolveStatus::unsolved);
  mpc::IpmSettings s;
  s.max_iter = 2;
  s.polish = false;
  auto limited = mpc::make_ipm_solver(s);
  // The same stop with polishing: the active-set solve runs at the limit (and may finish it).
  s.polish = true;
  s.max_iter = 1;
  auto polished = mpc::make_ipm_solver(s);
  const mpc::Qp feasible = mpc::test::small_qp(10, 8, 2, true);
  REQUIRE(limited->setup(feasible) == mpc::SolveStatus::unsolved);
  REQUIRE(polished->setup(feasible) == mpc::SolveStatus::unsolved);
  mpc::SolveStatus st1, st2, st3;
  std::size_t allocations = 0;
  {
    mpc::test::AllocationCounter c;
    st1 = solver->solve().status;
    st2 = limited->solve().status;
    st3 = polished->solve().status;
    allocations = c.count();
  }
  CHECK(allocations == 0);
  CHECK(st1 == mpc::SolveStatus::primal_infeasible);
  CHECK(st2 == mpc::SolveStatus::max_iterations);
  CHECK((st3 == mpc::SolveStatus::max_iterations || st3 == mpc::SolveStatus::solved));
}
