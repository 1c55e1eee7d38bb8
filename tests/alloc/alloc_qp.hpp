#pragma once
// A small random convex QP for the allocation tests (this binary has no test helpers).
#include <random>

#include "mpc/qp/qp.hpp"

namespace mpc::test {

/// P = MᵀM + 0.1 I (M 30 % dense), A (30 % dense plus one entry per row), boxes of width 1
/// around A x_f for a random x_f; row 0 an equality, row 1 without upper side, and with
/// `free_row` row 2 free on both sides.
inline mpc::Qp small_qp(int n, int m, unsigned seed, bool free_row = false) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Eigen::MatrixXd M(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) M(i, j) = unit(rng) < 0.3 ? normal(rng) : 0.0;
  }
  const Eigen::MatrixXd P = M.transpose() * M + 0.1 * Eigen::MatrixXd::Identity(n, n);
  const Eigen::MatrixXd P_upper = P.triangularView<Eigen::Upper>();
  Eigen::MatrixXd A(m, n);
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < n; ++j) A(i, j) = (unit(rng) < 0.3 || j == i % n) ? normal(rng) : 0.0;
  }
  mpc::Qp qp;
  qp.P = P_upper.sparseView();
  qp.A = A.sparseView();
  qp.P.makeCompressed();
  qp.A.makeCompressed();
  qp.q = Eigen::VectorXd(n);
  for (int j = 0; j < n; ++j) qp.q[j] = normal(rng);
  Eigen::VectorXd x_f(n);
  for (int j = 0; j < n; ++j) x_f[j] = normal(rng);
  const Eigen::VectorXd Ax = A * x_f;
  qp.l = Ax.array() - 0.5;
  qp.u = Ax.array() + 0.5;
  qp.l[0] = qp.u[0] = Ax[0];
  qp.u[1] = mpc::kInfinity;
  if (free_row) {
    qp.l[2] = -mpc::kInfinity;
    qp.u[2] = mpc::kInfinity;
  }
  return qp;
}

}  // namespace mpc::test
