// ADMM QP solver: optimality on random QPs, known answers, statuses, updates, warm start
// (plain and shifted by one MPC stage), polishing, dropped free rows; and the Qp type itself
// (validation, objective, P x from the upper triangle).
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "mpc/bench/random_mpc.hpp"
#include "mpc/common/error.hpp"
#include "mpc/io/qp_io.hpp"
#include "mpc/io/qp_record.hpp"
#include "mpc/qp/qp.hpp"
#include "mpc/session/build_scenario.hpp"
#include "mpc/solvers/active_set.hpp"
#include "mpc/solvers/admm.hpp"
#include "mpc/solvers/solver_factory.hpp"
#include "session_fixtures.hpp"
#include "test_helpers.hpp"

namespace {

using mpc::AdmmSettings;
using mpc::kInfinity;
using mpc::Qp;
using mpc::QpResult;
using mpc::SolveStatus;
using mpc::SparseMatrix;

SparseMatrix sparse(const Eigen::MatrixXd& M) {
  SparseMatrix S = M.sparseView();
  S.makeCompressed();
  return S;
}

Qp make_qp(const Eigen::MatrixXd& P_upper, const Eigen::VectorXd& q, const Eigen::MatrixXd& A, const Eigen::VectorXd& l,
           const Eigen::VectorXd& u) {
  Qp qp;
  qp.P = sparse(P_upper);
  qp.q = q;
  qp.A = sparse(A);
  qp.l = l;
  qp.u = u;
  return qp;
}

Eigen::VectorXd vec(std::initializer_list<double> v) {
  Eigen::VectorXd out(static_cast<Eigen::Index>(v.size()));
  Eigen::Index i = 0;
  for (double x : v) out[i++] = x;
  return out;
}

AdmmSettings tight(double eps = 1e-7) {
  AdmmSettings s;
  s.eps_abs = eps;
  s.eps_rel = eps;
  s.max_iter = 50000;
  return s;
}

QpResult solve(const Qp& qp, const AdmmSettings& settings) {
  auto solver = mpc::make_admm_solver(settings);
  const SolveStatus st = solver->setup(qp);
  REQUIRE(st == SolveStatus::unsolved);
  return solver->solve();
}

Eigen::VectorXd dense_P_times(const Qp& qp, const Eigen::VectorXd& x) {
  Eigen::VectorXd y(qp.n());
  mpc::symmetric_upper_multiply(qp.P, x, y);
  return y;
}

/// First-order optimality: l − tol ≤ A x ≤ u + tol, ‖P x + q + Aᵀ y‖∞ ≤ tol, and y_i > 0 only
/// where A_i x ≈ u_i, y_i < 0 only where A_i x ≈ l_i.
void check_kkt(const Qp& qp, const QpResult& r, double tol) {
  REQUIRE(r.x.size() == qp.n());
  REQUIRE(r.y.size() == qp.m());
  const Eigen::VectorXd Ax = qp.A * r.x;
  for (int i = 0; i < qp.m(); ++i) {
    CAPTURE(i, Ax[i], qp.l[i], qp.u[i], r.y[i]);
    CHECK(Ax[i] >= qp.l[i] - tol);
    CHECK(Ax[i] <= qp.u[i] + tol);
    if (r.y[i] > tol) CHECK(std::abs(Ax[i] - qp.u[i]) <= tol);
    if (r.y[i] < -tol) CHECK(std::abs(Ax[i] - qp.l[i]) <= tol);
  }
  const Eigen::VectorXd stationarity = dense_P_times(qp, r.x) + qp.q + qp.A.transpose() * r.y;
  CHECK(stationarity.lpNorm<Eigen::Infinity>() <= tol);
  CHECK(r.objective == Approx(qp.objective(r.x)));
}

/// A double-integrator MPC in the sparse formulation of DESIGN.md §3 (N steps, dt 0.1 s,
/// x = [q_0..q_N, u_0..u_{N−1}], |u| ≤ 1, |velocity| ≤ 2, q_0 = x0).
Qp mpc_qp(int N, const Eigen::Vector2d& x0) {
  const int nx = 2, nu = 1;
  const int n = (N + 1) * nx + N * nu;
  const int m = (N + 1) * nx + N * nx + N * nu;  // dynamics + q_0, state bounds, input bounds
  Eigen::Matrix2d Ad;
  Ad << 1.0, 0.1, 0.0, 1.0;
  const Eigen::Vector2d Bd(0.005, 0.1);
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(n, n);
  for (int k = 0; k <= N; ++k) {
    const double w = k == N ? 10.0 : 1.0;
    P(k * nx, k * nx) = 10.0 * w;
    P(k * nx + 1, k * nx + 1) = 0.1 * w;
  }
  for (int k = 0; k < N; ++k) P((N + 1) * nx + k, (N + 1) * nx + k) = 0.1;
  Eigen::VectorXd q = Eigen::VectorXd::Zero(n);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(m, n);
  Eigen::VectorXd l(m), u(m);
  // Rows 0..nx−1: q_0 = x0; then q_{k+1} − A q_k − B u_k = 0.
  A.block(0, 0, nx, nx).setIdentity();
  for (int i = 0; i < nx; ++i) l[i] = u[i] = x0[i];
  for (int k = 0; k < N; ++k) {
    const int r = nx + k * nx;
    A.block(r, (k + 1) * nx, nx, nx).setIdentity();
    A.block(r, k * nx, nx, nx) = -Ad;
    A.block(r, (N + 1) * nx + k, nx, nu) = -Bd;
    l.segment(r, nx).setZero();
    u.segment(r, nx).setZero();
  }
  int r = (N + 1) * nx;
  for (int k = 1; k <= N; ++k) {
    for (int i = 0; i < nx; ++i, ++r) {
      A(r, k * nx + i) = 1.0;
      l[r] = i == 1 ? -2.0 : -kInfinity;
      u[r] = i == 1 ? 2.0 : kInfinity;
    }
  }
  for (int k = 0; k < N; ++k, ++r) {
    A(r, (N + 1) * nx + k) = 1.0;
    l[r] = -1.0;
    u[r] = 1.0;
  }
  Eigen::MatrixXd P_upper = P.triangularView<Eigen::Upper>();
  return make_qp(P_upper, q, A, l, u);
}

}  // namespace

TEST_CASE("Qp::validate names the bad field", "[qp]") {
  const Qp good = make_qp(Eigen::MatrixXd::Identity(2, 2), vec({1, 2}), Eigen::MatrixXd::Identity(2, 2), vec({-1, -1}),
                          vec({1, 1}));
  CHECK_NOTHROW(good.validate());

  auto message = [](const Qp& qp) {
    try {
      qp.validate();
    } catch (const mpc::InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  Qp lower = good;
  Eigen::MatrixXd P(4, 4);
  P.setIdentity();
  P(3, 1) = 0.5;
  lower.P = sparse(P);
  lower.q = Eigen::VectorXd::Zero(4);
  lower.A = sparse(Eigen::MatrixXd::Identity(2, 4));
  CHECK(message(lower) == "qp.P: must be upper triangular: entry (3, 1) is below the diagonal");

  Qp bad_q = good;
  bad_q.q[1] = std::numeric_limits<double>::quiet_NaN();
  CHECK(message(bad_q).rfind("qp.q: ", 0) == 0);
  Qp short_q = good;
  short_q.q = vec({1});
  CHECK(message(short_q) == "qp.q: expected 2 entries, got 1");
  Qp crossed = good;
  crossed.l[0] = 2.0;
  CHECK(message(crossed) == "qp.l: l(0) = 2 exceeds u(0) = 1");
  Qp wide_A = good;
  wide_A.A = sparse(Eigen::MatrixXd::Identity(2, 3));
  CHECK(message(wide_A) == "qp.A: expected 2 columns, got 3");
  Qp short_u = good;
  short_u.u = vec({1});
  CHECK(message(short_u) == "qp.u: expected 2 entries, got 1");
  Qp inf_lower = good;
  inf_lower.l[1] = 1e21;
  inf_lower.u[1] = 1e21;
  CHECK(message(inf_lower).rfind("qp.l: ", 0) == 0);
}

TEST_CASE("Qp objective and symmetric_upper_multiply mirror the upper triangle", "[qp]") {
  Eigen::MatrixXd P(3, 3);
  P << 4, 1, -2, 1, 3, 0.5, -2, 0.5, 5;
  Eigen::MatrixXd P_upper = P.triangularView<Eigen::Upper>();
  const Qp qp = make_qp(P_upper, vec({1, -1, 2}), Eigen::MatrixXd::Zero(0, 3), Eigen::VectorXd(0), Eigen::VectorXd(0));
  const Eigen::VectorXd x = vec({0.3, -1.2, 2.0});
  Eigen::VectorXd y(3);
  mpc::symmetric_upper_multiply(qp.P, x, y);
  CHECK((y - P * x).lpNorm<Eigen::Infinity>() < 1e-14);
  CHECK(qp.objective(x) == Approx(0.5 * x.dot(P * x) + qp.q.dot(x)));
}

TEST_CASE("SolveStatus strings and success", "[qp]") {
  CHECK(std::string(mpc::to_string(SolveStatus::solved)) == "solved");
  CHECK(std::string(mpc::to_string(SolveStatus::primal_infeasible)) == "primal_infeasible");
  CHECK(std::string(mpc::to_string(SolveStatus::non_convex)) == "non_convex");
  CHECK(mpc::is_success(SolveStatus::solved));
  CHECK(mpc::is_success(SolveStatus::solved_inaccurate));
  CHECK_FALSE(mpc::is_success(SolveStatus::max_iterations));
  CHECK_FALSE(mpc::is_success(SolveStatus::invalid_input));
}

TEST_CASE("AdmmSettings::validate names the field", "[qp][admm]") {
  CHECK(AdmmSettings{}.validate().empty());
  AdmmSettings s;
  s.rho = -1;
  REQUIRE(s.validate().size() == 1);
  CHECK(s.validate()[0] == "admm.rho: must be > 0, got -1");
  s.alpha = 2.0;
  s.max_iter = 0;
  s.check_interval = 0;
  s.adaptive_rho_tolerance = 1.0;
  CHECK(s.validate().size() == 5);
  try {
    (void)mpc::make_admm_solver(s);
    FAIL("make_admm_solver accepted bad settings");
  } catch (const mpc::InputError& e) {
    CHECK(e.where() == "admm.rho");
  }
}

TEST_CASE("ADMM solves a scalar QP with an active upper bound", "[qp][admm]") {
  // min ½x² − x s.t. x ≤ 0.5: x = 0.5, and x − 1 + y = 0 gives y = 0.5 (> 0 on the upper bound).
  const Qp qp =
      make_qp(Eigen::MatrixXd::Ones(1, 1), vec({-1}), Eigen::MatrixXd::Ones(1, 1), vec({-kInfinity}), vec({0.5}));
  const QpResult r = solve(qp, tight(1e-9));
  REQUIRE(r.status == SolveStatus::solved);
  CHECK(r.x[0] == Approx(0.5).margin(1e-7));
  CHECK(r.y[0] == Approx(0.5).margin(1e-7));
  CHECK(r.objective == Approx(0.125 - 0.5).margin(1e-7));

  // Mirror: min ½x² + x s.t. x ≥ −0.5: x = −0.5, y = −0.5 (< 0 on the lower bound).
  const Qp lower =
      make_qp(Eigen::MatrixXd::Ones(1, 1), vec({1}), Eigen::MatrixXd::Ones(1, 1), vec({-0.5}), vec({kInfinity}));
  const QpResult rl = solve(lower, tight(1e-9));
  REQUIRE(rl.status == SolveStatus::solved);
  CHECK(rl.x[0] == Approx(-0.5).margin(1e-7));
  CHECK(rl.y[0] == Approx(-0.5).margin(1e-7));
}

TEST_CASE("ADMM meets the KKT conditions on random convex QPs", "[qp][admm]") {
  const auto [n, m, seed] = GENERATE(
      table<int, int, unsigned>({{1, 1, 1u}, {5, 3, 2u}, {10, 20, 3u}, {30, 15, 4u}, {50, 80, 5u}, {60, 30, 6u}}));
  const double equality_fraction = GENERATE(0.0, 0.2);
  const int scaling_iterations = GENERATE(0, 10);
  CAPTURE(n, m, seed, equality_fraction, scaling_iterations);
  const Qp qp = mpc::test::random_qp(n, m, seed, 0.3, equality_fraction);
  REQUIRE_NOTHROW(qp.validate());
  AdmmSettings s = tight(1e-7);
  s.scaling_iterations = scaling_iterations;
  const QpResult r = solve(qp, s);
  REQUIRE(r.status == SolveStatus::solved);
  CHECK(r.primal_residual <= 1e-5);
  CHECK(r.dual_residual <= 1e-5);
  check_kkt(qp, r, 1e-5);
}

TEST_CASE("ADMM meets the KKT conditions with adaptive rho off", "[qp][admm]") {
  const Qp qp = mpc::test::random_qp(20, 30, 42, 0.3, 0.1);
  AdmmSettings s = tight(1e-7);
  s.adaptive_rho = false;
  s.rho = 1.0;
  auto solver = mpc::make_admm_solver(s);
  REQUIRE(solver->setup(qp) == SolveStatus::unsolved);
  const QpResult r = solver->solve();
  REQUIRE(r.status == SolveStatus::solved);
  CHECK(mpc::info_of<mpc::AdmmInfo>(*solver)->rho_updates == 0);
  check_kkt(qp, r, 1e-5);
}

TEST_CASE("ADMM with equilibration solves a badly scaled QP in the original units", "[qp][admm]") {
  // Rows of A scaled by 10^±3 and variables by 10^±2: the same QP in other units. With
  // equilibration the solution maps back exactly and meets the KKT conditions unscaled.
  const int n = 20, m = 30;
  const Qp base = mpc::test::random_qp(n, m, 17, 0.3, 0.1);
  Eigen::VectorXd rs(m), cs(n);
  for (int i = 0; i < m; ++i) rs[i] = std::pow(10.0, 3.0 * std::sin(1.7 * i));
  for (int j = 0; j < n; ++j) cs[j] = std::pow(10.0, 2.0 * std::cos(2.3 * j));
  // x = diag(cs) x': P' = C P C, q' = C q, A' = R A C, bounds R l, R u.
  Qp qp = base;
  qp.A = rs.asDiagonal() * base.A * cs.asDiagonal();
  const Eigen::MatrixXd Pu = Eigen::MatrixXd(base.P);
  Eigen::MatrixXd P = Pu + Pu.transpose();
  P.diagonal() = Pu.diagonal();
  const Eigen::MatrixXd P2 = cs.asDiagonal() * P * cs.asDiagonal();
  const Eigen::MatrixXd P2u = P2.triangularView<Eigen::Upper>();
  qp.P = sparse(P2u);
  qp.q = cs.asDiagonal() * base.q;
  for (int i = 0; i < m; ++i) {
    if (qp.l[i] > -kInfinity) qp.l[i] *= rs[i];
    if (qp.u[i] < kInfinity) qp.u[i] *= rs[i];
  }
  const QpResult ref = solve(base, tight(1e-9));
  REQUIRE(ref.status == SolveStatus::solved);
  const QpResult r = solve(qp, tight(1e-9));
  REQUIRE(r.status == SolveStatus::solved);
  CHECK(r.objective == Approx(ref.objective).epsilon(1e-6));
  CHECK((cs.asDiagonal() * r.x - ref.x).lpNorm<Eigen::Infinity>() < 1e-4);
  check_kkt(qp, r, 1e-4 * std::max(1.0, qp.q.lpNorm<Eigen::Infinity>()));
}

TEST_CASE("ADMM on equality-constrained QPs matches a dense KKT solve", "[qp][admm]") {
  const auto [n, m, seed] = GENERATE(table<int, int, unsigned>({{4, 2, 7u}, {12, 5, 8u}, {30, 12, 9u}}));
  CAPTURE(n, m, seed);
  const Qp qp = mpc::test::random_qp(n, m, seed, 0.5, 1.0);
  const Eigen::MatrixXd A = Eigen::MatrixXd(qp.A);
  REQUIRE(Eigen::FullPivLU<Eigen::MatrixXd>(A).rank() == m);  // y unique
  // [P Aᵀ; A 0] [x; y] = [−q; b]
  const Eigen::MatrixXd Pu = Eigen::MatrixXd(qp.P);
  Eigen::MatrixXd P = Pu + Pu.transpose();
  P.diagonal() = Pu.diagonal();
  Eigen::MatrixXd KKT = Eigen::MatrixXd::Zero(n + m, n + m);
  KKT.topLeftCorner(n, n) = P;
  KKT.topRightCorner(n, m) = A.transpose();
  KKT.bottomLeftCorner(m, n) = A;
  Eigen::VectorXd rhs(n + m);
  rhs << -qp.q, qp.l;
  const Eigen::VectorXd sol = KKT.fullPivLu().solve(rhs);

  const QpResult r = solve(qp, tight(1e-9));
  REQUIRE(r.status == SolveStatus::solved);
  CHECK((r.x - sol.head(n)).lpNorm<Eigen::Infinity>() < 1e-5);
  CHECK((r.y - sol.tail(m)).lpNorm<Eigen::Infinity>() < 1e-5);
}

TEST_CASE("ADMM detects primal infeasibility", "[qp][admm]") {
  // x ≥ 1 and x ≤ 0 as two rows; with and without Anderson acceleration (its progress test
  // hands an infeasible problem back to the plain iterates).
  const Qp qp = make_qp(Eigen::MatrixXd::Ones(1, 1), vec({0}), Eigen::MatrixXd::Ones(2, 1), vec({1, -kInfinity}),
                        vec({kInfinity, 0}));
  AdmmSettings s;
  s.anderson_memory = GENERATE(0, 10);
  const QpResult r = solve(qp, s);
  REQUIRE(r.status == SolveStatus::primal_infeasible);
  // Certificate: Aᵀ δy ≈ 0 and uᵀ max(δy, 0) + lᵀ min(δy, 0) < 0.
  const Eigen::VectorXd& dy = r.primal_infeasibility_certificate;
  REQUIRE(dy.size() == 2);
  CHECK(dy.lpNorm<Eigen::Infinity>() == Approx(1.0));
  CHECK(std::abs(dy[0] + dy[1]) < 1e-4);
  CHECK(dy[0] < 0.0);  // pushes on the lower bound 1
  CHECK(dy[1] > 0.0);  // and on the upper bound 0
  CHECK(r.x.size() == 1);
}

TEST_CASE("ADMM detects dual infeasibility", "[qp][admm]") {
  // min −x s.t. x ≥ 0 with P = 0: unbounded along x → +∞.
  Qp qp;
  qp.P = SparseMatrix(1, 1);
  qp.P.makeCompressed();
  qp.q = vec({-1});
  qp.A = sparse(Eigen::MatrixXd::Ones(1, 1));
  qp.l = vec({0});
  qp.u = vec({kInfinity});
  const QpResult r = solve(qp, AdmmSettings{});
  REQUIRE(r.status == SolveStatus::dual_infeasible);
  REQUIRE(r.dual_infeasibility_certificate.size() == 1);
  CHECK(r.dual_infeasibility_certificate[0] == Approx(1.0));
}

TEST_CASE("ADMM stops at max_iter with the last iterate", "[qp][admm]") {
  const Qp qp = mpc::test::random_qp(15, 10, 3);
  AdmmSettings s;
  s.max_iter = 5;
  s.eps_abs = s.eps_rel = 1e-12;
  const QpResult r = solve(qp, s);
  CHECK(r.status == SolveStatus::max_iterations);
  CHECK(r.iterations == 5);
  CHECK(r.x.size() == 15);
  CHECK(r.y.size() == 10);
  CHECK(std::isfinite(r.primal_residual));
  CHECK(std::isfinite(r.dual_residual));
  CHECK(r.x.allFinite());
}

TEST_CASE("ADMM stops at the time limit", "[qp][admm]") {
  const Qp qp = mpc::test::random_qp(40, 30, 4);
  AdmmSettings s = tight(1e-14);
  s.time_limit = 1e-9;  // shorter than any iteration
  const QpResult r = solve(qp, s);
  CHECK(r.status == SolveStatus::time_limit);
  CHECK(r.iterations >= 1);
  CHECK(r.x.size() == 40);
}

TEST_CASE("ADMM returns invalid_input for bad data", "[qp][admm]") {
  const Qp good = mpc::test::random_qp(6, 4, 5);
  auto setup_status = [](const Qp& qp) {
    auto solver = mpc::make_admm_solver();
    const SolveStatus st = solver->setup(qp);
    CHECK(solver->solve().status == st);  // solve reports the failed setup
    return st;
  };
  Qp crossed = good;
  crossed.l[2] = crossed.u[2] + 1.0;
  CHECK(setup_status(crossed) == SolveStatus::invalid_input);
  Qp nan_q = good;
  nan_q.q[0] = std::numeric_limits<double>::quiet_NaN();
  CHECK(setup_status(nan_q) == SolveStatus::invalid_input);
  Qp short_l = good;
  short_l.l = Eigen::VectorXd::Zero(3);
  CHECK(setup_status(short_l) == SolveStatus::invalid_input);
  Qp wrong_A = good;
  wrong_A.A = sparse(Eigen::MatrixXd::Ones(4, 7));
  CHECK(setup_status(wrong_A) == SolveStatus::invalid_input);
  Qp full_P = good;
  full_P.P = sparse(Eigen::MatrixXd::Identity(6, 6) + Eigen::MatrixXd::Ones(6, 6));
  CHECK(setup_status(full_P) == SolveStatus::invalid_input);

  // Bad updates after a good setup are reported by the next solve, good ones recover.
  auto solver = mpc::make_admm_solver();
  REQUIRE(solver->setup(good) == SolveStatus::unsolved);
  Eigen::VectorXd q = good.q;
  q[1] = std::numeric_limits<double>::infinity();
  solver->update_q(q);
  CHECK(solver->solve().status == SolveStatus::invalid_input);
  solver->update_q(good.q);
  CHECK(solver->solve().status == SolveStatus::solved);
  Eigen::VectorXd l = good.l;
  l[0] = good.u[0] + 1.0;
  solver->update_bounds(l, good.u);
  CHECK(solver->solve().status == SolveStatus::invalid_input);
  solver->update_bounds(good.l, good.u);
  CHECK(solver->solve().status == SolveStatus::solved);
  CHECK_THROWS_AS(solver->update_q(Eigen::VectorXd::Zero(5)), mpc::InputError);
  CHECK_THROWS_AS(solver->warm_start(Eigen::VectorXd::Zero(6), Eigen::VectorXd::Zero(5)), mpc::InputError);
}

TEST_CASE("ADMM reports a non-convex P", "[qp][admm]") {
  const Qp qp = make_qp(-Eigen::MatrixXd::Identity(2, 2), vec({1, 1}), Eigen::MatrixXd::Identity(2, 2), vec({-1, -1}),
                        vec({1, 1}));
  auto solver = mpc::make_admm_solver();
  CHECK(solver->setup(qp) == SolveStatus::non_convex);
  CHECK(solver->solve().status == SolveStatus::non_convex);

  // Indefinite, and hidden by a large ρ on equality rows: P + σI is checked on its own.
  Eigen::MatrixXd P(2, 2);
  P << 1.0, 0.0, 0.0, -0.5;
  const Qp eq = make_qp(P, vec({0, 0}), Eigen::MatrixXd::Identity(2, 2), vec({0, 0}), vec({0, 0}));
  CHECK(solver->setup(eq) == SolveStatus::non_convex);

  // A positive semidefinite P (with a zero column) is convex.
  Eigen::MatrixXd Psd = Eigen::MatrixXd::Zero(2, 2);
  Psd(0, 0) = 1.0;
  const Qp psd = make_qp(Psd, vec({0, 1}), Eigen::MatrixXd::Identity(2, 2), vec({-1, -1}), vec({1, 1}));
  CHECK(solver->setup(psd) == SolveStatus::unsolved);
  const QpResult& r = solver->solve();
  CHECK(r.status == SolveStatus::solved);
  CHECK(r.x[1] == Approx(-1.0).margin(1e-3));
}

TEST_CASE("ADMM warm start from a solution converges within one check", "[qp][admm]") {
  const Qp qp = mpc::test::random_qp(30, 20, 8, 0.3, 0.2);
  AdmmSettings s = tight(1e-6);
  auto solver = mpc::make_admm_solver(s);
  REQUIRE(solver->setup(qp) == SolveStatus::unsolved);
  const QpResult first = solver->solve();
  REQUIRE(first.status == SolveStatus::solved);
  CHECK(first.iterations > s.check_interval);

  // settings.warm_start: the next solve starts from the previous solution.
  const QpResult& again = solver->solve();
  CHECK(again.status == SolveStatus::solved);
  CHECK(again.iterations <= s.check_interval);

  // Explicit warm start on a solver that starts cold otherwise.
  s.warm_start = false;
  auto cold = mpc::make_admm_solver(s);
  REQUIRE(cold->setup(qp) == SolveStatus::unsolved);
  cold->warm_start(first.x, first.y);
  const QpResult& warm = cold->solve();
  CHECK(warm.status == SolveStatus::solved);
  CHECK(warm.iterations <= s.check_interval);
  CHECK((warm.x - first.x).lpNorm<Eigen::Infinity>() < 1e-4);
  // Without warm_start(), it starts from zero again.
  CHECK(cold->solve().iterations == first.iterations);
}

TEST_CASE("ADMM update_q and update_bounds match a fresh setup", "[qp][admm]") {
  const Qp qp = mpc::test::random_qp(25, 18, 12, 0.3, 0.0);
  Qp changed = mpc::test::random_qp(25, 18, 13, 0.3, 0.0);
  changed.P = qp.P;
  changed.A = qp.A;
  // Turn two rows into equalities (changes ρ_i and forces a refactorization).
  const Eigen::VectorXd mid = 0.5 * (qp.l.cwiseMax(-1.0) + qp.u.cwiseMin(1.0));
  changed.l = qp.l;
  changed.u = qp.u;
  changed.l[0] = changed.u[0] = mid[0];
  changed.l[5] = changed.u[5] = mid[5];
  const AdmmSettings s = tight(1e-8);
  auto solver = mpc::make_admm_solver(s);
  REQUIRE(solver->setup(qp) == SolveStatus::unsolved);
  REQUIRE(solver->solve().status == SolveStatus::solved);
  solver->update_q(changed.q);
  solver->update_bounds(changed.l, changed.u);
  const QpResult updated = solver->solve();
  const QpResult fresh = solve(changed, s);
  REQUIRE(updated.status == fresh.status);
  if (fresh.status == SolveStatus::solved) {
    check_kkt(changed, updated, 1e-5);
    CHECK((updated.x - fresh.x).lpNorm<Eigen::Infinity>() < 1e-4);
  }
}

TEST_CASE("ADMM update_matrices: same pattern refactors, another pattern is refused", "[qp][admm]") {
  const Qp qp = mpc::test::random_qp(20, 15, 21, 0.3, 0.1);
  Qp scaled = qp;
  scaled.P.coeffs() *= 2.5;
  scaled.A.coeffs() *= -0.7;
  scaled.l = -0.7 * qp.u;
  scaled.u = -0.7 * qp.l;
  for (int i = 0; i < qp.m(); ++i) {
    if (std::abs(scaled.l[i]) > 1e19) scaled.l[i] = -kInfinity;
    if (std::abs(scaled.u[i]) > 1e19) scaled.u[i] = kInfinity;
  }
  const AdmmSettings s = tight(1e-8);
  auto solver = mpc::make_admm_solver(s);
  REQUIRE(solver->setup(qp) == SolveStatus::unsolved);
  REQUIRE(solver->solve().status == SolveStatus::solved);
  REQUIRE(solver->update_matrices(scaled.P, scaled.A));
  solver->update_bounds(scaled.l, scaled.u);
  const QpResult& r = solver->solve();
  REQUIRE(r.status == SolveStatus::solved);
  check_kkt(scaled, r, 1e-5);

  SparseMatrix other = scaled.A;
  other.coeffRef(0, 0) += 1.0;  // may add an entry
  other.makeCompressed();
  if (other.nonZeros() != scaled.A.nonZeros()) CHECK_FALSE(solver->update_matrices(scaled.P, other));
  CHECK_FALSE(solver->update_matrices(SparseMatrix(20, 20), scaled.A));

  // New values that make P indefinite give non_convex until fixed.
  Qp indefinite = qp;
  indefinite.P.coeffs() *= -1.0;
  REQUIRE(solver->update_matrices(indefinite.P, qp.A));
  CHECK(solver->solve().status == SolveStatus::non_convex);
  REQUIRE(solver->update_matrices(qp.P, qp.A));
  solver->update_bounds(qp.l, qp.u);
  CHECK(solver->solve().status == SolveStatus::solved);
}

TEST_CASE("ADMM adaptive rho recovers from a poor initial rho", "[qp][admm]") {
  const Qp qp = mpc::test::random_qp(30, 40, 31, 0.3, 0.1);
  AdmmSettings s = tight(1e-7);
  s.rho = 1e4;
  auto solver = mpc::make_admm_solver(s);
  REQUIRE(solver->setup(qp) == SolveStatus::unsolved);
  const QpResult r = solver->solve();
  REQUIRE(r.status == SolveStatus::solved);
  CHECK(mpc::info_of<mpc::AdmmInfo>(*solver)->rho_updates >= 1);
  check_kkt(qp, r, 1e-5);
}

TEST_CASE("ADMM solves an MPC-shaped QP and re-solves it warm", "[qp][admm]") {
  const int N = 20;
  const Qp qp = mpc_qp(N, Eigen::Vector2d(1.0, 0.0));
  REQUIRE_NOTHROW(qp.validate());
  AdmmSettings s = tight(1e-6);
  auto solver = mpc::make_admm_solver(s);
  REQUIRE(solver->setup(qp) == SolveStatus::unsolved);
  const QpResult r = solver->solve();
  REQUIRE(r.status == SolveStatus::solved);
  check_kkt(qp, r, 1e-4);
  // The input saturates at −1 on the first step to brake towards the origin.
  const int u0 = (N + 1) * 2;
  CHECK(r.x[u0] == Approx(-1.0).margin(1e-4));

  // Next step: new initial state via the bounds of the q_0 rows.
  Eigen::VectorXd l = qp.l, u = qp.u;
  l[0] = u[0] = 0.99;
  l[1] = u[1] = -0.1;
  solver->update_bounds(l, u);
  const QpResult& r2 = solver->solve();
  REQUIRE(r2.status == SolveStatus::solved);
  CHECK(r2.iterations <= r.iterations);
}

namespace {

/// Largest KKT violation of (x, y) in the original units: primal infeasibility
/// max(l − A x, A x − u, 0), stationarity ‖P x + q + Aᵀ y‖∞ and complementarity
/// min(|y_i|, distance of A_i x to the bound y_i's sign points at).
double kkt_residual(const Qp& qp, const Eigen::VectorXd& x, const Eigen::VectorXd& y) {
  const Eigen::VectorXd Ax = qp.A * x;
  double r = (dense_P_times(qp, x) + qp.q + qp.A.transpose() * y).lpNorm<Eigen::Infinity>();
  for (int i = 0; i < qp.m(); ++i) {
    r = std::max({r, qp.l[i] - Ax[i], Ax[i] - qp.u[i]});
    if (y[i] > 0) r = std::max(r, qp.u[i] >= kInfinity ? y[i] : std::min(y[i], std::abs(qp.u[i] - Ax[i])));
    if (y[i] < 0) r = std::max(r, qp.l[i] <= -kInfinity ? -y[i] : std::min(-y[i], std::abs(Ax[i] - qp.l[i])));
  }
  return r;
}

}  // namespace

TEST_CASE("AdmmSettings::validate names the polishing fields", "[qp][admm]") {
  AdmmSettings s;
  s.polish_delta = 0.0;
  s.polish_refine_iter = -1;
  const auto problems = s.validate();
  REQUIRE(problems.size() == 2);
  CHECK(problems[0].rfind("admm.polish_delta: must be > 0", 0) == 0);
  CHECK(problems[1].rfind("admm.polish_refine_iter: must be >= 0", 0) == 0);
  // The settings table carries them, so sessions can switch them.
  mpc::SolverConfig c;
  mpc::set_solver_setting(c, "polish", 1.0);
  mpc::set_solver_setting(c, "polish_refine_iter", 5.0);
  mpc::set_solver_setting(c, "shift_warm_start", 0.0);
  CHECK(c.admm.polish);
  CHECK(c.admm.polish_refine_iter == 5);
  CHECK_FALSE(c.admm.shift_warm_start);
}

TEST_CASE("ADMM polishing reaches KKT residuals of 1e-9 where plain ADMM at 1e-3 does not", "[qp][admm]") {
  const auto [n, m, seed] =
      GENERATE(table<int, int, unsigned>({{10, 20, 3u}, {30, 15, 4u}, {50, 80, 5u}, {60, 30, 6u}, {40, 60, 7u}}));
  const double equality_fraction = GENERATE(0.0, 0.2);
  CAPTURE(n, m, seed, equality_fraction);
  const Qp qp = mpc::test::random_qp(n, m, seed, 0.3, equality_fraction);
  AdmmSettings s;
  s.eps_abs = s.eps_rel = 1e-3;
  s.early_polish = false;  // plain ADMM: no polishing of any kind
  auto plain = mpc::make_admm_solver(s);
  REQUIRE(plain->setup(qp) == SolveStatus::unsolved);
  const QpResult rough = plain->solve();
  REQUIRE(rough.status == SolveStatus::solved);
  CHECK_FALSE(mpc::info_of<mpc::AdmmInfo>(*plain)->polish_attempted);
  const double rough_kkt = kkt_residual(qp, rough.x, rough.y);
  CAPTURE(rough_kkt);
  CHECK(rough_kkt > 1e-9);

  s.polish = true;
  auto polishing = mpc::make_admm_solver(s);
  REQUIRE(polishing->setup(qp) == SolveStatus::unsolved);
  const QpResult& r = polishing->solve();
  REQUIRE(r.status == SolveStatus::solved);
  const mpc::AdmmInfo* info = mpc::info_of<mpc::AdmmInfo>(*polishing);
  REQUIRE(info != nullptr);
  CHECK(info->polish_attempted);
  REQUIRE(info->polished);
  CHECK(r.iterations == rough.iterations);  // same ADMM run, then the polishing step
  CHECK(kkt_residual(qp, r.x, r.y) <= 1e-9);
  CHECK(r.primal_residual <= 1e-9);
  CHECK(r.dual_residual <= 1e-9);
  CHECK(r.objective == Approx(qp.objective(r.x)));
}

TEST_CASE("ADMM polishing keeps the ADMM point when the guessed active set is wrong", "[qp][admm]") {
  // min ½(x − 0.5)² s.t. 0 ≤ x ≤ 1: the optimum x = 0.5 is interior. One iteration from a
  // warm start with a large positive y, "solved" at a loose tolerance, leaves y > δ: the upper
  // bound is guessed active, and the polished x = 1 has y = −0.5, the wrong sign for an upper
  // bound. The polished point must be refused and the ADMM iterate returned.
  const Qp qp = make_qp(Eigen::MatrixXd::Ones(1, 1), vec({-0.5}), Eigen::MatrixXd::Ones(1, 1), vec({0.0}), vec({1.0}));
  AdmmSettings s;
  s.polish = true;
  s.max_iter = 1;
  s.eps_abs = s.eps_rel = 10.0;
  s.scaling_iterations = 0;
  auto solver = mpc::make_admm_solver(s);
  REQUIRE(solver->setup(qp) == SolveStatus::unsolved);
  solver->warm_start(vec({0.9}), vec({5.0}));
  const QpResult& r = solver->solve();
  REQUIRE(r.status == SolveStatus::solved);
  REQUIRE(r.y[0] > s.polish_delta);
  const mpc::AdmmInfo* info = mpc::info_of<mpc::AdmmInfo>(*solver);
  CHECK(info->polish_attempted);
  CHECK_FALSE(info->polished);
  CHECK(std::abs(r.x[0] - 1.0) > 1e-3);
}

TEST_CASE("ADMM drops rows free on both sides and brings them back when bounded", "[qp][admm]") {
  Qp qp = mpc::test::random_qp(20, 25, 51, 0.3, 0.1);
  for (int i : {2, 7, 11}) {
    qp.l[i] = -kInfinity;
    qp.u[i] = kInfinity;
  }
  const AdmmSettings s = tight(1e-8);
  auto solver = mpc::make_admm_solver(s);
  REQUIRE(solver->setup(qp) == SolveStatus::unsolved);
  const QpResult r = solver->solve();
  REQUIRE(r.status == SolveStatus::solved);
  CHECK(mpc::info_of<mpc::AdmmInfo>(*solver)->kept_rows == qp.m() - 3);
  CHECK(r.y[2] == 0.0);
  CHECK(r.y[7] == 0.0);
  CHECK(r.y[11] == 0.0);
  check_kkt(qp, r, 1e-5);

  // Row 7 gets a bound that cuts the previous solution off: it must be honoured.
  Qp bounded = qp;
  const double a7x = (qp.A * r.x)[7];
  bounded.u[7] = a7x - 0.5;
  bounded.l[7] = -kInfinity;
  solver->update_bounds(bounded.l, bounded.u);
  const QpResult& r2 = solver->solve();
  REQUIRE(r2.status == SolveStatus::solved);
  CHECK(mpc::info_of<mpc::AdmmInfo>(*solver)->kept_rows == qp.m() - 2);
  check_kkt(bounded, r2, 1e-5);
  CHECK((bounded.A * r2.x)[7] <= bounded.u[7] + 1e-5);
}

TEST_CASE("ADMM reports solved_inaccurate at max_iter within 10x the tolerance", "[qp][admm]") {
  const Qp qp = mpc::test::random_qp(30, 20, 9, 0.3, 0.1);
  AdmmSettings s;
  s.eps_abs = s.eps_rel = 1e-3;
  s.check_interval = 1;
  // Plain ADMM: the same iterates whatever the tolerance (the acceleration's progress test and
  // the early polishing depend on it).
  s.anderson_memory = 0;
  s.early_polish = false;
  const QpResult loose = solve(qp, s);
  REQUIRE(loose.status == SolveStatus::solved);
  // The same iterates with a 5× tighter tolerance, stopped where the loose run stopped: within
  // 10× of the new tolerance, but not within it (the loose test was first met there).
  s.eps_abs = s.eps_rel = 2e-4;
  s.max_iter = loose.iterations;
  const QpResult r = solve(qp, s);
  CHECK(r.iterations == loose.iterations);
  CHECK(r.status == SolveStatus::solved_inaccurate);
  CHECK(mpc::is_success(r.status));
  // Far from the tolerance the limit is reported as such.
  s.eps_abs = s.eps_rel = 1e-12;
  CHECK(solve(qp, s).status == SolveStatus::max_iterations);
}

TEST_CASE("ADMM shifted warm start needs no more iterations on a closed-loop sequence", "[qp][admm]") {
  // The QPs of the exact Tumbller sine loop (1000 steps), replayed warm through the solver made with
  // the stage layout (shifted start where it starts closer) and without the shift; same
  // tolerance, iterations counted at every iteration (check_interval 1).
  mpc::Session session = mpc::test::tumbller_sine_session();
  session.controller.solver.name = "active-set";  // the loop of exact solves
  const mpc::QpSequence seq = mpc::record_qp_sequence(session, 0);
  const mpc::Scenario sc = mpc::build_scenario(session);
  AdmmSettings s = session.controller.solver.admm;
  s.check_interval = 1;
  auto replay = [&](bool shift, std::vector<double>& objectives) {
    s.shift_warm_start = shift;
    auto solver = mpc::make_admm_solver(sc.problem, s);
    REQUIRE(solver->setup(seq.first) == SolveStatus::unsolved);
    long total = 0;
    int shifted = 0;
    for (int k = 0; k < seq.steps(); ++k) {
      solver->update_q(seq.q.col(k));
      solver->update_bounds(seq.l.col(k), seq.u.col(k));
      const QpResult& r = solver->solve();
      REQUIRE(r.status == SolveStatus::solved);
      total += r.iterations;
      shifted += mpc::info_of<mpc::AdmmInfo>(*solver)->shifted_start ? 1 : 0;
      objectives.push_back(r.objective);
    }
    if (shift) {
      CHECK(shifted > seq.steps() / 10);  // chosen on a good part of the steps
    } else {
      CHECK(shifted == 0);
    }
    return total;
  };
  std::vector<double> f_shift, f_plain;
  const long with_shift = replay(true, f_shift);
  const long without = replay(false, f_plain);
  CAPTURE(with_shift, without);
  // Measured 1152 against 1167: polishing on the cached factorization ends most warm solves at
  // their first check whichever start they take (before it, the shift saved over 10 %).
  CHECK(with_shift <= without);
  // The same QPs solved: objectives agree to the solver's accuracy.
  for (std::size_t k = 0; k < f_shift.size(); ++k) {
    CHECK(std::abs(f_shift[k] - f_plain[k]) <= 1e-2 * std::max(1.0, std::abs(f_plain[k])));
  }

  // Without the layout (plain make_admm_solver) nothing is shifted.
  auto no_layout = mpc::make_admm_solver(s);
  REQUIRE(no_layout->setup(seq.first) == SolveStatus::unsolved);
  no_layout->solve();
  no_layout->update_q(seq.q.col(1));
  no_layout->solve();
  CHECK_FALSE(mpc::info_of<mpc::AdmmInfo>(*no_layout)->shifted_start);
}

TEST_CASE("AdmmSettings::validate names the acceleration and early polishing fields", "[qp][admm]") {
  AdmmSettings s;
  s.anderson_memory = -1;
  s.early_polish_factor = 0.5;
  s.early_polish_max = -2;
  const auto problems = s.validate();
  REQUIRE(problems.size() == 3);
  CHECK(problems[0] == "admm.anderson_memory: must be >= 0 (0 = off), got -1");
  CHECK(problems[1] == "admm.early_polish_factor: must be >= 1, got 0.5");
  CHECK(problems[2] == "admm.early_polish_max: must be >= 0, got -2");
}

namespace {

/// The random MPC class (nx 10, nu 5, N 10, seed 1): `steps` closed-loop QPs, their exact
/// objectives (active-set solver, every step on its own), and an ADMM replay warm through the
/// solver with the stage layout at eps 1e-4.
struct RandomReplay {
  long iterations = 0;
  int polished = 0;
  int first_check = 0;          ///< steps ended by polishing at the first check (one iteration)
  std::vector<double> rel_err;  ///< |f − f*| / max(1, |f*|) per step
};

RandomReplay replay_random_mpc(const AdmmSettings& s, int steps) {
  const mpc::MpcProblem p = mpc::random_mpc_problem(10, 5, 10, 1);
  const mpc::QpSequence seq = mpc::random_mpc_sequence(p, steps, 1);
  mpc::ActiveSetSettings exact;
  exact.hot_start = false;
  auto reference = mpc::make_active_set_solver(p, exact);
  REQUIRE(reference->setup(seq.first) == SolveStatus::unsolved);
  auto solver = mpc::make_admm_solver(p, s);
  REQUIRE(solver->setup(seq.first) == SolveStatus::unsolved);
  RandomReplay out;
  for (int k = 0; k < seq.steps(); ++k) {
    reference->update_q(seq.q.col(k));
    reference->update_bounds(seq.l.col(k), seq.u.col(k));
    const QpResult& ref = reference->solve();
    REQUIRE(ref.status == SolveStatus::solved);
    solver->update_q(seq.q.col(k));
    solver->update_bounds(seq.l.col(k), seq.u.col(k));
    const QpResult& r = solver->solve();
    CAPTURE(k);
    REQUIRE(r.status == SolveStatus::solved);
    Qp qp = seq.first;
    qp.q = seq.q.col(k);
    qp.l = seq.l.col(k);
    qp.u = seq.u.col(k);
    const mpc::AdmmInfo* info = mpc::info_of<mpc::AdmmInfo>(*solver);
    // Every answer meets the KKT conditions to the tolerance's scale; a polished one exactly.
    check_kkt(qp, r, info->polished ? 1e-7 : 5e-3);
    out.iterations += r.iterations;
    out.polished += info->polished ? 1 : 0;
    out.first_check += info->polished && r.iterations == 1 ? 1 : 0;
    out.rel_err.push_back(std::abs(r.objective - ref.objective) / std::max(1.0, std::abs(ref.objective)));
    if (info->polished) CHECK(out.rel_err.back() <= 1e-8);
  }
  return out;
}

double median_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

TEST_CASE("ADMM with Anderson acceleration needs fewer iterations to a tight tolerance", "[qp][admm]") {
  // Random convex QPs to 1e-8 without polishing and with ρ fixed (ADMM's slow linear rate): the
  // accelerated solves reach the same optimum (KKT conditions) in far fewer iterations than
  // plain ADMM (2480 against 425 over the six, when written), on most of the instances.
  int fewer = 0, total = 0;
  long it_plain = 0, it_aa = 0;
  for (unsigned seed = 1; seed <= 6; ++seed) {
    const Qp qp = mpc::test::random_qp(40, 30, seed, 0.3, 0.1);
    AdmmSettings s = tight(1e-8);
    s.early_polish = false;
    s.adaptive_rho = false;
    s.anderson_memory = 0;
    const QpResult plain = solve(qp, s);
    s.anderson_memory = 10;
    const QpResult aa = solve(qp, s);
    REQUIRE(plain.status == SolveStatus::solved);
    REQUIRE(aa.status == SolveStatus::solved);
    check_kkt(qp, aa, 1e-6);
    CHECK(aa.objective == Approx(plain.objective).epsilon(1e-6).margin(1e-6));
    ++total;
    if (aa.iterations < plain.iterations) ++fewer;
    it_plain += plain.iterations;
    it_aa += aa.iterations;
  }
  CAPTURE(it_plain, it_aa, fewer, total);
  CHECK(it_aa < 0.7 * it_plain);
  CHECK(fewer >= total - 1);
}

TEST_CASE("ADMM warm polishing ends most random-class steps at the first check, exactly", "[qp][admm]") {
  // The boxes bind and move every step: from the first check's guess the active-set
  // corrections reach the exact solution on most steps (19 of 20 when written; replay_random_mpc
  // checks each polished objective to 1e-8 against the active-set solver); without the warm
  // attempt the run goes on to the later checks.
  AdmmSettings on;
  on.eps_abs = on.eps_rel = 1e-4;
  AdmmSettings off = on;
  off.warm_polish = false;
  const int steps = 20;
  const RandomReplay a = replay_random_mpc(on, steps);
  const RandomReplay b = replay_random_mpc(off, steps);
  CAPTURE(a.first_check, b.first_check, a.iterations, b.iterations);
  CHECK(a.first_check >= 3 * steps / 4);
  CHECK(b.first_check <= 2);
  CHECK(a.iterations < b.iterations / 2);
}

TEST_CASE("ADMM on the random MPC class: early polishing cuts the iterations and gives exact objectives",
          "[qp][admm]") {
  AdmmSettings fast;  // the defaults: early polishing, ρ tolerance 2
  fast.eps_abs = fast.eps_rel = 1e-4;
  AdmmSettings plain = fast;  // the OSQP algorithm as it is
  plain.early_polish = false;
  plain.adaptive_rho_tolerance = 5.0;
  const int steps = 20;
  const RandomReplay a = replay_random_mpc(fast, steps);
  const RandomReplay b = replay_random_mpc(plain, steps);
  CAPTURE(a.iterations, b.iterations, a.polished, median_of(a.rel_err), median_of(b.rel_err));
  CHECK(a.iterations < 0.8 * b.iterations);
  CHECK(a.polished >= steps / 2);
  CHECK(median_of(a.rel_err) <= 1e-6);
  CHECK(median_of(a.rel_err) <= median_of(b.rel_err));
}
