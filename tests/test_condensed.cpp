// Condensed MPC QP (states eliminated) against the sparse QP it comes from, and the constraint
// form conversions of the paper's eq. 24–26.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "mpc/common/error.hpp"
#include "mpc/qp/condensed.hpp"
#include "mpc/qp/qp_builder.hpp"
#include "mpc/solvers/active_set.hpp"
#include "mpc/solvers/admm.hpp"
#include "test_helpers.hpp"

// GCC 12 reports false -Wrestrict positives inside std::string's inlined copies at -O2/-O3
// (GCC bug 105329, fixed in GCC 13): here the models' "x" + std::to_string(i) names.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ < 13
#pragma GCC diagnostic ignored "-Wrestrict"
#endif

namespace {

using mpc::CondensedQp;
using mpc::kInfinity;
using mpc::MpcProblem;
using mpc::QpBuilder;

const double kInf = std::numeric_limits<double>::infinity();

/// Random MPC problem: A near identity, dense PSD weights, input boxes, and (when bounded) bounds
/// on the first two states; others infinite.
MpcProblem random_problem(int nx, int nu, int N, unsigned seed, bool bounded) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  auto randn = [&](int r, int c) {
    Eigen::MatrixXd M(r, c);
    for (int i = 0; i < r; ++i)
      for (int j = 0; j < c; ++j) M(i, j) = normal(rng);
    return M;
  };
  MpcProblem p;
  p.model.A = Eigen::MatrixXd::Identity(nx, nx) + 0.1 * randn(nx, nx);
  p.model.B = 0.3 * randn(nx, nu);
  p.model.c = 0.05 * randn(nx, 1);
  p.model.dt = 0.1;
  for (int i = 0; i < nx; ++i) p.model.state_names.push_back("x" + std::to_string(i));
  for (int i = 0; i < nu; ++i) p.model.input_names.push_back("u" + std::to_string(i));
  p.horizon = N;
  const Eigen::MatrixXd M = randn(nx, nx);
  p.Q = 0.2 * M * M.transpose() + Eigen::MatrixXd::Identity(nx, nx);
  p.QN = 3.0 * p.Q;
  const Eigen::MatrixXd S = randn(nu, nu);
  p.R = 0.1 * S * S.transpose() + 0.1 * Eigen::MatrixXd::Identity(nu, nu);
  p.x_min = Eigen::VectorXd::Constant(nx, -kInf);
  p.x_max = Eigen::VectorXd::Constant(nx, kInf);
  p.u_min = Eigen::VectorXd::Constant(nu, bounded ? -0.6 : -kInf);
  p.u_max = Eigen::VectorXd::Constant(nu, bounded ? 0.6 : kInf);
  if (bounded) {
    p.x_min.head(std::min(2, nx)).setConstant(-1.5);
    p.x_max.head(std::min(2, nx)).setConstant(1.5);
    p.x_max(0) = 1.0;
  }
  return p;
}

struct Step {
  Eigen::VectorXd x0;
  Eigen::MatrixXd x_ref, u_ref;
};

Step random_step(const MpcProblem& p, unsigned seed, double ref_scale) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Step s;
  s.x0.resize(p.nx());
  for (int i = 0; i < p.nx(); ++i) s.x0(i) = 0.3 * normal(rng);
  s.x_ref.resize(p.nx(), p.horizon + 1);
  for (int j = 0; j <= p.horizon; ++j)
    for (int i = 0; i < p.nx(); ++i) s.x_ref(i, j) = ref_scale * normal(rng);
  s.u_ref.resize(p.nu(), p.horizon);
  for (int j = 0; j < p.horizon; ++j)
    for (int i = 0; i < p.nu(); ++i) s.u_ref(i, j) = 0.1 * normal(rng);
  return s;
}

/// Minimizer of the sparse QP with the equality rows only: [P Eᵀ; E 0] [x; ν] = [−q; e].
Eigen::VectorXd sparse_equality_minimizer(const mpc::Qp& qp, int n_eq) {
  const int n = qp.n();
  const Eigen::MatrixXd Pu = Eigen::MatrixXd(qp.P);
  const Eigen::MatrixXd P = Pu.selfadjointView<Eigen::Upper>();
  const Eigen::MatrixXd E = Eigen::MatrixXd(qp.A).topRows(n_eq);
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + n_eq, n + n_eq);
  K.topLeftCorner(n, n) = P;
  K.topRightCorner(n, n_eq) = E.transpose();
  K.bottomLeftCorner(n_eq, n) = E;
  Eigen::VectorXd rhs(n + n_eq);
  rhs.head(n) = -qp.q;
  rhs.tail(n_eq) = qp.l.head(n_eq);
  const Eigen::VectorXd sol = K.fullPivLu().solve(rhs);
  return sol.head(n);
}

double rel_diff(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return (a - b).lpNorm<Eigen::Infinity>() / std::max(1.0, b.lpNorm<Eigen::Infinity>());
}

}  // namespace

TEST_CASE("Condensed QP has the sparse QP's minimizer (no bounds, dense KKT solves)", "[condensed]") {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const int nx = 2 + static_cast<int>(seed % 3), nu = 1 + static_cast<int>(seed % 2),
              N = 3 + 2 * static_cast<int>(seed);
    const MpcProblem p = random_problem(nx, nu, N, seed, false);
    const Step s = random_step(p, 100 + seed, 1.0);
    QpBuilder builder(p);
    builder.update(s.x0, s.x_ref, s.u_ref);
    CondensedQp cqp(p);
    CHECK(cqp.num_variables() == N * nu);
    CHECK(cqp.num_general() == 0);
    REQUIRE(cqp.update_from_sparse(builder.q(), builder.l(), builder.u()));

    const Eigen::VectorXd U = cqp.H().llt().solve(-cqp.g());
    Eigen::VectorXd x_condensed(builder.layout().n());
    cqp.expand(U, x_condensed);
    const Eigen::VectorXd x_sparse = sparse_equality_minimizer(builder.qp(), (N + 1) * nx);
    CAPTURE(seed);
    CHECK(rel_diff(x_condensed, x_sparse) < 1e-9);

    // The direct update gives the same g and bounds.
    CondensedQp direct(p);
    direct.update(s.x0, s.x_ref, s.u_ref);
    CHECK(rel_diff(direct.g(), cqp.g()) < 1e-12);
    CHECK((direct.x0() - cqp.x0()).lpNorm<Eigen::Infinity>() == 0.0);
  }
}

TEST_CASE("Condensed objective and rows equal the sparse ones along the dynamics", "[condensed]") {
  const MpcProblem p = random_problem(4, 2, 8, 7, true);
  const Step s = random_step(p, 8, 1.0);
  QpBuilder builder(p);
  builder.update(s.x0, s.x_ref, s.u_ref);
  CondensedQp cqp(p);
  REQUIRE(cqp.update_from_sparse(builder.q(), builder.l(), builder.u()));
  REQUIRE(cqp.num_general() == 2 * 8);  // two bounded states on q_1..q_8
  const mpc::SparseLayout& L = builder.layout();
  std::mt19937 rng(9);
  std::normal_distribution<double> normal(0.0, 1.0);
  double offset = 0.0;
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::VectorXd U(cqp.num_variables());
    for (int j = 0; j < U.size(); ++j) U(j) = normal(rng);
    Eigen::VectorXd x(L.n());
    cqp.expand(U, x);
    // Dynamics rows hold exactly.
    const Eigen::VectorXd Ax = builder.qp().A * x;
    CHECK((Ax.head((L.N + 1) * L.nx) - builder.l().head((L.N + 1) * L.nx)).lpNorm<Eigen::Infinity>() < 1e-12);
    // Objective differs by a constant (the terms in x̂ and the reference alone).
    const double diff = builder.qp().objective(x) - (0.5 * U.dot(cqp.H() * U) + cqp.g().dot(U));
    if (trial == 0) offset = diff;
    CHECK(diff == Approx(offset).epsilon(1e-10).margin(1e-10));
    // G U − lbA = q_k,i − x_min,i and ubA − G U = x_max,i − q_k,i on the general rows.
    const Eigen::VectorXd GU = cqp.G() * U;
    for (int r = 0; r < cqp.num_general(); ++r) {
      const int row = cqp.general_rows()[static_cast<std::size_t>(r)];
      CHECK(cqp.general_row_of(row) == r);
      CHECK(GU(r) - cqp.lbA()(r) == Approx(Ax(row) - builder.l()(row)).margin(1e-10));
      CHECK(cqp.ubA()(r) - GU(r) == Approx(builder.u()(row) - Ax(row)).margin(1e-10));
    }
  }
  // Input boxes map one to one.
  CHECK(cqp.lbU().minCoeff() == -0.6);
  CHECK(cqp.ubU().maxCoeff() == 0.6);
  CHECK(cqp.general_row_of(L.state_bound_row(1) + 3) == -1);  // unbounded state
}

TEST_CASE("Condensed QP follows changed dynamics offsets and refuses what it cannot represent", "[condensed]") {
  const MpcProblem p = random_problem(3, 1, 6, 11, false);
  const Step s = random_step(p, 12, 1.0);
  QpBuilder builder(p);
  builder.update(s.x0, s.x_ref, s.u_ref);
  CondensedQp cqp(p);
  Eigen::VectorXd l = builder.l(), u = builder.u();
  const int nx = 3, N = 6;
  // Time-varying offsets e_k on the dynamics rows.
  for (int i = nx; i < (N + 1) * nx; ++i) l(i) = u(i) = 0.01 * i;
  REQUIRE(cqp.update_from_sparse(builder.q(), l, u));
  mpc::Qp qp = builder.qp();
  qp.l = l;
  qp.u = u;
  const Eigen::VectorXd U = cqp.H().llt().solve(-cqp.g());
  Eigen::VectorXd x(builder.layout().n());
  cqp.expand(U, x);
  CHECK(rel_diff(x, sparse_equality_minimizer(qp, (N + 1) * nx)) < 1e-9);

  Eigen::VectorXd bad_l = l;
  bad_l(nx + 1) += 1.0;  // dynamics row no longer an equality
  CHECK_FALSE(cqp.update_bounds_from_sparse(bad_l, u));
  bad_l = l;
  bad_l(builder.layout().state_bound_row(2)) = -1.0;  // finite bound on a state without a row
  CHECK_FALSE(cqp.update_bounds_from_sparse(bad_l, u));
  bad_l = l;
  bad_l(builder.layout().input_bound_row(0)) = 2.0;  // l > u
  Eigen::VectorXd bad_u = u;
  bad_u(builder.layout().input_bound_row(0)) = 1.0;
  CHECK_FALSE(cqp.update_bounds_from_sparse(bad_l, bad_u));
  CHECK_FALSE(cqp.update_bounds_from_sparse(l.head(5), u.head(5)));
  Eigen::VectorXd bad_q = builder.q();
  bad_q(0) = std::nan("");
  CHECK_FALSE(cqp.update_linear(bad_q));
  CHECK(cqp.update_bounds_from_sparse(l, u));
}

TEST_CASE("Condensed QP with bounds: active-set solution equals ADMM's on the sparse QP", "[condensed]") {
  for (unsigned seed = 20; seed < 24; ++seed) {
    const MpcProblem p = random_problem(4, 2, 10, seed, true);
    const Step s = random_step(p, seed + 50, 3.0);
    QpBuilder builder(p);
    builder.update(s.x0, s.x_ref, s.u_ref);
    mpc::AdmmSettings as;
    as.eps_abs = as.eps_rel = 1e-9;
    as.max_iter = 200000;
    auto admm = mpc::make_admm_solver(as);
    REQUIRE(admm->setup(builder.qp()) == mpc::SolveStatus::unsolved);
    const mpc::QpResult& ra = admm->solve();
    auto active = mpc::make_active_set_solver(p);
    REQUIRE(active->setup(builder.qp()) == mpc::SolveStatus::unsolved);
    const mpc::QpResult& rs = active->solve();
    CAPTURE(seed, rs.iterations);
    REQUIRE(ra.status == mpc::SolveStatus::solved);
    REQUIRE(rs.status == mpc::SolveStatus::solved);
    CHECK(rs.iterations > 0);  // some constraint is active
    CHECK(rel_diff(rs.x, ra.x) < 1e-6);
  }
}

// --- Constraint forms ----------------------------------------------------------------------

namespace {

bool satisfies(const mpc::SparseMatrix& A, const Eigen::VectorXd& l, const Eigen::VectorXd& u,
               const Eigen::VectorXd& x) {
  const Eigen::VectorXd Ax = A * x;
  for (int i = 0; i < Ax.size(); ++i) {
    if (l(i) > -kInfinity && Ax(i) < l(i)) return false;
    if (u(i) < kInfinity && Ax(i) > u(i)) return false;
  }
  return true;
}

/// A QP with general rows, identity rows, a scaled and a negative singleton row, an equality
/// singleton, a free row and two rows on one variable.
mpc::Qp conversion_qp() {
  mpc::Qp qp = mpc::test::random_qp(6, 5, 3, 0.6, 0.0);
  Eigen::MatrixXd A = Eigen::MatrixXd(qp.A);
  Eigen::VectorXd l = qp.l, u = qp.u;
  const int m0 = static_cast<int>(A.rows());
  A.conservativeResize(m0 + 6, Eigen::NoChange);
  l.conservativeResize(m0 + 6);
  u.conservativeResize(m0 + 6);
  A.bottomRows(6).setZero();
  A(m0 + 0, 0) = 1.0;
  l(m0 + 0) = -1.0;
  u(m0 + 0) = 1.0;  // identity row
  A(m0 + 1, 1) = 2.0;
  l(m0 + 1) = -kInfinity;
  u(m0 + 1) = 1.0;  // 2 x_1 ≤ 1
  A(m0 + 2, 2) = -0.5;
  l(m0 + 2) = -0.25;
  u(m0 + 2) = kInfinity;  // −x_2/2 ≥ −1/4: x_2 ≤ 1/2
  A(m0 + 3, 3) = 1.0;
  l(m0 + 3) = 0.2;
  u(m0 + 3) = 0.2;  // x_3 = 0.2
  A(m0 + 4, 0) = 1.0;
  l(m0 + 4) = -0.5;
  u(m0 + 4) = 2.0;  // second row on x_0
  A(m0 + 5, 4) = 1.0;
  A(m0 + 5, 5) = 1.0;
  l(m0 + 5) = -kInfinity;
  u(m0 + 5) = kInfinity;  // free
  qp.A = A.sparseView();
  qp.A.makeCompressed();
  qp.l = l;
  qp.u = u;
  return qp;
}

}  // namespace

TEST_CASE("Bounds-plus-general form (qpOASES) keeps the feasible set", "[condensed][forms]") {
  const mpc::Qp qp = conversion_qp();
  const mpc::BoundsPlusGeneral f = mpc::to_bounds_plus_general(qp.A, qp.l, qp.u);
  const int m0 = qp.m() - 6;
  // The random rows with more than one nonzero stay general; the free row is dropped.
  int general_expected = 0;
  const Eigen::MatrixXd A = Eigen::MatrixXd(qp.A);
  for (int i = 0; i < m0; ++i) general_expected += (A.row(i).array() != 0.0).count() > 1 ? 1 : 0;
  CHECK(static_cast<int>(f.general_rows.size()) == general_expected);
  CHECK(f.A.rows() == general_expected);
  CHECK(f.lb.size() == qp.n());
  CHECK(f.ub(1) <= 0.5);
  CHECK(f.ub(2) <= 0.5);
  CHECK(f.lb(3) == 0.2);
  CHECK(f.ub(3) == 0.2);
  CHECK(f.lb(0) >= -0.5);
  CHECK(f.ub(0) <= 1.0);

  std::mt19937 rng(5);
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::VectorXd Id_lo = f.lb, Id_hi = f.ub;
  mpc::SparseMatrix I(qp.n(), qp.n());
  I.setIdentity();
  int feasible = 0, infeasible = 0;
  for (int t = 0; t < 4000; ++t) {
    Eigen::VectorXd x(qp.n());
    for (int j = 0; j < qp.n(); ++j) x(j) = 0.7 * normal(rng);
    if (t % 2 == 0) x(3) = 0.2;  // make the equality reachable
    const bool orig = satisfies(qp.A, qp.l, qp.u, x);
    const bool conv = satisfies(I, Id_lo, Id_hi, x) && satisfies(f.A, f.lbA, f.ubA, x);
    CAPTURE(t);
    REQUIRE(orig == conv);
    (orig ? feasible : infeasible)++;
  }
  CHECK(feasible > 10);
  CHECK(infeasible > 10);
}

TEST_CASE("One-sided form (quadprog) keeps the feasible set", "[condensed][forms]") {
  const mpc::Qp qp = conversion_qp();
  const mpc::OneSided f = mpc::to_one_sided(qp.A, qp.l, qp.u);
  int finite_sides = 0;
  for (int i = 0; i < qp.m(); ++i) finite_sides += (qp.l(i) > -kInfinity) + (qp.u(i) < kInfinity);
  CHECK(f.C.rows() == finite_sides);
  CHECK(f.d.size() == finite_sides);
  CHECK(static_cast<int>(f.sign.size()) == finite_sides);
  for (std::size_t r = 0; r + 1 < f.sign.size(); ++r) CHECK(f.sign[r] <= f.sign[r + 1]);  // [−A_lo; A_hi]

  std::mt19937 rng(6);
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::VectorXd no_lower = Eigen::VectorXd::Constant(f.d.size(), -kInfinity);
  int feasible = 0, infeasible = 0;
  for (int t = 0; t < 4000; ++t) {
    Eigen::VectorXd x(qp.n());
    for (int j = 0; j < qp.n(); ++j) x(j) = 0.7 * normal(rng);
    if (t % 2 == 0) x(3) = 0.2;
    const bool orig = satisfies(qp.A, qp.l, qp.u, x);
    const bool conv = satisfies(f.C, no_lower, f.d, x);
    REQUIRE(orig == conv);
    (orig ? feasible : infeasible)++;
  }
  CHECK(feasible > 10);
  CHECK(infeasible > 10);
}

TEST_CASE("Constraint forms of the MPC QP: sizes", "[condensed][forms]") {
  const MpcProblem p = random_problem(4, 2, 5, 3, true);
  QpBuilder builder(p);
  const mpc::Qp& qp = builder.qp();
  const mpc::BoundsPlusGeneral f = mpc::to_bounds_plus_general(qp.A, qp.l, qp.u);
  // Dynamics rows are general; q_0 = x̂, state and input bounds become simple bounds.
  CHECK(f.A.rows() == 5 * 4);
  CHECK(f.lb.head(4) == qp.l.head(4));
  CHECK(f.ub.head(4) == qp.u.head(4));
  int bounded = 0;
  for (int j = 0; j < qp.n(); ++j) bounded += (f.lb(j) > -kInfinity || f.ub(j) < kInfinity) ? 1 : 0;
  CHECK(bounded == 4 + 5 * 2 + 5 * 2);
  const mpc::OneSided o = mpc::to_one_sided(qp.A, qp.l, qp.u);
  // Equalities give two rows each, bounded states two per step, inputs two per step.
  CHECK(o.C.rows() == 2 * (6 * 4) + 2 * (5 * 2) + 2 * (5 * 2));
  CHECK_THROWS_AS(mpc::to_one_sided(qp.A, qp.l.head(3), qp.u), mpc::InputError);
  CHECK_THROWS_AS(mpc::to_bounds_plus_general(qp.A, qp.l, qp.u.head(3)), mpc::InputError);
}
