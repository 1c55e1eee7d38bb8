#pragma once
// Solver selection by name, with each solver's settings.
//
// What a session knob invalidates (live tuning): moving x̂ or the reference → update_q and
// update_bounds (no factorization); changing bounds → update_bounds; changing Q, QN or R →
// update_matrices (same sparsity: every weight's diagonal stays structural); changing N, dt,
// the model or a solver setting → a new setup. The GUI rebuilds the scenario on every edit
// (setup is cheap next to a 1000-step re-simulation) and marks the knobs of the last class.
#include <memory>
#include <string>
#include <vector>

#include "mpc/qp/mpc_problem.hpp"
#include "mpc/qp/qp.hpp"
#include "mpc/solvers/active_set.hpp"
#include "mpc/solvers/admm.hpp"
#include "mpc/solvers/ipm.hpp"
#include "mpc/solvers/riccati.hpp"

namespace mpc {

struct SolverConfig {
  std::string name = "admm";  ///< one of solver_names()
  AdmmSettings admm;
  IpmSettings ipm;
  RiccatiSettings riccati;
  ActiveSetSettings active_set;
  /// Messages naming bad fields ("controller.solver.settings.rho: must be > 0, got -1") or an
  /// unknown name ("controller.solver.name: ..."); empty if valid.
  std::vector<std::string> validate() const;
};

/// Names accepted by make_solver: "admm", "ipm", "riccati", "active-set".
std::vector<std::string> solver_names();
/// True for solvers that need the MPC structure (riccati, active-set).
bool solver_needs_structure(const std::string& name);

enum class SettingType { real, integer, boolean };
struct SettingInfo {
  std::string name;
  SettingType type = SettingType::real;
  double value = 0.0;       ///< integers and booleans as doubles (true = 1)
  std::string description;  ///< what the setting does, one line
};
/// The settings of the solver `config.name` with their current values, in a fixed order
/// (session files and exports write them in this order). Empty for an unknown name.
std::vector<SettingInfo> solver_settings(const SolverConfig& config);
/// Sets one setting of `config.name`'s solver. Throws InputError("controller.solver.settings.<name>")
/// for an unknown setting (listing the known ones) or a non-integer value for an integer setting.
void set_solver_setting(SolverConfig& config, const std::string& name, double value);

/// Throws InputError("controller.solver.name") for an unknown name, InputError naming the setting
/// for invalid settings, and InputError("controller.solver") when a structured solver gets no problem.
std::unique_ptr<QpSolver> make_solver(const SolverConfig& config, const MpcProblem* problem = nullptr);

}  // namespace mpc
