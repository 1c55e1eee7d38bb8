// What every solver shares through the interface: its own info alternative, the optional
// per-iteration record (off by default, the same solution with it on, one record per iteration),
// the traced steps of a QP sequence and their table, and the settings messages.
#include <catch2/catch.hpp>
#include <string>

#include "mpc/bench/iteration_trace.hpp"
#include "mpc/common/error.hpp"
#include "solver_fixtures.hpp"

namespace {

using mpc::SolveStatus;
using mpc::test::make_sequence_solver;

const mpc::test::SolverSequence& sequence() { return mpc::test::solver_sequence(); }
std::unique_ptr<mpc::QpSolver> make(const std::string& name) { return make_sequence_solver(name); }

/// Replays the sequence, recording when `record`; the x of every step.
std::vector<Eigen::VectorXd> replay(mpc::QpSolver& solver, bool record, std::vector<int>* records = nullptr,
                                    std::vector<int>* iterations = nullptr) {
  const mpc::QpSequence& seq = sequence().seq;
  REQUIRE(solver.setup(seq.first) == SolveStatus::unsolved);
  solver.record_iterations(record);
  std::vector<Eigen::VectorXd> xs;
  for (int k = 0; k < seq.steps(); ++k) {
    solver.update_q(seq.q.col(k));
    solver.update_bounds(seq.l.col(k), seq.u.col(k));
    const mpc::QpResult& r = solver.solve();
    REQUIRE(mpc::is_success(r.status));
    xs.push_back(r.x);
    if (records) records->push_back(solver.iteration_log().size());
    if (iterations) iterations->push_back(r.iterations);
  }
  return xs;
}

}  // namespace

TEST_CASE("every solver reports its own info alternative", "[solvers][info]") {
  CHECK(mpc::info_of<mpc::AdmmInfo>(*make("admm")) != nullptr);
  CHECK(mpc::info_of<mpc::IpmInfo>(*make("ipm")) != nullptr);
  CHECK(mpc::info_of<mpc::RiccatiInfo>(*make("riccati")) != nullptr);
  CHECK(mpc::info_of<mpc::ActiveSetInfo>(*make("active-set")) != nullptr);
  CHECK(mpc::info_of<mpc::ActiveSetInfo>(*make("admm")) == nullptr);
  CHECK(mpc::info_of<mpc::AdmmInfo>(*make("riccati")) == nullptr);
  const auto fields = mpc::info_fields(make("admm")->info());
  REQUIRE_FALSE(fields.empty());
  CHECK(std::string(fields.front().first) == "polish_attempted");
}

TEST_CASE("the iteration record is off by default and does not change the solution", "[solvers][records]") {
  const std::string name = GENERATE("admm", "ipm", "riccati", "active-set");
  CAPTURE(name);
  auto plain = make(name);
  std::vector<int> none;
  const auto x_plain = replay(*plain, false, &none);
  for (const int r : none) CHECK(r == 0);

  auto recorded = make(name);
  std::vector<int> records, iterations;
  const auto x_recorded = replay(*recorded, true, &records, &iterations);
  REQUIRE(x_recorded.size() == x_plain.size());
  for (std::size_t k = 0; k < x_plain.size(); ++k) {
    CAPTURE(k);
    CHECK(x_recorded[k] == x_plain[k]);  // bit for bit
    // One record per iteration; the interior-point solvers also record their starting point.
    const int start = name == "ipm" || name == "riccati" ? 1 : 0;
    CHECK(records[k] == iterations[k] + start);
  }
  const mpc::IterationLog& log = recorded->iteration_log();
  REQUIRE_FALSE(log.empty());
  CHECK(log.dropped() == 0);
  CHECK(log[log.size() - 1].iteration == recorded->result().iterations);
  recorded->record_iterations(false);
  recorded->solve();
  CHECK(recorded->iteration_log().empty());
}

TEST_CASE("the records hold each solver's measures", "[solvers][records]") {
  const std::string name = GENERATE("admm", "ipm", "riccati", "active-set");
  CAPTURE(name);
  const std::vector<mpc::TracedStep> steps = mpc::trace_iterations(
      sequence().seq,
      [&] {
        mpc::SolverConfig c;
        c.name = name;
        return c;
      }(),
      &sequence().problem, 2, 3);
  REQUIRE(steps.size() == 3);
  CHECK(steps.front().step == 2);
  const mpc::TracedStep& s = steps.front();
  REQUIRE_FALSE(s.records.empty());
  const mpc::IterationRecord& last = s.records.back();
  if (name == "admm") {
    CHECK(std::isfinite(last.primal_residual));
    CHECK(last.rho > 0.0);
  } else if (name == "active-set") {
    CHECK(last.active >= 0);
  } else {
    CHECK(std::isfinite(last.mu));
    CHECK(std::isfinite(last.dual_residual));
  }
  const std::string table = mpc::format_iteration_table(s);
  CHECK(table.find("it") != std::string::npos);
  CHECK(std::count(table.begin(), table.end(), '\n') == static_cast<long>(s.records.size()) + 1);
  CHECK(mpc::format_step_summary(s).rfind("step 2: ", 0) == 0);
  CHECK_THROWS_AS(mpc::trace_iterations(sequence().seq, mpc::SolverConfig{}, &sequence().problem, 7, 2),
                  mpc::InputError);
}

TEST_CASE("settings messages name every bad field", "[solvers][settings]") {
  mpc::RiccatiSettings r;
  r.max_iter = 0;
  r.mu0 = -1.0;
  const auto problems = r.validate();
  REQUIRE(problems.size() == 2);
  CHECK(problems[0] == "riccati.max_iter: must be >= 1, got 0");
  CHECK(problems[1] == "riccati.mu0: must be > 0, got -1");
  try {
    mpc::make_riccati_solver(sequence().problem, r);
    FAIL("no InputError");
  } catch (const mpc::InputError& e) {
    const std::string what = e.what();
    CHECK(what.find("riccati.max_iter") != std::string::npos);
    CHECK(what.find("riccati.mu0: must be > 0, got -1") != std::string::npos);
  }
}
