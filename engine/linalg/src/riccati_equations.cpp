// Algebraic Riccati equations (see riccati_equations.hpp).
#include "mpc/linalg/riccati_equations.hpp"

#include <cmath>
#include <string>

#include "mpc/common/error.hpp"

namespace mpc {
namespace {

std::string dims(Eigen::Index r, Eigen::Index c) { return std::to_string(r) + " x " + std::to_string(c); }

void require_size(const Eigen::MatrixXd& M, Eigen::Index r, Eigen::Index c, const std::string& where) {
  if (M.rows() != r || M.cols() != c)
    throw InputError(where, "expected " + dims(r, c) + ", got " + dims(M.rows(), M.cols()));
  if (!M.allFinite()) throw InputError(where, "contains a non-finite entry");
}

}  // namespace

DareSolution solve_dare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                        const Eigen::MatrixXd& R, double tol, int max_iter) {
  const Eigen::Index n = A.rows();
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd Ak = A;
  Eigen::MatrixXd Gk = B * R.llt().solve(B.transpose());
  Eigen::MatrixXd Hk = Q;
  DareSolution r;
  for (int it = 1; it <= max_iter; ++it) {
    const Eigen::PartialPivLU<Eigen::MatrixXd> W(I + Gk * Hk);
    const Eigen::MatrixXd WA = W.solve(Ak);  // W⁻¹ A
    const Eigen::MatrixXd WG = W.solve(Gk);  // W⁻¹ G
    const Eigen::MatrixXd Hn = Hk + Ak.transpose() * Hk * WA;
    Gk = Gk + Ak * WG * Ak.transpose();
    Gk = 0.5 * (Gk + Gk.transpose()).eval();
    const Eigen::MatrixXd An = Ak * WA;
    const double change = (Hn - Hk).cwiseAbs().maxCoeff();
    Hk = 0.5 * (Hn + Hn.transpose());
    Ak = An;
    r.iterations = it;
    if (!Hk.allFinite()) break;
    if (change <= tol * (1.0 + Hk.cwiseAbs().maxCoeff())) {
      r.converged = true;
      break;
    }
  }
  r.X = Hk;
  return r;
}

LqrSolution solve_lqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                      const Eigen::MatrixXd& R, double tol, int max_iter) {
  const DareSolution d = solve_dare(A, B, Q, R, tol, max_iter);
  LqrSolution s;
  s.converged = d.converged;
  s.X = 0.5 * (d.X + d.X.transpose());
  const Eigen::MatrixXd S = R + B.transpose() * s.X * B;
  s.K = S.llt().solve(B.transpose() * s.X * A);
  return s;
}

Eigen::MatrixXd finite_horizon_lqr_gain(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                                        const Eigen::MatrixXd& R, const Eigen::MatrixXd& QN, int N) {
  Eigen::MatrixXd S = QN;
  Eigen::MatrixXd K;
  for (int k = N - 1; k >= 0; --k) {
    const Eigen::MatrixXd H = R + B.transpose() * S * B;
    K = H.completeOrthogonalDecomposition().solve(B.transpose() * S * A);
    Eigen::MatrixXd Sn = Q + A.transpose() * S * (A - B * K);
    S = 0.5 * (Sn + Sn.transpose());
  }
  return K;
}

DareResult solve_filter_dare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& H, const Eigen::MatrixXd& Q,
                             const Eigen::MatrixXd& R, double tol, int max_iter) {
  const Eigen::Index n = A.rows();
  require_size(A, n, n, "estimator.A");
  require_size(Q, n, n, "estimator.Q");
  require_size(R, H.rows(), H.rows(), "estimator.R");
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  const Eigen::MatrixXd At = A.transpose(), Ht = H.transpose();
  const DareSolution d = solve_dare(At, Ht, Q, R, tol, max_iter);
  DareResult r;
  r.iterations = d.iterations;
  r.converged = d.converged;
  r.P_prior = d.X;
  const Eigen::MatrixXd S = H * r.P_prior * H.transpose() + R;
  r.K = r.P_prior * H.transpose() * S.llt().solve(Eigen::MatrixXd::Identity(S.rows(), S.cols()));
  const Eigen::MatrixXd IKH = I - r.K * H;
  r.P_post = IKH * r.P_prior * IKH.transpose() + r.K * R * r.K.transpose();
  r.P_post = 0.5 * (r.P_post + r.P_post.transpose()).eval();
  return r;
}

Eigen::MatrixXd care_residual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                              const Eigen::MatrixXd& R, const Eigen::MatrixXd& S) {
  return A.transpose() * S + S * A - S * B * R.ldlt().solve(B.transpose() * S) + Q;
}

Eigen::MatrixXd solve_care(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                           const Eigen::MatrixXd& R, const std::string& where) {
  const Eigen::Index n = A.rows();
  const Eigen::MatrixXd G = B * R.ldlt().solve(B.transpose());
  Eigen::MatrixXd Z(2 * n, 2 * n);
  Z << A, -G, -Q, -A.transpose();
  const Eigen::MatrixXd I2 = Eigen::MatrixXd::Identity(2 * n, 2 * n);
  bool converged = false;
  for (int it = 0; it < 100 && !converged; ++it) {
    Eigen::PartialPivLU<Eigen::MatrixXd> lu(Z);
    const double det = std::abs(lu.determinant());
    if (!(det > 0) || !std::isfinite(det))
      throw InputError(where, "LQR design failed: the Hamiltonian is singular (not stabilizable or detectable)");
    const double c = std::pow(det, 1.0 / static_cast<double>(2 * n));
    const Eigen::MatrixXd Zn = 0.5 * (Z / c + c * lu.solve(I2));
    converged = (Zn - Z).lpNorm<1>() <= 1e-13 * Zn.lpNorm<1>();
    Z = Zn;
  }
  if (!converged) throw InputError(where, "LQR design failed: the sign iteration did not converge");
  Eigen::MatrixXd lhs(2 * n, n), rhs(2 * n, n);
  lhs << Z.topRightCorner(n, n), Z.bottomRightCorner(n, n) + Eigen::MatrixXd::Identity(n, n);
  rhs << Z.topLeftCorner(n, n) + Eigen::MatrixXd::Identity(n, n), Z.bottomLeftCorner(n, n);
  Eigen::MatrixXd S = lhs.colPivHouseholderQr().solve(-rhs);
  S = 0.5 * (S + S.transpose()).eval();
  // Newton-Kleinman polish: the Lyapunov equation as an n² linear system (n is small).
  const Eigen::MatrixXd In = Eigen::MatrixXd::Identity(n, n);
  for (int it = 0; it < 3; ++it) {
    const Eigen::MatrixXd K = R.ldlt().solve(B.transpose() * S);
    const Eigen::MatrixXd Ac = A - B * K;
    const Eigen::MatrixXd Qk = Q + K.transpose() * R * K;
    Eigen::MatrixXd L(n * n, n * n);  // vec(Acᵀ S + S Ac) = (I ⊗ Acᵀ + Acᵀ ⊗ I) vec(S)
    for (Eigen::Index i = 0; i < n; ++i)
      for (Eigen::Index j = 0; j < n; ++j) L.block(i * n, j * n, n, n) = In(i, j) * Ac.transpose() + Ac(j, i) * In;
    const Eigen::VectorXd s = L.partialPivLu().solve(-Eigen::Map<const Eigen::VectorXd>(Qk.data(), n * n));
    Eigen::MatrixXd Sn = Eigen::Map<const Eigen::MatrixXd>(s.data(), n, n);
    Sn = 0.5 * (Sn + Sn.transpose()).eval();
    if (!Sn.allFinite()) break;
    if (care_residual(A, B, Q, R, Sn).norm() < care_residual(A, B, Q, R, S).norm()) S = Sn;
  }
  return S;
}

}  // namespace mpc
