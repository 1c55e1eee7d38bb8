#pragma once
// Estimation benchmarks of the paper's sec. VI:
//   Table III — MHE (horizons 6, 8, 10) vs the kinematic KF on the differential drive (eq. 39)
//               driven from [0.1, 0.1, 0] to [1.5, 1.5, 0] by an MPC, seeded noise, 10 runs;
//   Figure 3  — tilt KF vs complementary filter, RMSE at several accelerometer noise levels.
// Results are plain structs; format_* turns them into text tables. Seeded with
// std::mt19937_64 and an own Box–Muller transform, so numbers are bit-reproducible for a build.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "mpc/common/random.hpp"
#include "mpc/estimation/discrete_model.hpp"
#include "mpc/estimation/mhe.hpp"
#include "mpc/solvers/solver_factory.hpp"

namespace mpc {

/// Eq. 39 as a DiscreteModel: x⁺ = x + dt [v cos θ, v sin θ, ω], analytic Jacobians
///   Fx = [1 0 −dt v sin θ; 0 1 dt v cos θ; 0 0 1],  Fu = [dt cos θ 0; dt sin θ 0; 0 dt].
std::shared_ptr<DiscreteModel> make_diffdrive_discrete(double dt);

/// MHE measurement of [p_x, p_y, a_x, a_y] for the state [x, y, θ]: positions directly and
/// the accelerations "in terms of the position", a_k = (p_k − 2 p_{k−1} + p_{k−2}) / dt²
/// (C[0] = [S; S/dt²], C[1] = [0; −2S/dt²], C[2] = [0; S/dt²], S = [I₂ 0]).
MheMeasurement diffdrive_position_accel_measurement(double dt);

struct Table3Settings {
  int runs = 10;  ///< seeded runs (seed + r)
  std::uint64_t seed = 1;
  std::vector<int> horizons = {6, 8, 10};
  double dt = 0.1;                  ///< [s] sample period (N = 10 is a 1 s look-back)
  double duration = 15.0;           ///< [s] per run
  double sigma_pos = 0.1;           ///< [m] position measurement noise std
  double sigma_acc = 0.2;           ///< [m/s²] acceleration measurement noise std
  double sigma_v = 0.02;            ///< [m/s] actuator noise on v (process noise)
  double sigma_omega = 0.05;        ///< [rad/s] actuator noise on ω (process noise)
  double kkf_q = 5.0;               ///< [m²/s⁵] KKF jerk spectral density (best of 0.2, 1, 2, 5, 20, 100)
  int gauss_newton_iterations = 1;  ///< MHE GN iterations per step
  SolverConfig mhe_solver = default_mhe_solver();
  static SolverConfig default_mhe_solver();
};

struct Table3Row {
  std::string estimator;            ///< "MHE" or "KKF"
  int horizon = 0;                  ///< MHE horizon N (0 for the KKF)
  int variables = 0;                ///< QP decision variables ((N+1) nx + N nw = 5N + 3); KKF: state size 6
  double error_x = 0.0;             ///< [m] mean |x̂ − x| over all samples and runs
  double error_y = 0.0;             ///< [m] mean |ŷ − y|
  double position_error_sum = 0.0;  ///< [m] Σ over runs of the run's mean ‖p̂ − p‖
  double solve_time_us = 0.0;       ///< [µs] mean predict + update time per step
  int failed_solves = 0;            ///< MHE QP solves that did not succeed (all runs)
  int qp_iterations = 0;            ///< mean QP iterations per step (MHE)
};

struct Table3 {
  Table3Settings settings;
  std::vector<Table3Row> rows;  ///< one per horizon, then the KKF
  double final_distance = 0.0;  ///< [m] mean distance of the robot to the goal at the end
  int steps = 0;                ///< samples per run
};

/// Runs the Table III study: per run, an LTV MPC (eq. 39 re-linearized each step about its
/// previous plan, ADMM through QpSolver, state feedback so all estimators see the same data)
/// drives the noisy plant; every estimator replays the same measurements.
Table3 run_table3(const Table3Settings& settings = {});
std::string format_table3(const Table3& t);

struct TiltBenchSettings {
  double dt = 0.01;                                          ///< [s]
  double duration = 20.0;                                    ///< [s]
  std::vector<double> angle_noise = {0.02, 0.05, 0.1, 0.2};  ///< [rad] accelerometer noise, as angle
  double gyro_std = 0.02;                                    ///< [rad/s] gyro noise
  double gyro_bias = 0.05;                                   ///< [rad/s] constant gyro bias (unknown to the filters)
  double alpha = 0.98;                                       ///< complementary filter weight
  std::uint64_t seed = 7;
};

struct TiltRow {
  double angle_noise = 0.0;  ///< [rad]
  double kf_rmse = 0.0;      ///< [rad]
  double cf_rmse = 0.0;      ///< [rad]
};

/// Figure 3: true tilt θ(t) = 0.3 sin(π t) + 0.1 sin(2.6π t); gyro = θ̇ + bias + noise;
/// accelerometer a = g [sin θ, cos θ] + noise (std g·angle_noise per axis). Both filters get
/// the same samples; RMSE over the run after the first second.
std::vector<TiltRow> run_tilt_bench(const TiltBenchSettings& settings = {});
std::string format_tilt_bench(const std::vector<TiltRow>& rows);

}  // namespace mpc
