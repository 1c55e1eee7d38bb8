#pragma once
// Discrete-time dynamics with Jacobians, for the EKF and the MHE: an affine model, and a
// continuous mpc::Plant discretized with the input held (RK4 or forward Euler).
#include <Eigen/Dense>
#include <memory>

namespace mpc {

class Plant;

/// Discrete-time dynamics x_{k+1} = f(x_k, u_k) with Jacobians. Implementations keep their
/// own workspace (hence non-const); step() and jacobians() allocate nothing.
class DiscreteModel {
 public:
  virtual ~DiscreteModel() = default;
  virtual int nx() const = 0;
  virtual int nu() const = 0;
  virtual void step(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                    Eigen::Ref<Eigen::VectorXd> x_next) = 0;
  /// Fx = ∂f/∂x (nx x nx), Fu = ∂f/∂u (nx x nu) at (x, u).
  virtual void jacobians(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                         Eigen::Ref<Eigen::MatrixXd> Fx, Eigen::Ref<Eigen::MatrixXd> Fu) = 0;
  /// True if f is affine (Jacobians constant): MHE then never re-linearizes.
  virtual bool is_linear() const { return false; }
};

/// x_{k+1} = A x_k + B u_k + c.
class LinearDiscreteModel final : public DiscreteModel {
 public:
  LinearDiscreteModel(Eigen::MatrixXd A, Eigen::MatrixXd B, Eigen::VectorXd c = {});
  int nx() const override { return static_cast<int>(A_.rows()); }
  int nu() const override { return static_cast<int>(B_.cols()); }
  void step(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
            Eigen::Ref<Eigen::VectorXd> x_next) override;
  void jacobians(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                 Eigen::Ref<Eigen::MatrixXd> Fx, Eigen::Ref<Eigen::MatrixXd> Fu) override;
  bool is_linear() const override { return true; }

 private:
  Eigen::MatrixXd A_, B_;
  Eigen::VectorXd c_;
};

/// A continuous mpc::Plant discretized over dt with the input held (zero-order hold):
/// classical RK4 with `substeps` steps (method rk4) or one forward-Euler step x + dt f(x, u)
/// (method euler, the paper's eq. 39 form). Jacobians are central finite differences of this
/// discrete map (step h), so they match what step() computes, not the continuous A, B.
class PlantDiscretization final : public DiscreteModel {
 public:
  enum class Method { euler, rk4 };
  PlantDiscretization(std::shared_ptr<const Plant> plant, double dt, Method method = Method::rk4, int substeps = 1,
                      double h = 1e-6);
  int nx() const override { return nx_; }
  int nu() const override { return nu_; }
  void step(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
            Eigen::Ref<Eigen::VectorXd> x_next) override;
  void jacobians(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                 Eigen::Ref<Eigen::MatrixXd> Fx, Eigen::Ref<Eigen::MatrixXd> Fu) override;

 private:
  std::shared_ptr<const Plant> plant_;
  double dt_;
  Method method_;
  int substeps_, nx_, nu_;
  double h_;
  Eigen::VectorXd k1_, k2_, k3_, k4_, tmp_, xp_, xm_, up_, um_, fp_, fm_;
};

}  // namespace mpc
