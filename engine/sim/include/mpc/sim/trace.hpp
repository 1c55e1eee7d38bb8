#pragma once
// Everything a closed-loop run records, one column per control step.
#include <Eigen/Dense>
#include <ostream>
#include <string>
#include <vector>

#include "mpc/qp/qp.hpp"

namespace mpc {

struct Trace {
  std::vector<std::string> state_names;   ///< nx
  std::vector<std::string> input_names;   ///< nu
  std::vector<std::string> output_names;  ///< n_out, the plant's derived signals (Plant::output_names)
  std::vector<std::string> output_units;  ///< n_out (Plant::output_units; "" where the plant gives none)
  int nx = 0, nu = 0, horizon = 0, n_out = 0;
  double dt = 0.0;          ///< control period [s]
  Eigen::VectorXd t;        ///< steps, time of each control step [s]
  Eigen::MatrixXd x;        ///< nx x steps, true state at t_k
  Eigen::MatrixXd x_hat;    ///< nx x steps, state the controller used
  Eigen::MatrixXd u;        ///< nu x steps, input commanded over [t_k, t_k + dt) (saturated; without disturbances)
  Eigen::MatrixXd outputs;  ///< n_out x steps, Plant::outputs at t_k (state and first actuator value of the period)
  Eigen::MatrixXd x_ref;    ///< nx x steps, reference r(t_k)
  Eigen::MatrixXd pred_x;   ///< nx*(N+1) x steps, predicted q_0..q_N stacked per step
  Eigen::MatrixXd pred_u;   ///< nu*N x steps, predicted u_0..u_{N-1} stacked per step
  std::vector<SolveStatus> status;      ///< steps
  Eigen::VectorXi iterations;           ///< steps
  Eigen::VectorXd solve_us;             ///< steps, update + solve time [µs]
  std::vector<unsigned char> fallback;  ///< steps, 1 if the step used the fallback input
  std::vector<unsigned char> dropped;   ///< steps, 1 if the estimator gated out the step's measurement
  int steps() const { return static_cast<int>(t.size()); }
  /// Sizes every buffer (allocates; keeps capacity when sizes are unchanged).
  void resize(int steps, int nx_, int nu_, int N, int n_out_ = 0);
  /// Keeps the first `steps` control steps (a run stopped early); allocates.
  void keep_first(int steps);
  /// Predicted states of step k as an nx x (N+1) map.
  Eigen::Map<const Eigen::MatrixXd> predicted_states(int k) const { return {pred_x.col(k).data(), nx, horizon + 1}; }
  Eigen::Map<const Eigen::MatrixXd> predicted_inputs(int k) const { return {pred_u.col(k).data(), nu, horizon}; }
  /// CSV: t, x.<name>..., x_hat.<name>..., ref.<name>..., u.<name>..., out.<name>..., status, iterations,
  /// solve_us, fallback, dropped
  void write_csv(std::ostream& out) const;
  /// CSV of the plans (the predicted trajectories) of the control steps `which` (empty = every
  /// step; each in 0..steps() − 1, in the order given): one row per step and stage,
  ///   step, t, stage, t_stage, <state names...>, <input names...>
  /// with t = t_k, t_stage = t_k + stage·dt, the predicted state q_stage (in the MPC model's
  /// coordinates: ξ = x − Γ2 u under a first-order hold) and input u_stage; the inputs are empty
  /// on the last stage N. Numbers in their shortest exact form (they read back
  /// to the same doubles). Throws InputError("--plan-steps") for a step out of range.
  void write_plans_csv(std::ostream& out, const std::vector<int>& which = {}) const;
};

/// Control steps written as a comma-separated list ("0,50,100"), each an integer in
/// 0..steps − 1. Throws InputError(where, "...") naming the entry and the valid range for an
/// empty list, an entry that is not an integer or one out of range.
std::vector<int> parse_step_list(const std::string& text, int steps, const std::string& where);

}  // namespace mpc
