// Shared test utilities: random convex QPs.
#include "test_helpers.hpp"

#include <algorithm>
#include <numeric>
#include <vector>

namespace mpc::test {

Qp random_qp(int n, int m, unsigned seed, double density, double equality_fraction) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);

  // P = MᵀM + δI with M sparse (n x n), δ = 1e-2: positive definite, so the QP is bounded.
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (unit(rng) < density) M(i, j) = normal(rng);
    }
  }
  const Eigen::MatrixXd P_dense = M.transpose() * M + 1e-2 * Eigen::MatrixXd::Identity(n, n);
  Qp qp;
  const Eigen::MatrixXd P_upper = P_dense.triangularView<Eigen::Upper>();
  qp.P = P_upper.sparseView();
  qp.P.makeCompressed();
  qp.q = Eigen::VectorXd(n);
  for (int j = 0; j < n; ++j) qp.q[j] = normal(rng);

  // A sparse (m x n), at least one entry per row.
  Eigen::MatrixXd A_dense = Eigen::MatrixXd::Zero(m, n);
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < n; ++j) {
      if (unit(rng) < density) A_dense(i, j) = normal(rng);
    }
    if (n > 0 && A_dense.row(i).isZero(0.0)) {
      A_dense(i, static_cast<int>(unit(rng) * n) % n) = normal(rng);
    }
  }
  qp.A = A_dense.sparseView();
  qp.A.makeCompressed();

  // Bounds around A x_f: the QP is feasible at x_f. Some rows one-sided, a given share equalities.
  Eigen::VectorXd x_f(n);
  for (int j = 0; j < n; ++j) x_f[j] = normal(rng);
  const Eigen::VectorXd Ax = A_dense * x_f;
  qp.l = Eigen::VectorXd(m);
  qp.u = Eigen::VectorXd(m);
  std::vector<int> rows(static_cast<std::size_t>(m));
  std::iota(rows.begin(), rows.end(), 0);
  std::shuffle(rows.begin(), rows.end(), rng);
  const int n_eq = static_cast<int>(equality_fraction * m + 0.5);
  for (int k = 0; k < m; ++k) {
    const int i = rows[static_cast<std::size_t>(k)];
    if (k < n_eq) {
      qp.l[i] = qp.u[i] = Ax[i];
      continue;
    }
    qp.l[i] = Ax[i] - unit(rng);
    qp.u[i] = Ax[i] + unit(rng);
    const double side = unit(rng);
    if (side < 0.15)
      qp.l[i] = -kInfinity;
    else if (side < 0.3)
      qp.u[i] = kInfinity;
  }
  return qp;
}

}  // namespace mpc::test
