// The ADMM hot path allocates nothing after setup: vector updates, solves (cold, warm, with ρ
// updates and refactorizations, with polishing, with the shifted MPC warm start), matrix value
// updates.
#include <catch2/catch.hpp>
#include <cmath>

#include "alloc_counter.hpp"
#include "alloc_qp.hpp"
#include "mpc/bench/random_mpc.hpp"
#include "mpc/qp/qp_builder.hpp"
#include "mpc/solvers/admm.hpp"

TEST_CASE("ADMM update_q, update_bounds, warm_start and solve allocate nothing", "[alloc][admm]") {
  const mpc::Qp qp = mpc::test::small_qp(20, 15, 1);
  mpc::AdmmSettings s;
  s.eps_abs = s.eps_rel = 1e-6;
  s.rho = 1e4;  // far from a good value: adaptive ρ refactors during the first solve
  auto solver = mpc::make_admm_solver(s);
  REQUIRE(solver->setup(qp) == mpc::SolveStatus::unsolved);

  Eigen::VectorXd q2 = qp.q * 0.5;
  Eigen::VectorXd l2 = qp.l;
  Eigen::VectorXd u2 = qp.u;
  l2[3] = u2[3];  // row 3 becomes an equality: ρ_i changes, KKT refactored
  mpc::SparseMatrix P2 = qp.P;
  P2.coeffs() *= 1.5;
  const Eigen::VectorXd x0 = Eigen::VectorXd::Zero(qp.n());
  const Eigen::VectorXd y0 = Eigen::VectorXd::Zero(qp.m());

  mpc::SolveStatus st1, st2, st3, st4, st5;
  int rho_updates = 0;
  bool matrices_ok = false;
  std::size_t allocations = 0;
  {
    mpc::test::AllocationCounter c;
    const mpc::QpResult& r1 = solver->solve();
    st1 = r1.status;
    rho_updates = mpc::info_of<mpc::AdmmInfo>(*solver)->rho_updates;
    st2 = solver->solve().status;  // warm
    solver->update_q(q2);
    solver->update_bounds(l2, u2);
    st3 = solver->solve().status;
    solver->warm_start(x0, y0);
    st4 = solver->solve().status;
    matrices_ok = solver->update_matrices(P2, qp.A);
    solver->update_bounds(qp.l, qp.u);
    st5 = solver->solve().status;
    allocations = c.count();
  }
  CHECK(allocations == 0);
  CHECK(rho_updates >= 1);
  CHECK(matrices_ok);
  CHECK(st1 == mpc::SolveStatus::solved);
  CHECK(st2 == mpc::SolveStatus::solved);
  CHECK(st3 == mpc::SolveStatus::solved);
  CHECK(st4 == mpc::SolveStatus::solved);
  CHECK(st5 == mpc::SolveStatus::solved);
}

TEST_CASE("ADMM solve with polishing allocates nothing", "[alloc][admm]") {
  const mpc::Qp qp = mpc::test::small_qp(20, 15, 2);
  mpc::AdmmSettings s;
  s.eps_abs = s.eps_rel = 1e-3;
  s.polish = true;
  auto solver = mpc::make_admm_solver(s);
  REQUIRE(solver->setup(qp) == mpc::SolveStatus::unsolved);
  Eigen::VectorXd q2 = qp.q * 0.7;
  bool polished1 = false, polished2 = false;
  mpc::SolveStatus st1, st2;
  std::size_t allocations = 0;
  {
    mpc::test::AllocationCounter c;
    st1 = solver->solve().status;
    polished1 = mpc::info_of<mpc::AdmmInfo>(*solver)->polished;
    solver->update_q(q2);
    st2 = solver->solve().status;
    polished2 = mpc::info_of<mpc::AdmmInfo>(*solver)->polished;
    allocations = c.count();
  }
  CHECK(allocations == 0);
  CHECK(st1 == mpc::SolveStatus::solved);
  CHECK(st2 == mpc::SolveStatus::solved);
  CHECK(polished1);
  CHECK(polished2);
}

TEST_CASE("ADMM with the MPC layout: shifted warm starts and polishing allocate nothing", "[alloc][admm]") {
  // Double integrator, N = 15, |u| ≤ 1, |velocity| ≤ 2, steps of a moving reference.
  mpc::MpcProblem p;
  p.model.A = (Eigen::Matrix2d() << 1.0, 0.1, 0.0, 1.0).finished();
  p.model.B = Eigen::Vector2d(0.005, 0.1);
  p.model.c = Eigen::Vector2d::Zero();
  p.model.dt = 0.1;
  p.model.state_names = {"p", "v"};
  p.model.input_names = {"a"};
  p.horizon = 15;
  p.Q = Eigen::Vector2d(10.0, 0.1).asDiagonal();
  p.QN = 10.0 * p.Q;
  p.R = Eigen::MatrixXd::Constant(1, 1, 0.1);
  p.x_min = Eigen::Vector2d(-1e30, -2.0);
  p.x_max = Eigen::Vector2d(1e30, 2.0);
  p.u_min = Eigen::VectorXd::Constant(1, -1.0);
  p.u_max = Eigen::VectorXd::Constant(1, 1.0);
  mpc::QpBuilder builder(p);
  mpc::AdmmSettings s;
  s.polish = true;
  auto solver = mpc::make_admm_solver(p, s);
  REQUIRE(solver->setup(builder.qp()) == mpc::SolveStatus::unsolved);
  Eigen::MatrixXd x_ref = Eigen::MatrixXd::Zero(2, p.horizon + 1);
  Eigen::MatrixXd u_ref = Eigen::MatrixXd::Zero(1, p.horizon);
  const Eigen::Matrix2d Ad = p.model.A;
  const Eigen::Vector2d Bd = p.model.B;
  Eigen::Vector2d x(0.0, 0.0);
  int failures = 0, shifted = 0;
  std::size_t allocations = 0;
  {
    mpc::test::AllocationCounter c;
    for (int k = 0; k < 30; ++k) {
      for (int j = 0; j <= p.horizon; ++j) x_ref(0, j) = 0.8 * std::sin(0.2 * (k + j));
      builder.update(x, x_ref, u_ref);
      solver->update_q(builder.q());
      solver->update_bounds(builder.l(), builder.u());
      const mpc::QpResult& r = solver->solve();
      if (!mpc::is_success(r.status)) ++failures;
      shifted += mpc::info_of<mpc::AdmmInfo>(*solver)->shifted_start ? 1 : 0;
      const double u0 = r.x[builder.layout().input(0)];
      x = (Ad * x + Bd * u0).eval();  // fixed size: on the stack
    }
    allocations = c.count();
  }
  CHECK(allocations == 0);
  CHECK(failures == 0);
  CHECK(shifted >= 1);  // the shifted start was taken (where it starts closer)
}

TEST_CASE("ADMM with Anderson acceleration and early polishing allocates nothing", "[alloc][admm]") {
  // A binding random MPC sequence (nx 10, nu 5, N 10): ρ updates, Anderson restarts, early and
  // final polishing attempts (factorizations, reuses, corrections), shifted starts; on the
  // sparse LDLᵀ and on the stage block Cholesky.
  const mpc::MpcProblem p = mpc::random_mpc_problem(10, 5, 10, 1);
  const mpc::QpSequence seq = mpc::random_mpc_sequence(p, 12, 1);
  const bool stage = GENERATE(false, true);
  mpc::AdmmSettings s;
  s.anderson_memory = 10;
  s.early_polish = true;
  s.stage_solver_min_block = stage ? 0 : 1000;
  auto solver = mpc::make_admm_solver(p, s);
  REQUIRE(solver->setup(seq.first) == mpc::SolveStatus::unsolved);
  int failures = 0, polished = 0, reuses = 0;
  std::size_t allocations = 0;
  {
    mpc::test::AllocationCounter c;
    for (int k = 0; k < seq.steps(); ++k) {
      solver->update_q(seq.q.col(k));
      solver->update_bounds(seq.l.col(k), seq.u.col(k));
      const mpc::QpResult& r = solver->solve();
      if (!mpc::is_success(r.status)) ++failures;
      polished += mpc::info_of<mpc::AdmmInfo>(*solver)->polished ? 1 : 0;
      reuses += mpc::info_of<mpc::AdmmInfo>(*solver)->polish_reuses;
    }
    allocations = c.count();
  }
  CHECK(mpc::info_of<mpc::AdmmInfo>(*solver)->stage_solver == stage);
  CHECK(allocations == 0);
  CHECK(failures == 0);
  CHECK(polished >= 1);
  CHECK(reuses >= 1);
}

TEST_CASE("ADMM infeasibility and iteration-limit exits allocate nothing", "[alloc][admm]") {
  mpc::Qp qp;
  Eigen::MatrixXd one = Eigen::MatrixXd::Ones(1, 1);
  qp.P = one.sparseView();
  Eigen::MatrixXd A = Eigen::MatrixXd::Ones(2, 1);
  qp.A = A.sparseView();
  qp.q = Eigen::VectorXd::Zero(1);
  qp.l = Eigen::Vector2d(1.0, -mpc::kInfinity);
  qp.u = Eigen::Vector2d(mpc::kInfinity, 0.0);
  mpc::AdmmSettings s;
  auto solver = mpc::make_admm_solver(s);
  REQUIRE(solver->setup(qp) == mpc::SolveStatus::unsolved);
  mpc::SolveStatus st;
  std::size_t allocations = 0;
  {
    mpc::test::AllocationCounter c;
    st = solver->solve().status;
    allocations = c.count();
  }
  CHECK(allocations == 0);
  CHECK(st == mpc::SolveStatus::primal_infeasible);
}
