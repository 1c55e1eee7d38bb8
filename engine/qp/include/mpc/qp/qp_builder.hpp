#pragma once
// MPC problem → standard-form QP. P and A are built once; a step writes q, l, u in place.
#include "mpc/qp/mpc_problem.hpp"
#include "mpc/qp/qp.hpp"

namespace mpc {

class QpBuilder {
 public:
  explicit QpBuilder(const MpcProblem& problem);
  const SparseLayout& layout() const { return layout_; }
  const MpcProblem& problem() const { return problem_; }
  /// The full QP for the problem with x̂ = 0 and zero reference.
  const Qp& qp() const { return qp_; }

  /// Writes q, l, u of qp() for this step. No allocation.
  ///   x0:    nx, measured/estimated state
  ///   x_ref: nx x (N+1), state reference r_0..r_N
  ///   u_ref: nu x N, input reference
  void update(const Eigen::Ref<const Eigen::VectorXd>& x0, const Eigen::Ref<const Eigen::MatrixXd>& x_ref,
              const Eigen::Ref<const Eigen::MatrixXd>& u_ref);
  /// New bounds (same sizes) written into l, u for the state/input bound rows.
  void set_bounds(const Eigen::VectorXd& x_min, const Eigen::VectorXd& x_max, const Eigen::VectorXd& u_min,
                  const Eigen::VectorXd& u_max);
  const Eigen::VectorXd& q() const { return qp_.q; }
  const Eigen::VectorXd& l() const { return qp_.l; }
  const Eigen::VectorXd& u() const { return qp_.u; }

 private:
  MpcProblem problem_;
  SparseLayout layout_;
  Qp qp_;
  Eigen::MatrixXd neg_Q_, neg_QN_, neg_R_;  // −Q, −QN, −R for the linear cost term
};

}  // namespace mpc
