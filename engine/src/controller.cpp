#include "mpc/controller.hpp"

#include <chrono>

#include "mpc/error.hpp"

namespace mpc {

MpcController::MpcController(const MpcProblem& problem, std::unique_ptr<QpSolver> solver)
    : builder_(problem), solver_(std::move(solver)) {
  if (!solver_) throw InputError("controller.solver", "no solver given");
  const SparseLayout& L = builder_.layout();
  u0_ = Eigen::VectorXd::Zero(L.nu);
  pred_x_ = Eigen::MatrixXd::Zero(L.nx, L.N + 1);
  pred_u_ = Eigen::MatrixXd::Zero(L.nu, L.N);
  setup_status_ = solver_->setup(builder_.qp());
}

void MpcController::reset() {
  have_plan_ = false;
  pred_x_.setZero();
  pred_u_.setZero();
  u0_.setZero();
}

const StepInfo& MpcController::step(const Eigen::Ref<const Eigen::VectorXd>& x_hat,
                                    const Eigen::Ref<const Eigen::MatrixXd>& x_ref,
                                    const Eigen::Ref<const Eigen::MatrixXd>& u_ref) {
  const SparseLayout& L = builder_.layout();
  const auto t0 = std::chrono::steady_clock::now();
  builder_.update(x_hat, x_ref, u_ref);
  solver_->update_q(builder_.q());
  solver_->update_bounds(builder_.l(), builder_.u());
  const QpResult& r = solver_->solve();
  const auto t1 = std::chrono::steady_clock::now();

  info_.status = r.status;
  info_.iterations = r.iterations;
  info_.objective = r.objective;
  info_.solve_time = std::chrono::duration<double>(t1 - t0).count();
  info_.fallback = !is_success(r.status) || setup_status_ == SolveStatus::invalid_input ||
                   setup_status_ == SolveStatus::non_convex;
  if (!info_.fallback) {
    for (int k = 0; k <= L.N; ++k) pred_x_.col(k) = r.x.segment(L.state(k), L.nx);
    for (int k = 0; k < L.N; ++k) pred_u_.col(k) = r.x.segment(L.input(k), L.nu);
    u0_ = pred_u_.col(0);
    have_plan_ = true;
  } else {
    // Previous plan shifted by one step (its second input), clamped to the bounds.
    const MpcProblem& p = builder_.problem();
    if (have_plan_ && L.N > 1) {
      for (int k = 0; k + 1 < L.N; ++k) pred_u_.col(k) = pred_u_.col(k + 1);
      u0_ = pred_u_.col(0);
    } else {
      u0_.setZero();
    }
    u0_ = u0_.cwiseMax(p.u_min).cwiseMin(p.u_max);
  }
  return info_;
}

}  // namespace mpc
