// QP sequence files (Matrix Market reading/writing, errors with file:line), recording a
// session's QPs, replaying them through a solver, and the test-set success criterion.
#include <unistd.h>

#include <atomic>
#include <catch2/catch.hpp>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "mpc/bench/qp_bench.hpp"
#include "mpc/common/error.hpp"
#include "mpc/control/controller.hpp"
#include "mpc/io/qp_io.hpp"
#include "mpc/io/qp_record.hpp"
#include "mpc/session/build_scenario.hpp"
#include "mpc/solvers/admm.hpp"
#include "session_fixtures.hpp"
#include "test_helpers.hpp"

namespace {

namespace fs = std::filesystem;
using namespace mpc;

/// A fresh empty folder under the system temporary directory, removed at scope exit.
struct TempDir {
  fs::path path;
  TempDir() {
    static std::atomic<int> counter{0};
    path =
        fs::temp_directory_path() / ("mpcstudio_qp_io_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  std::string file(const std::string& name) const { return (path / name).string(); }
  void write(const std::string& name, const std::string& text) const {
    std::ofstream(path / name, std::ios::binary) << text;
  }
};

const std::string kMaros = mpc::test::maros_meszaros_dir();

template <class Derived>
bool same_bits(const Eigen::DenseBase<Derived>& a, const Eigen::DenseBase<Derived>& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  const Eigen::MatrixXd A = a, B = b;
  return std::memcmp(A.data(), B.data(), sizeof(double) * static_cast<std::size_t>(A.size())) == 0;
}

bool same_csc(const SparseMatrix& a, const SparseMatrix& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols() || a.nonZeros() != b.nonZeros()) return false;
  if (!a.isCompressed() || !b.isCompressed()) return false;
  const auto nnz = static_cast<std::size_t>(a.nonZeros());
  return std::memcmp(a.outerIndexPtr(), b.outerIndexPtr(), sizeof(int) * static_cast<std::size_t>(a.cols() + 1)) == 0 &&
         std::memcmp(a.innerIndexPtr(), b.innerIndexPtr(), sizeof(int) * nnz) == 0 &&
         std::memcmp(a.valuePtr(), b.valuePtr(), sizeof(double) * nnz) == 0;
}

/// The message of the InputError `f` throws ("" if it throws none).
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

/// A sequence folder with a valid 2-variable, 1-row QP except for the files given.
void write_small_qp(const TempDir& d) {
  d.write("P.mtx", "%%MatrixMarket matrix coordinate real symmetric\n2 2 3\n1 1 4\n2 1 1\n2 2 2\n");
  d.write("A.mtx", "%%MatrixMarket matrix coordinate real general\n1 2 2\n1 1 1\n1 2 1\n");
  d.write("q.mtx", "%%MatrixMarket matrix array real general\n2 1\n1\n1\n");
  d.write("l.mtx", "%%MatrixMarket matrix array real general\n1 1\n1\n");
  d.write("u.mtx", "%%MatrixMarket matrix array real general\n1 1\n1\n");
}

/// The tiny committed sequence: a double integrator (position, velocity; force), N = 3,
/// |u| ≤ 1, |velocity| ≤ 0.5, three closed-loop steps from x = (1, 0) towards 0.
QpSequence make_small_mpc_sequence() {
  MpcProblem p;
  const double dt = 0.1;
  p.model.A = (Eigen::Matrix2d() << 1, dt, 0, 1).finished();
  p.model.B = (Eigen::Vector2d() << 0.5 * dt * dt, dt).finished();
  p.model.c = Eigen::Vector2d::Zero();
  p.model.dt = dt;
  p.model.state_names = {"position", "velocity"};
  p.model.input_names = {"force"};
  p.horizon = 3;
  p.Q = Eigen::Vector2d(10, 1).asDiagonal();
  p.QN = 10 * p.Q;
  p.R = Eigen::MatrixXd::Constant(1, 1, 0.1);
  p.x_min = Eigen::Vector2d(-1e30, -0.5);
  p.x_max = Eigen::Vector2d(1e30, 0.5);
  p.u_min = Eigen::VectorXd::Constant(1, -1);
  p.u_max = Eigen::VectorXd::Constant(1, 1);
  AdmmSettings s;
  s.eps_abs = s.eps_rel = 1e-8;
  s.max_iter = 100000;
  MpcController c(p, make_admm_solver(s));
  const int steps = 3;
  QpSequence seq;
  seq.name = "double_integrator_N3";
  const SparseLayout& L = c.builder().layout();
  seq.q.resize(L.n(), steps);
  seq.l.resize(L.m(), steps);
  seq.u.resize(L.m(), steps);
  Eigen::VectorXd x = Eigen::Vector2d(1, 0);
  const Eigen::MatrixXd x_ref = Eigen::MatrixXd::Zero(2, L.N + 1), u_ref = Eigen::MatrixXd::Zero(1, L.N);
  for (int k = 0; k < steps; ++k) {
    c.step(x, x_ref, u_ref);
    seq.q.col(k) = c.builder().q();
    seq.l.col(k) = c.builder().l();
    seq.u.col(k) = c.builder().u();
    x = p.model.A * x + p.model.B * c.u0() + p.model.c;
  }
  seq.first = c.builder().qp();
  seq.select_step(0);
  seq.readme =
      "Double integrator (position, velocity; force), dt 0.1 s, N = 3, three closed-loop steps from "
      "x = (1, 0).\n\n" +
      describe_mpc_layout(L, p.model.state_names, p.model.input_names);
  return seq;
}

}  // namespace

TEST_CASE("QP sequence write then read is bit for bit", "[qp-io]") {
  Qp qp = test::random_qp(9, 7, 42, 0.4, 0.3);
  // P with an explicit zero (a structural entry whose weight is 0) and awkward values.
  std::vector<Eigen::Triplet<double>> t;
  for (int j = 0; j < qp.P.outerSize(); ++j)
    for (SparseMatrix::InnerIterator it(qp.P, j); it; ++it) t.emplace_back(it.row(), it.col(), it.value() / 3.0);
  qp.P.setFromTriplets(t.begin(), t.end());
  if (qp.P.coeff(0, 8) == 0.0) qp.P.coeffRef(0, 8) = 0.0;
  qp.P.coeffRef(1, 1) = 1e-300;
  qp.P.makeCompressed();
  const int K = 4;
  std::mt19937 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  QpSequence seq;
  seq.name = "random";
  seq.readme = "random QP sequence\nsecond line\n";
  seq.objective_constant = -1.0 / 7.0;
  seq.q.resize(qp.n(), K);
  seq.l.resize(qp.m(), K);
  seq.u.resize(qp.m(), K);
  for (int k = 0; k < K; ++k) {
    for (int i = 0; i < qp.n(); ++i) seq.q(i, k) = normal(rng) * std::pow(10.0, normal(rng) * 5);
    for (int i = 0; i < qp.m(); ++i) {
      const double a = normal(rng) / 3.0, w = std::abs(normal(rng));
      seq.l(i, k) = qp.l[i] <= -kInfinity ? -kInfiniteBound : a - w;  // infinite bounds as written: ±1e30
      seq.u(i, k) = qp.u[i] >= kInfinity ? kInfiniteBound : a + w;
    }
  }
  seq.q(0, 0) = -0.0;
  seq.first = qp;
  seq.select_step(0);

  TempDir d;
  write_qp_sequence(d.file("seq"), seq);
  const QpSequence back = load_qp_sequence(d.file("seq"));
  CHECK(back.steps() == K);
  CHECK(same_csc(back.first.P, seq.first.P));
  CHECK(same_csc(back.first.A, seq.first.A));
  CHECK(same_bits(back.q, seq.q));
  CHECK(same_bits(back.l, seq.l));
  CHECK(same_bits(back.u, seq.u));
  CHECK(same_bits(back.first.q, seq.first.q));
  CHECK(std::signbit(back.q(0, 0)));
  CHECK(back.objective_constant == seq.objective_constant);
  CHECK(back.readme == seq.readme);
  CHECK(back.name == "random");
  CHECK(back.first.P.coeff(1, 1) == 1e-300);
  // P is written from its upper triangle; a full matrix is refused rather than duplicated.
  const SparseMatrix full = SparseMatrix(seq.first.P.selfadjointView<Eigen::Upper>());
  CHECK_THAT(error_of([&] { format_matrix_market(full, true); }), Catch::Contains("below the diagonal"));

  // Bounds beyond 1e20 read as ±1e30, as QpBuilder writes them.
  TempDir d2;
  write_small_qp(d2);
  d2.write("l.mtx", "%%MatrixMarket matrix array real general\n1 2\n-3e20\n-inf\n");
  d2.write("u.mtx", "%%MatrixMarket matrix array real general\n1 2\n1e20\n5\n");
  const QpSequence s2 = load_qp_sequence(d2.path.string());
  CHECK(s2.steps() == 2);
  CHECK(s2.l(0, 0) == -1e30);
  CHECK(s2.l(0, 1) == -1e30);
  CHECK(s2.u(0, 0) == 1e30);
  CHECK(s2.q.col(1) == s2.q.col(0));  // a single q column is used for every step
}

TEST_CASE("Maros-Meszaros HS21 and QPTEST load with their meta sizes and a symmetric P", "[qp-io]") {
  const QpSequence hs21 = load_qp_sequence(kMaros + "/HS21");
  CHECK(hs21.name == "HS21");
  CHECK(hs21.n() == 2);  // meta.txt: n = 2, m = 3, nnz_A = 4, r = -100
  CHECK(hs21.m() == 3);
  CHECK(hs21.steps() == 1);
  CHECK(hs21.first.A.nonZeros() == 4);
  CHECK(hs21.objective_constant == -100.0);
  CHECK(hs21.first.u[0] == 1e30);
  CHECK(hs21.first.P.coeff(0, 0) == 0.02);
  CHECK(hs21.first.P.coeff(1, 1) == 2.0);
  CHECK_NOTHROW(hs21.first.validate());  // upper triangular, l ≤ u

  // QPTEST has an off-diagonal P entry stored in the lower triangle: it lands in the upper one.
  const QpSequence qt = load_qp_sequence(kMaros + "/QPTEST");
  const MatrixMarket raw = read_matrix_market(kMaros + "/QPTEST/P.mtx");
  REQUIRE(raw.symmetric);
  const Eigen::MatrixXd L = Eigen::MatrixXd(raw.sparse), U = Eigen::MatrixXd(qt.first.P);
  CHECK(U.isApprox(L.transpose(), 0.0));
  CHECK(U.triangularView<Eigen::StrictlyLower>().toDenseMatrix().isZero(0.0));
  CHECK(qt.first.P.nonZeros() == raw.sparse.nonZeros());
  const Eigen::MatrixXd full = U + U.transpose() - Eigen::MatrixXd(U.diagonal().asDiagonal());
  CHECK(full.isApprox(full.transpose(), 0.0));
}

TEST_CASE("general P with both triangles, symmetric lower and symmetric upper give the same Qp", "[qp-io]") {
  TempDir a, b, c;
  for (const TempDir* d : {&a, &b, &c}) write_small_qp(*d);
  a.write("P.mtx",
          "%%MatrixMarket matrix coordinate real general\n% both triangles\n2 2 4\n1 1 4\n2 1 1\n1 2 1\n2 2 2\n");
  b.write("P.mtx", "%%MatrixMarket matrix coordinate real symmetric\n2 2 3\n1 1 4\n2 1 1\n2 2 2\n");
  c.write("P.mtx", "%%MatrixMarket matrix coordinate real symmetric\n2 2 3\n2 2 2\n1 2 1\n1 1 4\n");
  const QpSequence sa = load_qp_sequence(a.path.string()), sb = load_qp_sequence(b.path.string()),
                   sc = load_qp_sequence(c.path.string());
  CHECK(same_csc(sa.first.P, sb.first.P));
  CHECK(same_csc(sa.first.P, sc.first.P));
  CHECK(sa.first.P.nonZeros() == 3);
  CHECK(sa.first.P.coeff(0, 1) == 1.0);
  CHECK(sa.first.P.coeff(1, 0) == 0.0);  // not stored: upper triangle only
}

TEST_CASE("malformed Matrix Market files are InputErrors naming file and line", "[qp-io]") {
  const std::string co = "%%MatrixMarket matrix coordinate real general\n";
  const std::string ar = "%%MatrixMarket matrix array real general\n";
  struct Case {
    const char* what;
    std::string text;
    const char* where;
    const char* message;
  };
  const Case cases[] = {
      {"short entry line", co + "% comment\n3 3 2\n1 1 1.5\n2 2\n", "P.mtx:5", "expected 3 numbers, got 2"},
      {"NaN value", co + "2 2 2\n1 1 nan\n2 2 1\n", "P.mtx:3", "NaN"},
      {"infinite matrix entry", co + "2 2 1\n1 1 inf\n", "P.mtx:3", "not finite"},
      {"row index out of range", co + "2 2 2\n1 1 1\n3 2 1\n", "P.mtx:4", "row index 3 out of range 1..2"},
      {"column index zero", co + "2 2 1\n1 0 1\n", "P.mtx:3", "column index 0 out of range"},
      {"truncated coordinate", co + "2 2 3\n1 1 1\n2 2 1\n", "P.mtx:5",
       "unexpected end of file: expected 3 entries, got 2"},
      {"too many entries", co + "2 2 1\n1 1 1\n2 2 1\n", "P.mtx:4", "more entries"},
      {"not a number", co + "2 2 1\n1 1 1.2.3\n", "P.mtx:3", "'1.2.3' is not a number"},
      {"wrong header", "%%MatrixMarket matrix coordinate complex general\n2 2 0\n", "P.mtx:1", "complex"},
      {"no header", "2 2 0\n", "P.mtx:1", "expected the header"},
      {"bad size line", co + "2 2\n", "P.mtx:2", "size line: expected 3 numbers"},
      {"duplicate entry", co + "2 2 2\n1 1 1\n1 1 2\n", "P.mtx:4", "duplicate entry (1, 1), also on line 3"},
      {"truncated array", ar + "3 1\n1\n2\n", "P.mtx:5", "expected 3 entries, got 2"},
      {"array NaN", ar + "2 1\n1\nNaN\n", "P.mtx:4", "NaN"},
      {"two numbers on an array line", ar + "2 1\n1 2\n3\n", "P.mtx:3", "expected 1 number, got 2"},
      {"empty file", "", "P.mtx:1", "empty file"},
  };
  for (const Case& c : cases) {
    INFO(c.what);
    const std::string msg = error_of([&] { parse_matrix_market(c.text, "P.mtx"); });
    CHECK_THAT(msg, Catch::Contains(c.where) && Catch::Contains(c.message));
  }

  // The same through a sequence folder: the error names the file in the folder.
  TempDir d;
  write_small_qp(d);
  d.write("A.mtx", co + "1 2 2\n1 1 1\n1 2\n");
  CHECK_THAT(error_of([&] { load_qp_sequence(d.path.string()); }),
             Catch::Contains("A.mtx:4: expected 3 numbers, got 2"));
  write_small_qp(d);
  d.write("P.mtx", co + "2 2 4\n1 1 4\n2 1 1\n1 2 1.5\n2 2 2\n");
  CHECK_THAT(error_of([&] { load_qp_sequence(d.path.string()); }),
             Catch::Contains("P.mtx:4: not symmetric: P(2, 1) = 1 but P(1, 2) = 1.5"));
  d.write("P.mtx", co + "2 2 2\n1 1 4\n2 1 1\n");
  CHECK_THAT(error_of([&] { load_qp_sequence(d.path.string()); }),
             Catch::Contains("P.mtx:4: not symmetric: P(2, 1) = 1 but P(1, 2) is not stored"));
  d.write("P.mtx", "%%MatrixMarket matrix coordinate real symmetric\n2 2 3\n1 1 4\n2 1 1\n1 2 1\n");
  CHECK_THAT(error_of([&] { load_qp_sequence(d.path.string()); }), Catch::Contains("P.mtx:5: duplicate entry (1, 2)"));
  // A 47-byte P.mtx declaring a 500000000 x 500000000 matrix is refused before its column
  // offsets are allocated.
  write_small_qp(d);
  d.write("P.mtx", co + "500000000 500000000 1\n1 1 1\n");
  CHECK_THAT(error_of([&] { load_qp_sequence(d.path.string()); }),
             Catch::Contains("P.mtx") && Catch::Contains("500000000 x 500000000") && Catch::Contains("at most"));
  write_small_qp(d);
  d.write("l.mtx", ar + "1 1\n2\n");
  CHECK_THAT(error_of([&] { load_qp_sequence(d.path.string()); }),
             Catch::Contains("l.mtx: column 1, row 1: l = 2 exceeds u = 1"));
  write_small_qp(d);
  d.write("q.mtx", ar + "2 1\n1\ninf\n");
  CHECK_THAT(error_of([&] { load_qp_sequence(d.path.string()); }),
             Catch::Contains("q.mtx:4: value 'inf' is not finite"));
  write_small_qp(d);
  d.write("meta.txt", "name = small\nn = 3\n");
  CHECK_THAT(error_of([&] { load_qp_sequence(d.path.string()); }),
             Catch::Contains("meta.txt:2: n = 3 but the matrices give 2"));
  d.write("meta.txt", "r = abc\n");
  CHECK_THAT(error_of([&] { load_qp_sequence(d.path.string()); }), Catch::Contains("meta.txt:1: r: expected"));
  fs::remove(d.path / "u.mtx");
  d.write("meta.txt", "r = 1.5\n");
  CHECK_THAT(error_of([&] { load_qp_sequence(d.path.string()); }),
             Catch::Contains("u.mtx") && Catch::Contains("cannot open"));
}

TEST_CASE("a QP folder's mismatched sizes, duplicates and infinite values are refused naming file and place",
          "[qp-io]") {
  // Each case: the file written over the small QP (P 2 x 2, A 1 x 2, one step) and the exact
  // message after the folder's path. Duplicate coordinate entries are refused (not summed).
  const std::string co = "%%MatrixMarket matrix coordinate real general\n";
  const std::string sy = "%%MatrixMarket matrix coordinate real symmetric\n";
  const std::string ar = "%%MatrixMarket matrix array real general\n";
  struct Case {
    const char* file;
    std::string text;
    const char* message;
  };
  const Case cases[] = {
      {"q.mtx", ar + "3 1\n1\n1\n1\n", "q.mtx:2: expected 2 rows (P.mtx is 2 x 2), got 3"},
      {"l.mtx", ar + "2 1\n0\n0\n", "l.mtx:2: expected 1 rows (A.mtx is 1 x 2), got 2"},
      {"u.mtx", ar + "0 1\n", "u.mtx:2: expected 1 rows (A.mtx is 1 x 2), got 0"},
      {"A.mtx", co + "1 3 1\n1 1 1\n", "A.mtx:2: expected 2 columns (P.mtx is 2 x 2), got 3"},
      {"P.mtx", sy + "2 2 3\n1 1 4\n2 1 1\n1 1 2\n",
       "P.mtx:5: duplicate entry (1, 1), also on line 3 (a 'symmetric' file stores one triangle; write 'general' to "
       "store both)"},
      {"A.mtx", co + "1 2 2\n1 1 1\n1 1 5\n", "A.mtx:4: duplicate entry (1, 1), also on line 3"},
      {"q.mtx", co + "2 1 2\n1 1 1\n1 1 1\n", "q.mtx:4: duplicate entry (1, 1), also on line 3"},
      {"P.mtx", sy + "2 2 2\n1 1 1.7e308\n2 2 1\n",
       "P.mtx:3: value 1.7e+308: a coefficient must be below 1e+20 in magnitude (1e+20 and beyond is infinite)"},
      {"A.mtx", co + "1 2 2\n1 1 1\n1 2 -1e20\n",
       "A.mtx:4: value -1e+20: a coefficient must be below 1e+20 in magnitude (1e+20 and beyond is infinite)"},
      {"q.mtx", ar + "2 1\n1\n2.5e21\n",
       "q.mtx: column 1, row 2: 2.5e+21: a coefficient must be below 1e+20 in magnitude (1e+20 and beyond is "
       "infinite)"},
      // A bound of 1e20 is named as given (it was once printed as the 1e30 it is stored as).
      {"l.mtx", ar + "1 1\n1e20\n",
       "l.mtx: column 1, row 1: lower bound 1e+20 is +infinite (1e+20 and beyond is infinite)"},
      {"u.mtx", ar + "1 1\n-inf\n",
       "u.mtx: column 1, row 1: upper bound -inf is -infinite (1e+20 and beyond is infinite)"},
      {"l.mtx", ar + "1 1\n2\n", "l.mtx: column 1, row 1: l = 2 exceeds u = 1"},
      // A coordinate q declaring 2 x 10^9 values is refused before they are made dense.
      {"q.mtx", co + "2 1000000000 1\n1 1 1\n",
       "q.mtx:2: size line: 2 x 1000000000 is too large (at most 100000000 entries)"},
  };
  TempDir d;
  for (const Case& c : cases) {
    INFO(c.file << ": " << c.message);
    write_small_qp(d);
    d.write(c.file, c.text);
    CHECK(error_of([&] { load_qp_sequence(d.path.string()); }) == (d.path / c.message).string());
  }
  // Steps: q, l, u have one column per step or a single one.
  write_small_qp(d);
  d.write("q.mtx", ar + "2 3\n1\n1\n1\n1\n1\n1\n");
  d.write("u.mtx", ar + "1 2\n1\n1\n");
  CHECK(error_of([&] { load_qp_sequence(d.path.string()); }) ==
        (d.path / "u.mtx: expected 3 columns (one per step, as q.mtx has) or 1, got 2").string());
  // The same values one step later (a second column) are refused the same way.
  write_small_qp(d);
  d.write("q.mtx", ar + "2 2\n1\n1\n1\n1e20\n");
  CHECK(error_of([&] { load_qp_sequence(d.path.string()); }) ==
        (d.path / "q.mtx: column 2, row 2: 1e+20: a coefficient must be below 1e+20 in magnitude (1e+20 and beyond is "
                  "infinite)")
            .string());
}

TEST_CASE("recorded Tumbller QPs replay through ADMM: every step solved, the controller's plans reproduced",
          "[qp-io]") {
  // eps 1e-5: the plans of two differently warm-started runs agree to the 1e-2 checked below.
  Session session = test::tumbller_sine_session();
  session.controller.solver.admm.eps_abs = session.controller.solver.admm.eps_rel = 1e-5;
  const QpSequence seq = record_qp_sequence(session, 20);
  const Scenario sc = build_scenario(session);
  const QpBuilder builder(sc.problem);
  const SparseLayout& L = builder.layout();
  REQUIRE(seq.steps() == 20);
  CHECK(seq.n() == L.n());
  CHECK(seq.m() == L.m());
  CHECK(same_csc(seq.first.P, builder.qp().P));
  CHECK(same_csc(seq.first.A, builder.qp().A));
  CHECK_THAT(seq.readme, Catch::Contains("q_0 = x_hat") && Catch::Contains("u_0 ("));
  // The initial-state rows carry each step's x̂: the state moves, so step 19 differs from step 0.
  CHECK((seq.l.col(19).head(L.nx) - seq.l.col(0).head(L.nx)).norm() > 0);
  CHECK(seq.l.col(0).head(L.nx) == seq.u.col(0).head(L.nx));

  // Exactly the controller's QPs: set up like the controller (its QP with x̂ = 0 and zero
  // reference; ADMM's cost scaling depends on q at setup) and replayed with the session's
  // settings, the warm-started chain reproduces every plan of the closed loop to rounding.
  Simulator sim(sc);
  const Trace& tr = sim.run();
  {
    QpSequence as_controller = seq;
    as_controller.first = builder.qp();
    const SequenceBenchResult exact = bench_qp_sequence(as_controller, make_solver(session.controller.solver), 1);
    for (int k = 0; k < 20; ++k) {
      INFO("step " << k);
      const Eigen::VectorXd& x = exact.per_step[static_cast<std::size_t>(k)].x;
      CHECK(std::abs(x[L.input(0)] - tr.pred_u(0, k)) < 1e-12);
      CHECK((x.head(L.nx) - tr.pred_x.col(k).head(L.nx)).cwiseAbs().maxCoeff() < 1e-12);
    }
  }

  // Through a folder and back, set up on step 0 as the benchmark does: every step solved, the
  // same plans within the solver tolerance (eps 1e-5, abs + rel, on a QP with Q up to 1e4).
  TempDir d;
  write_qp_sequence(d.file("tumbller"), seq);
  const QpSequence loaded = load_qp_sequence(d.file("tumbller"));
  const SequenceBenchResult r = bench_qp_sequence(loaded, make_solver(session.controller.solver), 2);
  CHECK(r.failures == 0);
  CHECK(r.steps == 20);
  CHECK(r.median_us > 0);
  CHECK(r.max_us >= r.p90_us);
  CHECK(r.p90_us >= r.median_us);
  for (int k = 0; k < 20; ++k) {
    INFO("step " << k);
    CHECK(r.per_step[static_cast<std::size_t>(k)].status == SolveStatus::solved);
    const Eigen::VectorXd& x = r.per_step[static_cast<std::size_t>(k)].x;
    CHECK(std::abs(x[L.input(0)] - tr.pred_u(0, k)) < 1e-2);
    CHECK((x.head(L.nx) - tr.x_hat.col(k)).cwiseAbs().maxCoeff() < 1e-3);  // q_0 = x̂ (equality row)
  }

  // Solutions CSV: header plus one line per step.
  write_solutions_csv(d.file("solutions.csv"), {r});
  std::ifstream in(d.file("solutions.csv"));
  std::string header, first;
  std::getline(in, header);
  std::getline(in, first);
  CHECK(header.rfind("step,solver,status,iterations,us,objective,x0,x1,", 0) == 0);
  CHECK(first.rfind("0,admm,solved,", 0) == 0);
  int lines = 2;
  for (std::string s; std::getline(in, s);) ++lines;
  CHECK(lines == 21);
}

TEST_CASE("the committed qp_small sequence loads and every step solves to a KKT point", "[qp-io]") {
  const QpSequence seq = load_qp_sequence(test::source_path("tests/data/qp_small"));
  REQUIRE(seq.steps() == 3);
  CHECK(seq.n() == 11);  // (N+1) nx + N nu = 4·2 + 3
  CHECK(seq.m() == 17);  // (N+1) nx + N nx + N nu
  CHECK_THAT(seq.readme, Catch::Contains("velocity"));
  // The generator reproduces the committed files: P and A exactly, the per-step vectors up to
  // the closed-loop solves' tolerance (x̂ depends on each step's solution).
  const QpSequence fresh = make_small_mpc_sequence();
  CHECK(same_csc(fresh.first.P, seq.first.P));
  CHECK(same_csc(fresh.first.A, seq.first.A));
  CHECK(fresh.q.isApprox(seq.q, 1e-6));
  CHECK((fresh.l - seq.l).cwiseAbs().maxCoeff() < 1e-6);

  AdmmSettings s;
  s.eps_abs = 1e-9;
  s.eps_rel = 0;
  s.max_iter = 200000;
  const SequenceBenchResult r = bench_qp_sequence(seq, make_admm_solver(s), 1);
  CHECK(r.failures == 0);
  QpSequence step = seq;
  for (int k = 0; k < 3; ++k) {
    INFO("step " << k);
    CHECK(r.per_step[static_cast<std::size_t>(k)].status == SolveStatus::solved);
    // Solve each step alone too, and check the optimality conditions on the returned pair.
    step.select_step(k);
    auto solver = make_admm_solver(s);
    REQUIRE(solver->setup(step.first) == SolveStatus::unsolved);
    const QpResult& res = solver->solve();
    REQUIRE(res.status == SolveStatus::solved);
    const OptimalityMeasures om = optimality_measures(step.first, res.x, res.y);
    CHECK(om.primal_residual < 1e-8);
    CHECK(om.dual_residual < 1e-8);
    CHECK(om.duality_gap < 1e-6);
    CHECK((res.x - r.per_step[static_cast<std::size_t>(k)].x).cwiseAbs().maxCoeff() < 1e-6);
  }
}

// Writes tests/data/qp_small (run by hand: mpcstudio_tests "[.qp-io-generate]").
TEST_CASE("generate tests/data/qp_small", "[.qp-io-generate]") {
  write_qp_sequence(test::source_path("tests/data/qp_small"), make_small_mpc_sequence());
}

TEST_CASE("optimality measures match hand-computed values", "[qp-io]") {
  // minimize ½x² − x  s.t.  0 ≤ x ≤ 0.5, and a second row x ≤ 1e30 (no upper bound).
  Qp qp;
  qp.P.resize(1, 1);
  qp.P.insert(0, 0) = 1.0;
  qp.P.makeCompressed();
  qp.q = Eigen::VectorXd::Constant(1, -1.0);
  qp.A.resize(2, 1);
  qp.A.insert(0, 0) = 1.0;
  qp.A.insert(1, 0) = 1.0;
  qp.A.makeCompressed();
  qp.l = Eigen::Vector2d(0.0, -1e30);
  qp.u = Eigen::Vector2d(0.5, 1e30);
  // Optimum x = 0.5 with y = 0.5 on the active upper bound: P x + q + Aᵀy = 0.5 − 1 + 0.5 = 0,
  // gap = x² − x + 0.5·0.5 = 0.
  OptimalityMeasures om = optimality_measures(qp, Eigen::VectorXd::Constant(1, 0.5), Eigen::Vector2d(0.5, 0));
  CHECK(om.primal_residual == 0.0);
  CHECK(om.dual_residual == 0.0);
  CHECK(om.duality_gap == 0.0);
  // x = 0.6: 0.1 outside; P x + q + y = 0.1; gap = 0.36 − 0.6 + 0.25 = 0.01.
  om = optimality_measures(qp, Eigen::VectorXd::Constant(1, 0.6), Eigen::Vector2d(0.5, 0));
  CHECK(om.primal_residual == Approx(0.1));
  CHECK(om.dual_residual == Approx(0.1));
  CHECK(om.duality_gap == Approx(0.01));
  // The multiplier on the second row (infinite upper bound) enters the dual residual but not
  // the gap (qpsolvers sums over finite bounds only): r_d = |0.5 − 1 + 0.5 + 0.25|.
  om = optimality_measures(qp, Eigen::VectorXd::Constant(1, 0.5), Eigen::Vector2d(0.5, 0.25));
  CHECK(om.dual_residual == Approx(0.25));
  CHECK(om.duality_gap == Approx(0.0).margin(1e-15));
  // Lower-bound multiplier (y < 0) pairs with l = 0: gap = |0.25 − 0.5 + 0| = 0.25.
  om = optimality_measures(qp, Eigen::VectorXd::Constant(1, 0.5), Eigen::Vector2d(-0.5, 0));
  CHECK(om.dual_residual == Approx(1.0));
  CHECK(om.duality_gap == Approx(0.25));

  TestsetResult t;
  t.status = SolveStatus::solved;
  t.prim_res = 1e-7;
  t.dual_res = 5e-7;
  t.gap = 1e-6;
  CHECK(t.success_at(1e-6));
  CHECK_FALSE(t.success_at(1e-9));
  t.status = SolveStatus::solved_inaccurate;
  CHECK_FALSE(t.success_at(1e-6));
}

TEST_CASE("HS21 solved by ADMM meets the test-set criterion and the known optimum", "[qp-io]") {
  const QpSequence hs21 = load_qp_sequence(kMaros + "/HS21");
  const TestsetResult r = solve_testset_problem(hs21, "admm", solver_maker("admm"), 1e-6, 10.0);
  CHECK(r.status == SolveStatus::solved);
  CHECK(r.success_at(1e-6));
  // optima.csv: HS21 OPT = -9.9960000e+01 (constant r = -100 included). x* = (2, 0), the
  // variable bound x_1 ≥ 2 active: ½·0.02·4 − 100 = −99.96.
  CHECK(r.objective == Approx(-99.96).margin(1e-5));
  CHECK(r.n == 2);
  CHECK(r.m == 3);

  // The test-set listing: filter by regex and size (n + m from the size lines).
  const auto all = list_testset(kMaros, "^HS2", 0);
  REQUIRE(all.size() >= 2);
  CHECK(all[0].name == "HS21");
  CHECK(all[0].n == 2);
  CHECK(all[0].m == 3);
  CHECK(list_testset(kMaros, "^HS21$", 4).empty());
  CHECK(list_testset(kMaros, "^HS21$", 5).size() == 1);
  CHECK_THAT(error_of([&] { list_testset(kMaros, "(", 0); }), Catch::Contains("--filter"));

  // The OSQP baseline file: every problem of the folder at two tolerances; OSQP solved HS21
  // within 1e-6.
  const auto base = read_osqp_baseline(kMaros + "/osqp_baseline.csv");
  CHECK(base.size() == 2 * list_testset(kMaros, "", 0).size());
  bool found = false;
  for (const auto& b : base)
    if (b.problem == "HS21" && b.eps == 1e-6) {
      found = true;
      CHECK(b.success_at(1e-6));
      CHECK(b.objective == Approx(-99.96));
    }
  CHECK(found);
}
