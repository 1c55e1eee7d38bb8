// Riccati interior-point solver: the unconstrained case against the closed-form LQR gains,
// KKT conditions of the sparse QP and agreement with ADMM on random constrained MPC problems,
// the Tumbller closed loop against ADMM, and the statuses (infeasible, non-convex, bad input,
// iteration limit), warm start and matrix updates, the square-root recursion of large stages
// (against the classic one, and its fallback on semidefinite cost-to-go Hessians), and the
// ballbot 5 m step (a long horizon with
// large cost gradients) against the sparse IPM.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "mpc/common/error.hpp"
#include "mpc/control/controller.hpp"
#include "mpc/io/qp_io.hpp"
#include "mpc/io/qp_record.hpp"
#include "mpc/qp/qp_builder.hpp"
#include "mpc/session/build_scenario.hpp"
#include "mpc/session/session.hpp"
#include "mpc/sim/reference.hpp"
#include "mpc/solvers/active_set.hpp"
#include "mpc/solvers/admm.hpp"
#include "mpc/solvers/ipm.hpp"
#include "mpc/solvers/riccati.hpp"
#include "session_fixtures.hpp"
#include "test_helpers.hpp"

// GCC 12 reports false -Wrestrict positives inside std::string's inlined copies at -O2/-O3
// (GCC bug 105329, fixed in GCC 13): here building names and sessions' strings.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ < 13
#pragma GCC diagnostic ignored "-Wrestrict"
#endif

namespace {

using mpc::kInfinity;
using mpc::MpcProblem;
using mpc::Qp;
using mpc::QpResult;
using mpc::SolveStatus;

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Random MPC problem: ‖A‖∞ = 0.98 and ‖c‖∞ ≤ 0.01, so u = 0 keeps ‖q_k‖∞ ≤ 1 from any
/// ‖x̂‖∞ ≤ 0.9 (the boxes below are feasible); full SPD weights; |q_0|, |q_1| ≤ 1, |u| ≤ 0.3.
MpcProblem random_problem(unsigned seed, int nx, int nu, int N) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  auto randn = [&](int r, int c) {
    Eigen::MatrixXd M(r, c);
    for (int j = 0; j < c; ++j)
      for (int i = 0; i < r; ++i) M(i, j) = normal(rng);
    return M;
  };
  MpcProblem p;
  p.model.A = randn(nx, nx);
  p.model.A *= 0.98 / p.model.A.cwiseAbs().rowwise().sum().maxCoeff();
  p.model.B = randn(nx, nu);
  p.model.c = 0.01 * randn(nx, 1).col(0).cwiseMax(-1.0).cwiseMin(1.0);
  p.model.dt = 0.1;
  for (int i = 0; i < nx; ++i) p.model.state_names.push_back("x" + std::to_string(i));
  for (int i = 0; i < nu; ++i) p.model.input_names.push_back("u" + std::to_string(i));
  p.horizon = N;
  const Eigen::MatrixXd M = randn(nx, nx);
  p.Q = M.transpose() * M / nx + Eigen::MatrixXd::Identity(nx, nx);
  p.QN = 5.0 * p.Q;
  const Eigen::MatrixXd S = randn(nu, nu);
  p.R = 0.1 * (S.transpose() * S / nu + Eigen::MatrixXd::Identity(nu, nu));
  p.x_min = Eigen::VectorXd::Constant(nx, -kInf);
  p.x_max = Eigen::VectorXd::Constant(nx, kInf);
  p.x_min.head(2).setConstant(-1.0);
  p.x_max.head(2).setConstant(1.0);
  p.u_min = Eigen::VectorXd::Constant(nu, -0.3);
  p.u_max = Eigen::VectorXd::Constant(nu, 0.3);
  return p;
}

/// The QP for x̂ and a reference that pulls state 0 to 3 (beyond its bound 1), so boxes bind.
Qp constrained_qp(const MpcProblem& p, const Eigen::VectorXd& x0) {
  mpc::QpBuilder b(p);
  Eigen::MatrixXd x_ref = Eigen::MatrixXd::Zero(p.nx(), p.horizon + 1);
  x_ref.row(0).setConstant(3.0);
  b.update(x0, x_ref, Eigen::MatrixXd::Zero(p.nu(), p.horizon));
  return b.qp();
}

mpc::AdmmSettings tight_admm(double eps) {
  mpc::AdmmSettings s;
  s.eps_abs = eps;
  s.eps_rel = eps;
  s.max_iter = 200000;
  return s;
}

/// P x + q + Aᵀ y ≈ 0, l ≤ A x ≤ u, y_i > 0 only on active upper and y_i < 0 only on active
/// lower bounds (|y_i| · distance to the bound ≤ tol). Returns the number of active box rows.
int check_kkt(const Qp& qp, const QpResult& r, double tol) {
  REQUIRE(r.x.size() == qp.n());
  REQUIRE(r.y.size() == qp.m());
  Eigen::VectorXd Px(qp.n());
  mpc::symmetric_upper_multiply(qp.P, r.x, Px);
  const Eigen::VectorXd stat = Px + qp.q + Eigen::VectorXd(qp.A.transpose() * r.y);
  CHECK(stat.lpNorm<Eigen::Infinity>() <= tol);
  const Eigen::VectorXd Ax = qp.A * r.x;
  int active = 0;
  for (int i = 0; i < qp.m(); ++i) {
    CAPTURE(i, Ax[i], qp.l[i], qp.u[i], r.y[i]);
    CHECK(Ax[i] >= qp.l[i] - tol);
    CHECK(Ax[i] <= qp.u[i] + tol);
    if (r.y[i] > 0) {
      REQUIRE(qp.u[i] < kInfinity);
      CHECK(r.y[i] * (qp.u[i] - Ax[i]) <= tol);
    }
    if (r.y[i] < 0) {
      REQUIRE(qp.l[i] > -kInfinity);
      CHECK(-r.y[i] * (Ax[i] - qp.l[i]) <= tol);
    }
    if (qp.l[i] != qp.u[i] && std::abs(r.y[i]) > 1e-6) ++active;
  }
  return active;
}

}  // namespace

TEST_CASE("Riccati solver without constraints reproduces the finite-horizon LQR law", "[riccati]") {
  const int nx = 3, nu = 2, N = 8;
  MpcProblem p = random_problem(7, nx, nu, N);
  p.model.c.setZero();
  p.model.A *= 1.3;  // open-loop unstable
  p.x_min.setConstant(-kInf);
  p.x_max.setConstant(kInf);
  p.u_min.setConstant(-kInf);
  p.u_max.setConstant(kInf);
  const Eigen::Vector3d x0(0.5, -0.2, 0.8);
  mpc::QpBuilder b(p);
  b.update(x0, Eigen::MatrixXd::Zero(nx, N + 1), Eigen::MatrixXd::Zero(nu, N));

  auto solver = mpc::make_riccati_solver(p);
  REQUIRE(solver->setup(b.qp()) == SolveStatus::unsolved);
  const QpResult& r = solver->solve();
  REQUIRE(r.status == SolveStatus::solved);
  CHECK(r.iterations <= 2);  // an equality-constrained QP: one Newton step is exact

  // Backward Riccati recursion S_N = QN, K_k = (R + BᵀS B)⁻¹ BᵀS A, S_k = Q + AᵀS (A − B K_k);
  // u_k = −K_k q_k along the optimal trajectory.
  const Eigen::MatrixXd& A = p.model.A;
  const Eigen::MatrixXd& B = p.model.B;
  std::vector<Eigen::MatrixXd> K(N);
  Eigen::MatrixXd S = p.QN;
  for (int k = N - 1; k >= 0; --k) {
    K[k] = (p.R + B.transpose() * S * B).ldlt().solve(B.transpose() * S * A);
    S = p.Q + A.transpose() * S * (A - B * K[k]);
  }
  const mpc::SparseLayout& L = b.layout();
  Eigen::VectorXd x = x0;
  for (int k = 0; k < N; ++k) {
    const Eigen::VectorXd u = -K[k] * x;
    CAPTURE(k);
    CHECK((r.x.segment(L.input(k), nu) - u).lpNorm<Eigen::Infinity>() < 1e-9);
    CHECK((r.x.segment(L.state(k), nx) - x).lpNorm<Eigen::Infinity>() < 1e-9);
    x = A * x + B * u;
  }
  // Optimal cost ½ x̂ᵀ S_0 x̂ (no linear terms).
  CHECK(r.objective == Approx(0.5 * x0.dot(S * x0)).epsilon(1e-10));
  check_kkt(b.qp(), r, 1e-8);
}

TEST_CASE("Riccati solver meets the KKT conditions and matches ADMM on random constrained MPC problems", "[riccati]") {
  const unsigned seed = GENERATE(range(1u, 9u));
  const int nx = 2 + static_cast<int>(seed % 4);  // 2..5
  const int nu = 1 + static_cast<int>(seed % 3);  // 1..3
  const int N = 5 + 3 * static_cast<int>(seed % 4);
  CAPTURE(seed, nx, nu, N);
  const MpcProblem p = random_problem(seed, nx, nu, N);
  std::mt19937 rng(seed + 100);
  std::uniform_real_distribution<double> unit(-0.9, 0.9);
  Eigen::VectorXd x0(nx);
  for (int i = 0; i < nx; ++i) x0[i] = unit(rng);
  const Qp qp = constrained_qp(p, x0);

  auto solver = mpc::make_riccati_solver(p);
  REQUIRE(solver->setup(qp) == SolveStatus::unsolved);
  const QpResult r = solver->solve();
  REQUIRE(r.status == SolveStatus::solved);
  const int active = check_kkt(qp, r, 1e-7);
  CHECK(active > 0);  // the test exercises active boxes
  CHECK(r.objective == Approx(qp.objective(r.x)).epsilon(1e-12));

  auto admm = mpc::make_admm_solver(tight_admm(1e-9));
  REQUIRE(admm->setup(qp) == SolveStatus::unsolved);
  const QpResult& ra = admm->solve();
  REQUIRE(ra.status == SolveStatus::solved);
  CHECK(std::abs(r.objective - ra.objective) <= 1e-6 * std::max(1.0, std::abs(ra.objective)));
  CHECK((r.x - ra.x).lpNorm<Eigen::Infinity>() < 1e-4);

  // Solving again warm-starts from the shifted solution and still converges.
  const QpResult& r2 = solver->solve();
  REQUIRE(r2.status == SolveStatus::solved);
  CHECK(std::abs(r2.objective - r.objective) <= 1e-7 * std::max(1.0, std::abs(r.objective)));

  // An explicit warm start at the solution converges in no more iterations than a cold start.
  solver->warm_start(r.x, r.y);
  const QpResult& r3 = solver->solve();
  REQUIRE(r3.status == SolveStatus::solved);
  CHECK(r3.iterations <= r.iterations);
  CHECK((r3.x - r.x).lpNorm<Eigen::Infinity>() < 1e-6);
}

TEST_CASE("Riccati solver in the Tumbller closed loop gives the exact inputs to its tolerance", "[riccati]") {
  // Along the riccati closed loop, each step's input against the active-set solver's (exact) at
  // the same state. An interior-point input next to a weakly active bound is off by about the
  // complementarity tolerance over the multiplier, so with the default eps_abs = 1e-8 the inputs
  // agree to ~1e-5 N, and to ~1e-7 N with eps_abs = 1e-10 (the error follows the tolerance).
  // With polishing most steps end on the exact active-set solution (agreement to rounding).
  const mpc::Session s = mpc::test::tumbller_sine_session();
  const mpc::Scenario sc = mpc::build_scenario(s);
  const MpcProblem& p = sc.problem;
  const auto ref = mpc::make_reference(s.reference, sc.robot->state_names, sc.robot->nu());
  const Eigen::VectorXd u_op = sc.plant->operating_input();
  const double eps = GENERATE(1e-8, 1e-10);
  const bool polish = GENERATE(false, true);
  CAPTURE(eps, polish);
  mpc::RiccatiSettings rs;
  rs.eps_abs = eps;
  rs.polish = polish;
  mpc::MpcController ric(p, mpc::make_riccati_solver(p, rs));
  mpc::MpcController exact(p, mpc::make_active_set_solver(p));
  REQUIRE(ric.setup_status() == SolveStatus::unsolved);
  const int nx = p.nx(), nu = p.nu(), N = p.horizon;
  const double dt = p.model.dt;
  Eigen::MatrixXd x_ref(nx, N + 1), u_ref(nu, N);
  Eigen::VectorXd x = sc.x0;
  double max_du = 0.0;
  int saturated = 0;
  std::vector<double> du;
  for (int k = 0; k < 300; ++k) {
    mpc::sample_window(*ref, k * dt, dt, x_ref, u_ref);
    u_ref.colwise() += u_op;
    const mpc::StepInfo ir = ric.step(x, x_ref, u_ref);
    const mpc::StepInfo ie = exact.step(x, x_ref, u_ref);
    CAPTURE(k);
    REQUIRE(ir.status == SolveStatus::solved);
    REQUIRE(ie.status == SolveStatus::solved);
    du.push_back((ric.u0() - exact.u0()).lpNorm<Eigen::Infinity>());
    max_du = std::max(max_du, du.back());
    if (std::abs(ric.u0()[0]) > 1.0 - 1e-6) ++saturated;
    x = p.model.A * x + p.model.B * ric.u0() + p.model.c;
  }
  CHECK(max_du < 3000.0 * eps);
  CHECK(saturated > 0);  // the input bound is active in this run
  std::sort(du.begin(), du.end());
  // Polished steps are exact active-set solutions: most steps agree to rounding.
  if (polish) CHECK(du[du.size() / 2] < 1e-10);
}

TEST_CASE("Riccati solver reports an unreachable state box instead of a solution", "[riccati]") {
  const int nx = 3, nu = 1, N = 10;
  MpcProblem p = random_problem(3, nx, nu, N);
  p.model.A = 0.95 * Eigen::MatrixXd::Identity(nx, nx);
  p.model.c.setZero();
  p.x_min.setConstant(-0.1);
  p.x_max.setConstant(0.1);
  p.u_min.setConstant(-0.01);
  p.u_max.setConstant(0.01);
  const Qp qp = constrained_qp(p, Eigen::VectorXd::Constant(nx, 5.0));  // q_1 ≈ 4.75 ± 0.01 |B|
  auto solver = mpc::make_riccati_solver(p);
  REQUIRE(solver->setup(qp) == SolveStatus::unsolved);
  for (int repeat = 0; repeat < 2; ++repeat) {  // the second solve follows a failed one
    const QpResult& r = solver->solve();
    CAPTURE(mpc::to_string(r.status), r.iterations);
    CHECK((r.status == SolveStatus::primal_infeasible || r.status == SolveStatus::max_iterations));
    CHECK(r.x.size() == qp.n());
    if (r.status == SolveStatus::primal_infeasible) {
      // Farkas certificate: Aᵀ δy ≈ 0 and uᵀ max(δy, 0) + lᵀ min(δy, 0) < 0.
      const Eigen::VectorXd& dy = r.primal_infeasibility_certificate;
      REQUIRE(dy.size() == qp.m());
      CHECK(dy.lpNorm<Eigen::Infinity>() == Approx(1.0));
      CHECK(Eigen::VectorXd(qp.A.transpose() * dy).lpNorm<Eigen::Infinity>() < 1e-5);
      double support = 0.0;
      for (int i = 0; i < qp.m(); ++i) {
        if (dy[i] > 0) support += qp.u[i] * dy[i];
        if (dy[i] < 0) support += qp.l[i] * dy[i];
      }
      CHECK(support < 0.0);
    }
  }
}

TEST_CASE("Riccati solver rejects non-convex weights, foreign QPs and bad data", "[riccati]") {
  const MpcProblem p = random_problem(11, 3, 2, 6);
  const Qp good = constrained_qp(p, Eigen::Vector3d(0.1, 0.2, -0.3));
  const mpc::SparseLayout L{3, 2, 6};

  SECTION("negative input weight: non_convex at setup and solve, fixed by update_matrices") {
    Qp bad = good;
    // Negate every R block entry (the input columns of P).
    for (int j = L.input(0); j < L.n(); ++j) {
      for (mpc::SparseMatrix::InnerIterator it(bad.P, j); it; ++it) it.valueRef() = -it.value();
    }
    auto solver = mpc::make_riccati_solver(p);
    CHECK(solver->setup(bad) == SolveStatus::non_convex);
    CHECK(solver->solve().status == SolveStatus::non_convex);
    REQUIRE(solver->update_matrices(good.P, good.A));
    CHECK(solver->solve().status == SolveStatus::solved);
    REQUIRE(solver->update_matrices(bad.P, bad.A));
    CHECK(solver->solve().status == SolveStatus::non_convex);
  }
  SECTION("a QP of another size is invalid input") {
    const MpcProblem other = random_problem(11, 3, 2, 7);
    auto solver = mpc::make_riccati_solver(other);
    CHECK(solver->setup(good) == SolveStatus::invalid_input);
    CHECK(solver->solve().status == SolveStatus::invalid_input);
  }
  SECTION("a cost coupling two stages is not this structure") {
    Qp coupled = good;
    Eigen::MatrixXd P = Eigen::MatrixXd(coupled.P);
    P(L.state(1), L.input(3)) = 0.1;
    coupled.P = P.sparseView();
    coupled.P.makeCompressed();
    auto solver = mpc::make_riccati_solver(p);
    CHECK(solver->setup(coupled) == SolveStatus::invalid_input);
  }
  SECTION("dynamics rows that are not equalities, and NaN in q, are invalid input") {
    auto solver = mpc::make_riccati_solver(p);
    REQUIRE(solver->setup(good) == SolveStatus::unsolved);
    Eigen::VectorXd u = good.u;
    u[L.nx + 1] += 0.5;
    solver->update_bounds(good.l, u);
    CHECK(solver->solve().status == SolveStatus::invalid_input);
    solver->update_bounds(good.l, good.u);
    CHECK(solver->solve().status == SolveStatus::solved);
    Eigen::VectorXd q = good.q;
    q[2] = std::nan("");
    solver->update_q(q);
    CHECK(solver->solve().status == SolveStatus::invalid_input);
    CHECK_THROWS_AS(solver->update_q(Eigen::VectorXd::Zero(3)), mpc::InputError);
  }
}

TEST_CASE("Riccati solver follows new weights through update_matrices", "[riccati]") {
  MpcProblem p = random_problem(5, 4, 2, 8);
  const Eigen::Vector4d x0(0.3, -0.5, 0.2, 0.1);
  const Qp qp1 = constrained_qp(p, x0);
  p.Q *= 3.0;
  p.R *= 0.5;
  const Qp qp2 = constrained_qp(p, x0);
  auto solver = mpc::make_riccati_solver(p);
  REQUIRE(solver->setup(qp1) == SolveStatus::unsolved);
  REQUIRE(solver->solve().status == SolveStatus::solved);
  REQUIRE(solver->update_matrices(qp2.P, qp2.A));
  solver->update_q(qp2.q);
  const QpResult& r = solver->solve();
  REQUIRE(r.status == SolveStatus::solved);
  check_kkt(qp2, r, 1e-7);
}

TEST_CASE("Riccati solver stops at the iteration limit with the last iterate", "[riccati]") {
  const MpcProblem p = random_problem(2, 3, 1, 10);
  const Qp qp = constrained_qp(p, Eigen::Vector3d(0.5, 0.5, 0.5));
  mpc::RiccatiSettings s;
  s.max_iter = 1;
  auto solver = mpc::make_riccati_solver(p, s);
  REQUIRE(solver->setup(qp) == SolveStatus::unsolved);
  const QpResult& r = solver->solve();
  CHECK(r.status == SolveStatus::max_iterations);
  CHECK(r.iterations == 1);
  CHECK(r.x.allFinite());
  CHECK(r.dual_residual > 0.0);
}

TEST_CASE("Riccati settings validation names the field", "[riccati]") {
  mpc::RiccatiSettings s;
  CHECK(s.validate().empty());
  s.max_iter = 0;
  s.step_fraction = 1.0;
  s.eps_abs = -1.0;
  const auto msgs = s.validate();
  REQUIRE(msgs.size() == 3);
  CHECK(msgs[0].rfind("riccati.eps_abs: must be > 0", 0) == 0);
  CHECK(msgs[1].rfind("riccati.max_iter: must be >= 1, got 0", 0) == 0);
  CHECK(msgs[2].rfind("riccati.step_fraction: must be in (0, 1)", 0) == 0);
  const MpcProblem p = random_problem(1, 2, 1, 3);
  CHECK_THROWS_AS(mpc::make_riccati_solver(p, s), mpc::InputError);
}

TEST_CASE("Riccati solver handles stage sizes beyond the stack-sized blocks", "[riccati]") {
  // nx = 17: the heap-sized fallback; nx = 10: stack-sized blocks. Dense weights and diagonal
  // Q, R (whose products and stage matrices take the elementwise path; QN stays dense).
  const int nx = GENERATE(17, 10);
  const bool diagonal = GENERATE(false, true);
  CAPTURE(nx, diagonal);
  const int nu = 2, N = 4;
  MpcProblem p = random_problem(21, nx, nu, N);
  if (diagonal) {
    p.Q = Eigen::MatrixXd(p.Q.diagonal().asDiagonal());
    p.R = Eigen::MatrixXd(p.R.diagonal().asDiagonal());
  }
  Eigen::VectorXd x0 = Eigen::VectorXd::Constant(nx, 0.4);
  const Qp qp = constrained_qp(p, x0);
  auto solver = mpc::make_riccati_solver(p);
  REQUIRE(solver->setup(qp) == SolveStatus::unsolved);
  const QpResult& r = solver->solve();
  REQUIRE(r.status == SolveStatus::solved);
  CHECK(check_kkt(qp, r, 1e-7) > 0);
  auto ipm = mpc::make_ipm_solver();
  REQUIRE(ipm->setup(qp) == SolveStatus::unsolved);
  const QpResult& ri = ipm->solve();
  REQUIRE(ri.status == SolveStatus::solved);
  CHECK(std::abs(r.objective - ri.objective) <= 1e-7 * std::max(1.0, std::abs(ri.objective)));
}

TEST_CASE("Riccati square-root recursion falls back to the classic one on semidefinite cost-to-go Hessians",
          "[riccati]") {
  // nx = 17 takes the square-root form. QN = 0 and Q weighting only the states 0 and 1 (the
  // boxed ones): P_N = D_N is nonzero only on those two, so its Cholesky factor fails and the
  // classic recursion must solve; the answer must still be the QP's optimum (KKT conditions,
  // the sparse IPM's objective).
  const int nx = 17, nu = 3, N = 5;
  MpcProblem p = random_problem(11, nx, nu, N);
  p.Q.setZero();
  p.Q(0, 0) = 1.0;
  p.Q(1, 1) = 0.5;
  p.QN.setZero();
  const Qp qp = constrained_qp(p, Eigen::VectorXd::Constant(nx, 0.5));
  auto solver = mpc::make_riccati_solver(p);
  REQUIRE(solver->setup(qp) == SolveStatus::unsolved);
  const QpResult r = solver->solve();
  REQUIRE(r.status == SolveStatus::solved);
  CHECK(check_kkt(qp, r, 1e-7) > 0);
  auto ipm = mpc::make_ipm_solver();
  REQUIRE(ipm->setup(qp) == SolveStatus::unsolved);
  const QpResult& ri = ipm->solve();
  REQUIRE(ri.status == SolveStatus::solved);
  CHECK(std::abs(r.objective - ri.objective) <= 1e-6 * std::max(1.0, std::abs(ri.objective)));
}

TEST_CASE("Riccati square-root and classic recursions give the same solutions", "[riccati]") {
  // The compile-time stage shapes of the shipped robots (nx 8, nu 3 here) use the classic
  // recursion, every other shape the square-root form: the same problem padded with states that
  // do not interact must give the same inputs and objective.
  const unsigned seed = GENERATE(1u, 2u, 3u);
  CAPTURE(seed);
  const int nx = 8, nu = 3, N = 8, pad = 10;
  const MpcProblem small = random_problem(seed, nx, nu, N);
  MpcProblem big = small;
  const int nb = nx + pad;
  big.model.A = Eigen::MatrixXd::Zero(nb, nb);
  big.model.A.topLeftCorner(nx, nx) = small.model.A;
  big.model.A.bottomRightCorner(pad, pad) = 0.5 * Eigen::MatrixXd::Identity(pad, pad);
  big.model.B = Eigen::MatrixXd::Zero(nb, nu);
  big.model.B.topRows(nx) = small.model.B;
  big.model.c = Eigen::VectorXd::Zero(nb);
  big.model.c.head(nx) = small.model.c;
  for (int i = nx; i < nb; ++i) big.model.state_names.push_back("pad" + std::to_string(i));
  auto pad_weight = [&](const Eigen::MatrixXd& W) {
    Eigen::MatrixXd out = Eigen::MatrixXd::Identity(nb, nb);
    out.topLeftCorner(nx, nx) = W;
    return out;
  };
  big.Q = pad_weight(small.Q);
  big.QN = pad_weight(small.QN);
  auto pad_bound = [&](const Eigen::VectorXd& v, double fill) {
    Eigen::VectorXd out = Eigen::VectorXd::Constant(nb, fill);
    out.head(nx) = v;
    return out;
  };
  big.x_min = pad_bound(small.x_min, -kInf);
  big.x_max = pad_bound(small.x_max, kInf);
  std::mt19937 rng(seed + 50);
  std::uniform_real_distribution<double> unit(-0.9, 0.9);
  Eigen::VectorXd x0(nx);
  for (int i = 0; i < nx; ++i) x0[i] = unit(rng);
  const Qp qs = constrained_qp(small, x0);
  const Qp qb = constrained_qp(big, pad_bound(x0, 0.0));
  auto rs_solver = mpc::make_riccati_solver(small);
  auto rb_solver = mpc::make_riccati_solver(big);
  REQUIRE(rs_solver->setup(qs) == SolveStatus::unsolved);
  REQUIRE(rb_solver->setup(qb) == SolveStatus::unsolved);
  const QpResult rs = rs_solver->solve();
  const QpResult rb = rb_solver->solve();
  REQUIRE(rs.status == SolveStatus::solved);
  REQUIRE(rb.status == SolveStatus::solved);
  CHECK(check_kkt(qb, rb, 1e-7) > 0);
  CHECK(std::abs(rs.objective - rb.objective) <= 1e-7 * std::max(1.0, std::abs(rs.objective)));
  const mpc::SparseLayout ls{nx, nu, N}, lb{nb, nu, N};
  for (int k = 0; k < N; ++k)
    CHECK((rs.x.segment(ls.input(k), nu) - rb.x.segment(lb.input(k), nu)).lpNorm<Eigen::Infinity>() < 1e-6);
}

TEST_CASE("Riccati solver solves the ballbot 5 m step QP and agrees with the sparse IPM", "[riccati]") {
  // N = 200 with a 65.6 rad reference step: cost gradients of 6.6e4 and box multipliers of 7e5
  // on the lean bounds. A cold start at μ₀ = 1 stalled at steps of 1e-3 and the absolute
  // 1e-8 tests on stationarity and complementarity were beyond double precision.
  mpc::Session s = mpc::load_session(mpc::test::source_path("sessions/ballbot_step.yaml"));
  s.reference.params["size"] = 5.0 / 0.0762;
  const mpc::QpSequence seq = mpc::record_qp_sequence(s, 3);
  const mpc::Scenario sc = mpc::build_scenario(s);
  REQUIRE(sc.problem.horizon == 200);
  auto ric = mpc::make_riccati_solver(sc.problem);
  REQUIRE(ric->setup(seq.first) == SolveStatus::unsolved);
  auto ipm = mpc::make_ipm_solver();
  REQUIRE(ipm->setup(seq.first) == SolveStatus::unsolved);
  for (int k = 0; k < seq.steps(); ++k) {
    CAPTURE(k);
    Qp qp = seq.first;
    qp.q = seq.q.col(k);
    qp.l = seq.l.col(k).cwiseMax(-kInfinity);
    qp.u = seq.u.col(k).cwiseMin(kInfinity);
    ric->update_q(qp.q);
    ric->update_bounds(qp.l, qp.u);
    const QpResult r = ric->solve();  // step 0 cold, then shifted warm starts
    REQUIRE(r.status == SolveStatus::solved);
    ipm->update_q(qp.q);
    ipm->update_bounds(qp.l, qp.u);
    const QpResult ri = ipm->solve();
    REQUIRE(ri.status == SolveStatus::solved);
    WARN("ballbot 5 m step, step " << k << ": riccati " << r.iterations << " iterations, objective " << r.objective
                                   << "; ipm " << ri.iterations << ", " << ri.objective);
    CHECK(r.objective == Approx(ri.objective).epsilon(1e-6));
    CHECK(r.objective == Approx(qp.objective(r.x)).epsilon(1e-12));
    // Feasible, and stationary relative to the size of the cost gradient.
    CHECK(r.primal_residual <= 1e-8);
    CHECK(r.dual_residual <= 1e-9 * qp.q.lpNorm<Eigen::Infinity>());
    CHECK(check_kkt(qp, r, 1e-4) > 0);
  }
}
