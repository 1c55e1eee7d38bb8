#pragma once
// The QP sequence the solver tests share: a binding random MPC sequence (nx 6, nu 3, N 10, 8
// steps) and its problem, and each solver built for it by name (the MPC-structured ones through
// that problem).
#include <memory>
#include <string>

#include "mpc/bench/random_mpc.hpp"
#include "mpc/solvers/solver_factory.hpp"

namespace mpc::test {

struct SolverSequence {
  MpcProblem problem = random_mpc_problem(6, 3, 10, 7);
  QpSequence seq = random_mpc_sequence(problem, 8, 7);
  SparseLayout layout{problem.nx(), problem.nu(), problem.horizon};
};

inline const SolverSequence& solver_sequence() {
  static const SolverSequence s;
  return s;
}

/// The solver `name` with its default settings, built for solver_sequence()'s problem.
inline std::unique_ptr<QpSolver> make_sequence_solver(const std::string& name) {
  SolverConfig c;
  c.name = name;
  return make_solver(c, &solver_sequence().problem);
}

}  // namespace mpc::test
