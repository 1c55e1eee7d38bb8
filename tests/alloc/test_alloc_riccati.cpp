// The Riccati interior-point hot path allocates nothing after setup: vector updates, cold,
// warm and explicitly warm-started solves, matrix updates, and the infeasible and
// iteration-limit exits, for every stage-block storage (compile-time sizes, stack-sized
// dynamic blocks, heap-sized blocks beyond 16 states).
#include <catch2/catch.hpp>
#include <random>
#include <string>

#include "alloc_counter.hpp"
#include "mpc/qp/qp_builder.hpp"
#include "mpc/solvers/riccati.hpp"

// GCC 12 reports false -Wrestrict positives inside std::string's inlined copies at -O2/-O3
// (GCC bug 105329, fixed in GCC 13): here the models' "x" + std::to_string(i) names.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ < 13
#pragma GCC diagnostic ignored "-Wrestrict"
#endif

namespace {

/// A box-constrained MPC problem (built here: this binary has no test helpers).
mpc::MpcProblem problem(int nx, int nu, int N, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  mpc::MpcProblem p;
  p.model.A = Eigen::MatrixXd(nx, nx);
  p.model.B = Eigen::MatrixXd(nx, nu);
  for (int j = 0; j < nx; ++j)
    for (int i = 0; i < nx; ++i) p.model.A(i, j) = normal(rng);
  for (int j = 0; j < nu; ++j)
    for (int i = 0; i < nx; ++i) p.model.B(i, j) = normal(rng);
  p.model.A *= 0.98 / p.model.A.cwiseAbs().rowwise().sum().maxCoeff();
  p.model.c = Eigen::VectorXd::Constant(nx, 0.001);
  p.model.dt = 0.1;
  for (int i = 0; i < nx; ++i) p.model.state_names.push_back("x" + std::to_string(i));
  for (int i = 0; i < nu; ++i) p.model.input_names.push_back("u" + std::to_string(i));
  p.horizon = N;
  p.Q = Eigen::MatrixXd::Identity(nx, nx);
  p.QN = 10.0 * p.Q;
  p.R = 0.1 * Eigen::MatrixXd::Identity(nu, nu);
  const double inf = std::numeric_limits<double>::infinity();
  p.x_min = Eigen::VectorXd::Constant(nx, -inf);
  p.x_max = Eigen::VectorXd::Constant(nx, inf);
  p.x_min[0] = -1.0;
  p.x_max[0] = 1.0;
  p.u_min = Eigen::VectorXd::Constant(nu, -0.3);
  p.u_max = Eigen::VectorXd::Constant(nu, 0.3);
  return p;
}

void run_hot_path(int nx, int nu, int N) {
  CAPTURE(nx, nu, N);
  const mpc::MpcProblem p = problem(nx, nu, N, 3);
  mpc::QpBuilder b(p);
  Eigen::MatrixXd x_ref = Eigen::MatrixXd::Zero(nx, N + 1);
  x_ref.row(0).setConstant(3.0);  // beyond the state bound: boxes become active
  const Eigen::MatrixXd u_ref = Eigen::MatrixXd::Zero(nu, N);
  b.update(Eigen::VectorXd::Constant(nx, 0.2), x_ref, u_ref);
  mpc::RiccatiSettings s;
  auto solver = mpc::make_riccati_solver(p, s);
  REQUIRE(solver->setup(b.qp()) == mpc::SolveStatus::unsolved);

  // Inputs of the later solves, prepared before counting.
  const Eigen::VectorXd x1 = Eigen::VectorXd::Constant(nx, -0.3);
  const Eigen::VectorXd x_far = Eigen::VectorXd::Constant(nx, 50.0);  // q_1 cannot meet |q_1,0| ≤ 1
  mpc::QpBuilder b2(p);
  b2.update(x1, x_ref, u_ref);
  mpc::QpBuilder b3(p);
  b3.update(x_far, x_ref, u_ref);
  const mpc::SparseMatrix P2 = b.qp().P * 2.0;
  const Eigen::VectorXd q = b.qp().q;
  const Eigen::VectorXd l = b.qp().l;
  const Eigen::VectorXd u = b.qp().u;

  mpc::SolveStatus st[6];
  bool matrices_ok = false;
  std::size_t allocations = 0;
  {
    mpc::test::AllocationCounter c;
    st[0] = solver->solve().status;  // cold
    solver->update_q(b2.q());
    solver->update_bounds(b2.l(), b2.u());
    st[1] = solver->solve().status;  // warm, shifted
    const mpc::QpResult& r = solver->result();
    solver->warm_start(r.x, r.y);
    st[2] = solver->solve().status;  // explicit warm start
    solver->update_q(b3.q());
    solver->update_bounds(b3.l(), b3.u());
    st[3] = solver->solve().status;  // infeasible
    solver->update_q(q);
    solver->update_bounds(l, u);
    matrices_ok = solver->update_matrices(P2, b.qp().A);
    st[4] = solver->solve().status;
    st[5] = solver->solve().status;
    allocations = c.count();
  }
  CHECK(allocations == 0);
  CHECK(matrices_ok);
  CHECK(st[0] == mpc::SolveStatus::solved);
  CHECK(st[1] == mpc::SolveStatus::solved);
  CHECK(st[2] == mpc::SolveStatus::solved);
  CHECK((st[3] == mpc::SolveStatus::primal_infeasible || st[3] == mpc::SolveStatus::max_iterations));
  CHECK(st[4] == mpc::SolveStatus::solved);
  CHECK(st[5] == mpc::SolveStatus::solved);
}

}  // namespace

TEST_CASE("Riccati update_q, update_bounds, warm_start, update_matrices and solve allocate nothing",
          "[alloc][riccati]") {
  run_hot_path(4, 1, 20);  // compile-time 4/1 blocks (Tumbller)
  run_hot_path(8, 3, 10);  // compile-time 8/3 blocks (quadrotor)
  run_hot_path(5, 2, 12);  // stack-sized dynamic blocks
  run_hot_path(17, 2, 4);  // heap blocks sized at setup
}
