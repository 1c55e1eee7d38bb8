// The dense kernels' variants (engine/src/dense_kernels.cpp): every variant this CPU runs gives
// the generic variant's results within rounding, on sizes that exercise each variant's row
// blocks and tails (1..3 and 1..7 leftover rows, 4- to 32-row blocks, 1..8 column blocks) and
// inside larger storage (entries outside the block untouched), and the variant in use is the
// one MPCSTUDIO_KERNELS selects.
#include <Eigen/Dense>
#include <catch2/catch.hpp>
#include <cstdlib>
#include <string>
#include <vector>

#include "mpc/linalg/dense_mv.hpp"
#include "mpc/linalg/kernels.hpp"

using namespace mpc::detail;

namespace {

const int kSizes[] = {1, 2, 3, 4, 5, 7, 8, 9, 11, 12, 15, 16, 17, 23, 24, 25, 31, 32, 33, 40, 47, 57, 65};

/// Lower-triangular n x n with a safe diagonal and an exactly zero strict upper part, stored at
/// (2, 1) of a larger matrix whose other entries are garbage.
Eigen::MatrixXd lower_in_storage(int n) {
  Eigen::MatrixXd big = Eigen::MatrixXd::Random(n + 3, n + 2);
  Eigen::MatrixXd L = Eigen::MatrixXd::Random(n, n);
  L.triangularView<Eigen::StrictlyUpper>().setZero();
  L.diagonal().array() = L.diagonal().array().abs() + 1.0;
  big.block(2, 1, n, n) = L;
  return big;
}

double maxdiff(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) { return (a - b).cwiseAbs().maxCoeff(); }

const DenseKernels& generic() { return *dense_kernel_variants().front(); }

}  // namespace

TEST_CASE("The generic kernel variant is always there and comes first", "[dense][kernels]") {
  REQUIRE(!dense_kernel_variants().empty());
  CHECK(std::string(generic().name) == "generic");
  CHECK_FALSE(generic().inv_blocks);
  for (const DenseKernels* k : dense_kernel_variants()) {
    INFO(k->name);
    CHECK(k->potrf_l != nullptr);
    CHECK(k->trmm_rl != nullptr);
    CHECK(k->inv_blocks == (std::string(k->name) == "avx512"));
  }
}

TEST_CASE("dense_kernels_for: MPCSTUDIO_KERNELS caps the variant at the one it names", "[dense][kernels]") {
  const auto all = dense_kernel_variants();
  CHECK(dense_kernels_for(nullptr) == all.back());
  CHECK(dense_kernels_for("") == all.back());
  CHECK(dense_kernels_for("auto") == all.back());
  CHECK(dense_kernels_for("generic") == all.front());
  CHECK(dense_kernels_for("avx") == nullptr);
  CHECK(dense_kernels_for("GENERIC") == nullptr);
  // avx2 never selects avx512; each name selects itself where the CPU runs it.
  CHECK(std::string(dense_kernels_for("avx2")->name) != "avx512");
  for (const DenseKernels* k : all) CHECK(dense_kernels_for(k->name) == k);
}

TEST_CASE("The kernels in use are the ones MPCSTUDIO_KERNELS selects", "[dense][kernels]") {
  const char* env = std::getenv("MPCSTUDIO_KERNELS");
  const DenseKernels* want = dense_kernels_for(env);
  if (want == nullptr) want = dense_kernels_for(nullptr);  // unknown value: the widest
  CHECK(&dense_kernels() == want);
  CHECK(std::string(mpc::dense_kernels_name()) == want->name);
  if (env != nullptr && std::string(env) == "generic") CHECK(std::string(mpc::dense_kernels_name()) == "generic");
}

TEST_CASE("Every kernel variant agrees with the generic one", "[dense][kernels]") {
  const DenseKernels& g = generic();
  for (const DenseKernels* kp : dense_kernel_variants()) {
    const DenseKernels& k = *kp;
    INFO("variant " << k.name);
    for (int m : kSizes) {
      INFO("m " << m);
      // gemv_n / gemv_t, every Store, on a block of larger storage.
      for (int n : {1, 2, 3, 4, 5, 8, 9, 17}) {
        const Eigen::MatrixXd A = Eigen::MatrixXd::Random(m + 3, n);
        const Eigen::VectorXd x = Eigen::VectorXd::Random(std::max(m, n));
        const Eigen::VectorXd y0 = Eigen::VectorXd::Random(std::max(m, n) + 2);
        for (int s = 0; s < 3; ++s) {
          Eigen::VectorXd yg = y0, yk = y0;
          g.gemv_n[s](m, n, A.data(), A.rows(), x.data(), yg.data());
          k.gemv_n[s](m, n, A.data(), A.rows(), x.data(), yk.data());
          CHECK(maxdiff(yg, yk) <= 1e-13);
          CHECK(yk.tail(y0.size() - m) == y0.tail(y0.size() - m));
          yg = y0;
          yk = y0;
          g.gemv_t[s](m, n, A.data(), A.rows(), x.data(), yg.data());
          k.gemv_t[s](m, n, A.data(), A.rows(), x.data(), yk.data());
          CHECK(maxdiff(yg, yk) <= 1e-13);
          CHECK(yk.tail(y0.size() - n) == y0.tail(y0.size() - n));
        }
      }
      // gemm_nt, every Store, whole and lower, B as rows of a larger matrix.
      for (int n : {1, 2, 3, 4, 5, 7, 8, 9, 13}) {
        for (int K : {0, 1, 3, 8, 13}) {
          const Eigen::MatrixXd A = Eigen::MatrixXd::Random(m + 3, K + 1);
          const Eigen::MatrixXd B = Eigen::MatrixXd::Random(n + 2, K + 2);
          const Eigen::MatrixXd C0 = Eigen::MatrixXd::Random(m + 1, n);
          for (int s = 0; s < 3; ++s) {
            for (int lower = 0; lower < 2; ++lower) {
              if (lower && m < n) continue;
              Eigen::MatrixXd Cg = C0, Ck = C0;
              g.gemm_nt[s][lower](m, n, K, &A(1, 0), A.rows(), &B(2, 1), 1, B.rows(), Cg.data(), Cg.rows());
              k.gemm_nt[s][lower](m, n, K, &A(1, 0), A.rows(), &B(2, 1), 1, B.rows(), Ck.data(), Ck.rows());
              CHECK(maxdiff(Cg, Ck) <= 1e-13);
              CHECK(Ck.row(m) == C0.row(m));
              if (lower) {
                for (int j = 0; j < n; ++j)
                  for (int i = 0; i < j; ++i) CHECK(Ck(i, j) == C0(i, j));
              }
            }
          }
        }
      }
    }
    for (int n : kSizes) {
      INFO("n " << n);
      const Eigen::MatrixXd big = lower_in_storage(n);
      const double* l = &big(2, 1);
      const Eigen::Index ld = big.rows();
      const Eigen::VectorXd x = Eigen::VectorXd::Random(n), y0 = Eigen::VectorXd::Random(n + 2);
      for (int s = 0; s < 3; ++s) {
        Eigen::VectorXd yg = y0, yk = y0;
        g.trmv_ln[s](n, l, ld, x.data(), yg.data());
        k.trmv_ln[s](n, l, ld, x.data(), yk.data());
        CHECK(maxdiff(yg, yk) <= 1e-12);
        CHECK(yk.tail(2) == y0.tail(2));
        yg = y0;
        yk = y0;
        g.trmv_lt[s](n, l, ld, x.data(), yg.data());
        k.trmv_lt[s](n, l, ld, x.data(), yk.data());
        CHECK(maxdiff(yg, yk) <= 1e-12);
        CHECK(yk.tail(2) == y0.tail(2));
      }
      // trmm_rl: C = A L.
      for (int m : {1, 3, 8, 13, 30}) {
        const Eigen::MatrixXd A = Eigen::MatrixXd::Random(m + 1, n);
        const Eigen::MatrixXd C0 = Eigen::MatrixXd::Random(m + 2, n);
        Eigen::MatrixXd Cg = C0, Ck = C0;
        g.trmm_rl(m, n, A.data(), A.rows(), l, ld, Cg.data(), Cg.rows());
        k.trmm_rl(m, n, A.data(), A.rows(), l, ld, Ck.data(), Ck.rows());
        CHECK(maxdiff(Cg, Ck) <= 1e-12);
        CHECK(Ck.bottomRows(2) == C0.bottomRows(2));
      }
      // Solves without and with the inverse diagonal.
      const Eigen::VectorXd inv = big.block(2, 1, n, n).diagonal().cwiseInverse();
      for (const double* id : {static_cast<const double*>(nullptr), inv.data()}) {
        Eigen::VectorXd yg = x, yk = x;
        g.trsv_ln(n, l, ld, yg.data(), id, nullptr);
        k.trsv_ln(n, l, ld, yk.data(), id, nullptr);
        CHECK(maxdiff(yg, yk) <= 1e-10 * (1.0 + yg.cwiseAbs().maxCoeff()));
        yg = x;
        yk = x;
        g.trsv_lt(n, l, ld, yg.data(), id, nullptr);
        k.trsv_lt(n, l, ld, yk.data(), id, nullptr);
        CHECK(maxdiff(yg, yk) <= 1e-10 * (1.0 + yg.cwiseAbs().maxCoeff()));
      }
    }
    // potrf_l: whole, with the rank update, first columns, with each variant's inv_blocks and
    // the solves that use them; a failed pivot fails in every variant.
    for (int m : kSizes) {
      INFO("potrf m " << m);
      const Eigen::MatrixXd G = Eigen::MatrixXd::Random(m, m);
      Eigen::MatrixXd W = G * G.transpose() + static_cast<double>(m) * Eigen::MatrixXd::Identity(m, m);
      W.triangularView<Eigen::StrictlyUpper>().setConstant(7.0);  // neither read nor written
      const Eigen::MatrixXd M = Eigen::MatrixXd::Random(m + 2, 5);
      for (int ncols : {m, std::min(m, 1), std::min(m, 5), std::min(m, 9)}) {
        for (int K : {0, 5}) {
          Eigen::MatrixXd Fg = W, Fk = W;
          Eigen::VectorXd ig = Eigen::VectorXd::Constant(m, -3.0), ik = ig;
          std::vector<double> bg(static_cast<std::size_t>(inv_blocks_size(ncols)), 0.0), bk = bg;
          REQUIRE(g.potrf_l(m, ncols, Fg.data(), Fg.rows(), M.data(), M.rows(), K, ig.data(), bg.data()));
          REQUIRE(k.potrf_l(m, ncols, Fk.data(), Fk.rows(), M.data(), M.rows(), K, ik.data(), bk.data()));
          CHECK(maxdiff(Fg, Fk) <= 1e-12);
          CHECK(maxdiff(ig, ik) <= 1e-14);
          CHECK((ik.tail(m - ncols).array() == -3.0).all());
          CHECK(Fk.triangularView<Eigen::StrictlyUpper>().toDenseMatrix() ==
                W.triangularView<Eigen::StrictlyUpper>().toDenseMatrix());
          if (!k.inv_blocks) CHECK(bk == bg);  // not written
          const Eigen::VectorXd x = Eigen::VectorXd::Random(ncols);
          Eigen::VectorXd yg = x, yk = x;
          g.trsv_ln(ncols, Fg.data(), Fg.rows(), yg.data(), ig.data(), bg.data());
          k.trsv_ln(ncols, Fk.data(), Fk.rows(), yk.data(), ik.data(), bk.data());
          CHECK(maxdiff(yg, yk) <= 1e-12);
          yg = x;
          yk = x;
          g.trsv_lt(ncols, Fg.data(), Fg.rows(), yg.data(), ig.data(), bg.data());
          k.trsv_lt(ncols, Fk.data(), Fk.rows(), yk.data(), ik.data(), bk.data());
          CHECK(maxdiff(yg, yk) <= 1e-12);
        }
      }
      if (m >= 2) {
        Eigen::MatrixXd Bad = W;
        Bad(m - 1, m - 1) = -1.0e6;
        CHECK_FALSE(k.potrf_l(m, m, Bad.data(), Bad.rows(), nullptr, 0, 0, nullptr, nullptr));
      }
    }
  }
}
