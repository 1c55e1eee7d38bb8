// Quadrotor (5 kg subterranean drone) for position tracking.
//
// State x = [x, y, z, vx, vy, vz, phi, theta] (ground frame; roll and pitch with yaw folded
// in), input u = [phi_cmd, theta_cmd, T_cmd] with T the mass-normalized thrust [m/s^2].
// Translational dynamics (paper eq. 2-4, yaw ψ = 0, F_ext an external force):
//   p̈ = T · R e3 − g e3 + F_ext / m,   R e3 = [sinθ cosφ, −sinφ, cosθ cosφ]   (R = Rz Ry Rx)
// Attitude: the inner attitude loop is modelled as a first-order response (eq. 8-9):
//   φ̇ = (k φ_cmd − φ)/τ,   θ̇ = (k θ_cmd − θ)/τ.
// Linearized about hover (φ = θ = 0, T = g; eq. 7): ẍ = g θ, ÿ = −g φ, z̈ = T − g, so the
// gravity/thrust offset is the affine term c = −g e_z (with the input reference T = g).
// The printed discrete eq. 10 has dimensional slips (dt²/(2g) where g·dt²/2 belongs); the
// MPC model here is discretized exactly by ZOH from these continuous equations instead.
#include <cmath>

#include "mpc/error.hpp"
#include "mpc/robot_model.hpp"

namespace mpc {
namespace {

constexpr const char* kScript = "authors' public drone simulation script (linear_mpc)";

struct QuadParams {
  double m, g, k, tau, fx, fy, fz;
  explicit QuadParams(const ModelParameters& p)
      : m(p.get("mass")),
        g(p.get("gravity")),
        k(p.get("attitude_gain")),
        tau(p.get("attitude_time_constant")),
        fx(p.get("external_force_x")),
        fy(p.get("external_force_y")),
        fz(p.get("external_force_z")) {}
};

class QuadrotorPlant final : public Plant {
 public:
  explicit QuadrotorPlant(const QuadParams& p) : p_(p) {
    if (p_.m <= 0 || p_.g <= 0 || p_.tau <= 0 || p_.k <= 0)
      throw InputError("model.parameters", "quadrotor mass, gravity, attitude gain and time constant must be > 0");
  }
  int nx() const override { return 8; }
  int nu() const override { return 3; }

  void dynamics(double, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                Eigen::Ref<Eigen::VectorXd> xdot) const override {
    const double phi = x(6), th = x(7), T = u(2);
    xdot.head<3>() = x.segment<3>(3);
    xdot(3) = T * std::sin(th) * std::cos(phi) + p_.fx / p_.m;
    xdot(4) = -T * std::sin(phi) + p_.fy / p_.m;
    xdot(5) = T * std::cos(th) * std::cos(phi) - p_.g + p_.fz / p_.m;
    xdot(6) = (p_.k * u(0) - phi) / p_.tau;
    xdot(7) = (p_.k * u(1) - th) / p_.tau;
  }

  ContinuousModel linearize() const override {
    ContinuousModel cm;
    cm.A = Eigen::MatrixXd::Zero(8, 8);
    cm.B = Eigen::MatrixXd::Zero(8, 3);
    cm.c = Eigen::VectorXd::Zero(8);
    for (int i = 0; i < 3; ++i) cm.A(i, 3 + i) = 1;
    cm.A(3, 7) = p_.g;   // ẍ = g θ
    cm.A(4, 6) = -p_.g;  // ÿ = −g φ
    cm.B(5, 2) = 1;      // z̈ = T − g
    cm.A(6, 6) = -1 / p_.tau;
    cm.A(7, 7) = -1 / p_.tau;
    cm.B(6, 0) = p_.k / p_.tau;
    cm.B(7, 1) = p_.k / p_.tau;
    // Affine part at the operating point (x_op = 0, u_op = [0, 0, g]): f(x_op, u_op) − B u_op.
    cm.c(5) = -p_.g;
    cm.c(3) = p_.fx / p_.m;
    cm.c(4) = p_.fy / p_.m;
    cm.c(5) += p_.fz / p_.m;
    return cm;
  }
  Eigen::VectorXd operating_input() const override { return Eigen::Vector3d(0, 0, p_.g); }

 private:
  QuadParams p_;
};

class QuadrotorModel final : public RobotModel {
 public:
  QuadrotorModel() {
    name = "quadrotor";
    title = "Quadrotor (5 kg)";
    description = "Position control through roll/pitch/thrust commands; first-order attitude response.";
    state_names = {"x", "y", "z", "vx", "vy", "vz", "phi", "theta"};
    state_units = {"m", "m", "m", "m/s", "m/s", "m/s", "rad", "rad"};
    input_names = {"phi_cmd", "theta_cmd", "T"};
    input_units = {"rad", "rad", "m/s^2"};
    default_session = "drone_step.yaml";
  }
  ModelParameters default_parameters() const override {
    return ModelParameters({
        {"mass", 5.0, "kg", "vehicle mass", "paper sec. IV-B"},
        {"gravity", 9.81, "m/s^2", "gravitational acceleration", "standard value"},
        {"attitude_gain", 1.0, "", "steady-state gain k of the attitude response (eq. 8-9)", kScript},
        {"attitude_time_constant", 0.1, "s", "time constant tau of the attitude response (eq. 8-9)", kScript},
        {"external_force_x", 0.0, "N", "constant external force (eq. 2)", "scenario setting"},
        {"external_force_y", 0.0, "N", "constant external force (eq. 2)", "scenario setting"},
        {"external_force_z", 0.0, "N", "constant external force (eq. 2)", "scenario setting"},
    });
  }
  std::unique_ptr<Plant> make_plant(const ModelParameters& p) const override {
    return std::make_unique<QuadrotorPlant>(QuadParams(p));
  }
};

}  // namespace

void register_model_quadrotor(ModelRegistry& r) { r.add(std::make_unique<QuadrotorModel>()); }

}  // namespace mpc
