#pragma once
// The estimator a session puts in the closed loop (session key `estimator:`), built from the
// scenario: the filter, which states it measures and the simulated sensor noise. Used by the
// Simulator (closed loop with noise) and by replay-log (recorded data).
//
// Measurement model: y = x[measured] (+ noise in simulation), ny = measured.size().
// Estimator input: the absolute input applied to the plant (what the MPC model's B multiplies;
// the model's affine term c carries the operating point), one predict per control period.
#include <Eigen/Dense>
#include <memory>
#include <string>
#include <vector>

#include "mpc/estimation/estimator.hpp"
#include "mpc/sim/config.hpp"
#include "mpc/solvers/solver_factory.hpp"

namespace mpc {

struct Scenario;

/// Defaults for empty lists in `estimator:` (standard deviations in state units).
inline constexpr double kDefaultMeasurementNoise = 1e-3;  ///< measurement_noise entry
inline constexpr double kDefaultProcessNoise = 1e-3;      ///< process_noise entry, per control period
inline constexpr double kDefaultInitialStd = 1e-2;        ///< initial_std entry

struct LoopEstimator {
  std::unique_ptr<Estimator> estimator;  ///< nullptr for kind "none" (the controller sees the true state)
  std::vector<int> measured;             ///< ny indices into the MPC state
  Eigen::VectorXd noise_std;             ///< ny, simulated sensor noise std [state units]
  Eigen::VectorXd x0;                    ///< nx, initial estimate (x0 + estimator.initial_error)
  Eigen::MatrixXd P0;                    ///< nx x nx, initial covariance (diag of initial_std²)
  Eigen::MatrixXd H;                     ///< ny x nx, selection of the measured states (y = H x)
  GateSettings gate;                     ///< the estimator's gate (chi2_probability = gate_probability)
  int ny() const { return static_cast<int>(measured.size()); }
};

/// Builds the session's estimator for the scenario's MPC model: "kf" a linear Kalman filter on
/// (A, B, c) at the control period, "ekf" an extended Kalman filter on the plant's nonlinear
/// dynamics (RK4, simulation.substeps steps per period; Jacobians by central differences of that
/// map), "mhe" a moving horizon estimator on the MPC model solved with
/// the session's QP solver. Not reset: call estimator->reset(x0, P0).
/// Defaults: measured empty = every state; measurement_noise empty = kDefaultMeasurementNoise
/// (1e-3) per measured state; process_noise empty = 1e-3 (Q = diag(process_noise²)); initial_std
/// empty = 1e-2 (P0 = diag(initial_std²)); R = diag(measurement_noise²). gate_probability > 0
/// sets a chi-square innovation gate (kf, ekf; an error for mhe). MHE: additive process noise,
/// arrival covariance = the steady-state a-posteriori covariance of the KF on the same model.
/// Also checks estimator.log sizes (ny measurement columns, nu input columns or none).
/// Throws InputError naming the field ("estimator.measured[2]: unknown state 'z'; expected one of
/// x, theta, ...", "estimator.measurement_noise: expected 2 entries (one per measured state), got 3").
LoopEstimator make_loop_estimator(const Scenario& scenario);

/// y = x[measured]: the indices of estimator.measured in `names` (empty = every state). Throws
/// InputError("estimator.measured[i]") for an unknown state or one listed twice.
std::vector<int> measured_states(const EstimatorConfig& e, const std::vector<std::string>& names, int nx);

/// The QP solver the mhe uses: the session's controller solver, or "ipm" (default settings) when
/// that one needs the MPC structure (riccati, active-set) and cannot take the MHE's QP.
SolverConfig mhe_solver(const SolverConfig& session_solver);

/// Estimator kinds a session may name.
std::vector<std::string> estimator_kinds();

}  // namespace mpc
