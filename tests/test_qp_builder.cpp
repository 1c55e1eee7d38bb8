// Sparse MPC → QP: a hand-assembled N = 2 case, and the unconstrained minimizer against the
// Riccati (LQR) solution as a second method.
#include <catch2/catch.hpp>

#include "mpc/qp/qp_builder.hpp"

using namespace mpc;

namespace {

MpcProblem small_problem() {
  MpcProblem p;
  p.model.A = Eigen::MatrixXd(2, 2);
  p.model.A << 1, 0.1, 0, 1;
  p.model.B = Eigen::MatrixXd(2, 1);
  p.model.B << 0.005, 0.1;
  p.model.c = Eigen::Vector2d(0.01, 0.02);
  p.model.dt = 0.1;
  p.model.state_names = {"p", "v"};
  p.model.input_names = {"a"};
  p.horizon = 2;
  p.Q = Eigen::Vector2d(1, 2).asDiagonal();
  p.QN = Eigen::Vector2d(3, 4).asDiagonal();
  p.R = Eigen::MatrixXd::Constant(1, 1, 0.5);
  p.x_min = Eigen::Vector2d(-1, -2);
  p.x_max = Eigen::Vector2d(1, 2);
  p.u_min = Eigen::VectorXd::Constant(1, -3);
  p.u_max = Eigen::VectorXd::Constant(1, 3);
  return p;
}

}  // namespace

TEST_CASE("N = 2 QP matches the hand-assembled matrices", "[qp][builder]") {
  QpBuilder b(small_problem());
  const Qp& qp = b.qp();
  REQUIRE(qp.n() == 8);   // q0, q1, q2 (2 each), u0, u1
  REQUIRE(qp.m() == 12);  // 2 initial + 4 dynamics + 4 state bounds + 2 input bounds

  Eigen::VectorXd Pd(8);
  Pd << 1, 2, 1, 2, 3, 4, 0.5, 0.5;
  const Eigen::MatrixXd P = Eigen::MatrixXd(qp.P);
  CHECK((P - Eigen::MatrixXd(Pd.asDiagonal())).norm() == 0.0);

  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(12, 8);
  // columns: q0 = 0,1; q1 = 2,3; q2 = 4,5; u0 = 6; u1 = 7
  A(0, 0) = 1;
  A(1, 1) = 1;
  // q1 − A q0 − B u0 = c
  A(2, 0) = -1;
  A(2, 1) = -0.1;
  A(2, 2) = 1;
  A(2, 6) = -0.005;
  A(3, 1) = -1;
  A(3, 3) = 1;
  A(3, 6) = -0.1;
  // q2 − A q1 − B u1 = c
  A(4, 2) = -1;
  A(4, 3) = -0.1;
  A(4, 4) = 1;
  A(4, 7) = -0.005;
  A(5, 3) = -1;
  A(5, 5) = 1;
  A(5, 7) = -0.1;
  A(6, 2) = 1;
  A(7, 3) = 1;
  A(8, 4) = 1;
  A(9, 5) = 1;  // state bounds q1, q2
  A(10, 6) = 1;
  A(11, 7) = 1;  // input bounds u0, u1
  CHECK((Eigen::MatrixXd(qp.A) - A).norm() == 0.0);

  Eigen::Vector2d x0(0.3, -0.4);
  Eigen::MatrixXd xr(2, 3);
  xr << 1, 2, 3, 4, 5, 6;
  Eigen::MatrixXd ur(1, 2);
  ur << 0.7, -0.9;
  b.update(x0, xr, ur);
  Eigen::VectorXd q(8);
  q << -1 * 1, -2 * 4, -1 * 2, -2 * 5, -3 * 3, -4 * 6, -0.5 * 0.7, -0.5 * -0.9;
  CHECK((b.q() - q).norm() < 1e-15);
  Eigen::VectorXd l(12), u(12);
  l << 0.3, -0.4, 0.01, 0.02, 0.01, 0.02, -1, -2, -1, -2, -3, -3;
  u << 0.3, -0.4, 0.01, 0.02, 0.01, 0.02, 1, 2, 1, 2, 3, 3;
  CHECK((b.l() - l).norm() < 1e-15);
  CHECK((b.u() - u).norm() < 1e-15);
}

TEST_CASE("infinite bounds become solver infinities and zero weights keep the pattern", "[qp][builder]") {
  MpcProblem p = small_problem();
  p.x_min(0) = -std::numeric_limits<double>::infinity();
  p.x_max(0) = std::numeric_limits<double>::infinity();
  p.Q(1, 1) = 0.0;
  QpBuilder b(p);
  CHECK(b.l()(6) <= -kInfinity);
  CHECK(b.u()(6) >= kInfinity);
  CHECK(b.qp().P.nonZeros() == 8);  // every diagonal entry stays structural
}

TEST_CASE("unconstrained QP minimizer equals the Riccati LQR solution and satisfies the dynamics", "[qp][builder]") {
  MpcProblem p = small_problem();
  p.model.c.setZero();
  p.horizon = 6;
  QpBuilder b(p);
  const Eigen::Vector2d x0(0.8, -0.3);
  b.update(x0, Eigen::MatrixXd::Zero(2, 7), Eigen::MatrixXd::Zero(1, 6));
  const Qp& qp = b.qp();
  const int n = qp.n(), neq = (p.horizon + 1) * 2;
  // Equality-constrained KKT: [P Aeᵀ; Ae 0] [x; λ] = [−q; be], solved densely.
  Eigen::MatrixXd P = Eigen::MatrixXd(qp.P);
  P = P.selfadjointView<Eigen::Upper>();
  const Eigen::MatrixXd Ae = Eigen::MatrixXd(qp.A).topRows(neq);
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + neq, n + neq);
  K.topLeftCorner(n, n) = P;
  K.topRightCorner(n, neq) = Ae.transpose();
  K.bottomLeftCorner(neq, n) = Ae;
  Eigen::VectorXd rhs(n + neq);
  rhs << -qp.q, qp.l.head(neq);
  const Eigen::VectorXd sol = K.fullPivLu().solve(rhs);
  const Eigen::VectorXd x = sol.head(n);
  CHECK((Ae * x - qp.l.head(neq)).cwiseAbs().maxCoeff() < 1e-12);  // dynamics hold exactly

  // Riccati: S_N = QN, K_k = (R + BᵀSB)⁻¹BᵀSA, S = Q + AᵀS(A − BK); u_k = −K_k q_k.
  const auto& Ad = p.model.A;
  const auto& Bd = p.model.B;
  std::vector<Eigen::MatrixXd> gains(p.horizon);
  Eigen::MatrixXd S = p.QN;
  for (int k = p.horizon - 1; k >= 0; --k) {
    gains[k] = (p.R + Bd.transpose() * S * Bd).inverse() * Bd.transpose() * S * Ad;
    S = p.Q + Ad.transpose() * S * (Ad - Bd * gains[k]);
  }
  Eigen::VectorXd xs = x0;
  const SparseLayout& L = b.layout();
  for (int k = 0; k < p.horizon; ++k) {
    const Eigen::VectorXd uk = -gains[k] * xs;
    CHECK((x.segment(L.input(k), 1) - uk).norm() < 1e-10);
    CHECK((x.segment(L.state(k), 2) - xs).norm() < 1e-10);
    xs = Ad * xs + Bd * uk;
  }
}

TEST_CASE("QpBuilder rejects inconsistent problems with the field name", "[qp][builder][bad-input]") {
  MpcProblem p = small_problem();
  p.Q = Eigen::MatrixXd::Identity(3, 3);
  CHECK_THROWS_WITH(QpBuilder(p), Catch::Contains("controller.Q") && Catch::Contains("expected 2x2"));
  p = small_problem();
  p.R(0, 0) = -1;
  CHECK_THROWS_WITH(QpBuilder(p), Catch::Contains("controller.R") && Catch::Contains("semidefinite"));
  p = small_problem();
  p.horizon = 0;
  CHECK_THROWS_WITH(QpBuilder(p), Catch::Contains("controller.horizon"));
  p = small_problem();
  p.u_min(0) = 5;
  CHECK_THROWS_WITH(QpBuilder(p), Catch::Contains("controller.bounds.input_min[0]"));
  p = small_problem();
  p.x_max(1) = std::nan("");
  CHECK_THROWS_WITH(QpBuilder(p), Catch::Contains("controller.bounds.state_max[1]") && Catch::Contains("NaN"));
}
