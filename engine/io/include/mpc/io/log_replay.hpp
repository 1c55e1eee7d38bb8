#pragma once
// CSV logs recorded on a robot, replaying one through an Estimator, replaying it through a
// session (its estimator and its MPC: replay_log), and generating logs from a simulated robot.
// The CSV format and reader are in mpc/common/csv.hpp.
#include <Eigen/Dense>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include "mpc/common/csv.hpp"
#include "mpc/sim/trace.hpp"

namespace mpc {

class Estimator;
struct Scenario;

/// Which log columns feed the estimator: measurement entry i ← column measurement[i], input
/// entry j ← column input[j] (inputs may be empty for an estimator without input).
struct LogMapping {
  std::vector<std::string> measurement;  ///< ny column names
  std::vector<std::string> input;        ///< nu column names
};

struct ReplayResult {
  Eigen::VectorXd t;                  ///< samples, [s]
  Eigen::MatrixXd estimate;           ///< nx x samples, x̂ after each sample's update
  std::vector<char> accepted;         ///< samples, 1 if the update took the sample
  int dropped = 0;                    ///< samples the estimator's gate dropped during the replay
  int held_inputs = 0;                ///< input entries that were missing and held at their last value
  double dt_min = 0.0, dt_max = 0.0;  ///< [s] smallest / largest log sample spacing
};

/// Replays a log through an estimator (not reset here: call est.reset(x0, P0) first).
/// Sample 0: update(y_0); sample i ≥ 1: predict(u_{i−1}) then update(y_i), with u held from
/// the previous sample (zero-order hold). The estimator runs at its own fixed period; compare
/// dt_min/dt_max with it. A missing input entry holds its last finite value (0 before any).
/// Throws InputError("<file>:1", "column 'az' not in the log (mapped to measurement 2); ...")
/// for a mapped column that is absent, or if the mapping sizes differ from the estimator's.
ReplayResult replay_estimator(const Log& log, const LogMapping& mapping, Estimator& est);

// ---------------------------------------------------------------------------------------------
// [SECTION] Session replay of a log: the session's estimator, then its MPC on the estimates

/// The re-run MPC's command against the logged one, for one input.
struct InputComparison {
  std::string name;       ///< input name (the model's)
  std::string column;     ///< log column it was compared with
  int samples = 0;        ///< samples with a logged value (NaN entries are skipped)
  double rms = 0.0;       ///< [input units] sqrt(mean (u_new − u_logged)²)
  double max_abs = 0.0;   ///< [input units] max |u_new − u_logged|
  double max_time = 0.0;  ///< [s] log time of that largest difference
};

struct LogReplayReport {
  std::string source;                            ///< the log's file name
  std::string estimator;                         ///< estimator.kind
  std::vector<std::string> state_names;          ///< nx
  std::vector<std::string> input_names;          ///< nu
  std::vector<std::string> measurement_columns;  ///< ny log columns, in estimator.measured order
  std::vector<std::string> input_columns;        ///< nu log columns of the applied command (empty = not logged)
  double dt = 0.0;                               ///< [s] the estimator's / controller's period
  Eigen::VectorXd t;                             ///< samples, log time [s]
  Eigen::MatrixXd x_hat;                         ///< nx x samples, estimate after each sample
  Eigen::MatrixXd x_ref;                         ///< nx x samples, the session's reference at t − t_0
  Eigen::MatrixXd u_logged;                      ///< nu x samples (NaN = missing); 0 columns if not logged
  Eigen::MatrixXd u_new;                         ///< nu x samples, the session's MPC on x̂; 0 columns if not logged
  std::vector<char> accepted;                    ///< samples, 1 if the estimator took the sample
  int samples = 0;
  int dropped = 0;                      ///< samples not taken (gated or with a missing value)
  int dropped_missing = 0;              ///< of those: a mapped measurement was missing (NaN/empty)
  int missing_values = 0;               ///< missing entries in the mapped columns
  int held_inputs = 0;                  ///< missing input entries held at their last value
  bool truncated_last_line = false;     ///< the log's cut-off last line was dropped
  double dt_min = 0.0, dt_max = 0.0;    ///< [s] log sample spacing
  std::vector<InputComparison> inputs;  ///< nu when the log has the commands, else empty
  int mpc_fallbacks = 0;                ///< re-run steps whose solve failed (fallback input)
  std::vector<std::string> warnings;    ///< also sent to the log sink
};

/// Replays a log through a session: columns mapped by estimator.log (time; measurement: ny
/// columns in the order of estimator.measured, empty = columns named after the measured
/// states; input: nu columns of the applied command, empty = not logged). The estimator
/// (make_loop_estimator, reset to its x0, P0) runs as replay_estimator does; the inputs it
/// predicts with are the logged commands (held over missing entries; the plant's operating
/// input if none is logged). Where the log has the commands, the session's MPC (MpcController
/// with make_solver) is re-run on x̂_k with the session's reference at t_k − t_0 (input reference
/// plus the operating input, as the Simulator does), u_new clamped to the input bounds, and each
/// input's RMS / max difference to the logged command is reported: zero for the tuning that
/// produced the log, the change in behaviour for a new tuning.
/// Throws InputError("estimator.kind") for kind none, InputError("<file>:1") for a mapped
/// column that is absent (naming it and the mapping key), or the loop estimator's errors.
/// A log spacing that differs from controller.dt by more than 1 % gives a warning.
LogReplayReport replay_log(const Log& log, const Scenario& scenario);

/// CSV: t, x_hat.<state>..., ref.<state>..., u_log.<input>..., u_new.<input>..., accepted.
void write_replay_csv(const LogReplayReport& r, std::ostream& out);

/// A Trace of the replay for the plot code: x = x̂, x_ref = reference, inputs = the logged
/// commands ("<input> logged") followed by the re-run MPC's ("<input> new"): 2 nu rows (nu when
/// the log has no commands: the MPC is not re-run then and the input rows are empty). No prediction.
Trace replay_trace(const LogReplayReport& r);

// ---------------------------------------------------------------------------------------------
// [SECTION] Log generation: a simulated robot with realistic sensors

/// Sensor model of generate_log. Tumbller (measured states among x, theta, theta_dot): an
/// MPU-6050-like IMU and wheel encoders; every other measured state, or any other robot:
/// the state plus white noise of estimator.measurement_noise.
struct LogGenerationSettings {
  unsigned seed = 1;
  double duration = 0.0;  ///< [s]; 0 = simulation.duration
  /// Input disturbance: white noise std added to the applied input each period [input units]
  /// (on top of simulation.disturbance), the unmodelled part of the robot.
  double input_noise_std = 0.02;
  // Tumbller IMU (raw counts as the firmware reads them over I²C)
  double accel_counts_per_g = 17500.0;               ///< [counts/g] upright a_z reads 17000–18000
  double accel_noise_counts = 120.0;                 ///< white noise std per axis [counts]
  double accel_bias_x = 40.0, accel_bias_z = -60.0;  ///< [counts]
  double gyro_counts_per_dps = 131.0;                ///< [counts/(°/s)] (±250 °/s range)
  double gyro_noise = 0.01;                          ///< [rad/s] white noise std
  double gyro_bias = 0.005;                          ///< [rad/s] constant bias
  double wheel_radius = 0.034;                       ///< [m]
  int encoder_edges_per_rev = 780;                   ///< quadrature edges per wheel revolution
  /// I²C corruption of the raw a_z: samples (a Poisson process of this rate, never sample 0)
  /// whose a_z reads a value uniform in [spike_min, spike_max] counts instead (0 = none).
  double spike_rate = 1.5;                      ///< [1/s]
  double spike_min = -3000.0, spike_max = 0.0;  ///< [counts]
};

struct GeneratedLog {
  std::string csv;                   ///< the log text (header + one line per control period)
  std::vector<int> spike_samples;    ///< sample indices whose raw a_z was corrupted
  std::vector<std::string> columns;  ///< header, time first
  int samples = 0;
  double estimator_rmse = 0.0;  ///< the robot's own estimate vs the truth, over every state
};

/// Simulates the robot closed loop as it would run: the nonlinear plant (RK4, simulation.substeps
/// per period, the model's dynamics, input saturated), sensors as in LogGenerationSettings, the
/// session's estimator on those measurements (kind none: the true state), the session's MPC on
/// its estimate. Columns: t, then sensor columns (Tumbller: ax_raw, az_raw, gyro_raw [counts],
/// wheel_angle [rad]), the mapped measurement columns (estimator.log.measurement, else named
/// after the measured states; Tumbller: x ← wheel_angle · wheel_radius, theta ← atan2(ax_raw,
/// az_raw), theta_dot ← gyro_raw in rad/s, i.e. already in state units), the applied command
/// (estimator.log.input, else u_<input>), then the simulation truth: true_<state>... and
/// true_spike (1 on a corrupted sample). Numbers are written in shortest round-trip form, so
/// replay_log with the same session reproduces the robot's estimate and command exactly.
GeneratedLog generate_log(const Scenario& scenario, const LogGenerationSettings& settings = {});

}  // namespace mpc
