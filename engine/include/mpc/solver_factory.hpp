#pragma once
// Solver selection by name, with each solver's settings.
#include <memory>
#include <string>
#include <vector>

#include "mpc/admm.hpp"
#include "mpc/qp.hpp"

namespace mpc {

struct SolverConfig {
  std::string name = "admm";  ///< "admm"
  AdmmSettings admm;
  /// Messages naming bad fields (prefix "controller.solver."); empty if valid.
  std::vector<std::string> validate() const;
};

/// Names accepted by make_solver.
std::vector<std::string> solver_names();
/// Throws InputError("controller.solver.name") for an unknown name.
std::unique_ptr<QpSolver> make_solver(const SolverConfig& config);

}  // namespace mpc
