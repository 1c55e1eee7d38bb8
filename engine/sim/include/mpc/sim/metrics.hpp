#pragma once
// Numbers that summarise a closed-loop run.
#include <Eigen/Dense>
#include <string>
#include <vector>

#include "mpc/qp/mpc_problem.hpp"
#include "mpc/sim/trace.hpp"

namespace mpc {

struct Metrics {
  std::vector<std::string> state_names, input_names;
  int steps = 0;
  Eigen::VectorXd rmse;            ///< nx, RMS of x − ref over the run
  Eigen::VectorXd max_abs_error;   ///< nx, max |x − ref|
  Eigen::VectorXd max_abs_u;       ///< nu
  int state_violations = 0;        ///< steps where some state left its bounds (tol 1e-6)
  double max_state_violation = 0;  ///< largest excursion beyond a state bound
  int input_violations = 0;        ///< steps where some input left its bounds (tol 1e-6)
  double max_input_violation = 0;
  Eigen::VectorXd estimation_rmse;  ///< nx, RMS of x − x̂ over the run (zeros without an estimator)
  int dropped_samples = 0;          ///< measurements the estimator gated out
  int fallbacks = 0;                ///< steps that used the fallback input
  int failed_solves = 0;            ///< steps whose status was not solved/solved_inaccurate
  double solve_us_median = 0, solve_us_p99 = 0, solve_us_max = 0;
  double iterations_median = 0;
  int iterations_max = 0;
  /// Why the run counts as failed, one sentence each (empty: it did not). A run fails when a
  /// solve failed or a state diverged: became non-finite or left 1e6 times its scale (the
  /// largest of 1, |x0|, |reference| and its finite bounds), a size no working loop reaches.
  std::vector<std::string> failures;
  bool failed() const { return !failures.empty(); }
};

/// A state's divergence threshold as a multiple of its scale (Metrics::failures).
inline constexpr double kDivergenceFactor = 1e6;

Metrics compute_metrics(const Trace& trace, const MpcProblem& problem);
/// JSON object with per-state values keyed by state name (see README).
std::string metrics_to_json(const Metrics& m);
/// The same object with `plan`: the predicted trajectories of control step `plan_step` of the run,
///   "plan": {"step", "t", "dt", "states": [[nx] per stage 0..N], "inputs": [[nu] per stage
///   0..N−1], "state_names", "input_names"}
/// (no `plan` when the run has no such step).
std::string metrics_to_json(const Metrics& m, const Trace& trace, int plan_step = 0);
/// Human-readable table.
std::string metrics_table(const Metrics& m);
/// p in [0, 1]; linear interpolation between order statistics. Copies (not for hot paths).
double percentile(std::vector<double> values, double p);

}  // namespace mpc
