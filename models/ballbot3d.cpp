// 3D ballbot as two decoupled planar ballbots (paper sec. IV-C assumptions (ii)-(iii) and
// sec. VII-F): the sagittal x–z plane and the frontal y–z plane each follow the planar model
// of models/ballbot.cpp (eq. 12-16 with the balancing loop of eq. 20-21), with the same
// parameters. The paper controls each plane with its own MPC; subsystems() declares the two
// planes so controller.decoupled can do the same.
//
// State x = [theta_x, phi_x, theta_dot_x, phi_dot_x, theta_y, phi_y, theta_dot_y, phi_dot_y]:
// per plane the ball angle θ (ball position r θ along +x or +y) and the body lean φ (positive
// towards +x or +y) with their rates. Input û = the balancing-loop setpoints of each plane in
// the same order. Linearization: blkdiag(A_cl, A_cl), blkdiag(B_cl, B_cl) (eq. 21 per plane).
//
// Simulation structure: xs = [x (8)] (+ the two eq. 49 filter states [y_x, y_y] in the hardware
// variant), actuator = [τ_x, τ_y] (+ the two filter inputs), each torque saturated at
// ±torque_limit; the inner loop runs at 500 Hz per plane exactly as in the planar model.
// Outputs: ball position [x_ball, y_ball] = r [θ_x, θ_y] [m].
#include <limits>

#include "ballbot_planar.hpp"
#include "mpc/model/robot_model.hpp"

namespace mpc {
namespace ballbot {
namespace {

class Ballbot3dPlant final : public Plant {
 public:
  explicit Ballbot3dPlant(const Params& p) : plane_(p) {}
  int nx() const override { return 8; }
  int nu() const override { return 8; }

  /// Both planes' continuous closed loops, ẋ_i = f(x_i, sat(K (û_i − x_i))).
  void dynamics(double, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                Eigen::Ref<Eigen::VectorXd> xdot) const override {
    for (int i = 0; i < 2; ++i) plane_.closed_loop(x.data() + 4 * i, u.data() + 4 * i, xdot.data() + 4 * i);
  }

  /// Eq. 21 per plane, block diagonal.
  ContinuousModel linearize() const override {
    ContinuousModel cm;
    cm.A = Eigen::MatrixXd::Zero(8, 8);
    cm.B = Eigen::MatrixXd::Zero(8, 8);
    cm.c = Eigen::VectorXd::Zero(8);
    const Eigen::Matrix4d A = plane_.closed_loop_A(), B = plane_.closed_loop_B();
    for (int i = 0; i < 2; ++i) {
      cm.A.block<4, 4>(4 * i, 4 * i) = A;
      cm.B.block<4, 4>(4 * i, 4 * i) = B;
    }
    return cm;
  }

  std::vector<Subsystem> subsystems() const override {
    return {{"x plane", {0, 1, 2, 3}, {0, 1, 2, 3}}, {"y plane", {4, 5, 6, 7}, {4, 5, 6, 7}}};
  }

  int sim_nx() const override { return 8 + 2 * plane_.filter_states(); }
  int actuator_nu() const override { return 2 + 2 * plane_.filter_states(); }
  double inner_period() const override { return plane_.params().inner_period; }
  void inner_control(double, const Eigen::Ref<const Eigen::VectorXd>& xs,
                     const Eigen::Ref<const Eigen::VectorXd>& command,
                     Eigen::Ref<Eigen::VectorXd> actuator) const override {
    const bool f = plane_.filter_states() > 0;
    for (int i = 0; i < 2; ++i) {
      double unused = 0.0;
      plane_.inner(xs.data() + 4 * i, f ? xs(8 + i) : 0.0, command.data() + 4 * i, &actuator(i),
                   f ? &actuator(2 + i) : &unused);
    }
  }
  Eigen::VectorXd actuator_min() const override { return bound(-1.0); }
  Eigen::VectorXd actuator_max() const override { return bound(1.0); }
  void sim_dynamics(double, const Eigen::Ref<const Eigen::VectorXd>& xs,
                    const Eigen::Ref<const Eigen::VectorXd>& actuator,
                    Eigen::Ref<Eigen::VectorXd> xsdot) const override {
    const bool f = plane_.filter_states() > 0;
    for (int i = 0; i < 2; ++i) {
      double unused = 0.0;
      plane_.sim(xs.data() + 4 * i, f ? xs(8 + i) : 0.0, actuator(i), f ? actuator(2 + i) : 0.0, xsdot.data() + 4 * i,
                 f ? &xsdot(8 + i) : &unused);
    }
  }

  std::vector<std::string> output_names() const override { return {"x_ball", "y_ball"}; }
  std::vector<std::string> output_units() const override { return {"m", "m"}; }
  /// Ball position r θ per plane [m] (the paper's convention, as in the planar model).
  void outputs(double, const Eigen::Ref<const Eigen::VectorXd>& xs, const Eigen::Ref<const Eigen::VectorXd>&,
               Eigen::Ref<Eigen::VectorXd> out) const override {
    out(0) = plane_.params().r * xs(0);
    out(1) = plane_.params().r * xs(4);
  }

 private:
  Eigen::VectorXd bound(double sign) const {
    Eigen::VectorXd b = Eigen::VectorXd::Constant(actuator_nu(), sign * std::numeric_limits<double>::infinity());
    b.head<2>().setConstant(sign * plane_.params().torque_limit);
    return b;
  }
  Plane plane_;
};

class Ballbot3dModel final : public RobotModel {
 public:
  Ballbot3dModel() {
    name = "ballbot3d";
    title = "3D ballbot (two decoupled planes)";
    description =
        "CMU ballbot in 3D as two decoupled planar ballbots (x-z and y-z planes, eq. 12-16 each) with their "
        "LQR balancing loops; the MPC sends each plane's setpoints. Ball position = r * [theta_x, theta_y]. "
        "Parameters are shared with the planar model.";
    state_names = {"theta_x", "phi_x", "theta_dot_x", "phi_dot_x", "theta_y", "phi_y", "theta_dot_y", "phi_dot_y"};
    state_units = {"rad", "rad", "rad/s", "rad/s", "rad", "rad", "rad/s", "rad/s"};
    input_names = {"theta_x_sp", "phi_x_sp", "theta_dot_x_sp", "phi_dot_x_sp",
                   "theta_y_sp", "phi_y_sp", "theta_dot_y_sp", "phi_dot_y_sp"};
    input_units = state_units;
    default_session = "ballbot_circle.yaml";
  }
  ModelParameters default_parameters() const override { return ModelParameters(default_parameter_list()); }
  std::unique_ptr<Plant> make_plant(const ModelParameters& p) const override {
    return std::make_unique<Ballbot3dPlant>(params_from(p));
  }
};

}  // namespace
}  // namespace ballbot

void register_model_ballbot3d(ModelRegistry& r) { r.add(std::make_unique<ballbot::Ballbot3dModel>()); }

}  // namespace mpc
