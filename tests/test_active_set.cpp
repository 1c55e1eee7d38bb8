// Dual active-set solver on the condensed MPC QP: KKT conditions (condensed and sparse),
// agreement with ADMM, hot start, a closed loop, statuses and settings.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "mpc/common/error.hpp"
#include "mpc/control/controller.hpp"
#include "mpc/qp/condensed.hpp"
#include "mpc/qp/qp_builder.hpp"
#include "mpc/session/build_scenario.hpp"
#include "mpc/solvers/active_set.hpp"
#include "mpc/solvers/admm.hpp"
#include "session_fixtures.hpp"

// GCC 12 reports false -Wrestrict positives inside std::string's inlined copies at -O2/-O3
// (GCC bug 105329, fixed in GCC 13): here the models' "x" + std::to_string(i) names.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ < 13
#pragma GCC diagnostic ignored "-Wrestrict"
#endif

namespace {

using mpc::MpcProblem;
using mpc::QpBuilder;
using mpc::QpResult;
using mpc::SolveStatus;

const double kInf = std::numeric_limits<double>::infinity();

/// Random MPC problem: A near identity, dense PSD weights, input boxes ±u_box, bounds on the
/// first two states.
MpcProblem random_problem(int nx, int nu, int N, unsigned seed, double u_box = 0.6) {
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
  p.x_min.head(2).setConstant(-1.5);
  p.x_max.head(2).setConstant(1.5);
  p.x_max(0) = 1.0;
  p.u_min = Eigen::VectorXd::Constant(nu, -u_box);
  p.u_max = Eigen::VectorXd::Constant(nu, u_box);
  return p;
}

void random_step(QpBuilder& b, unsigned seed, double ref_scale) {
  const MpcProblem& p = b.problem();
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::VectorXd x0(p.nx());
  for (int i = 0; i < p.nx(); ++i) x0(i) = 0.3 * normal(rng);
  Eigen::MatrixXd xr(p.nx(), p.horizon + 1), ur(p.nu(), p.horizon);
  for (int j = 0; j <= p.horizon; ++j)
    for (int i = 0; i < p.nx(); ++i) xr(i, j) = ref_scale * normal(rng);
  for (int j = 0; j < p.horizon; ++j)
    for (int i = 0; i < p.nu(); ++i) ur(i, j) = 0.1 * normal(rng);
  b.update(x0, xr, ur);
}

/// Sparse KKT: P x + q + Aᵀ y = 0, l ≤ A x ≤ u, y_i > 0 only at u_i, y_i < 0 only at l_i.
/// Returns the number of active bound rows.
int check_sparse_kkt(const mpc::Qp& qp, const QpResult& r, double tol) {
  REQUIRE(r.x.size() == qp.n());
  REQUIRE(r.y.size() == qp.m());
  Eigen::VectorXd Px(qp.n());
  mpc::symmetric_upper_multiply(qp.P, r.x, Px);
  const Eigen::VectorXd grad = Px + qp.q;
  const Eigen::VectorXd Aty = qp.A.transpose() * r.y;
  const double scale = std::max({1.0, grad.lpNorm<Eigen::Infinity>(), Aty.lpNorm<Eigen::Infinity>()});
  CHECK((grad + Aty).lpNorm<Eigen::Infinity>() <= tol * scale);
  const Eigen::VectorXd Ax = qp.A * r.x;
  int active = 0;
  for (int i = 0; i < qp.m(); ++i) {
    CAPTURE(i, Ax(i), qp.l(i), qp.u(i), r.y(i));
    CHECK(Ax(i) >= qp.l(i) - tol * std::max(1.0, std::abs(qp.l(i))));
    CHECK(Ax(i) <= qp.u(i) + tol * std::max(1.0, std::abs(qp.u(i))));
    if (qp.l(i) == qp.u(i)) continue;
    if (r.y(i) > tol) CHECK(std::abs(Ax(i) - qp.u(i)) <= tol * std::max(1.0, std::abs(qp.u(i))));
    if (r.y(i) < -tol) CHECK(std::abs(Ax(i) - qp.l(i)) <= tol * std::max(1.0, std::abs(qp.l(i))));
    if (std::abs(r.y(i)) > tol) ++active;
  }
  CHECK(r.dual_residual <= tol * scale);
  CHECK(r.primal_residual <= tol);
  return active;
}

double rel_diff(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return (a - b).lpNorm<Eigen::Infinity>() / std::max(1.0, b.lpNorm<Eigen::Infinity>());
}

mpc::AdmmSettings tight_admm() {
  mpc::AdmmSettings s;
  s.eps_abs = s.eps_rel = 1e-9;
  s.max_iter = 200000;
  return s;
}

}  // namespace

TEST_CASE("Active set: KKT of the condensed and the sparse QP on random problems with active boxes", "[active-set]") {
  int total_active_boxes = 0;
  for (unsigned seed = 1; seed <= 8; ++seed) {
    const int nx = 2 + static_cast<int>(seed % 4), nu = 1 + static_cast<int>(seed % 3);
    const int N = 4 + 3 * static_cast<int>(seed % 4);
    const MpcProblem p = random_problem(nx, nu, N, seed);
    QpBuilder b(p);
    random_step(b, 1000 + seed, 3.0);
    auto solver = mpc::make_active_set_solver(p);
    REQUIRE(solver->setup(b.qp()) == SolveStatus::unsolved);
    solver->update_q(b.q());
    solver->update_bounds(b.l(), b.u());
    const QpResult& r = solver->solve();
    CAPTURE(seed, nx, nu, N, r.iterations);
    REQUIRE(r.status == SolveStatus::solved);

    // Condensed KKT: H U + g + yU + Gᵀ yA = 0 with the multipliers read back from the sparse rows.
    mpc::CondensedQp c(p);
    REQUIRE(c.update_from_sparse(b.q(), b.l(), b.u()));
    const mpc::SparseLayout& L = b.layout();
    const Eigen::VectorXd U = r.x.segment(L.input(0), c.num_variables());
    const Eigen::VectorXd yU = r.y.segment(L.input_bound_row(0), c.num_variables());
    Eigen::VectorXd yA(c.num_general());
    for (int i = 0; i < c.num_general(); ++i) yA(i) = r.y(c.general_rows()[static_cast<std::size_t>(i)]);
    const Eigen::VectorXd stat = c.H() * U + c.g() + yU + c.G().transpose() * yA;
    CHECK(stat.lpNorm<Eigen::Infinity>() <= 1e-9 * std::max(1.0, c.g().lpNorm<Eigen::Infinity>()));
    const Eigen::VectorXd GU = c.G() * U;
    for (int j = 0; j < U.size(); ++j) {
      CHECK(U(j) >= c.lbU()(j) - 1e-9);
      CHECK(U(j) <= c.ubU()(j) + 1e-9);
      if (yU(j) > 1e-9) CHECK(U(j) == Approx(c.ubU()(j)).margin(1e-9));
      if (yU(j) < -1e-9) CHECK(U(j) == Approx(c.lbU()(j)).margin(1e-9));
      if (std::abs(yU(j)) > 1e-9) ++total_active_boxes;
    }
    for (int i = 0; i < GU.size(); ++i) {
      CHECK(GU(i) >= c.lbA()(i) - 1e-9);
      CHECK(GU(i) <= c.ubA()(i) + 1e-9);
      if (yA(i) > 1e-9) CHECK(GU(i) == Approx(c.ubA()(i)).margin(1e-9));
      if (yA(i) < -1e-9) CHECK(GU(i) == Approx(c.lbA()(i)).margin(1e-9));
    }
    // Sparse KKT, dynamics-row multipliers included.
    check_sparse_kkt(b.qp(), r, 1e-9);
    CHECK(r.objective == Approx(b.qp().objective(r.x)).epsilon(1e-12).margin(1e-12));
  }
  CHECK(total_active_boxes >= 8);
}

TEST_CASE("Active set agrees with ADMM (eps 1e-9) on the sparse QP", "[active-set]") {
  for (unsigned seed = 30; seed < 36; ++seed) {
    const MpcProblem p = random_problem(4, 2, 12, seed);
    QpBuilder b(p);
    random_step(b, seed, 3.0);
    auto admm = mpc::make_admm_solver(tight_admm());
    REQUIRE(admm->setup(b.qp()) == SolveStatus::unsolved);
    const QpResult& ra = admm->solve();
    auto as = mpc::make_active_set_solver(p);
    REQUIRE(as->setup(b.qp()) == SolveStatus::unsolved);
    const QpResult& rs = as->solve();
    CAPTURE(seed);
    REQUIRE(ra.status == SolveStatus::solved);
    REQUIRE(rs.status == SolveStatus::solved);
    CHECK(std::abs(rs.objective - ra.objective) <= 1e-6 * std::max(1.0, std::abs(ra.objective)));
    // The exact minimizer is no worse than ADMM's point, which may undercut it only through its
    // constraint violation v (within ADMM's tolerance): f(x_admm) ≥ f* − ‖y‖₁ v.
    const Eigen::VectorXd Ax = b.qp().A * ra.x;
    const double violation = std::max(0.0, std::max((Ax - b.qp().u).maxCoeff(), (b.qp().l - Ax).maxCoeff()));
    CAPTURE(violation);
    CHECK(rs.objective <= ra.objective + ra.y.lpNorm<1>() * violation + 1e-9 * std::max(1.0, std::abs(ra.objective)));
    CHECK(rel_diff(rs.x, ra.x) < 1e-5);
  }
}

TEST_CASE("Active set hot start: an identical second solve changes nothing", "[active-set]") {
  const MpcProblem p = random_problem(4, 2, 15, 3);
  QpBuilder b(p);
  random_step(b, 77, 3.0);
  auto solver = mpc::make_active_set_solver(p);
  REQUIRE(solver->setup(b.qp()) == SolveStatus::unsolved);
  const QpResult r1 = solver->solve();
  REQUIRE(r1.status == SolveStatus::solved);
  REQUIRE(r1.iterations > 0);
  const mpc::ActiveSetInfo* info = mpc::info_of<mpc::ActiveSetInfo>(*solver);
  REQUIRE(info != nullptr);
  const int ws = info->working_set_size;
  CHECK(ws > 0);
  const QpResult& r2 = solver->solve();
  CHECK(r2.status == SolveStatus::solved);
  CHECK(r2.iterations == 0);
  CHECK(info->hot_started);
  CHECK(info->working_set_size == ws);
  CHECK(rel_diff(r2.x, r1.x) < 1e-12);
  CHECK(rel_diff(r2.y, r1.y) < 1e-10);
  // A new setup forgets the working set: the next solve is cold and gives the same answer.
  REQUIRE(solver->setup(b.qp()) == SolveStatus::unsolved);
  CHECK(solver->solve().iterations == r1.iterations);
  CHECK(rel_diff(solver->result().x, r1.x) < 1e-12);

  // A cold solver (hot_start off) takes the full number of changes again and agrees.
  mpc::ActiveSetSettings cold;
  cold.hot_start = false;
  auto solver_cold = mpc::make_active_set_solver(p, cold);
  REQUIRE(solver_cold->setup(b.qp()) == SolveStatus::unsolved);
  CHECK(solver_cold->solve().iterations == r1.iterations);
  CHECK(solver_cold->solve().iterations == r1.iterations);
  CHECK(rel_diff(solver_cold->result().x, r1.x) < 1e-10);
  CHECK(mpc::info_of<mpc::ActiveSetInfo>(*mpc::make_admm_solver()) == nullptr);
}

TEST_CASE("Active set in the Tumbller closed loop: hot starts while the active set changes", "[active-set]") {
  mpc::Scenario sc = mpc::build_scenario(mpc::test::tumbller_sine_session());
  const MpcProblem& p = sc.problem;
  const int nx = p.nx(), nu = p.nu(), N = p.horizon;
  mpc::MpcController hot(p, mpc::make_active_set_solver(p));
  mpc::ActiveSetSettings cs;
  cs.hot_start = false;
  mpc::MpcController cold(p, mpc::make_active_set_solver(p, cs));
  REQUIRE(hot.setup_status() == SolveStatus::unsolved);
  auto ref = mpc::make_reference(sc.reference, sc.problem.model.state_names, nu);
  Eigen::MatrixXd xr(nx, N + 1), ur(nu, N);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(nx);
  x(0) = -0.3;  // start off the reference: the input and velocity bounds engage
  const double dt = p.model.dt;
  int changed = 0, unchanged = 0, max_ws = 0;
  for (int k = 0; k < 300; ++k) {
    mpc::sample_window(*ref, k * dt, dt, xr, ur);
    const mpc::StepInfo& sh = hot.step(x, xr, ur);
    const mpc::StepInfo& sc_ = cold.step(x, xr, ur);
    CAPTURE(k);
    REQUIRE(sh.status == SolveStatus::solved);
    REQUIRE(sc_.status == SolveStatus::solved);
    CHECK((hot.u0() - cold.u0()).lpNorm<Eigen::Infinity>() <= 1e-8);
    if (k % 25 == 0) check_sparse_kkt(hot.builder().qp(), hot.solver().result(), 1e-8);
    (sh.iterations > 0 ? changed : unchanged)++;
    max_ws = std::max(max_ws, mpc::info_of<mpc::ActiveSetInfo>(hot.solver())->working_set_size);
    x = p.model.A * x + p.model.B * hot.u0() + p.model.c;
    // The plant is the model: its next state is the planned q_1, inside |ẋ| ≤ 1, |θ| ≤ π/2.
    CHECK(std::abs(x(1)) <= 1.0 + 1e-9);
    CHECK(std::abs(hot.u0()(0)) <= 1.0 + 1e-9);
  }
  CHECK(changed >= 3);
  CHECK(unchanged >= 100);
  CHECK(max_ws >= 1);
}

TEST_CASE("Active set detects an infeasible problem and certifies it", "[active-set]") {
  mpc::Scenario sc = mpc::build_scenario(mpc::test::tumbller_sine_session());
  const MpcProblem& p = sc.problem;
  QpBuilder b(p);
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(p.nx());
  x0(1) = 5.0;  // 5 m/s with |ẋ| ≤ 1 from the first step and |u| ≤ 1 N
  b.update(x0, Eigen::MatrixXd::Zero(p.nx(), p.horizon + 1), Eigen::MatrixXd::Zero(p.nu(), p.horizon));
  auto solver = mpc::make_active_set_solver(p);
  REQUIRE(solver->setup(b.qp()) == SolveStatus::unsolved);
  solver->update_q(b.q());
  solver->update_bounds(b.l(), b.u());
  const QpResult& r = solver->solve();
  REQUIRE(r.status == SolveStatus::primal_infeasible);
  // Farkas: Aᵀ δy = 0 and uᵀ max(δy, 0) + lᵀ min(δy, 0) < 0 (infinite sides carry no weight).
  const Eigen::VectorXd& dy = r.primal_infeasibility_certificate;
  REQUIRE(dy.lpNorm<Eigen::Infinity>() == Approx(1.0));
  CHECK((b.qp().A.transpose() * dy).lpNorm<Eigen::Infinity>() < 1e-9);
  double farkas = 0.0;
  for (int i = 0; i < dy.size(); ++i) {
    if (dy(i) > 0) {
      REQUIRE(b.u()(i) < mpc::kInfinity);
      farkas += b.u()(i) * dy(i);
    } else if (dy(i) < 0) {
      REQUIRE(b.l()(i) > -mpc::kInfinity);
      farkas += b.l()(i) * dy(i);
    }
  }
  CHECK(farkas < -1e-6);
  // Back to a feasible state: the next (hot) solve recovers.
  x0(1) = 0.2;
  b.update(x0, Eigen::MatrixXd::Zero(p.nx(), p.horizon + 1), Eigen::MatrixXd::Zero(p.nu(), p.horizon));
  solver->update_q(b.q());
  solver->update_bounds(b.l(), b.u());
  CHECK(solver->solve().status == SolveStatus::solved);
  check_sparse_kkt(b.qp(), solver->result(), 1e-9);
}

TEST_CASE("Active set: invalid input, settings and the iteration limit", "[active-set]") {
  const MpcProblem p = random_problem(3, 1, 6, 5);
  QpBuilder b(p);
  random_step(b, 5, 3.0);

  SECTION("settings") {
    mpc::ActiveSetSettings s;
    CHECK(s.validate().empty());
    s.max_iter = 0;
    s.tolerance = -1;
    s.time_limit = -2;
    const auto msgs = s.validate();
    REQUIRE(msgs.size() == 3);
    CHECK(msgs[0] == "active_set.max_iter: must be >= 1, got 0");
    CHECK(msgs[1].rfind("active_set.tolerance:", 0) == 0);
    CHECK_THROWS_AS(mpc::make_active_set_solver(p, s), mpc::InputError);
    MpcProblem bad = p;
    bad.horizon = 0;
    CHECK_THROWS_AS(mpc::make_active_set_solver(bad), mpc::InputError);
  }
  SECTION("a QP that is not this problem's") {
    auto solver = mpc::make_active_set_solver(p);
    const QpBuilder other(random_problem(3, 1, 6, 6));
    CHECK(solver->setup(other.qp()) == SolveStatus::invalid_input);
    CHECK(solver->solve().status == SolveStatus::invalid_input);
    const QpBuilder longer(random_problem(3, 1, 7, 5));
    CHECK(solver->setup(longer.qp()) == SolveStatus::invalid_input);
  }
  SECTION("bad vectors") {
    auto solver = mpc::make_active_set_solver(p);
    REQUIRE(solver->setup(b.qp()) == SolveStatus::unsolved);
    Eigen::VectorXd q = b.q();
    q(2) = std::nan("");
    solver->update_q(q);
    CHECK(solver->solve().status == SolveStatus::invalid_input);
    solver->update_q(b.q());
    Eigen::VectorXd l = b.l();
    l(b.layout().state_bound_row(1) + 2) = -3.0;  // state 2 has no bound row in the condensed QP
    solver->update_bounds(l, b.u());
    CHECK(solver->solve().status == SolveStatus::invalid_input);
    solver->update_bounds(b.l(), b.u());
    CHECK(solver->solve().status == SolveStatus::solved);
  }
  SECTION("iteration limit") {
    mpc::ActiveSetSettings s;
    s.max_iter = 1;
    auto solver = mpc::make_active_set_solver(p, s);
    REQUIRE(solver->setup(b.qp()) == SolveStatus::unsolved);
    const QpResult& r = solver->solve();
    CHECK(r.status == SolveStatus::max_iterations);
    CHECK(r.iterations == 1);
    CHECK(r.x.size() == b.layout().n());
  }
}

TEST_CASE("Active set regularizes a semidefinite H and reports the shift", "[active-set]") {
  MpcProblem p = random_problem(3, 2, 5, 9);
  p.model.B.col(1) = p.model.B.col(0);  // two inputs with the same effect
  p.R.setZero();                        // and no input weight: H is singular
  QpBuilder b(p);
  random_step(b, 9, 1.0);
  auto solver = mpc::make_active_set_solver(p);
  REQUIRE(solver->setup(b.qp()) == SolveStatus::unsolved);
  const mpc::ActiveSetInfo* info = mpc::info_of<mpc::ActiveSetInfo>(*solver);
  CHECK(info->regularization > 0.0);
  CHECK(info->regularization < 1e-6);
  const QpResult& r = solver->solve();
  REQUIRE(r.status == SolveStatus::solved);
  auto admm = mpc::make_admm_solver(tight_admm());
  REQUIRE(admm->setup(b.qp()) == SolveStatus::unsolved);
  const QpResult& ra = admm->solve();
  REQUIRE(ra.status == SolveStatus::solved);
  CHECK(std::abs(r.objective - ra.objective) <= 1e-6 * std::max(1.0, std::abs(ra.objective)));
}

TEST_CASE("Active set: new weights through update_matrices, warm start from multipliers", "[active-set]") {
  const MpcProblem p = random_problem(4, 2, 10, 13);
  QpBuilder b(p);
  random_step(b, 14, 3.0);
  auto solver = mpc::make_active_set_solver(p);
  REQUIRE(solver->setup(b.qp()) == SolveStatus::unsolved);
  solver->update_q(b.q());
  solver->update_bounds(b.l(), b.u());
  const QpResult r1 = solver->solve();
  REQUIRE(r1.status == SolveStatus::solved);

  SECTION("update_matrices") {
    MpcProblem p2 = p;
    p2.Q *= 2.0;
    p2.R *= 0.5;
    QpBuilder b2(p2);
    CHECK(solver->update_matrices(b2.qp().P, b2.qp().A));
    // q still holds the old reference weighting: give the new one and compare with a fresh solver.
    solver->update_q(b.q());
    const QpResult& r2 = solver->solve();
    REQUIRE(r2.status == SolveStatus::solved);
    mpc::Qp qp2 = b2.qp();
    qp2.q = b.q();
    qp2.l = b.l();
    qp2.u = b.u();
    auto fresh = mpc::make_active_set_solver(p2);
    REQUIRE(fresh->setup(qp2) == SolveStatus::unsolved);
    CHECK(rel_diff(r2.x, fresh->solve().x) < 1e-10);
    check_sparse_kkt(qp2, r2, 1e-9);
    // A different pattern (another horizon) is refused.
    MpcProblem p3 = p;
    p3.horizon = 11;
    QpBuilder b3(p3);
    CHECK_FALSE(solver->update_matrices(b3.qp().P, b3.qp().A));
  }
  SECTION("warm_start") {
    mpc::ActiveSetSettings cold;
    cold.hot_start = false;  // an explicit warm start is used all the same
    auto other = mpc::make_active_set_solver(p, cold);
    REQUIRE(other->setup(b.qp()) == SolveStatus::unsolved);
    other->update_q(b.q());
    other->update_bounds(b.l(), b.u());
    other->warm_start(r1.x, r1.y);
    const QpResult& r = other->solve();
    CHECK(r.status == SolveStatus::solved);
    CHECK(r.iterations == 0);
    CHECK(rel_diff(r.x, r1.x) < 1e-10);
    CHECK(other->solve().iterations == r1.iterations);  // cold again
  }
}
