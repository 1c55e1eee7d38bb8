#pragma once
// A closed-loop run's setup, resolved against a model: the concrete plant, the discrete MPC
// problem, the initial state, and the parts of the configuration nothing else here holds
// (solver, fallback, reference, estimator, simulation). Everything is derived once from a
// session (mpc/session/build_scenario.hpp), and each fact has one home: the weights, bounds,
// horizon and dt live in `problem`, the initial state in `x0`, the fallback in `fallback`.
#include <Eigen/Dense>
#include <memory>
#include <string>
#include <vector>

#include "mpc/control/controller.hpp"
#include "mpc/model/robot_model.hpp"
#include "mpc/qp/mpc_problem.hpp"
#include "mpc/sim/config.hpp"
#include "mpc/sim/reference.hpp"
#include "mpc/solvers/solver_factory.hpp"

namespace mpc {

struct Scenario {
  std::string name;                         ///< the session's name (reports, exports)
  std::string model;                        ///< the model's registry name (robot->name when robot is set)
  std::shared_ptr<const RobotModel> robot;  ///< a shipped robot (not owned) or a model the session wrote
  ModelParameters parameters;               ///< defaults with the session's overrides applied
  std::shared_ptr<const Plant> plant;
  ContinuousModel continuous;  ///< linearization the MPC plans on
  MpcProblem problem;          ///< discretized (ZOH) with weights and bounds
  Eigen::VectorXd x0;          ///< nx initial state (simulation.initial_state, zeros if empty)
  SolverConfig solver;         ///< the MPC's QP solver
  /// What the controller applies when a solve fails: hold, or pd with the gain K
  /// (controller.fallback.gain, or the LQR gain of the MPC's A, B, Q, R when the session gives none).
  FallbackLaw fallback;
  bool decoupled = false;  ///< one MPC per subsystem the plant declares (controller.decoupled)
  ReferenceConfig reference;
  std::string source_dir;  ///< where relative paths (reference.file) resolve
  EstimatorConfig estimator;
  SimulationConfig simulation;  ///< initial_state is read into x0; the simulator reads x0
  /// Spectral radius of the unconstrained receding-horizon loop on the MPC model (≥ 1: the
  /// controller cannot stabilise even without active constraints).
  double unconstrained_radius = 0.0;
  std::vector<std::string> warnings;  ///< tuning problems worth showing (also sent to the log)
};

/// The scenario's reference: r(t) for the states, and u_ref(t) the plant's operating input
/// except where reference.inputs says otherwise. What the simulator, the log replay and the QP
/// recorder all track.
std::unique_ptr<Reference> make_scenario_reference(const Scenario& scenario);

}  // namespace mpc
