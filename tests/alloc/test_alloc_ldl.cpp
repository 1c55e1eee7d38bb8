// The sparse LDLᵀ refactorization and solve allocate nothing after analyze(), for the
// up-looking (simplicial) and the supernodal factorization.
#include <catch2/catch.hpp>
#include <random>

#include "alloc_counter.hpp"
#include "mpc/linalg/ldl.hpp"

namespace {

/// Analyzes K (dense, symmetric quasi-definite) with `method`, then counts the allocations of
/// factor(K), factor(2 K) and one solve of 2 K b = 1; checks none happened, that both
/// factorizations succeeded and that the solve is right to `tol`.
void check_refactor_and_solve(const Eigen::MatrixXd& K, mpc::SparseLdl::Method method, double tol) {
  const Eigen::MatrixXd U = K.triangularView<Eigen::Upper>();
  mpc::SparseMatrix S = U.sparseView();
  S.makeCompressed();
  mpc::SparseLdl ldl;
  ldl.set_method(method);
  ldl.analyze(S);
  const Eigen::Index n = K.rows();
  Eigen::VectorXd b = Eigen::VectorXd::Ones(n);
  bool ok = false;
  std::size_t allocations = 0;
  {
    mpc::test::AllocationCounter c;
    ok = ldl.factor(S);
    S.coeffs() *= 2.0;
    ok = ok && ldl.factor(S);
    ldl.solve_in_place(b);
    allocations = c.count();
  }
  CHECK(allocations == 0);
  REQUIRE(ok);
  if (method != mpc::SparseLdl::Method::automatic) CHECK(ldl.method() == method);
  CHECK((2.0 * K * b - Eigen::VectorXd::Ones(n)).lpNorm<Eigen::Infinity>() < tol);
}

}  // namespace

TEST_CASE("LDL refactor and solve allocate nothing", "[alloc][ldl]") {
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(6, 6);
  K.topLeftCorner(3, 3) << 4, 1, 0, 1, 3, 1, 0, 1, 2;
  K.bottomRightCorner(3, 3) = -Eigen::MatrixXd::Identity(3, 3);
  K(0, 3) = K(3, 0) = 1.0;
  K(2, 5) = K(5, 2) = 0.5;
  check_refactor_and_solve(K, mpc::SparseLdl::Method::automatic, 1e-12);
}

TEST_CASE("LDL supernodal refactor and solve allocate nothing", "[alloc][ldl]") {
  // A dense 60 x 60 block with a sparse coupling: supernodes wider than one panel.
  const int n = 60, m = 30;
  std::mt19937 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::MatrixXd M(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) M(i, j) = normal(rng);
  }
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + m, n + m);
  K.topLeftCorner(n, n) = M.transpose() * M + Eigen::MatrixXd::Identity(n, n);
  for (int i = 0; i < m; ++i) {
    K(n + i, n + i) = -1.0;
    K(2 * i, n + i) = K(n + i, 2 * i) = 1.0;
  }
  check_refactor_and_solve(K, mpc::SparseLdl::Method::supernodal, 1e-10);
}
