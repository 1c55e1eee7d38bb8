// Tumbller two-wheeled self-balancing robot, modelled as a cart-pole.
//
// State x = [x, x_dot, theta, theta_dot]: cart position [m], velocity [m/s], pendulum angle
// from upright [rad] (positive leaning towards +x), angular rate [rad/s]. Input u = F:
// horizontal force on the cart [N].
//
// Lagrangian with pendulum COM at (x + l sinθ, l cosθ), T = ½(M+m)ẋ² + m l ẋ θ̇ cosθ + ½ J θ̇²
// (J = I + m l²), V = m g l cosθ, viscous friction b ẋ on the cart:
//   (M+m) ẍ + m l cosθ θ̈ − m l sinθ θ̇² = F − b ẋ
//   m l cosθ ẍ + J θ̈ − m g l sinθ = 0
// Linearized about upright (θ = 0), with p = (M+m) J − m² l²:
//   ẍ = [−J b ẋ − m² g l² θ + J F] / p,   θ̈ = [m l b ẋ + (M+m) m g l θ − m l F] / p.
// The ẍ row's input gain is J / p = (I + m l²) / p (a published script had a precedence
// slip there).
//
// Output motor_voltage (paper sec. IV-A): V = R_r / (2 k_T) · F. Each of the two wheel motors,
// with armature resistance R_r and back-EMF neglected, draws i = V / R_r and pushes the robot with
// k_T i (k_T here the force constant at the wheel rim: motor torque constant × gear ratio /
// wheel radius, [N/A]), so F = 2 k_T V / R_r. Units: Ω · N / (N/A) = V.
#include <cmath>
#include <string>
#include <vector>

#include "mpc/common/error.hpp"
#include "mpc/model/robot_model.hpp"

namespace mpc {
namespace {

constexpr const char* kScript = "authors' public Tumbller simulation script (linear_mpc)";
constexpr const char* kMotor =
    "assumed (the paper prints V = R_r/(2 k_T) u without values): 370-size brushed gear motor, k_t ~ 0.0085 N m/A, "
    "1:30 gearbox, 0.034 m wheel radius -> 7.5 N/A; R ~ 4 ohm";

struct TumbllerParams {
  double M, m, I, l, b, g;
  double R_r, k_T;  ///< motor resistance [Ω], force constant per motor at the wheel [N/A]
  explicit TumbllerParams(const ModelParameters& p)
      : M(p.get("cart_mass")),
        m(p.get("pendulum_mass")),
        I(p.get("pendulum_inertia")),
        l(p.get("com_distance")),
        b(p.get("friction")),
        g(p.get("gravity")),
        R_r(p.get("motor_resistance")),
        k_T(p.get("motor_force_constant")) {}
};

class TumbllerPlant final : public Plant {
 public:
  explicit TumbllerPlant(const TumbllerParams& p) : p_(p) {
    if (p_.M <= 0 || p_.m <= 0 || p_.I < 0 || p_.l <= 0 || p_.b < 0 || p_.g <= 0)
      throw InputError("model.parameters",
                       "Tumbller masses, COM distance and gravity must be > 0, "
                       "inertia and friction >= 0");
    if (!(p_.R_r > 0) || !(p_.k_T > 0))
      throw InputError("model.parameters", "Tumbller motor_resistance and motor_force_constant must be > 0");
  }
  int nx() const override { return 4; }
  int nu() const override { return 1; }

  void dynamics(double, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                Eigen::Ref<Eigen::VectorXd> xdot) const override {
    const double xd = x(1), th = x(2), thd = x(3), F = u(0);
    const double s = std::sin(th), c = std::cos(th);
    const double J = p_.I + p_.m * p_.l * p_.l;
    const double ml = p_.m * p_.l;
    const double det = (p_.M + p_.m) * J - ml * ml * c * c;
    const double rhs1 = F - p_.b * xd + ml * s * thd * thd;  // cart equation right-hand side
    const double rhs2 = ml * p_.g * s;                       // pendulum equation right-hand side
    xdot(0) = xd;
    xdot(1) = (J * rhs1 - ml * c * rhs2) / det;
    xdot(2) = thd;
    xdot(3) = ((p_.M + p_.m) * rhs2 - ml * c * rhs1) / det;
  }

  ContinuousModel linearize() const override {
    const double J = p_.I + p_.m * p_.l * p_.l;
    const double ml = p_.m * p_.l;
    const double p = (p_.M + p_.m) * J - ml * ml;
    ContinuousModel cm;
    cm.A = Eigen::MatrixXd::Zero(4, 4);
    cm.B = Eigen::MatrixXd::Zero(4, 1);
    cm.c = Eigen::VectorXd::Zero(4);
    cm.A(0, 1) = 1;
    cm.A(1, 1) = -J * p_.b / p;
    cm.A(1, 2) = -ml * ml * p_.g / p;
    cm.A(2, 3) = 1;
    cm.A(3, 1) = ml * p_.b / p;
    cm.A(3, 2) = (p_.M + p_.m) * ml * p_.g / p;
    cm.B(1, 0) = J / p;
    cm.B(3, 0) = -ml / p;
    cm.state_names = {"x", "x_dot", "theta", "theta_dot"};
    cm.input_names = {"F"};
    return cm;
  }

  std::vector<std::string> output_names() const override { return {"motor_voltage"}; }
  std::vector<std::string> output_units() const override { return {"V"}; }
  /// Motor voltage V = R_r / (2 k_T) F (sec. IV-A) for the applied force F = actuator(0).
  void outputs(double, const Eigen::Ref<const Eigen::VectorXd>&, const Eigen::Ref<const Eigen::VectorXd>& actuator,
               Eigen::Ref<Eigen::VectorXd> out) const override {
    out(0) = p_.R_r / (2.0 * p_.k_T) * actuator(0);
  }

 private:
  TumbllerParams p_;
};

class TumbllerModel final : public RobotModel {
 public:
  TumbllerModel() {
    name = "tumbller";
    title = "Tumbller self-balancing robot";
    description = "Two-wheeled inverted pendulum as a cart-pole; input is the horizontal wheel force.";
    state_names = {"x", "x_dot", "theta", "theta_dot"};
    state_units = {"m", "m/s", "rad", "rad/s"};
    input_names = {"F"};
    input_units = {"N"};
    default_session = "tumbller_sine.yaml";
  }
  ModelParameters default_parameters() const override {
    return ModelParameters({
        {"cart_mass", 0.493, "kg", "mass of the wheel base (cart)", kScript},
        {"pendulum_mass", 0.312, "kg", "mass of the body (pendulum)", kScript},
        {"pendulum_inertia", 0.00024, "kg m^2", "body inertia about its COM", kScript},
        {"com_distance", 0.04, "m", "pivot (axle) to body COM", kScript},
        {"friction", 0.01, "N s/m", "viscous friction on the cart", kScript},
        {"gravity", 9.81, "m/s^2", "gravitational acceleration", "standard value"},
        {"motor_resistance", 4.0, "ohm", "armature resistance R_r of each wheel motor (motor_voltage = R_r/(2 k_T) F)",
         kMotor},
        {"motor_force_constant", 7.5, "N/A",
         "force per ampere k_T of each motor at the wheel rim (torque constant x gear ratio / wheel radius)", kMotor},
    });
  }
  std::unique_ptr<Plant> make_plant(const ModelParameters& p) const override {
    return std::make_unique<TumbllerPlant>(TumbllerParams(p));
  }
};

}  // namespace

void register_model_tumbller(ModelRegistry& r) { r.add(std::make_unique<TumbllerModel>()); }

}  // namespace mpc
