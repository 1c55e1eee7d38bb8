#pragma once
// A Session resolved against the model registry: the concrete plant, the discrete MPC
// problem, and the closed-loop simulator that runs it.
#include <memory>
#include <string>
#include <vector>

#include "mpc/controller.hpp"
#include "mpc/metrics.hpp"
#include "mpc/mpc_problem.hpp"
#include "mpc/reference.hpp"
#include "mpc/robot_model.hpp"
#include "mpc/session.hpp"
#include "mpc/trace.hpp"

namespace mpc {

struct Scenario {
  Session session;              ///< what it was built from
  const RobotModel* robot = nullptr;
  ModelParameters parameters;   ///< defaults with the session's overrides applied
  std::shared_ptr<const Plant> plant;
  ContinuousModel continuous;   ///< linearization the MPC plans on
  MpcProblem problem;           ///< discretized (ZOH) with weights and bounds
  Eigen::VectorXd x0;           ///< nx initial state
  /// Spectral radius of the unconstrained receding-horizon loop on the MPC model (≥ 1: the
  /// controller cannot stabilise even without active constraints).
  double unconstrained_radius = 0.0;
  std::vector<std::string> warnings;  ///< tuning problems worth showing (also sent to the log)
};

/// Throws InputError naming the key path.
Scenario build_scenario(const Session& session);

/// Closed-loop simulation. Construction sizes everything; run() re-simulates the whole
/// horizon into a reused Trace without allocating.
class Simulator {
 public:
  explicit Simulator(const Scenario& scenario);
  const Trace& run();
  const Trace& trace() const { return trace_; }
  const Scenario& scenario() const { return scenario_; }
  const MpcController& controller() const { return controller_; }

 private:
  Scenario scenario_;
  MpcController controller_;
  std::unique_ptr<Reference> reference_;
  Trace trace_;
  Eigen::MatrixXd x_ref_win_, u_ref_win_;
  Eigen::VectorXd x_, x_next_, u_, k1_, k2_, k3_, k4_, tmp_;
  Eigen::VectorXd u_op_;  ///< nu, the plant's operating input (added to the input reference)
};

/// build_scenario + Simulator::run + compute_metrics in one call.
struct RunResult {
  Trace trace;
  Metrics metrics;
};
RunResult run_session(const Session& session);

}  // namespace mpc
