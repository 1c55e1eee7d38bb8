// With the per-iteration record on, a solve still allocates nothing: the record's room is
// reserved when it is turned on; every solver, over a binding random MPC sequence.
#include <catch2/catch.hpp>
#include <string>

#include "alloc_counter.hpp"
#include "mpc/bench/random_mpc.hpp"
#include "mpc/solvers/solver_factory.hpp"

TEST_CASE("solves that record their iterations allocate nothing", "[alloc][records]") {
  const std::string name = GENERATE("admm", "ipm", "riccati", "active-set");
  CAPTURE(name);
  const mpc::MpcProblem p = mpc::random_mpc_problem(6, 3, 10, 3);
  const mpc::QpSequence seq = mpc::random_mpc_sequence(p, 10, 3);
  mpc::SolverConfig c;
  c.name = name;
  auto solver = mpc::make_solver(c, &p);
  solver->record_iterations(true);
  REQUIRE(solver->setup(seq.first) == mpc::SolveStatus::unsolved);
  int failures = 0, records = 0;
  std::size_t allocations = 0;
  {
    mpc::test::AllocationCounter counter;
    for (int k = 0; k < seq.steps(); ++k) {
      solver->update_q(seq.q.col(k));
      solver->update_bounds(seq.l.col(k), seq.u.col(k));
      if (!mpc::is_success(solver->solve().status)) ++failures;
      records += solver->iteration_log().size();
    }
    allocations = counter.count();
  }
  CHECK(allocations == 0);
  CHECK(failures == 0);
  CHECK(records >= seq.steps());
}
