// Discrete models for the EKF and the MHE: affine, and a Plant discretized by RK4 or Euler.
#include "mpc/estimation/discrete_model.hpp"

#include <cmath>

#include "mpc/common/error.hpp"
#include "mpc/model/robot_model.hpp"

namespace mpc {

LinearDiscreteModel::LinearDiscreteModel(Eigen::MatrixXd A, Eigen::MatrixXd B, Eigen::VectorXd c)
    : A_(std::move(A)), B_(std::move(B)), c_(std::move(c)) {
  if (A_.rows() != A_.cols() || A_.rows() < 1) throw InputError("estimator.model.A", "must be square and non-empty");
  if (B_.size() == 0) B_ = Eigen::MatrixXd::Zero(A_.rows(), 0);
  if (B_.rows() != A_.rows()) throw InputError("estimator.model.B", "expected " + std::to_string(A_.rows()) + " rows");
  if (c_.size() == 0) c_ = Eigen::VectorXd::Zero(A_.rows());
  if (c_.size() != A_.rows())
    throw InputError("estimator.model.c", "expected " + std::to_string(A_.rows()) + " entries");
}

void LinearDiscreteModel::step(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                               Eigen::Ref<Eigen::VectorXd> x_next) {
  x_next.noalias() = A_ * x;
  if (B_.cols() > 0) x_next.noalias() += B_ * u;
  x_next += c_;
}

void LinearDiscreteModel::jacobians(const Eigen::Ref<const Eigen::VectorXd>&, const Eigen::Ref<const Eigen::VectorXd>&,
                                    Eigen::Ref<Eigen::MatrixXd> Fx, Eigen::Ref<Eigen::MatrixXd> Fu) {
  Fx = A_;
  Fu = B_;
}

PlantDiscretization::PlantDiscretization(std::shared_ptr<const Plant> plant, double dt, Method method, int substeps,
                                         double h)
    : plant_(std::move(plant)), dt_(dt), method_(method), substeps_(substeps), h_(h) {
  if (!plant_) throw InputError("estimator.model", "no plant given");
  if (!(dt > 0.0)) throw InputError("estimator.dt", "must be > 0, got " + std::to_string(dt));
  if (substeps < 1) throw InputError("estimator.substeps", "must be >= 1, got " + std::to_string(substeps));
  nx_ = plant_->nx();
  nu_ = plant_->nu();
  for (Eigen::VectorXd* v : {&k1_, &k2_, &k3_, &k4_, &tmp_, &xp_, &xm_, &fp_, &fm_}) *v = Eigen::VectorXd::Zero(nx_);
  up_ = Eigen::VectorXd::Zero(nu_);
  um_ = up_;
}

void PlantDiscretization::step(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                               Eigen::Ref<Eigen::VectorXd> x_next) {
  x_next = x;
  if (method_ == Method::euler) {
    plant_->dynamics(0.0, x, u, k1_);
    x_next += dt_ * k1_;
    return;
  }
  const double h = dt_ / substeps_;
  for (int s = 0; s < substeps_; ++s) {
    const double t = s * h;
    plant_->dynamics(t, x_next, u, k1_);
    tmp_ = x_next + 0.5 * h * k1_;
    plant_->dynamics(t + 0.5 * h, tmp_, u, k2_);
    tmp_ = x_next + 0.5 * h * k2_;
    plant_->dynamics(t + 0.5 * h, tmp_, u, k3_);
    tmp_ = x_next + h * k3_;
    plant_->dynamics(t + h, tmp_, u, k4_);
    x_next += (h / 6.0) * (k1_ + 2.0 * k2_ + 2.0 * k3_ + k4_);
  }
}

void PlantDiscretization::jacobians(const Eigen::Ref<const Eigen::VectorXd>& x,
                                    const Eigen::Ref<const Eigen::VectorXd>& u, Eigen::Ref<Eigen::MatrixXd> Fx,
                                    Eigen::Ref<Eigen::MatrixXd> Fu) {
  up_ = u;
  for (int j = 0; j < nx_; ++j) {
    const double hj = h_ * (1.0 + std::abs(x(j)));
    xp_ = x;
    xp_(j) += hj;
    xm_ = x;
    xm_(j) -= hj;
    step(xp_, up_, fp_);
    step(xm_, up_, fm_);
    Fx.col(j) = (fp_ - fm_) / (2.0 * hj);
  }
  for (int j = 0; j < nu_; ++j) {
    const double hj = h_ * (1.0 + std::abs(u(j)));
    up_ = u;
    up_(j) += hj;
    um_ = u;
    um_(j) -= hj;
    step(x, up_, fp_);
    step(x, um_, fm_);
    Fu.col(j) = (fp_ - fm_) / (2.0 * hj);
  }
}

}  // namespace mpc
