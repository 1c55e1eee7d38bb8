#pragma once
// What a closed-loop run is configured with beyond the MPC problem: the simulation (plant,
// duration, rates, noise, disturbances) and the estimator in the loop. Plain data: the session
// file's `simulation:` and `estimator:` sections read into them (mpc/session/session.hpp).
#include <string>
#include <vector>

namespace mpc {

/// Disturbances acting on the plant that the controller does not know about (session key
/// `simulation.disturbance`). Drawn from the session's seeded RNG: a run is reproducible bit for bit.
struct DisturbanceConfig {
  std::vector<double> input_offset;  ///< nu, constant offset added to the applied input (empty = none)
  std::vector<double> input_std;     ///< nu, white-noise std added to the applied input, redrawn every control period
  std::vector<double> state_std;  ///< nx, process-noise std added to the plant state each control period [state units]
};

struct SimulationConfig {
  double duration = 10.0;             ///< [s] > 0
  std::string plant = "linear";       ///< "linear" (discrete model) | "nonlinear" (model dynamics, RK4)
  std::vector<double> initial_state;  ///< nx (empty = zeros)
  unsigned seed = 1;
  int substeps = 10;  ///< nonlinear plant: RK4 steps per control period (≥ 1); with an
                      ///< inner loop, rounded up to a whole number per inner period
  /// Nonlinear plant of a hierarchical model (Plant::inner_period() > 0): true runs the inner loop
  /// as a discrete controller at its own rate with the MPC command held between updates (the real
  /// robot); false integrates the ideal continuous inner loop (Plant::dynamics).
  bool inner_loop = true;
  DisturbanceConfig disturbance;
};

/// Which logged columns feed the estimator in `replay-log` (session key `estimator.log`).
struct LogColumnsConfig {
  std::string time = "t";                ///< time column [s]
  std::vector<std::string> measurement;  ///< ny column names, in the order of `estimator.measured`
  std::vector<std::string> input;        ///< nu column names of the applied command (empty = not logged)
};

/// State estimation in the loop (session key `estimator:`).
struct EstimatorConfig {
  std::string kind = "none";              ///< "none": the controller sees the true state | "kf" | "ekf" | "mhe"
  std::vector<std::string> measured;      ///< measured state names, y = those states (empty = all states)
  std::vector<double> measurement_noise;  ///< ny std devs [state units]: the simulated sensor noise and the filter's R
  std::vector<double> process_noise;      ///< nx std devs per control period: the filter's Q (empty = 1e-3)
  std::vector<double> initial_std;        ///< nx std devs of the initial estimate: P0 (empty = 1e-2)
  std::vector<double> initial_error;      ///< nx, x̂0 − x0 (empty = zeros)
  int horizon = 10;                       ///< mhe: window length N ≥ 1
  double gate_probability = 0.0;          ///< chi-square (Mahalanobis) gate, e.g. 0.999; 0 = off
  LogColumnsConfig log;
};

}  // namespace mpc
