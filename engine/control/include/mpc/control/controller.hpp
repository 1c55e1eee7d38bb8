#pragma once
// Receding-horizon MPC: each step updates the QP's vectors for x̂ and the reference window,
// solves warm-started, and returns u0 with the predicted trajectory. When a solve does not
// succeed (not solved / solved_inaccurate) the configured fallback law supplies u0.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "mpc/linalg/riccati_equations.hpp"
#include "mpc/qp/qp_builder.hpp"
#include "mpc/solvers/solver_factory.hpp"

namespace mpc {

struct StepInfo {
  SolveStatus status = SolveStatus::unsolved;
  int iterations = 0;
  double solve_time = 0.0;  ///< [s], update + solve
  double objective = 0.0;
  bool fallback = false;  ///< true if u0 did not come from a successful solve
};

/// What u0 is when a solve fails or stops at a limit (session key `controller.fallback`).
struct FallbackLaw {
  enum class Kind { hold, pd };
  /// hold: the previous plan shifted one step (zero on the first step), clamped to the input bounds.
  /// pd:   u0 = u_ref,0 − K (x̂ − r_0), clamped to the input bounds.
  Kind kind = Kind::hold;
  Eigen::MatrixXd K;  ///< nu x nx baseline gain (pd)
};

/// The gain K of solve_lqr (mpc/linalg/riccati_equations.hpp) for the fallback law. Throws
/// InputError("controller.fallback.gain") if R is not positive definite or the Riccati equation does not converge ((A,
/// B) not stabilizable), saying to give the gain explicitly.
Eigen::MatrixXd lqr_gain(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                         const Eigen::MatrixXd& R);

class MpcController {
 public:
  /// Builds the QP and sets the solver up. Throws InputError if the problem is invalid or the
  /// fallback gain has the wrong size.
  MpcController(const MpcProblem& problem, std::unique_ptr<QpSolver> solver, FallbackLaw fallback = {});
  SolveStatus setup_status() const { return setup_status_; }

  /// One control step. x_hat: nx; x_ref: nx x (N+1); u_ref: nu x N. Allocates nothing.
  /// On a failed solve u0 comes from the fallback law and StepInfo::fallback is set; with pd the
  /// predicted trajectory is the fallback law rolled out on the MPC model.
  const StepInfo& step(const Eigen::Ref<const Eigen::VectorXd>& x_hat, const Eigen::Ref<const Eigen::MatrixXd>& x_ref,
                       const Eigen::Ref<const Eigen::MatrixXd>& u_ref);

  const Eigen::VectorXd& u0() const { return u0_; }                    ///< nu
  const Eigen::MatrixXd& predicted_states() const { return pred_x_; }  ///< nx x (N+1)
  const Eigen::MatrixXd& predicted_inputs() const { return pred_u_; }  ///< nu x N
  const StepInfo& last_step() const { return info_; }
  const QpBuilder& builder() const { return builder_; }
  const QpSolver& solver() const { return *solver_; }
  const FallbackLaw& fallback_law() const { return fallback_; }
  /// Forget the previous solution (next step starts cold).
  void reset();

 private:
  void apply_fallback(const Eigen::Ref<const Eigen::VectorXd>& x_hat, const Eigen::Ref<const Eigen::MatrixXd>& x_ref,
                      const Eigen::Ref<const Eigen::MatrixXd>& u_ref);

  QpBuilder builder_;
  std::unique_ptr<QpSolver> solver_;
  FallbackLaw fallback_;
  SolveStatus setup_status_ = SolveStatus::unsolved;
  Eigen::VectorXd u0_;
  Eigen::VectorXd xi_;  ///< nx, the state the QP starts from (x̂, or x̂ − Γ2 u under a first-order hold)
  /// x̂ in the model's coordinates: x̂ itself, or x̂ − hold_offset u for a first-order-hold model.
  const Eigen::VectorXd& planning_state(const Eigen::Ref<const Eigen::VectorXd>& x_hat,
                                        const Eigen::Ref<const Eigen::MatrixXd>& u_ref);
  Eigen::MatrixXd pred_x_, pred_u_;
  Eigen::VectorXd e_, xn_;  ///< nx scratch (pd roll-out)
  StepInfo info_;
  bool have_plan_ = false;
};

/// One decoupled subsystem of an MPC problem: its indices into the full state and input, and
/// the sub-problem on them (rows/columns of A, B, c, Q, QN, R and the bounds).
struct SubProblem {
  std::string name;
  std::vector<int> states, inputs;
  MpcProblem problem;
};

/// A subsystem's state and input indices (Plant::Subsystem without the model dependency).
struct SubsystemIndices {
  std::string name;
  std::vector<int> states, inputs;
};
/// Splits `p` along the subsystems (together a partition of the states and of the inputs).
/// Throws InputError("controller.decoupled", ...) when they do not partition the states and
/// inputs, when A or B couple them (an entry beyond 1e-12: "the model's subsystems are coupled
/// through A(2,5) = 0.3") or when Q, QN or R is not block diagonal along them.
std::vector<SubProblem> decouple_problem(const MpcProblem& p, const std::vector<SubsystemIndices>& subsystems);

/// Several independent MPCs on the subsystems of one problem, stepped as one controller: the
/// full x̂ and reference are split, each sub-controller solves its own QP, and u0 and the
/// predicted trajectories are assembled back. StepInfo: iterations and solve time summed,
/// status the first unsuccessful one (else solved_inaccurate if any, else solved), fallback if any.
class DecoupledController {
 public:
  /// `make` builds each sub-problem's solver; `fallback` is split into the subsystem blocks of K.
  DecoupledController(const MpcProblem& problem, std::vector<SubProblem> parts,
                      const std::function<std::unique_ptr<QpSolver>(const MpcProblem&)>& make,
                      const FallbackLaw& fallback = {});
  const StepInfo& step(const Eigen::Ref<const Eigen::VectorXd>& x_hat, const Eigen::Ref<const Eigen::MatrixXd>& x_ref,
                       const Eigen::Ref<const Eigen::MatrixXd>& u_ref);
  const Eigen::VectorXd& u0() const { return u0_; }
  const Eigen::MatrixXd& predicted_states() const { return pred_x_; }
  const Eigen::MatrixXd& predicted_inputs() const { return pred_u_; }
  const StepInfo& last_step() const { return info_; }
  int parts() const { return static_cast<int>(ctl_.size()); }
  const MpcController& part(int i) const { return ctl_[static_cast<std::size_t>(i)]; }
  const SubProblem& sub_problem(int i) const { return sub_[static_cast<std::size_t>(i)]; }
  void reset();

 private:
  std::vector<SubProblem> sub_;
  std::vector<MpcController> ctl_;
  std::vector<Eigen::VectorXd> xh_;       // per part: x̂ of the part
  std::vector<Eigen::MatrixXd> xr_, ur_;  // per part: reference windows
  Eigen::VectorXd u0_;
  Eigen::MatrixXd pred_x_, pred_u_;
  StepInfo info_;
};

}  // namespace mpc
