// The small dense kernels (engine/src/dense_mv.hpp) in use (the widest variant this CPU runs,
// or the one MPCSTUDIO_KERNELS selects) against Eigen's products, triangular solves and Cholesky
// factor, on sizes that exercise every row block and tail (four-lane vectors: 1..3 leftover
// rows, 4-, 8-, 12- and 16-row blocks; eight-lane vectors in the avx512 variant: 1..7 leftover
// rows, 8-, 16-, 24- and 32-row blocks; column blocks of 1..4, or 1..8 with AVX-512) and on
// sub-blocks with a leading dimension. test_kernel_dispatch.cpp compares the variants.
#include <Eigen/Dense>
#include <catch2/catch.hpp>

#include "mpc/linalg/dense_mv.hpp"

using namespace mpc::detail;

namespace {

/// A lower-triangular n x n matrix with a safe diagonal and an exactly zero strict upper part.
Eigen::MatrixXd lower_factor(int n) {
  Eigen::MatrixXd L = Eigen::MatrixXd::Random(n, n);
  L.triangularView<Eigen::StrictlyUpper>().setZero();
  L.diagonal().array() = L.diagonal().array().abs() + 1.0;
  return L;
}

const int kSizes[] = {1, 2, 3, 4, 5, 7, 8, 9, 12, 15, 16, 17, 23, 24, 30, 31, 33, 40, 47, 49, 57, 65};

}  // namespace

TEST_CASE("gemm_nt: C (=, +=, -=) A B^T with B as rows, columns or a transpose, and its lower triangle", "[dense]") {
  for (int m : kSizes) {
    for (int n : {1, 2, 3, 4, 5, 7, 9, 13}) {
      for (int K : {0, 1, 3, 8, 13}) {
        // Sub-blocks of larger matrices: every kernel must honour its leading dimensions.
        Eigen::MatrixXd Abig = Eigen::MatrixXd::Random(m + 3, K + 1);
        Eigen::MatrixXd Bbig = Eigen::MatrixXd::Random(n + 2, K + 2);
        Eigen::MatrixXd C0 = Eigen::MatrixXd::Random(m + 1, n);
        const auto A = Abig.block(1, 0, m, K);
        const auto B = Bbig.block(2, 1, n, K);
        const Eigen::MatrixXd R = A * B.transpose();
        const double* bptr = &Bbig(2, 1);

        Eigen::MatrixXd C = C0;
        gemm_nt<Store::assign>(m, n, K, &Abig(1, 0), Abig.rows(), bptr, 1, Bbig.rows(), C.data(), C.rows());
        CHECK((C.topRows(m) - R).cwiseAbs().maxCoeff() <= 1e-13);
        CHECK(C.row(m) == C0.row(m));  // nothing outside the block

        C = C0;
        gemm_nt<Store::add>(m, n, K, &Abig(1, 0), Abig.rows(), bptr, 1, Bbig.rows(), C.data(), C.rows());
        CHECK((C.topRows(m) - (C0.topRows(m) + R)).cwiseAbs().maxCoeff() <= 1e-13);

        // B given transposed (Bt is K x n, B(c, k) = Bt(k, c)).
        const Eigen::MatrixXd Bt = B.transpose();
        C = C0;
        gemm_nt<Store::sub>(m, n, K, &Abig(1, 0), Abig.rows(), Bt.data(), Bt.rows(), 1, C.data(), C.rows());
        CHECK((C.topRows(m) - (C0.topRows(m) - R)).cwiseAbs().maxCoeff() <= 1e-13);

        if (m >= n) {
          C = C0;
          gemm_nt<Store::add, true>(m, n, K, &Abig(1, 0), Abig.rows(), bptr, 1, Bbig.rows(), C.data(), C.rows());
          for (int j = 0; j < n; ++j) {
            for (int i = 0; i < m; ++i) {
              const double want = i >= j ? C0(i, j) + R(i, j) : C0(i, j);  // strict upper untouched
              CHECK(std::abs(C(i, j) - want) <= 1e-13);
            }
          }
        }
      }
    }
  }
}

TEST_CASE("gemv_n and gemv_t against Eigen's products", "[dense]") {
  for (int m : kSizes) {
    for (int n : {1, 3, 4, 6, 17}) {
      Eigen::MatrixXd Abig = Eigen::MatrixXd::Random(m + 2, n);
      const auto A = Abig.topRows(m);
      const Eigen::VectorXd x = Eigen::VectorXd::Random(n), xt = Eigen::VectorXd::Random(m);
      const Eigen::VectorXd y0 = Eigen::VectorXd::Random(m), yt0 = Eigen::VectorXd::Random(n);
      Eigen::VectorXd y = y0, yt = yt0;
      gemv_n<Store::assign>(m, n, Abig.data(), Abig.rows(), x.data(), y.data());
      CHECK((y - A * x).cwiseAbs().maxCoeff() <= 1e-13);
      y = y0;
      gemv_n<Store::sub>(m, n, Abig.data(), Abig.rows(), x.data(), y.data());
      CHECK((y - (y0 - A * x)).cwiseAbs().maxCoeff() <= 1e-13);
      gemv_t<Store::add>(m, n, Abig.data(), Abig.rows(), xt.data(), yt.data());
      CHECK((yt - (yt0 + A.transpose() * xt)).cwiseAbs().maxCoeff() <= 1e-13);
      gemv_t<Store::assign>(m, n, Abig.data(), Abig.rows(), xt.data(), yt.data());
      CHECK((yt - A.transpose() * xt).cwiseAbs().maxCoeff() <= 1e-13);
    }
  }
}

TEST_CASE("trmm_rl: C = A L with L lower triangular, inside larger storage", "[dense]") {
  for (int n : kSizes) {
    for (int m : {1, 3, 8, 13, 30}) {
      Eigen::MatrixXd big = Eigen::MatrixXd::Random(n + 2, n + 1);
      const Eigen::MatrixXd L = lower_factor(n);
      big.block(2, 1, n, n) = L;
      const Eigen::MatrixXd Abig = Eigen::MatrixXd::Random(m + 1, n);
      Eigen::MatrixXd C = Eigen::MatrixXd::Random(m + 3, n);
      const Eigen::MatrixXd C0 = C;
      trmm_rl(m, n, Abig.data(), Abig.rows(), &big(2, 1), big.rows(), C.data(), C.rows());
      CHECK((C.topRows(m) - Abig.topRows(m) * L).cwiseAbs().maxCoeff() <= 1e-12);
      CHECK(C.bottomRows(3) == C0.bottomRows(3));  // nothing outside the block
    }
  }
}

TEST_CASE("Triangular products and solves with L and its transpose", "[dense]") {
  for (int n : kSizes) {
    // L inside a larger matrix (leading dimension n + 3); the strict upper triangle of the
    // block is zero, as the kernels require, the rest of the storage is garbage.
    Eigen::MatrixXd big = Eigen::MatrixXd::Random(n + 3, n + 1);
    const Eigen::MatrixXd L = lower_factor(n);
    big.block(3, 1, n, n) = L;
    const double* l = &big(3, 1);
    const Eigen::Index ld = big.rows();
    const Eigen::VectorXd x = Eigen::VectorXd::Random(n), y0 = Eigen::VectorXd::Random(n);

    Eigen::VectorXd y = y0;
    trmv_ln<Store::assign>(n, l, ld, x.data(), y.data());
    CHECK((y - L * x).cwiseAbs().maxCoeff() <= 1e-12);
    y = y0;
    trmv_ln<Store::sub>(n, l, ld, x.data(), y.data());
    CHECK((y - (y0 - L * x)).cwiseAbs().maxCoeff() <= 1e-12);
    trmv_lt<Store::assign>(n, l, ld, x.data(), y.data());
    CHECK((y - L.transpose() * x).cwiseAbs().maxCoeff() <= 1e-12);

    y = x;
    trsv_ln(n, l, ld, y.data());
    CHECK((L * y - x).cwiseAbs().maxCoeff() <= 1e-10);
    y = x;
    trsv_lt(n, l, ld, y.data());
    CHECK((L.transpose() * y - x).cwiseAbs().maxCoeff() <= 1e-10);

    // With the inverse diagonal supplied (multiplications instead of divisions).
    const Eigen::VectorXd inv = L.diagonal().cwiseInverse();
    y = x;
    trsv_ln(n, l, ld, y.data(), inv.data());
    CHECK((L * y - x).cwiseAbs().maxCoeff() <= 1e-10);
    y = x;
    trsv_lt(n, l, ld, y.data(), inv.data());
    CHECK((L.transpose() * y - x).cwiseAbs().maxCoeff() <= 1e-10);
  }
}

TEST_CASE("potrf_l: in-place Cholesky factor, whole or its first columns, and a failed pivot", "[dense]") {
  for (int m : kSizes) {
    const Eigen::MatrixXd G = Eigen::MatrixXd::Random(m, m);
    const Eigen::MatrixXd W = G * G.transpose() + static_cast<double>(m) * Eigen::MatrixXd::Identity(m, m);
    const Eigen::MatrixXd Lref = W.llt().matrixL();
    // Stored with garbage in the strict upper triangle, which must be neither read nor written.
    Eigen::MatrixXd S = W;
    S.triangularView<Eigen::StrictlyUpper>().setConstant(7.0);
    Eigen::MatrixXd F = S;
    REQUIRE(potrf_l(m, m, F.data(), F.rows()));
    CHECK((F.triangularView<Eigen::Lower>().toDenseMatrix() - Lref).cwiseAbs().maxCoeff() <= 1e-12);
    CHECK((F.triangularView<Eigen::StrictlyUpper>().toDenseMatrix() -
           S.triangularView<Eigen::StrictlyUpper>().toDenseMatrix())
              .cwiseAbs()
              .maxCoeff() == 0.0);

    // The diagonal blocks' inverses (written with AVX-512, where the triangular solves then
    // multiply by them): the solves with the factor must still be exact.
    {
      std::vector<double> blocks(static_cast<std::size_t>(inv_blocks_size(m)), 0.0);
      Eigen::VectorXd inv(m);
      F = S;
      REQUIRE(potrf_l(m, m, F.data(), F.rows(), nullptr, 0, 0, inv.data(), blocks.data()));
      CHECK((F.triangularView<Eigen::Lower>().toDenseMatrix() - Lref).cwiseAbs().maxCoeff() <= 1e-12);
      const Eigen::VectorXd x = Eigen::VectorXd::Random(m);
      Eigen::VectorXd y = x;
      trsv_ln(m, F.data(), F.rows(), y.data(), inv.data(), blocks.data());
      CHECK((Lref * y - x).cwiseAbs().maxCoeff() <= 1e-10);
      y = x;
      trsv_lt(m, F.data(), F.rows(), y.data(), inv.data(), blocks.data());
      CHECK((Lref.transpose() * y - x).cwiseAbs().maxCoeff() <= 1e-10);
      for (int j = 0; dense_kernels().inv_blocks && j < m;
           j += 8) {  // L_bb L_bb⁻¹ = I, and the second matrix is its transpose
        const int nb = std::min(8, m - j);
        const Eigen::Map<const Eigen::Matrix<double, 8, 8>> Bi(blocks.data() + j / 8 * kInvBlock);
        const Eigen::Map<const Eigen::Matrix<double, 8, 8>> Bt(blocks.data() + j / 8 * kInvBlock + 64);
        CHECK((Lref.block(j, j, nb, nb) * Bi.topLeftCorner(nb, nb) - Eigen::MatrixXd::Identity(nb, nb))
                  .cwiseAbs()
                  .maxCoeff() <= 1e-12);
        CHECK((Bt - Bi.transpose()).cwiseAbs().maxCoeff() == 0.0);
        if (nb < 8)
          CHECK(Bi.bottomRows(8 - nb).cwiseAbs().maxCoeff() + Bi.rightCols(8 - nb).cwiseAbs().maxCoeff() == 0.0);
      }
    }

    // First k columns: L_11 and L_21 = W_21 L_11^-T, the trailing block left as it was.
    for (int k : {1, 3, 4, 5, 8, 9}) {
      if (k >= m) continue;
      F = S;
      Eigen::VectorXd inv = Eigen::VectorXd::Constant(m, -3.0);  // -3: not written
      REQUIRE(potrf_l(m, k, F.data(), F.rows(), nullptr, 0, 0, inv.data()));
      double err = 0.0;
      for (int j = 0; j < k; ++j)
        for (int i = j; i < m; ++i) err = std::max(err, std::abs(F(i, j) - Lref(i, j)));
      CHECK(err <= 1e-12);
      // The inverse diagonal of the factored columns only.
      CHECK((inv.head(k) - F.diagonal().head(k).cwiseInverse()).cwiseAbs().maxCoeff() <= 1e-15);
      CHECK((inv.tail(m - k).array() == -3.0).all());
      CHECK(F.bottomRightCorner(m - k, m - k) == S.bottomRightCorner(m - k, m - k));
      // A panel's factor (the first k columns) with its blocks' inverses: solves with L_11.
      std::vector<double> blocks(static_cast<std::size_t>(inv_blocks_size(k)), 0.0);
      F = S;
      REQUIRE(potrf_l(m, k, F.data(), F.rows(), nullptr, 0, 0, inv.data(), blocks.data()));
      const Eigen::MatrixXd L11 = Lref.topLeftCorner(k, k);
      const Eigen::VectorXd x = Eigen::VectorXd::Random(k);
      Eigen::VectorXd y = x;
      trsv_ln(k, F.data(), F.rows(), y.data(), inv.data(), blocks.data());
      CHECK((L11 * y - x).cwiseAbs().maxCoeff() <= 1e-10);
      y = x;
      trsv_lt(k, F.data(), F.rows(), y.data(), inv.data(), blocks.data());
      CHECK((L11.transpose() * y - x).cwiseAbs().maxCoeff() <= 1e-10);
    }

    // With the rank update fused: the factor of S + M Mᵀ.
    for (int K : {1, 6}) {
      const Eigen::MatrixXd M = Eigen::MatrixXd::Random(m + 2, K);  // m rows used, ld m + 2
      const Eigen::MatrixXd Lm = (W + M.topRows(m) * M.topRows(m).transpose()).llt().matrixL();
      F = S;
      REQUIRE(potrf_l(m, m, F.data(), F.rows(), M.data(), M.rows(), K));
      CHECK((F.triangularView<Eigen::Lower>().toDenseMatrix() - Lm).cwiseAbs().maxCoeff() <= 1e-12);
    }

    // Not positive definite: the last pivot is negative.
    if (m >= 2) {
      Eigen::MatrixXd Bad = W;
      Bad(m - 1, m - 1) = -1.0;
      CHECK_FALSE(potrf_l(m, m, Bad.data(), Bad.rows()));
    }
  }
}
