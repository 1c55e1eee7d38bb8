// Cross-solver agreement: ADMM, interior point, Riccati and active set on the same QPs (random
// MPC class nx 4 / 8, random convex QPs for the sparse solvers, the Tumbller and drone session
// QPs at closed-loop steps) reach the same objective to 1e-6 (relative) and each meets the KKT
// conditions to its own tolerance; and each solver stopped by its iteration or time limit
// returns its finite last iterate with the matching status.
#include <catch2/catch.hpp>
#include <cmath>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "mpc/bench/qp_bench.hpp"
#include "mpc/bench/random_mpc.hpp"
#include "mpc/io/qp_io.hpp"
#include "mpc/io/qp_record.hpp"
#include "mpc/session/build_scenario.hpp"
#include "mpc/session/session.hpp"
#include "mpc/solvers/solver_factory.hpp"
#include "session_fixtures.hpp"
#include "test_helpers.hpp"

namespace {

using mpc::MpcProblem;
using mpc::Qp;
using mpc::QpResult;
using mpc::SolverConfig;
using mpc::SolveStatus;

struct Case {
  std::string name;
  Qp qp;
  std::shared_ptr<const MpcProblem> problem;  ///< null: no MPC structure (sparse solvers only)
};

void add_sequence_steps(std::vector<Case>& cases, const std::string& name, mpc::QpSequence seq,
                        const MpcProblem& problem, const std::vector<int>& steps) {
  const auto p = std::make_shared<const MpcProblem>(problem);
  for (const int k : steps) {
    seq.select_step(k);
    cases.push_back({name + " step " + std::to_string(k), seq.first, p});
  }
}

void add_session(std::vector<Case>& cases, const mpc::Session& s, const std::vector<int>& steps) {
  const mpc::Scenario sc = mpc::build_scenario(s);
  add_sequence_steps(cases, s.name, mpc::record_qp_sequence(s, steps.back() + 1), sc.problem, steps);
}

const std::vector<Case>& cases() {
  static const std::vector<Case> all = [] {
    std::vector<Case> c;
    for (const int nx : {4, 8}) {
      const MpcProblem p = mpc::random_mpc_problem(nx, nx / 2, 10, 100 + static_cast<unsigned>(nx));
      add_sequence_steps(c, mpc::random_mpc_name(nx, nx / 2, 10, 100 + static_cast<unsigned>(nx)),
                         mpc::random_mpc_sequence(p, 12, 1), p, {0, 5, 11});
    }
    for (const unsigned seed : {1u, 2u, 3u})
      c.push_back({"random_qp seed " + std::to_string(seed), mpc::test::random_qp(30, 40, seed, 0.3, 0.2), nullptr});
    add_session(c, mpc::test::tumbller_sine_session(), {0, 60, 150});
    add_session(c, mpc::load_session(mpc::test::source_path("sessions/drone_step.yaml")), {0, 27, 40});
    return c;
  }();
  return all;
}

/// Tight settings: every solver converged far below the 1e-6 agreement.
SolverConfig tight(const std::string& name) {
  SolverConfig c;
  c.name = name;
  c.admm.eps_abs = c.admm.eps_rel = 1e-9;
  c.admm.max_iter = 200000;
  c.admm.polish = true;
  c.ipm.eps_abs = c.ipm.eps_rel = 1e-9;
  c.ipm.max_iter = 200;
  c.riccati.eps_abs = 1e-9;
  c.riccati.eps_gap = 1e-10;
  c.riccati.max_iter = 200;
  return c;
}

/// (eps_abs, eps_rel) each solver's termination test uses, for the KKT check.
std::pair<double, double> tolerance(const std::string& name) {
  if (name == "riccati") return {1e-9, 0.0};
  if (name == "active-set") return {1e-9, 1e-12};
  return {1e-9, 1e-9};
}

const QpResult& solve(int case_id, const std::string& name) {
  static std::map<std::pair<int, std::string>, QpResult> cache;
  const auto key = std::make_pair(case_id, name);
  const auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  const Case& c = cases()[static_cast<std::size_t>(case_id)];
  const auto solver = mpc::make_solver(tight(name), c.problem.get());
  REQUIRE(solver->setup(c.qp) == SolveStatus::unsolved);
  return cache[key] = solver->solve();
}

bool applicable(const Case& c, const std::string& name) { return c.problem || !mpc::solver_needs_structure(name); }

}  // namespace

TEST_CASE("Every solver reaches the same optimum and meets the KKT conditions", "[agreement]") {
  const std::string name = GENERATE(as<std::string>{}, "admm", "ipm", "riccati", "active-set");
  const int id = GENERATE(range(0, 15));
  REQUIRE(cases().size() == 15);
  const Case& c = cases()[static_cast<std::size_t>(id)];
  if (!applicable(c, name)) return;
  INFO(name << " on " << c.name);
  const QpResult& r = solve(id, name);
  REQUIRE(r.status == SolveStatus::solved);
  REQUIRE(r.x.size() == c.qp.n());
  REQUIRE(r.y.size() == c.qp.m());
  REQUIRE(r.x.allFinite());
  REQUIRE(r.y.allFinite());

  // KKT: A x ∈ [l, u], P x + q + Aᵀ y = 0, y ≥ 0 only at upper bounds and ≤ 0 only at lower
  // ones (|y_i| times the distance to that side small), to the solver's own tolerance.
  const auto [eps_abs, eps_rel] = tolerance(name);
  Eigen::VectorXd Px(c.qp.n());
  mpc::symmetric_upper_multiply(c.qp.P, r.x, Px);
  const Eigen::VectorXd Ax = c.qp.A * r.x;
  const Eigen::VectorXd Aty = c.qp.A.transpose() * r.y;
  const mpc::OptimalityMeasures om = mpc::optimality_measures(c.qp, r.x, r.y);
  const double scale_p = Ax.lpNorm<Eigen::Infinity>();
  const double scale_d =
      std::max({Px.lpNorm<Eigen::Infinity>(), Aty.lpNorm<Eigen::Infinity>(), c.qp.q.lpNorm<Eigen::Infinity>()});
  INFO("r_p " << om.primal_residual << " r_d " << om.dual_residual << " gap " << om.duality_gap);
  CHECK(om.primal_residual <= 10 * (eps_abs + eps_rel * scale_p));
  CHECK(om.dual_residual <= 10 * (eps_abs + eps_rel * scale_d));
  double comp = 0.0;
  for (int i = 0; i < c.qp.m(); ++i) {
    if (r.y(i) > 0 && c.qp.u(i) < mpc::kInfinity) comp = std::max(comp, r.y(i) * std::max(0.0, c.qp.u(i) - Ax(i)));
    if (r.y(i) < 0 && c.qp.l(i) > -mpc::kInfinity) comp = std::max(comp, -r.y(i) * std::max(0.0, Ax(i) - c.qp.l(i)));
  }
  CHECK(comp <= 1e-6 * std::max(1.0, std::abs(r.objective)));

  // The same objective as every other solver that takes this QP.
  for (const std::string other : {"admm", "ipm", "riccati", "active-set"}) {
    if (other == name || !applicable(c, other)) continue;
    const QpResult& o = solve(id, other);
    INFO("against " << other << ": " << r.objective << " vs " << o.objective);
    CHECK(std::abs(r.objective - o.objective) <= 1e-6 * std::max(1.0, std::abs(o.objective)));
  }
}

TEST_CASE("Every solver stopped by its iteration or time limit returns its last iterate", "[agreement]") {
  const std::string name = GENERATE(as<std::string>{}, "admm", "ipm", "riccati", "active-set");
  const bool by_time = GENERATE(false, true);
  INFO(name << (by_time ? " time limit" : " iteration limit"));
  // A cold solve with active boxes (every step of the random class has one) takes several
  // iterations (and working-set changes) in every method.
  const MpcProblem p = mpc::random_mpc_problem(8, 4, 10, 108);
  const mpc::QpSequence seq = mpc::random_mpc_sequence(p, 1, 1);
  SolverConfig c = tight(name);
  c.admm.polish = false;
  c.active_set.hot_start = false;
  if (by_time) {
    c.admm.time_limit = c.ipm.time_limit = c.riccati.time_limit = c.active_set.time_limit = 1e-12;
  } else {
    c.admm.max_iter = c.ipm.max_iter = c.riccati.max_iter = c.active_set.max_iter = 1;
  }
  const auto solver = mpc::make_solver(c, &p);
  REQUIRE(solver->setup(seq.first) == SolveStatus::unsolved);
  const QpResult& r = solver->solve();
  REQUIRE(r.status == (by_time ? SolveStatus::time_limit : SolveStatus::max_iterations));
  REQUIRE(r.x.size() == seq.n());
  REQUIRE(r.x.allFinite());
  // The limit is respected (an interior-point method may stop on time before its first step).
  if (!by_time) REQUIRE(r.iterations <= 1);
  // Not the optimum: a stop after one step is far from it.
  const auto exact = mpc::make_solver(tight("active-set"), &p);
  REQUIRE(exact->setup(seq.first) == SolveStatus::unsolved);
  const QpResult& e = exact->solve();
  REQUIRE(e.status == SolveStatus::solved);
  CHECK((r.x - e.x).lpNorm<Eigen::Infinity>() > 1e-6);
}
