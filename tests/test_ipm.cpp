// Interior-point QP solver: optimality on random QPs, known answers, degenerate structure
// (duplicated equality rows, free variables, degenerate LPs), statuses, updates, an MPC QP against
// ADMM and small Maros–Meszaros problems against their published optima and the absolute criterion.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "mpc/common/error.hpp"
#include "mpc/qp/qp.hpp"
#include "mpc/qp/qp_builder.hpp"
#include "mpc/session/build_scenario.hpp"
#include "mpc/solvers/admm.hpp"
#include "mpc/solvers/ipm.hpp"
#include "session_fixtures.hpp"
#include "test_helpers.hpp"

namespace {

using mpc::IpmSettings;
using mpc::kInfinity;
using mpc::Qp;
using mpc::QpResult;
using mpc::SolveStatus;
using mpc::SparseMatrix;

SparseMatrix sparse(const Eigen::MatrixXd& M) {
  SparseMatrix S = M.sparseView();
  S.makeCompressed();
  return S;
}

Qp make_qp(const Eigen::MatrixXd& P_upper, const Eigen::VectorXd& q, const Eigen::MatrixXd& A, const Eigen::VectorXd& l,
           const Eigen::VectorXd& u) {
  Qp qp;
  qp.P = sparse(P_upper);
  qp.q = q;
  qp.A = sparse(A);
  qp.l = l;
  qp.u = u;
  return qp;
}

Eigen::VectorXd vec(std::initializer_list<double> v) {
  Eigen::VectorXd out(static_cast<Eigen::Index>(v.size()));
  Eigen::Index i = 0;
  for (double x : v) out[i++] = x;
  return out;
}

IpmSettings tight(double eps = 1e-9) {
  IpmSettings s;
  s.eps_abs = eps;
  s.eps_rel = 0.0;
  return s;
}

QpResult solve(const Qp& qp, const IpmSettings& settings) {
  auto solver = mpc::make_ipm_solver(settings);
  REQUIRE(solver->setup(qp) == SolveStatus::unsolved);
  return solver->solve();
}

Eigen::VectorXd P_times(const Qp& qp, const Eigen::VectorXd& x) {
  Eigen::VectorXd y(qp.n());
  mpc::symmetric_upper_multiply(qp.P, x, y);
  return y;
}

Eigen::MatrixXd dense_P(const Qp& qp) {
  const Eigen::MatrixXd Pu = Eigen::MatrixXd(qp.P);
  Eigen::MatrixXd P = Pu + Pu.transpose();
  P.diagonal() = Pu.diagonal();
  return P;
}

/// |xᵀPx + qᵀx + uᵀ max(y, 0) + lᵀ min(y, 0)|: zero at a primal-dual optimum.
double duality_gap(const Qp& qp, const QpResult& r) {
  double bound_term = 0.0;
  for (int i = 0; i < qp.m(); ++i) {
    if (r.y[i] > 0.0) bound_term += qp.u[i] * r.y[i];
    if (r.y[i] < 0.0) bound_term += qp.l[i] * r.y[i];
  }
  return std::abs(r.x.dot(P_times(qp, r.x)) + qp.q.dot(r.x) + bound_term);
}

/// First-order optimality: l − tol ≤ A x ≤ u + tol, ‖P x + q + Aᵀ y‖∞ ≤ tol, y_i > 0 only
/// where A_i x ≈ u_i, y_i < 0 only where A_i x ≈ l_i, and the reported residuals are honest.
void check_kkt(const Qp& qp, const QpResult& r, double tol) {
  REQUIRE(r.x.size() == qp.n());
  REQUIRE(r.y.size() == qp.m());
  const Eigen::VectorXd Ax = qp.A * r.x;
  for (int i = 0; i < qp.m(); ++i) {
    CAPTURE(i, Ax[i], qp.l[i], qp.u[i], r.y[i]);
    CHECK(Ax[i] >= qp.l[i] - tol);
    CHECK(Ax[i] <= qp.u[i] + tol);
    if (r.y[i] > tol) CHECK(std::abs(Ax[i] - qp.u[i]) <= tol);
    if (r.y[i] < -tol) CHECK(std::abs(Ax[i] - qp.l[i]) <= tol);
  }
  const Eigen::VectorXd stationarity = P_times(qp, r.x) + qp.q + qp.A.transpose() * r.y;
  CHECK(stationarity.lpNorm<Eigen::Infinity>() <= tol);
  CHECK(duality_gap(qp, r) <= tol * std::max(1.0, std::abs(r.objective)));
  CHECK(r.objective == Approx(qp.objective(r.x)));
  CHECK(r.dual_residual == Approx(stationarity.lpNorm<Eigen::Infinity>()).margin(1e-12));
}

// ---- Maros–Meszaros reader: Matrix Market coordinate real symmetric/general and array real ----

struct MatrixMarket {
  int rows = 0, cols = 0;
  bool symmetric = false;
  std::vector<Eigen::Triplet<double>> entries;  ///< coordinate, 0-based
  std::vector<double> values;                   ///< array, column-major
};

MatrixMarket read_matrix_market(const std::string& path) {
  std::ifstream in(path);
  REQUIRE(in.good());
  std::string line;
  std::getline(in, line);
  MatrixMarket mm;
  const bool array = line.find(" array ") != std::string::npos;
  mm.symmetric = line.find("symmetric") != std::string::npos;
  REQUIRE(line.find(" real ") != std::string::npos);
  while (std::getline(in, line) && (line.empty() || line[0] == '%')) {
  }
  std::istringstream head(line);
  double v = 0.0;
  if (array) {
    head >> mm.rows >> mm.cols;
    while (in >> v) mm.values.push_back(v);
    REQUIRE(static_cast<int>(mm.values.size()) == mm.rows * mm.cols);
  } else {
    int nnz = 0, i = 0, j = 0;
    head >> mm.rows >> mm.cols >> nnz;
    while (in >> i >> j >> v) mm.entries.emplace_back(i - 1, j - 1, v);
    REQUIRE(static_cast<int>(mm.entries.size()) == nnz);
  }
  return mm;
}

Eigen::VectorXd vector_of(const MatrixMarket& mm) {
  Eigen::VectorXd out(static_cast<Eigen::Index>(mm.values.size()));
  for (std::size_t k = 0; k < mm.values.size(); ++k) {
    out[static_cast<Eigen::Index>(k)] = std::clamp(mm.values[k], -kInfinity, kInfinity);  // |v| ≥ 1e20 infinite
  }
  return out;
}

/// The QP of a Maros–Meszaros folder (P upper triangle from either triangle) and its constant r.
Qp load_maros_meszaros(const std::string& dir, double& r) {
  const MatrixMarket P = read_matrix_market(dir + "/P.mtx");
  const MatrixMarket A = read_matrix_market(dir + "/A.mtx");
  std::vector<Eigen::Triplet<double>> upper;
  for (const auto& t : P.entries) {
    if (P.symmetric) {
      upper.emplace_back(std::min(t.row(), t.col()), std::max(t.row(), t.col()), t.value());
    } else if (t.row() <= t.col()) {
      upper.push_back(t);
    }
  }
  Qp qp;
  qp.P = SparseMatrix(P.rows, P.cols);
  qp.P.setFromTriplets(upper.begin(), upper.end());
  qp.P.makeCompressed();
  qp.A = SparseMatrix(A.rows, A.cols);
  qp.A.setFromTriplets(A.entries.begin(), A.entries.end());
  qp.A.makeCompressed();
  qp.q = vector_of(read_matrix_market(dir + "/q.mtx"));
  qp.l = vector_of(read_matrix_market(dir + "/l.mtx"));
  qp.u = vector_of(read_matrix_market(dir + "/u.mtx"));
  r = 0.0;
  std::ifstream meta(dir + "/meta.txt");
  std::string line;
  while (std::getline(meta, line)) {
    if (line.rfind("r = ", 0) == 0) r = std::stod(line.substr(4));
  }
  return qp;
}

double maros_meszaros_optimum(const std::string& root, const std::string& name) {
  std::ifstream in(root + "/optima.csv");
  REQUIRE(in.good());
  std::string line;
  while (std::getline(in, line)) {
    const auto c1 = line.find(',');
    if (line.substr(0, c1) != name) continue;
    const auto c2 = line.find(',', c1 + 1);
    return std::stod(line.substr(c1 + 1, c2 - c1 - 1));
  }
  FAIL("no optimum for " << name);
  return 0.0;
}

}  // namespace

TEST_CASE("IpmSettings::validate names the field", "[ipm]") {
  CHECK(IpmSettings{}.validate().empty());
  IpmSettings s;
  s.max_iter = 0;
  s.step_fraction = 1.5;
  s.rho_init = -1.0;
  const auto msgs = s.validate();
  REQUIRE(msgs.size() >= 3);
  CHECK(msgs[0].rfind("ipm.", 0) == 0);
  auto has = [&](const std::string& key) {
    for (const auto& m : msgs) {
      if (m.find(key) != std::string::npos) return true;
    }
    return false;
  };
  CHECK(has("ipm.max_iter: must be >= 1, got 0"));
  CHECK(has("ipm.step_fraction"));
  CHECK(has("ipm.rho_init"));
  CHECK_THROWS_AS(mpc::make_ipm_solver(s), mpc::InputError);
}

TEST_CASE("IPM solves tiny QPs with known answers", "[ipm]") {
  SECTION("scalar with an active upper bound") {
    // min ½x² − 2x s.t. 0 ≤ x ≤ 1: x = 1, y = 2 − x = 1 > 0 on the upper bound.
    const Qp qp = make_qp(Eigen::MatrixXd::Ones(1, 1), vec({-2}), Eigen::MatrixXd::Ones(1, 1), vec({0}), vec({1}));
    const QpResult r = solve(qp, tight());
    REQUIRE(r.status == SolveStatus::solved);
    CHECK(r.x[0] == Approx(1.0).margin(1e-8));
    CHECK(r.y[0] == Approx(1.0).margin(1e-7));
    CHECK(r.objective == Approx(-1.5).margin(1e-8));
  }
  SECTION("projection onto a half-plane with an active lower bound") {
    // min ½‖x − (1, 2)‖² s.t. x0 + x1 ≥ 5: x = (2, 3), y = −1 (lower side active).
    const Qp qp = make_qp(Eigen::MatrixXd::Identity(2, 2), vec({-1, -2}), Eigen::MatrixXd::Ones(1, 2), vec({5}),
                          vec({kInfinity}));
    const QpResult r = solve(qp, tight());
    REQUIRE(r.status == SolveStatus::solved);
    CHECK(r.x[0] == Approx(2.0).margin(1e-8));
    CHECK(r.x[1] == Approx(3.0).margin(1e-8));
    CHECK(r.y[0] == Approx(-1.0).margin(1e-7));
    check_kkt(qp, r, 1e-8);
  }
  SECTION("no constraints") {
    Qp qp = make_qp(2.0 * Eigen::MatrixXd::Identity(2, 2), vec({-2, 4}), Eigen::MatrixXd::Zero(0, 2),
                    Eigen::VectorXd(0), Eigen::VectorXd(0));
    const QpResult r = solve(qp, tight());
    REQUIRE(r.status == SolveStatus::solved);
    CHECK(r.x[0] == Approx(1.0).margin(1e-8));
    CHECK(r.x[1] == Approx(-2.0).margin(1e-8));
  }
}

TEST_CASE("IPM meets the KKT conditions on random convex QPs", "[ipm]") {
  const auto [n, m, seed] = GENERATE(table<int, int, unsigned>(
      {{1, 1, 1u}, {5, 3, 2u}, {10, 20, 3u}, {30, 15, 4u}, {50, 80, 5u}, {60, 30, 6u}, {100, 150, 7u}}));
  const double equality_fraction = GENERATE(0.0, 0.2, 0.5);
  CAPTURE(n, m, seed, equality_fraction);
  const Qp qp = mpc::test::random_qp(n, m, seed, 0.3, equality_fraction);
  REQUIRE_NOTHROW(qp.validate());
  const QpResult r = solve(qp, tight(1e-9));
  REQUIRE(r.status == SolveStatus::solved);
  CHECK(r.iterations <= 40);
  CHECK(r.primal_residual <= 1e-9);
  CHECK(r.dual_residual <= 1e-9);
  check_kkt(qp, r, 1e-7);
}

TEST_CASE("IPM without equilibration meets the KKT conditions", "[ipm]") {
  const Qp qp = mpc::test::random_qp(40, 60, 11, 0.3, 0.2);
  IpmSettings s = tight(1e-9);
  s.scaling_iterations = 0;
  const QpResult r = solve(qp, s);
  REQUIRE(r.status == SolveStatus::solved);
  check_kkt(qp, r, 1e-7);
}

TEST_CASE("IPM on equality-constrained QPs matches a dense KKT solve", "[ipm]") {
  const auto [n, m, seed] = GENERATE(table<int, int, unsigned>({{4, 2, 7u}, {12, 5, 8u}, {30, 12, 9u}}));
  CAPTURE(n, m, seed);
  const Qp qp = mpc::test::random_qp(n, m, seed, 0.5, 1.0);
  const Eigen::MatrixXd A = Eigen::MatrixXd(qp.A);
  REQUIRE(Eigen::FullPivLU<Eigen::MatrixXd>(A).rank() == m);
  // [P Aᵀ; A 0] [x; y] = [−q; b]
  Eigen::MatrixXd KKT = Eigen::MatrixXd::Zero(n + m, n + m);
  KKT.topLeftCorner(n, n) = dense_P(qp);
  KKT.topRightCorner(n, m) = A.transpose();
  KKT.bottomLeftCorner(m, n) = A;
  Eigen::VectorXd rhs(n + m);
  rhs << -qp.q, qp.l;
  const Eigen::VectorXd sol = KKT.fullPivLu().solve(rhs);
  const QpResult r = solve(qp, tight(1e-10));
  REQUIRE(r.status == SolveStatus::solved);
  CHECK((r.x - sol.head(n)).lpNorm<Eigen::Infinity>() < 1e-8);
  CHECK((r.y - sol.tail(m)).lpNorm<Eigen::Infinity>() < 1e-7);
}

TEST_CASE("IPM handles duplicated equality rows", "[ipm]") {
  // A with row 0 repeated (rank-deficient equalities): same x; the multipliers of the two copies
  // share the single multiplier of the original row.
  const Qp base = mpc::test::random_qp(20, 10, 21, 0.4, 0.5);
  int eq_row = -1;
  for (int i = 0; i < base.m(); ++i) {
    if (base.l[i] == base.u[i]) eq_row = i;
  }
  REQUIRE(eq_row >= 0);
  const Eigen::MatrixXd A0 = Eigen::MatrixXd(base.A);
  Eigen::MatrixXd A(base.m() + 1, base.n());
  A << A0, A0.row(eq_row);
  Eigen::VectorXd l(base.m() + 1), u(base.m() + 1);
  l << base.l, base.l[eq_row];
  u << base.u, base.u[eq_row];
  Qp dup = base;
  dup.A = sparse(A);
  dup.l = l;
  dup.u = u;
  const QpResult ref = solve(base, tight(1e-10));
  const QpResult r = solve(dup, tight(1e-10));
  REQUIRE(ref.status == SolveStatus::solved);
  REQUIRE(r.status == SolveStatus::solved);
  check_kkt(dup, r, 1e-7);
  CHECK((r.x - ref.x).lpNorm<Eigen::Infinity>() < 1e-7);
  CHECK(r.y[eq_row] + r.y[base.m()] == Approx(ref.y[eq_row]).margin(1e-6));
  CHECK(r.objective == Approx(ref.objective).epsilon(1e-9));
}

TEST_CASE("IPM handles free variables and a singular P", "[ipm]") {
  // min ½x0² + x1 s.t. x1 − x0 ≥ −1, x2 appears nowhere (zero column of P and A) and x3 only in
  // the cost through an equality x3 = x0: x0 = −1, x1 = −2, x3 = −1, objective −1.5.
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(4, 4);
  P(0, 0) = 1.0;
  Eigen::MatrixXd A(2, 4);
  A << -1, 1, 0, 0,  //
      -1, 0, 0, 1;
  const Qp qp = make_qp(P, vec({0, 1, 0, 0}), A, vec({-1, 0}), vec({kInfinity, 0}));
  const QpResult r = solve(qp, tight(1e-9));
  REQUIRE(r.status == SolveStatus::solved);
  CHECK(r.x[0] == Approx(-1.0).margin(1e-7));
  CHECK(r.x[1] == Approx(-2.0).margin(1e-7));
  CHECK(r.x[3] == Approx(-1.0).margin(1e-7));
  CHECK(r.objective == Approx(-1.5).margin(1e-8));
  check_kkt(qp, r, 1e-7);
}

TEST_CASE("IPM ignores rows free on both sides", "[ipm]") {
  Qp qp = mpc::test::random_qp(15, 12, 31, 0.4, 0.2);
  Qp with_free = qp;
  with_free.l[3] = -kInfinity;
  with_free.u[3] = kInfinity;
  // Removing row 3 entirely gives the reference.
  Eigen::MatrixXd A = Eigen::MatrixXd(qp.A);
  Eigen::MatrixXd A_red(qp.m() - 1, qp.n());
  A_red << A.topRows(3), A.bottomRows(qp.m() - 4);
  Qp reduced = qp;
  reduced.A = sparse(A_red);
  reduced.l = Eigen::VectorXd(qp.m() - 1);
  reduced.u = Eigen::VectorXd(qp.m() - 1);
  reduced.l << qp.l.head(3), qp.l.tail(qp.m() - 4);
  reduced.u << qp.u.head(3), qp.u.tail(qp.m() - 4);
  const QpResult r = solve(with_free, tight());
  const QpResult ref = solve(reduced, tight());
  REQUIRE(r.status == SolveStatus::solved);
  REQUIRE(ref.status == SolveStatus::solved);
  CHECK(r.y[3] == 0.0);
  CHECK((r.x - ref.x).lpNorm<Eigen::Infinity>() < 1e-7);
  check_kkt(with_free, r, 1e-7);
}

TEST_CASE("IPM detects primal infeasibility", "[ipm]") {
  SECTION("x >= 1 and x <= 0") {
    const Qp qp = make_qp(Eigen::MatrixXd::Ones(1, 1), vec({0}), Eigen::MatrixXd::Ones(2, 1), vec({1, -kInfinity}),
                          vec({kInfinity, 0}));
    const QpResult r = solve(qp, IpmSettings{});
    REQUIRE(r.status == SolveStatus::primal_infeasible);
    const Eigen::VectorXd& dy = r.primal_infeasibility_certificate;
    REQUIRE(dy.size() == 2);
    CHECK(dy.lpNorm<Eigen::Infinity>() == Approx(1.0));
    CHECK(std::abs(dy[0] + dy[1]) < 1e-5);  // Aᵀ δy ≈ 0
    CHECK(dy[0] < 0.0);
    CHECK(dy[1] > 0.0);
    CHECK(r.x.size() == 1);
  }
  SECTION("inconsistent equalities with a box") {
    // x0 + x1 = 1, x0 + x1 = 2, 0 ≤ x ≤ 5.
    Eigen::MatrixXd A(4, 2);
    A << 1, 1, 1, 1, 1, 0, 0, 1;
    const Qp qp = make_qp(Eigen::MatrixXd::Identity(2, 2), vec({1, 1}), A, vec({1, 2, 0, 0}), vec({1, 2, 5, 5}));
    const QpResult r = solve(qp, IpmSettings{});
    REQUIRE(r.status == SolveStatus::primal_infeasible);
    const Eigen::VectorXd& dy = r.primal_infeasibility_certificate;
    const Eigen::VectorXd Atdy = qp.A.transpose() * dy;
    CHECK(Atdy.lpNorm<Eigen::Infinity>() < 1e-5);
    double support = 0.0;
    for (int i = 0; i < 4; ++i) support += dy[i] > 0 ? qp.u[i] * dy[i] : qp.l[i] * dy[i];
    CHECK(support < 0.0);
  }
}

TEST_CASE("IPM detects dual infeasibility", "[ipm]") {
  SECTION("min -x s.t. x >= 0 with P = 0") {
    Qp qp;
    qp.P = SparseMatrix(1, 1);
    qp.P.makeCompressed();
    qp.q = vec({-1});
    qp.A = sparse(Eigen::MatrixXd::Ones(1, 1));
    qp.l = vec({0});
    qp.u = vec({kInfinity});
    const QpResult r = solve(qp, IpmSettings{});
    REQUIRE(r.status == SolveStatus::dual_infeasible);
    REQUIRE(r.dual_infeasibility_certificate.size() == 1);
    CHECK(r.dual_infeasibility_certificate[0] == Approx(1.0));
  }
  SECTION("a ray along a free direction of a PSD P") {
    // P = diag(1, 0), q = (0, −1), x0 ∈ [−1, 1], x1 ≥ x0: unbounded along (0, 1).
    Eigen::MatrixXd P = Eigen::MatrixXd::Zero(2, 2);
    P(0, 0) = 1.0;
    Eigen::MatrixXd A(2, 2);
    A << 1, 0, -1, 1;
    const Qp qp = make_qp(P, vec({0, -1}), A, vec({-1, 0}), vec({1, kInfinity}));
    const QpResult r = solve(qp, IpmSettings{});
    REQUIRE(r.status == SolveStatus::dual_infeasible);
    const Eigen::VectorXd& dx = r.dual_infeasibility_certificate;
    CHECK(std::abs(dx[0]) < 1e-5);
    CHECK(dx[1] == Approx(1.0));
  }
}

TEST_CASE("IPM stops at max_iter and the time limit with a sized iterate", "[ipm]") {
  const Qp qp = mpc::test::random_qp(15, 10, 3, 0.3, 0.2);
  IpmSettings s = tight(1e-12);
  s.max_iter = 2;
  s.polish = false;  // polishing could finish the solve from the second iterate
  const QpResult r = solve(qp, s);
  CHECK(r.status == SolveStatus::max_iterations);
  CHECK(r.iterations == 2);
  CHECK(r.x.size() == 15);
  CHECK(r.y.size() == 10);
  CHECK(std::isfinite(r.objective));

  IpmSettings t = tight(1e-12);
  t.time_limit = 1e-12;
  const QpResult rt = solve(qp, t);
  CHECK(rt.status == SolveStatus::time_limit);
  CHECK(rt.x.size() == 15);
}

TEST_CASE("IPM returns invalid_input for bad data", "[ipm]") {
  auto solver = mpc::make_ipm_solver();
  Qp bad = make_qp(Eigen::MatrixXd::Identity(2, 2), vec({1, 2}), Eigen::MatrixXd::Identity(2, 2), vec({1, -1}),
                   vec({0, 1}));  // l > u
  CHECK(solver->setup(bad) == SolveStatus::invalid_input);
  CHECK(solver->solve().status == SolveStatus::invalid_input);

  const Qp good = make_qp(Eigen::MatrixXd::Identity(2, 2), vec({1, 2}), Eigen::MatrixXd::Identity(2, 2), vec({-1, -1}),
                          vec({1, 1}));
  REQUIRE(solver->setup(good) == SolveStatus::unsolved);
  solver->update_q(vec({1, NAN}));
  CHECK(solver->solve().status == SolveStatus::invalid_input);
  solver->update_q(vec({1, 2}));
  solver->update_bounds(vec({2, -1}), vec({1, 1}));
  CHECK(solver->solve().status == SolveStatus::invalid_input);
  solver->update_bounds(good.l, good.u);
  CHECK(solver->solve().status == SolveStatus::solved);
  CHECK_THROWS_AS(solver->update_q(vec({1})), mpc::InputError);
}

TEST_CASE("IPM reports a non-convex P", "[ipm]") {
  const Qp qp = make_qp(-Eigen::MatrixXd::Identity(2, 2), vec({1, 1}), Eigen::MatrixXd::Identity(2, 2), vec({-1, -1}),
                        vec({1, 1}));
  auto solver = mpc::make_ipm_solver();
  CHECK(solver->setup(qp) == SolveStatus::non_convex);
  CHECK(solver->solve().status == SolveStatus::non_convex);

  // Indefinite but positive on the null space of the equalities: still non-convex as stated.
  Eigen::MatrixXd P(2, 2);
  P << 1.0, 0.0, 0.0, -0.5;
  const Qp eq = make_qp(P, vec({0, 0}), Eigen::MatrixXd::Identity(2, 2), vec({0, 0}), vec({0, 0}));
  CHECK(solver->setup(eq) == SolveStatus::non_convex);

  // Positive semidefinite with a zero column is convex.
  Eigen::MatrixXd Psd = Eigen::MatrixXd::Zero(2, 2);
  Psd(0, 0) = 1.0;
  const Qp psd = make_qp(Psd, vec({0, 1}), Eigen::MatrixXd::Identity(2, 2), vec({-1, -1}), vec({1, 1}));
  REQUIRE(solver->setup(psd) == SolveStatus::unsolved);
  const QpResult& r = solver->solve();
  CHECK(r.status == SolveStatus::solved);
  CHECK(r.x[1] == Approx(-1.0).margin(1e-7));
}

TEST_CASE("IPM updates match a fresh setup, warm or cold", "[ipm]") {
  const Qp qp = mpc::test::random_qp(30, 25, 41, 0.3, 0.2);
  Qp moved = qp;
  moved.q = qp.q * -0.7 + Eigen::VectorXd::Constant(qp.n(), 0.3);
  for (int i = 0; i < qp.m(); ++i) {
    if (moved.l[i] > -kInfinity) moved.l[i] -= 0.1;
    if (moved.u[i] < kInfinity) moved.u[i] += (i % 3 == 0 ? -0.05 : 0.1);
    if (moved.l[i] > moved.u[i]) moved.l[i] = moved.u[i];
  }
  const QpResult ref = solve(moved, tight());
  REQUIRE(ref.status == SolveStatus::solved);
  const bool warm = GENERATE(false, true);
  CAPTURE(warm);
  IpmSettings s = tight();
  s.warm_start = warm;
  auto solver = mpc::make_ipm_solver(s);
  REQUIRE(solver->setup(qp) == SolveStatus::unsolved);
  REQUIRE(solver->solve().status == SolveStatus::solved);
  solver->update_q(moved.q);
  solver->update_bounds(moved.l, moved.u);
  const QpResult r = solver->solve();
  REQUIRE(r.status == SolveStatus::solved);
  CHECK((r.x - ref.x).lpNorm<Eigen::Infinity>() < 1e-7);
  check_kkt(moved, r, 1e-7);

  // An explicit warm start from the solution converges and stays there.
  solver->warm_start(ref.x, ref.y);
  const QpResult w = solver->solve();
  REQUIRE(w.status == SolveStatus::solved);
  CHECK((w.x - ref.x).lpNorm<Eigen::Infinity>() < 1e-7);
}

TEST_CASE("IPM update_matrices: same pattern refactors, another pattern is refused", "[ipm]") {
  const Qp qp = mpc::test::random_qp(20, 15, 51, 0.3, 0.2);
  Qp scaled = qp;
  scaled.P.coeffs() *= 2.0;
  scaled.A.coeffs() *= 0.5;
  auto solver = mpc::make_ipm_solver(tight());
  REQUIRE(solver->setup(qp) == SolveStatus::unsolved);
  REQUIRE(solver->update_matrices(scaled.P, scaled.A));
  const QpResult r = solver->solve();
  REQUIRE(r.status == SolveStatus::solved);
  check_kkt(scaled, r, 1e-7);
  SparseMatrix other = sparse(Eigen::MatrixXd::Identity(20, 20));
  CHECK_FALSE(solver->update_matrices(other, qp.A));
}

TEST_CASE("IPM on the Tumbller MPC QP agrees with ADMM", "[ipm]") {
  const mpc::Scenario sc = mpc::build_scenario(mpc::test::tumbller_sine_session());
  mpc::QpBuilder builder(sc.problem);
  const auto& layout = builder.layout();
  // Tilted start far from the reference position: the input bound is active early on.
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(layout.nx);
  x0[0] = -0.2;
  x0[2] = 0.15;
  Eigen::MatrixXd x_ref = Eigen::MatrixXd::Zero(layout.nx, layout.N + 1);
  for (int k = 0; k <= layout.N; ++k) x_ref(0, k) = 0.3 * std::sin(0.8 * 0.01 * k);
  const Eigen::MatrixXd u_ref = Eigen::MatrixXd::Zero(layout.nu, layout.N);
  builder.update(x0, x_ref, u_ref);
  const Qp& qp = builder.qp();

  mpc::AdmmSettings as;
  as.eps_abs = as.eps_rel = 1e-9;
  as.max_iter = 200000;
  auto admm = mpc::make_admm_solver(as);
  REQUIRE(admm->setup(qp) == SolveStatus::unsolved);
  const QpResult ra = admm->solve();
  REQUIRE(ra.status == SolveStatus::solved);

  auto ipm = mpc::make_ipm_solver(tight(1e-9));
  REQUIRE(ipm->setup(qp) == SolveStatus::unsolved);
  const QpResult r = ipm->solve();
  REQUIRE(r.status == SolveStatus::solved);
  WARN("Tumbller MPC QP (n = " << qp.n() << ", m = " << qp.m() << "): IPM " << r.iterations << " iterations, ADMM "
                               << ra.iterations);
  CHECK(r.objective == Approx(ra.objective).epsilon(1e-6));
  CHECK((r.x - ra.x).lpNorm<Eigen::Infinity>() < 1e-4);
  check_kkt(qp, r, 1e-7);
  // Input bound active at the first step.
  CHECK(std::abs(r.x[layout.input(0)]) == Approx(1.0).margin(1e-6));

  // Receding-horizon re-solve through update_q / update_bounds.
  x0[2] = -0.1;
  builder.update(x0, x_ref, u_ref);
  ipm->update_q(builder.q());
  ipm->update_bounds(builder.l(), builder.u());
  const QpResult r2 = ipm->solve();
  REQUIRE(r2.status == SolveStatus::solved);
  check_kkt(builder.qp(), r2, 1e-7);
}

TEST_CASE("IPM solves small Maros-Meszaros problems to their optima", "[ipm]") {
  const std::string root = mpc::test::maros_meszaros_dir();
  const std::string name = GENERATE(as<std::string>{}, "HS21", "HS35", "HS51", "HS76", "HS118", "QAFIRO", "DUAL1",
                                    "QPCBLEND", "GENHS28", "TAME", "ZECEVIC2", "LOTSCHD");
  CAPTURE(name);
  double r_const = 0.0;
  const Qp qp = load_maros_meszaros(root + "/" + name, r_const);
  REQUIRE_NOTHROW(qp.validate());
  IpmSettings s = tight(1e-6);
  s.max_iter = 200;
  const QpResult r = solve(qp, s);
  REQUIRE(r.status == SolveStatus::solved);
  const double opt = maros_meszaros_optimum(root, name);
  WARN(name << ": " << r.iterations << " iterations, objective " << r.objective + r_const << " (optimum " << opt
            << ")");
  CHECK(r.primal_residual <= 1e-6);
  CHECK(r.dual_residual <= 1e-6);
  CHECK(duality_gap(qp, r) <= 1e-6);
  CHECK(r.objective + r_const == Approx(opt).epsilon(1e-6).margin(1e-6));
}

namespace {

/// qpbenchmark's success at tolerance eps (absolute): solved, and ‖A x − Π_[l,u](A x)‖∞,
/// ‖P x + q + Aᵀ y‖∞ and the duality gap all ≤ eps.
struct BenchmarkMeasures {
  double primal = 0.0, dual = 0.0, gap = 0.0;
  double max() const { return std::max({primal, dual, gap}); }
};

/// ‖A x − Π_[l,u](A x)‖∞, ‖P x + q + Aᵀ y‖∞ and the duality gap, computed here.
BenchmarkMeasures benchmark_measures(const Qp& qp, const QpResult& r) {
  const Eigen::VectorXd Ax = qp.A * r.x;
  BenchmarkMeasures m;
  for (int i = 0; i < qp.m(); ++i) m.primal = std::max({m.primal, Ax[i] - qp.u[i], qp.l[i] - Ax[i]});
  m.dual = (P_times(qp, r.x) + qp.q + qp.A.transpose() * r.y).lpNorm<Eigen::Infinity>();
  m.gap = duality_gap(qp, r);
  return m;
}

void check_benchmark_success(const Qp& qp, const QpResult& r, double eps) {
  REQUIRE(r.status == SolveStatus::solved);
  const BenchmarkMeasures m = benchmark_measures(qp, r);
  CHECK(m.primal <= eps);
  CHECK(m.dual <= eps);
  CHECK(m.gap <= eps);
}

/// A degenerate LP (P = 0): min cᵀx s.t. E x = b with row 0 of E duplicated (rank-deficient),
/// a free variable x_{n−1} in every equality row, and 0 ≤ x_j ≤ 1 on the others, b from a point
/// with a third of the coordinates at each bound, so many bounds are active at the optimum.
Qp degenerate_lp(unsigned seed, int n, int me) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> sym(-1.0, 1.0), unit(0.0, 1.0);
  Eigen::MatrixXd E = Eigen::MatrixXd::Zero(me + 1, n);
  for (int i = 0; i < me; ++i) {
    for (int j = 0; j < n; ++j) {
      if (unit(rng) < 0.3) E(i, j) = sym(rng);
    }
    E(i, n - 1) = 1.0;
  }
  E.row(me) = E.row(0);
  Eigen::VectorXd x0(n);
  for (int j = 0; j < n; ++j) x0[j] = j % 3 == 0 ? 0.0 : (j % 3 == 1 ? 1.0 : unit(rng));
  Eigen::VectorXd c(n);
  for (int j = 0; j < n; ++j) c[j] = sym(rng);
  c[n - 1] = 0.0;
  const int m = me + 1 + n - 1;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(m, n);
  A.topRows(me + 1) = E;
  Eigen::VectorXd l(m), u(m);
  l.head(me + 1) = u.head(me + 1) = E * x0;
  for (int j = 0; j + 1 < n; ++j) {
    A(me + 1 + j, j) = 1.0;
    l[me + 1 + j] = 0.0;
    u[me + 1 + j] = 1.0;
  }
  return make_qp(Eigen::MatrixXd::Zero(n, n), c, A, l, u);
}

}  // namespace

TEST_CASE("IPM polishing at the iteration limit never worsens the iterate and finishes early solves", "[ipm]") {
  // Stopped after k iterations, the polished point (equality-constrained QP on the active set
  // guessed from the iterate) is kept only if it is better, so max(primal residual, dual
  // residual, gap) with polishing is at most the unpolished one; once the guess is right the
  // polished point is a KKT point to rounding and the solve reports solved, in fewer
  // iterations than the unpolished method needs for the same tolerance.
  const unsigned seed = GENERATE(range(1u, 6u));
  CAPTURE(seed);
  const Qp qp = mpc::test::random_qp(30, 25, seed, 0.3, 0.2);
  const double eps = 1e-11;
  IpmSettings plain = tight(eps);
  plain.polish = false;
  const QpResult full = solve(qp, plain);
  REQUIRE(full.status == SolveStatus::solved);
  int first_polished_solve = -1;
  for (int k = 1; k < full.iterations; ++k) {
    CAPTURE(k);
    IpmSettings with = tight(eps);
    with.max_iter = k;
    IpmSettings without = with;
    without.polish = false;
    const QpResult rp = solve(qp, with);
    const QpResult ru = solve(qp, without);
    CHECK(benchmark_measures(qp, rp).max() <= benchmark_measures(qp, ru).max() * (1.0 + 1e-12));
    if (rp.status == SolveStatus::solved) {
      check_benchmark_success(qp, rp, eps);
      CHECK(std::abs(rp.objective - full.objective) <= 1e-9 * std::max(1.0, std::abs(full.objective)));
      if (first_polished_solve < 0) first_polished_solve = k;
    } else {
      CHECK(rp.status == SolveStatus::max_iterations);
    }
  }
  WARN("seed " << seed << ": unpolished " << full.iterations << " iterations, polished solve from iteration "
               << first_polished_solve);
  CHECK(first_polished_solve > 0);
}

TEST_CASE("IPM solves degenerate LPs with duplicated equalities and a free variable to 1e-9", "[ipm]") {
  // With P = 0 and active bounds, W ≈ δ ≈ 1e-10 on the active rows: a multiplier recovered from
  // Ā dx would carry the solve's row residual times 1/δ into the dual residual.
  const unsigned seed = GENERATE(range(1u, 21u));
  CAPTURE(seed);
  const Qp qp = degenerate_lp(seed, 60, 20);
  IpmSettings s = tight(1e-9);
  s.max_iter = 100;
  const QpResult r = solve(qp, s);
  check_benchmark_success(qp, r, 1e-9);
  // Complementarity per row: |y_i| times the distance to its side (an LP optimum may be dual
  // degenerate, with tiny multipliers on bounds that are not quite active).
  const Eigen::VectorXd Ax = qp.A * r.x;
  for (int i = 0; i < qp.m(); ++i) {
    CAPTURE(i, Ax[i], qp.l[i], qp.u[i], r.y[i]);
    if (r.y[i] > 0.0) CHECK(r.y[i] * (qp.u[i] - Ax[i]) <= 1e-9);
    if (r.y[i] < 0.0) CHECK(-r.y[i] * (Ax[i] - qp.l[i]) <= 1e-9);
  }
}

TEST_CASE("IPM meets the absolute 1e-6 criterion on degenerate Maros-Meszaros problems", "[ipm]") {
  // LPs and near-LPs where the dual residual used to blow up once μ fell below 1e-8 (QADLITTL,
  // QSCAGR7) or that stalled at max_iter (PRIMALC1, PRIMALC8).
  const std::string root = mpc::test::maros_meszaros_dir();
  const std::string name = GENERATE(as<std::string>{}, "QADLITTL", "QSCAGR7", "PRIMALC1", "PRIMALC8");
  CAPTURE(name);
  double r_const = 0.0;
  const Qp qp = load_maros_meszaros(root + "/" + name, r_const);
  const QpResult r = solve(qp, tight(1e-6));
  WARN(name << ": " << r.iterations << " iterations, objective " << r.objective + r_const);
  check_benchmark_success(qp, r, 1e-6);
}
