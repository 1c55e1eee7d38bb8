// Random MPC class (the OSQP benchmark suite's control problems): determinism for a seed,
// the spectrum of A, QN as the DARE solution, and the closed-loop sequence keeping a box active
// at every step in the exact (active-set) solution.
#include <Eigen/Eigenvalues>
#include <catch2/catch.hpp>
#include <cmath>
#include <memory>

#include "mpc/bench/random_mpc.hpp"
#include "mpc/qp/qp_builder.hpp"
#include "mpc/solvers/active_set.hpp"

namespace {

using mpc::MpcProblem;
using mpc::QpSequence;

void require_same(const MpcProblem& a, const MpcProblem& b) {
  REQUIRE(a.model.A == b.model.A);
  REQUIRE(a.model.B == b.model.B);
  REQUIRE(a.Q == b.Q);
  REQUIRE(a.QN == b.QN);
  REQUIRE(a.R == b.R);
  REQUIRE(a.x_min == b.x_min);
  REQUIRE(a.x_max == b.x_max);
  REQUIRE(a.u_min == b.u_min);
  REQUIRE(a.u_max == b.u_max);
  REQUIRE(a.horizon == b.horizon);
}

/// Some box of q_1..q_N or u_0..u_{N-1} is met: |x_i − bound| ≤ tol (1 + |bound|).
bool some_box_active(const MpcProblem& p, const Eigen::VectorXd& x, double tol) {
  const int nx = p.nx(), nu = p.nu(), N = p.horizon;
  auto at = [tol](double v, double b) { return std::abs(v - b) <= tol * (1.0 + std::abs(b)); };
  for (int k = 1; k <= N; ++k)
    for (int i = 0; i < nx; ++i) {
      const double v = x(k * nx + i);
      if (at(v, p.x_min(i)) || at(v, p.x_max(i))) return true;
    }
  for (int k = 0; k < N; ++k)
    for (int j = 0; j < nu; ++j) {
      const double v = x((N + 1) * nx + k * nu + j);
      if (at(v, p.u_min(j)) || at(v, p.u_max(j))) return true;
    }
  return false;
}

}  // namespace

TEST_CASE("Random MPC: the same seed gives the same problem and sequence, another seed does not", "[random-mpc]") {
  const MpcProblem a = mpc::random_mpc_problem(6, 3, 10, 42);
  const MpcProblem b = mpc::random_mpc_problem(6, 3, 10, 42);
  require_same(a, b);
  const MpcProblem c = mpc::random_mpc_problem(6, 3, 10, 43);
  REQUIRE(a.model.A != c.model.A);
  REQUIRE(a.model.B != c.model.B);

  REQUIRE_NOTHROW(a.validate());
  REQUIRE(a.nx() == 6);
  REQUIRE(a.nu() == 3);
  REQUIRE(a.R.isApprox(0.1 * Eigen::MatrixXd::Identity(3, 3), 0.0));
  // Q diagonal, entries in [0, 1]; all bounds finite and symmetric.
  REQUIRE((a.Q - Eigen::MatrixXd(a.Q.diagonal().asDiagonal())).norm() == 0.0);
  REQUIRE(a.Q.diagonal().minCoeff() >= 0.0);
  REQUIRE(a.Q.diagonal().maxCoeff() > 0.0);
  REQUIRE(a.Q.diagonal().maxCoeff() <= 1.0);
  REQUIRE(a.x_max.allFinite());
  REQUIRE(a.u_max.allFinite());
  REQUIRE(a.x_min == -a.x_max);
  REQUIRE(a.u_min == -a.u_max);
  REQUIRE(a.x_max.minCoeff() >= 1.0);
  REQUIRE(a.x_max.maxCoeff() <= 2.0);
  REQUIRE(a.u_max.minCoeff() > 0.0);

  const QpSequence s1 = mpc::random_mpc_sequence(a, 12, 7);
  const QpSequence s2 = mpc::random_mpc_sequence(b, 12, 7);
  REQUIRE(s1.q == s2.q);
  REQUIRE(s1.l == s2.l);
  REQUIRE(s1.u == s2.u);
  REQUIRE(s1.name == "random_mpc_nx6_nu3_N10_seed7");  // the sequence seed
  const QpSequence s3 = mpc::random_mpc_sequence(a, 12, 8);
  REQUIRE(s1.l != s3.l);
}

TEST_CASE("Random MPC: every eigenvalue of A lies inside the unit circle", "[random-mpc]") {
  for (const int nx : {2, 4, 10, 20, 40}) {
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
      const MpcProblem p = mpc::random_mpc_problem(nx, std::max(1, nx / 2), 10, seed);
      const Eigen::VectorXcd lambda = Eigen::EigenSolver<Eigen::MatrixXd>(p.model.A, false).eigenvalues();
      INFO("nx " << nx << " seed " << seed << " max |lambda| " << lambda.cwiseAbs().maxCoeff());
      REQUIRE(lambda.cwiseAbs().maxCoeff() <= mpc::kRandomMpcSpectralRadius + 1e-9);
      // A = I + 0.1 G is spread over a disc around 1 of radius about 0.1 √nx, which reaches
      // outside the unit circle from nx ≈ 4 on: the shrink keeps the slow modes near the rim.
      REQUIRE(lambda.cwiseAbs().maxCoeff() > 0.5);
    }
  }
}

TEST_CASE("Random MPC: QN solves the control DARE, and its LQR gain stabilises A", "[random-mpc]") {
  for (const int nx : {4, 10, 40}) {
    const MpcProblem p = mpc::random_mpc_problem(nx, nx / 2, 10, 3);
    const Eigen::MatrixXd& A = p.model.A;
    const Eigen::MatrixXd& B = p.model.B;
    const Eigen::MatrixXd& X = p.QN;
    // X = AᵀXA − AᵀXB (R + BᵀXB)⁻¹ BᵀXA + Q
    const Eigen::MatrixXd H = p.R + B.transpose() * X * B;
    const Eigen::MatrixXd res =
        A.transpose() * X * A - A.transpose() * X * B * H.ldlt().solve(B.transpose() * X * A) + p.Q - X;
    INFO("nx " << nx << " residual " << res.cwiseAbs().maxCoeff() << " |X| " << X.cwiseAbs().maxCoeff());
    REQUIRE(res.cwiseAbs().maxCoeff() <= 1e-9 * std::max(1.0, X.cwiseAbs().maxCoeff()));
    REQUIRE((X - X.transpose()).norm() == 0.0);
    REQUIRE(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(X).eigenvalues().minCoeff() >= -1e-9);
    // The stabilizing solution: ρ(A − B K) < 1.
    const mpc::LqrSolution lqr = mpc::solve_lqr(A, B, p.Q, p.R);
    REQUIRE(lqr.converged);
    REQUIRE((lqr.X - X).cwiseAbs().maxCoeff() <= 1e-12 * std::max(1.0, X.cwiseAbs().maxCoeff()));
    const Eigen::MatrixXd Acl = A - B * lqr.K;
    REQUIRE(Eigen::EigenSolver<Eigen::MatrixXd>(Acl, false).eigenvalues().cwiseAbs().maxCoeff() < 1.0);
  }
}

TEST_CASE("Random MPC: in the closed-loop sequence some box is active at every step", "[random-mpc]") {
  for (const int nx : {4, 10}) {
    const MpcProblem p = mpc::random_mpc_problem(nx, nx / 2, 10, 5);
    mpc::RandomMpcSequenceInfo info;
    QpSequence seq = mpc::random_mpc_sequence(p, 30, 11, &info);
    REQUIRE(seq.steps() == 30);
    mpc::QpBuilder builder(p);
    REQUIRE(seq.n() == builder.layout().n());
    REQUIRE(seq.m() == builder.layout().m());
    // The bounds bind in the loop by themselves: few steps need a rescaled state.
    INFO("nx " << nx << " kicks " << info.kicks);
    REQUIRE(info.kicks <= 6);

    mpc::ActiveSetSettings exact;
    exact.hot_start = false;
    const auto solver = mpc::make_active_set_solver(p, exact);
    REQUIRE(solver->setup(seq.first) == mpc::SolveStatus::unsolved);
    for (int k = 0; k < seq.steps(); ++k) {
      // The step's QP is the MPC QP from the recorded x̂ (initial-state rows l = u = x̂).
      builder.update(info.x_hat.col(k), Eigen::MatrixXd::Zero(nx, p.horizon + 1),
                     Eigen::MatrixXd::Zero(p.nu(), p.horizon));
      REQUIRE((builder.q() - seq.q.col(k)).norm() == 0.0);
      REQUIRE((builder.l() - seq.l.col(k)).norm() == 0.0);
      REQUIRE((builder.u() - seq.u.col(k)).norm() == 0.0);
      solver->update_q(seq.q.col(k));
      solver->update_bounds(seq.l.col(k), seq.u.col(k));
      const mpc::QpResult& r = solver->solve();
      INFO("step " << k);
      REQUIRE(r.status == mpc::SolveStatus::solved);
      REQUIRE(some_box_active(p, r.x, 1e-7));
      // Feasible: within every box.
      const Eigen::VectorXd Ax = seq.first.A * r.x;
      REQUIRE((Ax - seq.u.col(k)).maxCoeff() <= 1e-9);
      REQUIRE((seq.l.col(k) - Ax).maxCoeff() <= 1e-9);
    }
  }
}
