// Sparse LDLᵀ of quasi-definite matrices: solves, refactorization, ordering, inertia.
#include <Eigen/Dense>
#include <catch2/catch.hpp>
#include <random>
#include <vector>

#include "mpc/common/error.hpp"
#include "mpc/linalg/ldl.hpp"

namespace {

using mpc::SparseLdl;
using mpc::SparseMatrix;

/// Random quasi-definite K = [H, Bᵀ; B, −G] (dense, both triangles), (n + m) x (n + m):
/// H = MᵀM + I (n x n, sparse M), B sparse (m x n), G diagonal positive.
Eigen::MatrixXd random_quasi_definite(int n, int m, unsigned seed, double density) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n, n);
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(m, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (unit(rng) < density) M(i, j) = normal(rng);
    }
  }
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < n; ++j) {
      if (unit(rng) < density) B(i, j) = normal(rng);
    }
  }
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + m, n + m);
  K.topLeftCorner(n, n) = M.transpose() * M + Eigen::MatrixXd::Identity(n, n);
  K.bottomLeftCorner(m, n) = B;
  K.topRightCorner(n, m) = B.transpose();
  for (int i = 0; i < m; ++i) K(n + i, n + i) = -(0.1 + unit(rng));
  return K;
}

SparseMatrix upper_of(const Eigen::MatrixXd& K) {
  const Eigen::MatrixXd U = K.triangularView<Eigen::Upper>();
  SparseMatrix S = U.sparseView();
  S.makeCompressed();
  return S;
}

double solve_residual(SparseLdl& ldl, const Eigen::MatrixXd& K, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::VectorXd b(K.rows());
  for (Eigen::Index i = 0; i < b.size(); ++i) b[i] = normal(rng);
  Eigen::VectorXd x = b;
  ldl.solve_in_place(x);
  return (K * x - b).lpNorm<Eigen::Infinity>() / std::max(1.0, b.lpNorm<Eigen::Infinity>());
}

}  // namespace

TEST_CASE("LDL solves random quasi-definite systems", "[ldl]") {
  const auto [n, m, seed] = GENERATE(
      table<int, int, unsigned>({{1, 0, 1u}, {1, 1, 2u}, {5, 3, 3u}, {20, 10, 4u}, {40, 60, 5u}, {80, 30, 6u}}));
  const double density = GENERATE(0.05, 0.3);
  CAPTURE(n, m, seed, density);
  const Eigen::MatrixXd K = random_quasi_definite(n, m, seed, density);
  SparseLdl ldl;
  ldl.analyze(upper_of(K));
  REQUIRE(ldl.factor(upper_of(K)));
  CHECK(ldl.positive_pivots() == n);
  CHECK(ldl.negative_pivots() == m);
  CHECK(solve_residual(ldl, K, seed + 100) < 1e-10);
}

TEST_CASE("LDL refactors new values of the same pattern", "[ldl]") {
  const int n = 30, m = 20;
  const Eigen::MatrixXd K1 = random_quasi_definite(n, m, 11, 0.2);
  // Same pattern, new values: scale H, change the −G diagonal (as a change of ρ does).
  Eigen::MatrixXd K2 = K1;
  K2.topLeftCorner(n, n) *= 3.0;
  K2.topRightCorner(n, m) *= -0.5;
  K2.bottomLeftCorner(m, n) *= -0.5;
  for (int i = 0; i < m; ++i) K2(n + i, n + i) = -1e-3 * (i + 1);
  const SparseMatrix S1 = upper_of(K1);
  const SparseMatrix S2 = upper_of(K2);
  REQUIRE(S1.nonZeros() == S2.nonZeros());

  SparseLdl ldl;
  ldl.analyze(S1);
  CHECK(ldl.same_pattern(S2));
  REQUIRE(ldl.factor(S1));
  CHECK(solve_residual(ldl, K1, 1) < 1e-10);
  REQUIRE(ldl.factor(S2));
  CHECK(solve_residual(ldl, K2, 2) < 1e-10);
  // From the raw value array too, and back to the first values.
  REQUIRE(ldl.factor(S1.valuePtr()));
  CHECK(solve_residual(ldl, K1, 3) < 1e-10);

  // A matrix with one entry more is a different pattern.
  Eigen::MatrixXd K3 = K1;
  bool added = false;
  for (int j = 1; j < n + m && !added; ++j) {
    for (int i = 0; i < j && !added; ++i) {
      if (K3(i, j) == 0.0) {
        K3(i, j) = K3(j, i) = 0.123;
        added = true;
      }
    }
  }
  REQUIRE(added);
  CHECK_FALSE(ldl.same_pattern(upper_of(K3)));
}

TEST_CASE("LDL ordering: AMD removes the fill of an arrow matrix", "[ldl]") {
  // Arrow matrix: dense first row and column, diagonal otherwise. Eliminating node 0 first fills
  // L completely (n(n−1)/2 entries); eliminating it last gives no fill (n − 1 entries).
  const int n = 40;
  Eigen::MatrixXd K = Eigen::MatrixXd::Identity(n, n) * 4.0;
  for (int i = 1; i < n; ++i) K(0, i) = K(i, 0) = 0.1 * i / n;
  K(0, 0) = 100.0;
  const SparseMatrix S = upper_of(K);

  SparseLdl natural;
  natural.analyze(S, SparseLdl::Ordering::natural);
  REQUIRE(natural.factor(S));
  CHECK(natural.nnz_l() == n * (n - 1) / 2);
  CHECK(solve_residual(natural, K, 1) < 1e-12);

  SparseLdl amd;
  amd.analyze(S);
  REQUIRE(amd.factor(S));
  CHECK(amd.nnz_l() == n - 1);
  CHECK(amd.permutation().back() == 0);  // the dense node is the last pivot
  CHECK(solve_residual(amd, K, 2) < 1e-12);
}

TEST_CASE("LDL with a given permutation matches a dense solve", "[ldl]") {
  // A non-trivial permutation on a matrix with distinct values everywhere: a permutation applied
  // on one side only, or inverted, gives a wrong answer here.
  const int n = 12, m = 7;
  const Eigen::MatrixXd K = random_quasi_definite(n, m, 21, 0.5);
  std::vector<int> perm(static_cast<std::size_t>(n + m));
  for (int k = 0; k < n + m; ++k) perm[static_cast<std::size_t>(k)] = (5 * k + 3) % (n + m);  // 5 is coprime to 19
  SparseLdl ldl;
  ldl.analyze(upper_of(K), perm);
  CHECK(ldl.permutation() == perm);
  REQUIRE(ldl.factor(upper_of(K)));
  Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(n + m, -1.0, 2.0);
  Eigen::VectorXd x = b;
  ldl.solve_in_place(x);
  const Eigen::VectorXd x_dense = K.lu().solve(b);
  CHECK((x - x_dense).lpNorm<Eigen::Infinity>() < 1e-10);
  // The pivots are those of the permuted matrix: D(0) is K(perm[0], perm[0]).
  CHECK(ldl.d().front() == Approx(K(perm[0], perm[0])));

  CHECK_THROWS_AS(ldl.analyze(upper_of(K), std::vector<int>{0, 1}), mpc::InputError);
  std::vector<int> repeated = perm;
  repeated[1] = repeated[0];
  CHECK_THROWS_AS(ldl.analyze(upper_of(K), repeated), mpc::InputError);
}

TEST_CASE("LDL reports zero pivots and rejects a lower-triangular input", "[ldl]") {
  Eigen::MatrixXd K(2, 2);
  K << 0.0, 1.0, 1.0, 0.0;  // indefinite but not quasi-definite: a zero first pivot
  SparseLdl ldl;
  ldl.analyze(upper_of(K), SparseLdl::Ordering::natural);
  CHECK_FALSE(ldl.factor(upper_of(K)));
  CHECK_FALSE(ldl.factored());

  const Eigen::MatrixXd full = Eigen::MatrixXd::Ones(3, 3);
  SparseMatrix S = full.sparseView();
  CHECK_THROWS_AS(ldl.analyze(S), mpc::InputError);
}

TEST_CASE("LDL counts pivots of an indefinite matrix by inertia", "[ldl]") {
  // Symmetric with eigenvalues of both signs; every symmetric LDLᵀ has the same pivot signs count.
  Eigen::MatrixXd K(3, 3);
  K << 2.0, 1.0, 0.0, 1.0, -3.0, 1.0, 0.0, 1.0, 1.0;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(K);
  const int positive = static_cast<int>((eig.eigenvalues().array() > 0).count());
  SparseLdl ldl;
  ldl.analyze(upper_of(K));
  REQUIRE(ldl.factor(upper_of(K)));
  CHECK(ldl.positive_pivots() == positive);
  CHECK(ldl.negative_pivots() == 3 - positive);
  CHECK(solve_residual(ldl, K, 5) < 1e-12);
}

TEST_CASE("LDL supernodal factorization matches the simplicial one", "[ldl]") {
  // Sparse and denser patterns; the dense H block of the last case makes supernodes wider than
  // the panel and the cache blocks of the dense products.
  const auto [n, m, seed, density] = GENERATE(table<int, int, unsigned, double>({{1, 0, 31u, 0.5},
                                                                                 {5, 3, 32u, 0.3},
                                                                                 {40, 60, 33u, 0.05},
                                                                                 {80, 30, 34u, 0.3},
                                                                                 {120, 90, 35u, 0.1},
                                                                                 {300, 40, 36u, 0.9}}));
  CAPTURE(n, m, seed, density);
  const Eigen::MatrixXd K = random_quasi_definite(n, m, seed, density);
  const SparseMatrix S = upper_of(K);
  SparseLdl simplicial;
  simplicial.set_method(SparseLdl::Method::simplicial);
  simplicial.analyze(S);
  REQUIRE(simplicial.method() == SparseLdl::Method::simplicial);
  CHECK(simplicial.supernodes() == 0);
  REQUIRE(simplicial.factor(S));

  SparseLdl supernodal;
  supernodal.set_method(SparseLdl::Method::supernodal);
  supernodal.analyze(S);
  REQUIRE(supernodal.method() == SparseLdl::Method::supernodal);
  CHECK(supernodal.supernodes() >= 1);
  CHECK(supernodal.supernodes() <= n + m);
  CHECK(supernodal.nnz_l() == simplicial.nnz_l());
  CHECK(supernodal.permutation() == simplicial.permutation());
  REQUIRE(supernodal.factor(S));
  CHECK(supernodal.positive_pivots() == n);
  CHECK(supernodal.negative_pivots() == m);
  // Same factorization (unique for a fixed pivot order): the same D.
  for (int k = 0; k < n + m; ++k) {
    CHECK(supernodal.d()[static_cast<std::size_t>(k)] ==
          Approx(simplicial.d()[static_cast<std::size_t>(k)]).epsilon(1e-9).margin(1e-12));
  }
  CHECK(solve_residual(supernodal, K, seed + 7) < 1e-10);

  // Refactor with new values of the same pattern (as a change of ρ, δ does).
  Eigen::MatrixXd K2 = K;
  K2.topLeftCorner(n, n) *= 2.0;
  for (int i = 0; i < m; ++i) K2(n + i, n + i) *= 1e-2;
  REQUIRE(supernodal.factor(upper_of(K2)));
  CHECK(solve_residual(supernodal, K2, seed + 8) < 1e-10);
}

TEST_CASE("LDL picks the supernodal method for large fill and reports its zero pivots", "[ldl]") {
  // A dense 400 x 400 block: Σ_j |L_{*j}|² ≈ 400³/3 ≥ kSupernodalWork.
  const Eigen::MatrixXd K = random_quasi_definite(380, 20, 41, 1.0);
  SparseLdl ldl;
  ldl.analyze(upper_of(K));
  CHECK(ldl.method() == SparseLdl::Method::supernodal);
  REQUIRE(ldl.factor(upper_of(K)));
  CHECK(ldl.positive_pivots() == 380);
  CHECK(ldl.negative_pivots() == 20);
  CHECK(solve_residual(ldl, K, 42) < 1e-10);

  SparseLdl small;
  small.analyze(upper_of(random_quasi_definite(20, 10, 43, 0.3)));
  CHECK(small.method() == SparseLdl::Method::simplicial);

  Eigen::MatrixXd Z(2, 2);
  Z << 0.0, 1.0, 1.0, 0.0;
  SparseLdl zero;
  zero.set_method(SparseLdl::Method::supernodal);
  zero.analyze(upper_of(Z), SparseLdl::Ordering::natural);
  CHECK_FALSE(zero.factor(upper_of(Z)));
  CHECK_FALSE(zero.factored());
}
