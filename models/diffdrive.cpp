// Differential-drive (unicycle) robot, the kinematics of the paper's eq. 39 in continuous form:
//   ẋ = v cos θ,  ẏ = v sin θ,  θ̇ = ω.
// State [x, y, theta]: position [m], heading [rad] (from the x axis, counter-clockwise).
// Input [v, omega]: forward speed [m/s], turn rate [rad/s]. Eq. 39 is its forward-Euler step.
//
// Operating point. Linearized about a standing robot (v = 0) the heading drops out of the
// position rows (∂ẋ/∂θ = −v sin θ = 0): the lateral direction is uncontrollable and no linear
// MPC can reach a goal beside the robot. linearize() therefore uses a moving operating point,
// x_op = [0, 0, θ0], u_op = [v0, 0] with v0 > 0 (default 0.2 m/s) and θ0 (default π/4, the
// heading from the paper's start [0.1, 0.1] to its goal [1.5, 1.5]):
//   A = [0 0 −v0 sin θ0; 0 0 v0 cos θ0; 0 0 0],  B = [cos θ0 0; sin θ0 0; 0 1],
//   c = f(x_op, u_op) − A x_op − B u_op = [v0 θ0 sin θ0, −v0 θ0 cos θ0, 0].
// (A, B) is then controllable (rank [B AB] = 3). This operating point is not an equilibrium
// (f(x_op, u_op) = [v0 cos θ0, v0 sin θ0, 0]); a goal-reaching loop should re-linearize about
// its current estimate each step (see estimation_bench.cpp), this one-point model is the
// starting guess and what an LTI session uses.
#include "mpc/models/diffdrive.hpp"

#include <cmath>
#include <numbers>

#include "mpc/common/error.hpp"
#include "mpc/model/robot_model.hpp"

namespace mpc {

void diffdrive_kinematics(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                          Eigen::Ref<Eigen::VectorXd> xdot) {
  xdot(0) = u(0) * std::cos(x(2));
  xdot(1) = u(0) * std::sin(x(2));
  xdot(2) = u(1);
}

void diffdrive_jacobians(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                         Eigen::Ref<Eigen::MatrixXd> fx, Eigen::Ref<Eigen::MatrixXd> fu) {
  const double s = std::sin(x(2)), c = std::cos(x(2));
  fx.setZero();
  fx(0, 2) = -u(0) * s;
  fx(1, 2) = u(0) * c;
  fu.setZero();
  fu(0, 0) = c;
  fu(1, 0) = s;
  fu(2, 1) = 1.0;
}

namespace {

constexpr const char* kChoice = "operating point chosen so the linearization is controllable (models/diffdrive.cpp)";

class DiffDrivePlant final : public Plant {
 public:
  DiffDrivePlant(double v0, double theta0) : v0_(v0), th0_(theta0) {
    if (!(v0 > 0.0) || !std::isfinite(v0))
      throw InputError("model.parameters.v0",
                       "must be > 0 (a standing robot's linearization is uncontrollable), got " + std::to_string(v0));
    if (!std::isfinite(theta0)) throw InputError("model.parameters.theta0", "must be finite");
  }
  int nx() const override { return 3; }
  int nu() const override { return 2; }

  void dynamics(double, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                Eigen::Ref<Eigen::VectorXd> xdot) const override {
    diffdrive_kinematics(x, u, xdot);
  }

  ContinuousModel linearize() const override {
    const double s = std::sin(th0_), c = std::cos(th0_);
    ContinuousModel cm;
    cm.A = Eigen::MatrixXd::Zero(3, 3);
    cm.B = Eigen::MatrixXd::Zero(3, 2);
    diffdrive_jacobians(operating_state(), operating_input(), cm.A, cm.B);
    cm.c = Eigen::VectorXd::Zero(3);
    cm.c(0) = v0_ * th0_ * s;
    cm.c(1) = -v0_ * th0_ * c;
    cm.state_names = {"x", "y", "theta"};
    cm.input_names = {"v", "omega"};
    return cm;
  }
  Eigen::VectorXd operating_state() const override { return Eigen::Vector3d(0.0, 0.0, th0_); }
  Eigen::VectorXd operating_input() const override { return Eigen::Vector2d(v0_, 0.0); }
  bool operating_point_is_equilibrium() const override { return false; }

 private:
  double v0_, th0_;
};

class DiffDriveModel final : public RobotModel {
 public:
  DiffDriveModel() {
    name = "diffdrive";
    title = "Differential-drive robot (kinematic)";
    description = "Unicycle kinematics of eq. 39: inputs forward speed and turn rate; used for MHE vs KKF.";
    state_names = {"x", "y", "theta"};
    state_units = {"m", "m", "rad"};
    input_names = {"v", "omega"};
    input_units = {"m/s", "rad/s"};
    default_session = "diffdrive_goal.yaml";
  }
  ModelParameters default_parameters() const override {
    return ModelParameters({
        {"v0", 0.2, "m/s", "forward speed of the linearization point (> 0)", kChoice},
        {"theta0", std::numbers::pi / 4, "rad", "heading of the linearization point", kChoice},
    });
  }
  std::unique_ptr<Plant> make_plant(const ModelParameters& p) const override {
    return std::make_unique<DiffDrivePlant>(p.get("v0"), p.get("theta0"));
  }
};

}  // namespace

void register_model_diffdrive(ModelRegistry& r) { r.add(std::make_unique<DiffDriveModel>()); }

}  // namespace mpc
