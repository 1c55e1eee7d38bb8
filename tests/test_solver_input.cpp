// What every solver does with data it cannot solve: NaN or ±Inf where a number is needed, a
// bound at or beyond kInfinity (1e20), a lower bound above its upper one, a non-convex or NaN P,
// coefficients too large to compute with (1.7e308). Each case ends in a status (invalid_input,
// non_convex, dual_infeasible) and never in a 'solved'; the infinite bounds ±1e20, ±1e30 and
// ±Inf are one and the same. The MPC-structured solvers (riccati, active-set) take the same
// problems through the MPC problem they are built for.
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "solver_fixtures.hpp"

namespace {

using mpc::Qp;
using mpc::SolveStatus;
using mpc::test::make_sequence_solver;
using mpc::test::solver_sequence;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

const char* const kSolvers[] = {"admm", "ipm", "riccati", "active-set"};

/// Step k of the sequence as a Qp.
Qp step(int k) {
  mpc::QpSequence s = solver_sequence().seq;
  s.select_step(k);
  return s.first;
}

/// Sets M's stored value at (i, j) (for P: the upper triangle, i ≤ j).
void set_entry(mpc::SparseMatrix& M, int i, int j, double v) {
  for (mpc::SparseMatrix::InnerIterator it(M, j); it; ++it) {
    if (it.row() == i) {
      it.valueRef() = v;
      return;
    }
  }
  FAIL("entry (" << i << ", " << j << ") is not stored");
}

/// A fault written into step 1's QP, in q, l, u (an update_q / update_bounds) or in P, A (an
/// update_matrices), and the status a solve of it must end with.
struct Fault {
  const char* what;
  std::function<void(Qp&)> apply;
  SolveStatus expected;
  bool in_matrices = false;
};

/// Gives the solver qp's q, l, u, or its P and A (which must be taken: same pattern).
void feed(mpc::QpSolver& solver, const Qp& qp, bool matrices) {
  if (matrices) {
    CHECK(solver.update_matrices(qp.P, qp.A));
    return;
  }
  solver.update_q(qp.q);
  solver.update_bounds(qp.l, qp.u);
}

/// The solver `name` on the fault: given to setup, or as an update after a solved step 0; in
/// the update case good data again must then be solved (the refusal does not stick).
void check_fault(const std::string& name, const Fault& f, bool at_setup) {
  INFO(name << ": " << f.what << (at_setup ? " at setup" : " in an update"));
  auto solver = make_sequence_solver(name);
  Qp bad = step(1);
  f.apply(bad);
  if (at_setup) {
    CHECK(solver->setup(bad) == f.expected);
    CHECK(solver->solve().status == f.expected);
    return;
  }
  REQUIRE(solver->setup(step(0)) == SolveStatus::unsolved);
  REQUIRE(solver->solve().status == SolveStatus::solved);
  feed(*solver, bad, f.in_matrices);
  CHECK(solver->solve().status == f.expected);
  feed(*solver, step(1), f.in_matrices);
  CHECK(solver->solve().status == SolveStatus::solved);
}

std::vector<Fault> data_faults() {
  const mpc::SparseLayout& L = solver_sequence().layout;
  const int box = L.input_bound_row(2);  // an input box row
  const int state_box = L.state_bound_row(3) + 1;
  const int dyn = L.nx + 2;  // a dynamics (equality) row
  const SolveStatus invalid = SolveStatus::invalid_input;
  return {
      {"NaN in q", [](Qp& qp) { qp.q[5] = kNaN; }, invalid},
      {"+Inf in q", [](Qp& qp) { qp.q[5] = kInf; }, invalid},
      {"-Inf in q", [](Qp& qp) { qp.q[0] = -kInf; }, invalid},
      {"1e20 in q", [](Qp& qp) { qp.q[3] = 1e20; }, invalid},
      {"NaN in l (box)", [=](Qp& qp) { qp.l[box] = kNaN; }, invalid},
      {"NaN in u (box)", [=](Qp& qp) { qp.u[state_box] = kNaN; }, invalid},
      {"NaN in l = u (x_hat)", [](Qp& qp) { qp.l[1] = qp.u[1] = kNaN; }, invalid},
      {"NaN in l = u (dynamics)", [=](Qp& qp) { qp.l[dyn] = qp.u[dyn] = kNaN; }, invalid},
      {"+Inf in l = u (x_hat)", [](Qp& qp) { qp.l[0] = qp.u[0] = kInf; }, invalid},
      {"l > u (box)", [=](Qp& qp) { qp.l[box] = qp.u[box] + 1.0; }, invalid},
      {"l = u = +Inf (box)", [=](Qp& qp) { qp.l[box] = qp.u[box] = kInf; }, invalid},
      {"l = 1e20 (box)", [=](Qp& qp) { qp.l[box] = 1e20, qp.u[box] = 1e30; }, invalid},
      {"u = -1e20 (box)", [=](Qp& qp) { qp.u[state_box] = -1e20, qp.l[state_box] = -kInf; }, invalid},
  };
}

std::vector<Fault> matrix_faults() {
  const mpc::SparseLayout& L = solver_sequence().layout;
  // Every stage's Q(0, 0) made negative: P is indefinite in every solver's view of it (the
  // sparse P, the stage weights, the condensed Hessian).
  auto indefinite = [L](Qp& qp) {
    for (int k = 0; k <= L.N; ++k) set_entry(qp.P, L.state(k), L.state(k), -50.0);
  };
  // R(0, 0) of every stage 1.7e308: convex, but beyond what the solvers compute with.
  auto huge_weight = [L](Qp& qp) {
    for (int k = 0; k < L.N; ++k) set_entry(qp.P, L.input(k), L.input(k), 1.7e308);
  };
  const SolveStatus invalid = SolveStatus::invalid_input;
  return {
      {"NaN in P", [L](Qp& qp) { set_entry(qp.P, L.input(1), L.input(1), kNaN); }, invalid, true},
      {"+Inf in P", [L](Qp& qp) { set_entry(qp.P, L.state(2), L.state(2), kInf); }, invalid, true},
      {"NaN in A", [](Qp& qp) { qp.A.valuePtr()[7] = kNaN; }, invalid, true},
      {"1.7e308 in A", [](Qp& qp) { qp.A.valuePtr()[9] = 1.7e308; }, invalid, true},
      {"non-convex P", indefinite, SolveStatus::non_convex, true},
      {"1.7e308 in P (convex)", huge_weight, invalid, true},
  };
}

}  // namespace

TEST_CASE("every solver refuses NaN, Inf and crossed bounds in q, l, u with invalid_input", "[solvers][input]") {
  const std::string name = GENERATE(from_range(std::begin(kSolvers), std::end(kSolvers)));
  const bool at_setup = GENERATE(true, false);
  for (const Fault& f : data_faults()) check_fault(name, f, at_setup);
}

TEST_CASE("every solver refuses a non-convex or non-finite P with its status, never solved", "[solvers][input]") {
  const std::string name = GENERATE(from_range(std::begin(kSolvers), std::end(kSolvers)));
  const bool at_setup = GENERATE(true, false);
  for (const Fault& f : matrix_faults()) check_fault(name, f, at_setup);
}

TEST_CASE("every solver reads bounds of magnitude 1e20 and beyond as infinite, the same as +-Inf", "[solvers][input]") {
  const std::string name = GENERATE(from_range(std::begin(kSolvers), std::end(kSolvers)));
  const mpc::SparseLayout& L = solver_sequence().layout;
  // Step 1 with every state and input box opened to ±X, solved cold (set up with it) or after
  // step 0 as given (its boxes bind: the warm or hot start leaves the old active set). Each X
  // must give the same solve.
  struct Solve {
    Eigen::VectorXd x, y;
    int iterations = 0;
    std::vector<double> info;  ///< info_fields' values (ADMM's kept rows among them)
    bool operator==(const Solve& o) const {
      return x == o.x && y == o.y && iterations == o.iterations && info == o.info;
    }
  };
  const bool cold = GENERATE(true, false);
  auto run = [&](double X) {
    Qp open = step(1);
    for (int i = L.state_bound_row(1); i < L.m(); ++i) {
      open.l[i] = -X;
      open.u[i] = X;
    }
    auto solver = make_sequence_solver(name);
    if (cold) {
      REQUIRE(solver->setup(open) == SolveStatus::unsolved);
    } else {
      REQUIRE(solver->setup(step(0)) == SolveStatus::unsolved);
      REQUIRE(solver->solve().status == SolveStatus::solved);
      solver->update_q(open.q);
      solver->update_bounds(open.l, open.u);
    }
    const mpc::QpResult& r = solver->solve();
    INFO(name << (cold ? " cold" : " after step 0") << " with bounds +-" << X);
    REQUIRE(r.status == SolveStatus::solved);
    Solve out{r.x, r.y, r.iterations, {}};
    for (const auto& field : mpc::info_fields(solver->info())) out.info.push_back(field.second);
    return out;
  };
  const Solve reference = run(1e30);
  for (const double X : {1e20, 5e25, kInf}) {
    INFO(name << ": bounds +-" << X << " against +-1e30");
    CHECK(run(X) == reference);  // x and y bit for bit: no solver saw a finite bound
  }
  // Just inside the threshold a bound is a bound: an inactive one changes what the interior-point
  // methods do (a slack per finite side) and ADMM's rows (a row free at setup is left out). The
  // active set never adds a constraint that is not violated, and a warm-started ADMM polishes
  // to the same point on either (the one-variable test below tells them apart).
  INFO(name << (cold ? " cold" : " after step 0") << ": bounds +-5e19");
  if (name == "ipm" || name == "riccati" || (name == "admm" && cold)) CHECK_FALSE(run(0.5e20) == reference);
}

TEST_CASE("the general solvers on one-variable QPs: unbounded at +-1e20, non-convex, huge entries",
          "[solvers][input]") {
  const std::string name = GENERATE("admm", "ipm");
  mpc::SolverConfig c;
  c.name = name;
  auto qp_of = [](const std::vector<double>& p_diag, double q0) {
    Qp qp;
    const int n = static_cast<int>(p_diag.size());
    qp.P.resize(n, n);
    for (int j = 0; j < n; ++j)
      if (p_diag[static_cast<std::size_t>(j)] != 0.0) qp.P.insert(j, j) = p_diag[static_cast<std::size_t>(j)];
    qp.P.makeCompressed();
    qp.q = Eigen::VectorXd::Zero(n);
    qp.q[0] = q0;
    qp.A.resize(n, n);
    qp.A.setIdentity();
    qp.A.makeCompressed();
    qp.l = Eigen::VectorXd::Constant(n, -1.0);
    qp.u = Eigen::VectorXd::Constant(n, 1.0);
    return qp;
  };
  SECTION("min x with x between -X and X: no bound for X >= 1e20") {
    for (const double X : {1e20, 1e30, kInf}) {
      INFO(name << " with bounds +-" << X);
      Qp qp = qp_of({0.0}, 1.0);
      qp.l[0] = -X;
      qp.u[0] = X;
      auto solver = mpc::make_solver(c);
      REQUIRE(solver->setup(qp) == SolveStatus::unsolved);
      CHECK(solver->solve().status == SolveStatus::dual_infeasible);
    }
    // Below the threshold the bound holds: the cost is bounded below (at x = -5e19).
    Qp qp = qp_of({0.0}, 1.0);
    qp.l[0] = -5e19;
    qp.u[0] = 5e19;
    auto solver = mpc::make_solver(c);
    REQUIRE(solver->setup(qp) == SolveStatus::unsolved);
    CHECK(solver->solve().status != SolveStatus::dual_infeasible);
  }
  SECTION("P = [1 2; 2 1] (eigenvalue -1): non_convex") {
    Qp qp = qp_of({1.0, 1.0}, 1.0);
    qp.P.coeffRef(0, 1) = 2.0;
    qp.P.makeCompressed();
    auto solver = mpc::make_solver(c);
    CHECK(solver->setup(qp) == SolveStatus::non_convex);
    CHECK(solver->solve().status == SolveStatus::non_convex);
  }
  SECTION("a convex P with an entry of 1.7e308: invalid_input, not non_convex") {
    for (const double big : {1.7e308, 1e20}) {
      INFO(name << " with P(0, 0) = " << big);
      Qp qp = qp_of({big, 1.0}, 1.0);
      auto solver = mpc::make_solver(c);
      CHECK(solver->setup(qp) == SolveStatus::invalid_input);
      CHECK(solver->solve().status == SolveStatus::invalid_input);
    }
    Qp qp = qp_of({1.0, 1.0}, 1.0);
    qp.A.coeffRef(1, 1) = 1.7e308;
    auto solver = mpc::make_solver(c);
    CHECK(solver->setup(qp) == SolveStatus::invalid_input);
  }
}
