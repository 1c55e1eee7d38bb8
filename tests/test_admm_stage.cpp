// ADMM's stage-structured KKT solve and its polishing cache / active-set corrections.
#include <Eigen/Dense>
#include <catch2/catch.hpp>
#include <cmath>

#include "../engine/solvers/src/stage_kkt.hpp"
#include "mpc/bench/random_mpc.hpp"
#include "mpc/io/qp_io.hpp"
#include "mpc/io/qp_record.hpp"
#include "mpc/qp/qp_builder.hpp"
#include "mpc/session/build_scenario.hpp"
#include "mpc/solvers/admm.hpp"
#include "mpc/solvers/ipm.hpp"
#include "session_fixtures.hpp"

namespace {

double reference_objective(const mpc::Qp& qp) {
  mpc::IpmSettings s;
  s.eps_abs = 1e-10;
  s.eps_rel = 0.0;
  auto ipm = mpc::make_ipm_solver(s);
  ipm->setup(qp);
  const mpc::QpResult& r = ipm->solve();
  REQUIRE(mpc::is_success(r.status));
  return r.objective;
}

/// The Tumbller loop's QPs at horizon N (the session's own closed loop, first `steps` steps) and
/// the MPC problem they come from.
struct TumbllerLoop {
  mpc::QpSequence seq;
  mpc::MpcProblem problem;
};
TumbllerLoop tumbller_loop(int steps, int N) {
  const mpc::Session base = mpc::test::tumbller_sine_session();
  mpc::Session s = base;
  s.controller.horizon = N;
  return {mpc::record_qp_sequence(base, steps, N), mpc::build_scenario(s).problem};
}

/// Step k of seq into qp (q, l, u) and through the solver: update, then solve.
const mpc::QpResult& solve_step(mpc::QpSolver& solver, const mpc::QpSequence& seq, int k, mpc::Qp& qp) {
  qp.q = seq.q.col(k);
  qp.l = seq.l.col(k);
  qp.u = seq.u.col(k);
  solver.update_q(qp.q);
  solver.update_bounds(qp.l, qp.u);
  return solver.solve();
}

}  // namespace

TEST_CASE("StageKkt solves the reduced ADMM system of an MPC QP like a dense Cholesky", "[admm][stage_kkt]") {
  // Stage blocks of 9 and 21 variables (four- and eight-lane kernel paths, their tails).
  const auto [nx, nu] = GENERATE(std::pair{6, 3}, std::pair{14, 7});
  const mpc::MpcProblem p = mpc::random_mpc_problem(nx, nu, 5, 3);
  const mpc::QpBuilder builder(p);
  const mpc::Qp& qp = builder.qp();
  const mpc::SparseLayout layout = builder.layout();
  mpc::detail::StageKkt kkt;
  REQUIRE(kkt.analyze(layout, qp.P, qp.A));
  // Classes: initial-state and dynamics rows "equality", bound rows "inequality", every
  // seventh row "free"; the weights are the ρ of each class.
  std::vector<int> cls(static_cast<std::size_t>(qp.m()), 0);
  for (int i = 0; i < qp.m(); ++i) cls[i] = i % 7 == 6 ? 2 : (i < (layout.N + 1) * layout.nx ? 1 : 0);
  kkt.set_rows(qp.A, cls.data());
  const std::array<double, 3> w = {0.7, 700.0, 1e-6};
  const double sigma = 1e-6;
  REQUIRE(kkt.factor(qp.P, sigma, w));

  const Eigen::MatrixXd A = Eigen::MatrixXd(qp.A);
  Eigen::VectorXd r(qp.m());
  for (int i = 0; i < qp.m(); ++i) r[i] = w[cls[i]];
  Eigen::MatrixXd H = Eigen::MatrixXd(qp.P).selfadjointView<Eigen::Upper>();
  H += A.transpose() * r.asDiagonal() * A;
  H.diagonal().array() += sigma;
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(qp.n(), -1.0, 2.0).array().sin();
  const Eigen::VectorXd expected = H.llt().solve(b);
  Eigen::VectorXd x = b;
  kkt.solve_in_place(x.data());
  CHECK((x - expected).lpNorm<Eigen::Infinity>() <= 1e-9 * std::max(1.0, expected.lpNorm<Eigen::Infinity>()));
  CHECK((H * x - b).lpNorm<Eigen::Infinity>() <= 1e-8 * std::max(1.0, b.lpNorm<Eigen::Infinity>()));

  // The full system [P + σI, Aᵀ; A, −diag(1/weight)] [x; ν] = [r_x; r_z] through reduced_solve,
  // against a dense solve of the rows of nonzero weight (a row of weight 0 has ν_i = −r_i).
  // The weights are those of the factor: their class's ρ.
  {
    const int n = qp.n(), m = qp.m();
    const Eigen::VectorXd rhs = Eigen::VectorXd::LinSpaced(n + m, 0.5, -3.0).array().cos();
    Eigen::VectorXd sol = rhs;
    kkt.reduced_solve(r.data(), sol.data());
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + m, n + m);
    K.topLeftCorner(n, n) = Eigen::MatrixXd(qp.P).selfadjointView<Eigen::Upper>();
    K.topLeftCorner(n, n).diagonal().array() += sigma;
    K.topRightCorner(n, m) = A.transpose();
    K.bottomLeftCorner(m, n) = A;
    K.bottomRightCorner(m, m).diagonal() = -r.cwiseInverse();
    const Eigen::VectorXd want = K.partialPivLu().solve(rhs);
    CHECK((sol - want).lpNorm<Eigen::Infinity>() <= 1e-8 * std::max(1.0, want.lpNorm<Eigen::Infinity>()));
    // Weight 0 on the free class: ν_i = −r_i there, and x solves H with those rows left out.
    std::vector<double> w0(r.data(), r.data() + m);
    for (int i = 0; i < m; ++i)
      if (cls[i] == 2) w0[i] = 0.0;
    const std::array<double, 3> wz = {w[0], w[1], 0.0};
    REQUIRE(kkt.factor(qp.P, sigma, wz));
    sol = rhs;
    kkt.reduced_solve(w0.data(), sol.data());
    Eigen::VectorXd rx = rhs.head(n);
    Eigen::MatrixXd H0 = Eigen::MatrixXd(qp.P).selfadjointView<Eigen::Upper>();
    H0.diagonal().array() += sigma;
    for (int i = 0; i < m; ++i) {
      if (w0[i] == 0.0) continue;
      H0 += w0[i] * A.row(i).transpose() * A.row(i);
      rx += w0[i] * rhs[n + i] * A.row(i).transpose();
    }
    const Eigen::VectorXd x0 = H0.llt().solve(rx);
    CHECK((sol.head(n) - x0).lpNorm<Eigen::Infinity>() <= 1e-8 * std::max(1.0, x0.lpNorm<Eigen::Infinity>()));
    for (int i = 0; i < m; ++i) {
      const double want_nu = w0[i] == 0.0 ? -rhs[n + i] : w0[i] * (A.row(i).dot(x0) - rhs[n + i]);
      CHECK(sol[n + i] == Approx(want_nu).margin(1e-7 * std::max(1.0, std::abs(want_nu))));
    }
  }

  // The products with the rows given to set_rows: y = A x, w = Aᵀ v.
  {
    const Eigen::VectorXd xv = Eigen::VectorXd::LinSpaced(qp.n(), -2.0, 1.0).array().sin();
    const Eigen::VectorXd vv = Eigen::VectorXd::LinSpaced(qp.m(), 3.0, -1.0).array().cos();
    Eigen::VectorXd y(qp.m()), wv(qp.n());
    kkt.multiply(xv.data(), vv.data(), y.data(), wv.data());
    CHECK((y - A * xv).lpNorm<Eigen::Infinity>() <= 1e-12 * std::max(1.0, (A * xv).lpNorm<Eigen::Infinity>()));
    CHECK((wv - A.transpose() * vv).lpNorm<Eigen::Infinity>() <=
          1e-12 * std::max(1.0, (A.transpose() * vv).lpNorm<Eigen::Infinity>()));
  }

  // A row coupling q_0 and q_2 (two stages apart) does not fit the stage blocks.
  Eigen::MatrixXd A2 = Eigen::MatrixXd::Zero(qp.m() + 1, qp.n());
  A2.topRows(qp.m()) = A;
  A2(qp.m(), layout.state(0)) = 1.0;
  A2(qp.m(), layout.state(2)) = 1.0;
  const mpc::SparseMatrix A2s = A2.sparseView();
  CHECK_FALSE(kkt.analyze(layout, qp.P, A2s));
}

TEST_CASE("ADMM iterates the same on the stage block Cholesky and on the sparse LDL", "[admm][stage_kkt]") {
  // Plain ADMM (no acceleration, no polishing, fixed ρ): the two linear solvers give the same
  // iteration up to rounding, so the same iteration counts and the same points.
  const mpc::MpcProblem p = mpc::random_mpc_problem(8, 4, 8, 2);
  const mpc::QpSequence seq = mpc::random_mpc_sequence(p, 8, 2);
  mpc::AdmmSettings s;
  s.anderson_memory = 0;
  s.early_polish = false;
  s.adaptive_rho = false;
  s.eps_abs = s.eps_rel = 1e-6;
  s.stage_solver_min_block = 0;
  auto stage = mpc::make_admm_solver(p, s);
  s.stage_solver_min_block = 1000;
  auto sparse = mpc::make_admm_solver(p, s);
  REQUIRE(stage->setup(seq.first) == mpc::SolveStatus::unsolved);
  REQUIRE(sparse->setup(seq.first) == mpc::SolveStatus::unsolved);
  for (int k = 0; k < seq.steps(); ++k) {
    for (auto* solver : {stage.get(), sparse.get()}) {
      solver->update_q(seq.q.col(k));
      solver->update_bounds(seq.l.col(k), seq.u.col(k));
    }
    const mpc::QpResult& a = stage->solve();
    const mpc::QpResult& b = sparse->solve();
    INFO("step " << k);
    CHECK(mpc::info_of<mpc::AdmmInfo>(*stage)->stage_solver);
    CHECK_FALSE(mpc::info_of<mpc::AdmmInfo>(*sparse)->stage_solver);
    CHECK(a.status == b.status);
    CHECK(a.iterations == b.iterations);
    CHECK((a.x - b.x).lpNorm<Eigen::Infinity>() <= 1e-7 * std::max(1.0, b.x.lpNorm<Eigen::Infinity>()));
  }
}

TEST_CASE("ADMM polishes on the stage structure to the exact solution, as on the sparse LDL", "[admm][polish]") {
  // The random class's closed loop (boxes binding every step) with the stage solver (which then
  // polishes on the stage factorization) and without it: each polished step is the exact
  // optimum (the sparse IPM's objective to 1e-8) on both paths, with factorizations on both.
  const mpc::MpcProblem p = mpc::random_mpc_problem(8, 4, 8, 3);
  const mpc::QpSequence seq = mpc::random_mpc_sequence(p, 12, 3);
  mpc::AdmmSettings s;
  s.stage_solver_min_block = 0;
  auto stage = mpc::make_admm_solver(p, s);
  s.stage_solver_min_block = 1000;
  auto sparse = mpc::make_admm_solver(p, s);
  int factorizations[2] = {0, 0}, polished[2] = {0, 0};
  for (int which = 0; which < 2; ++which) {
    mpc::QpSolver& solver = which == 0 ? *stage : *sparse;
    mpc::Qp qp = seq.first;
    REQUIRE(solver.setup(qp) == mpc::SolveStatus::unsolved);
    const mpc::AdmmInfo& info = *mpc::info_of<mpc::AdmmInfo>(solver);
    for (int k = 0; k < seq.steps(); ++k) {
      const mpc::QpResult& r = solve_step(solver, seq, k, qp);
      INFO((which == 0 ? "stage" : "sparse") << " step " << k);
      REQUIRE(mpc::is_success(r.status));
      CHECK(info.polish_stage == (which == 0));
      factorizations[which] += info.polish_factorizations;
      if (info.polished) {
        ++polished[which];
        const double f = reference_objective(qp);
        CHECK(std::abs(r.objective - f) <= 1e-8 * std::max(1.0, std::abs(f)));
      }
    }
  }
  CHECK(factorizations[0] >= 3);
  CHECK(factorizations[1] >= 3);
  CHECK(polished[0] >= seq.steps() / 2);
  CHECK(polished[1] >= seq.steps() / 2);
}

TEST_CASE("ADMM polishing reuses its factorization while the active rows repeat", "[admm][polish]") {
  // The Tumbller loop (its input bound binds for stretches): solves whose guessed active rows
  // are the cached ones polish without a factorization, and return the exact solution.
  const TumbllerLoop loop = tumbller_loop(60, 20);
  const mpc::QpSequence& seq = loop.seq;
  auto solver = mpc::make_admm_solver(loop.problem, mpc::AdmmSettings{});
  REQUIRE(solver->setup(seq.first) == mpc::SolveStatus::unsolved);
  int reused_steps = 0;
  mpc::Qp qp = seq.first;
  for (int k = 0; k < seq.steps(); ++k) {
    const mpc::QpResult& r = solve_step(*solver, seq, k, qp);
    const mpc::AdmmInfo& info = *mpc::info_of<mpc::AdmmInfo>(*solver);
    REQUIRE(mpc::is_success(r.status));
    if (info.polished && info.polish_factorizations == 0) {
      ++reused_steps;
      CHECK(info.polish_reuses >= 1);
      const double f = reference_objective(qp);
      CHECK(std::abs(r.objective - f) <= 1e-8 * std::max(1.0, std::abs(f)));
    }
  }
  CHECK(reused_steps >= 3);

  // New matrix values: the cached factorization is dropped, the next solve's polishing
  // factors anew (its attempts may reuse that new factorization).
  mpc::SparseMatrix P2 = qp.P;
  P2 *= 2.0;
  REQUIRE(solver->update_matrices(P2, qp.A));
  solver->solve();
  const mpc::AdmmInfo& after = *mpc::info_of<mpc::AdmmInfo>(*solver);
  REQUIRE(after.polish_attempted);
  CHECK(after.polish_factorizations >= 1);
}

TEST_CASE("ADMM repairs a rejected early polish by active-set corrections", "[admm][polish]") {
  // The Tumbller loop's first steps (large transients, weakly active boxes) end ADMM at 1e-4
  // with an active-set guess that polishing rejects; the corrections make every step exact to
  // the 1e-4 objective accuracy the bench asks of ADMM, and a corrected polish exactly.
  const TumbllerLoop loop = tumbller_loop(40, 20);
  const mpc::QpSequence& seq = loop.seq;
  auto solver = mpc::make_admm_solver(loop.problem, mpc::AdmmSettings{});
  mpc::Qp qp = seq.first;
  REQUIRE(solver->setup(qp) == mpc::SolveStatus::unsolved);
  int corrected = 0;
  for (int k = 0; k < seq.steps(); ++k) {
    const mpc::QpResult& r = solve_step(*solver, seq, k, qp);
    const mpc::AdmmInfo& info = *mpc::info_of<mpc::AdmmInfo>(*solver);
    REQUIRE(mpc::is_success(r.status));
    const double f = reference_objective(qp);
    const double err = std::abs(r.objective - f) / std::max(1.0, std::abs(f));
    INFO("step " << k << ": objective " << r.objective << ", reference " << f);
    CHECK(err <= 1e-4);
    if (info.polished && info.polish_corrections > 0) {
      ++corrected;
      CHECK(err <= 1e-8);
    }
  }
  CHECK(corrected >= 1);
}

TEST_CASE("ADMM and IPM report an MPC QP whose initial state cannot reach the state bounds primal infeasible",
          "[admm][ipm][infeasible]") {
  // x̂ = 50·1, far outside the random boxes, with |u| ≤ 1e-3: q_1 = A x̂ + B u_0 cannot meet
  // the bounds of q_1. ADMM with and without Anderson acceleration, on the stage solver and on
  // the sparse LDLᵀ; the IPM on its sparse KKT system.
  const mpc::MpcProblem p = mpc::random_mpc_problem(6, 3, 8, 5);
  const mpc::QpBuilder builder(p);
  mpc::Qp qp = builder.qp();
  const mpc::SparseLayout L = builder.layout();
  qp.l.head(L.nx).setConstant(50.0);
  qp.u.head(L.nx).setConstant(50.0);
  for (int k = 0; k < L.N; ++k) {
    qp.l.segment(L.input_bound_row(k), L.nu).setConstant(-1e-3);
    qp.u.segment(L.input_bound_row(k), L.nu).setConstant(1e-3);
  }
  auto check_certificate = [&](const mpc::QpResult& r) {
    const Eigen::VectorXd& dy = r.primal_infeasibility_certificate;
    REQUIRE(dy.size() == qp.m());
    const Eigen::VectorXd Atdy = qp.A.transpose() * dy;
    double support = 0.0;
    for (int i = 0; i < qp.m(); ++i) support += dy[i] > 0 ? qp.u[i] * dy[i] : qp.l[i] * dy[i];
    CHECK(Atdy.lpNorm<Eigen::Infinity>() <= 1e-3 * dy.lpNorm<Eigen::Infinity>());
    CHECK(support < 0.0);
  };
  SECTION("ADMM") {
    mpc::AdmmSettings s;
    s.anderson_memory = GENERATE(0, 10);
    s.stage_solver_min_block = GENERATE(0, 1000);
    CAPTURE(s.anderson_memory, s.stage_solver_min_block);
    auto admm = mpc::make_admm_solver(p, s);
    admm->setup(qp);
    const mpc::QpResult& r = admm->solve();
    REQUIRE(r.status == mpc::SolveStatus::primal_infeasible);
    CHECK(mpc::info_of<mpc::AdmmInfo>(*admm)->stage_solver == (s.stage_solver_min_block == 0));
    check_certificate(r);
  }
  SECTION("IPM") {
    auto ipm = mpc::make_ipm_solver(mpc::IpmSettings{});
    ipm->setup(qp);
    const mpc::QpResult& r = ipm->solve();
    REQUIRE(r.status == mpc::SolveStatus::primal_infeasible);
    check_certificate(r);
  }
}
