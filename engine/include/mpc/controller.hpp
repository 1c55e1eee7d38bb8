#pragma once
// Receding-horizon MPC: each step updates the QP's vectors for x̂ and the reference window,
// solves warm-started, and returns u0 with the predicted trajectory.
#include <memory>

#include "mpc/qp_builder.hpp"
#include "mpc/solver_factory.hpp"

namespace mpc {

struct StepInfo {
  SolveStatus status = SolveStatus::unsolved;
  int iterations = 0;
  double solve_time = 0.0;  ///< [s], update + solve
  double objective = 0.0;
  bool fallback = false;    ///< true if u0 did not come from a successful solve
};

class MpcController {
 public:
  /// Builds the QP and sets the solver up. Throws InputError if the problem is invalid.
  MpcController(const MpcProblem& problem, std::unique_ptr<QpSolver> solver);
  SolveStatus setup_status() const { return setup_status_; }

  /// One control step. x_hat: nx; x_ref: nx x (N+1); u_ref: nu x N. Allocates nothing.
  /// On a failed solve u0 falls back to the previous plan shifted by one step, clamped to the
  /// input bounds (zero on the first step), and StepInfo::fallback is set.
  const StepInfo& step(const Eigen::Ref<const Eigen::VectorXd>& x_hat, const Eigen::Ref<const Eigen::MatrixXd>& x_ref,
                       const Eigen::Ref<const Eigen::MatrixXd>& u_ref);

  const Eigen::VectorXd& u0() const { return u0_; }                        ///< nu
  const Eigen::MatrixXd& predicted_states() const { return pred_x_; }      ///< nx x (N+1)
  const Eigen::MatrixXd& predicted_inputs() const { return pred_u_; }      ///< nu x N
  const StepInfo& last_step() const { return info_; }
  const QpBuilder& builder() const { return builder_; }
  const QpSolver& solver() const { return *solver_; }
  /// Forget the previous solution (next step starts cold).
  void reset();

 private:
  QpBuilder builder_;
  std::unique_ptr<QpSolver> solver_;
  SolveStatus setup_status_ = SolveStatus::unsolved;
  Eigen::VectorXd u0_;
  Eigen::MatrixXd pred_x_, pred_u_;
  StepInfo info_;
  bool have_plan_ = false;
};

}  // namespace mpc
