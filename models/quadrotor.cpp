// Quadrotor (5 kg subterranean drone) for position tracking.
//
// MPC model. State x = [x, y, z, vx, vy, vz, phi, theta] (ground frame; roll and pitch with yaw
// folded in), input u = [phi_cmd, theta_cmd, T_cmd] with T the mass-normalized thrust [m/s^2].
// Translational dynamics (paper eq. 2-4, yaw ψ = 0, F_ext an external force):
//   p̈ = T · R e3 − g e3 + F_ext / m,   R e3 = [sinθ cosφ, −sinφ, cosθ cosφ]   (R = Rz Ry Rx)
// Attitude: the inner attitude loop is modelled as a first-order response (eq. 8-9):
//   φ̇ = (k φ_cmd − φ)/τ,   θ̇ = (k θ_cmd − θ)/τ.
// Linearized about hover (φ = θ = 0, T = g; eq. 7): ẍ = g θ, ÿ = −g φ, z̈ = T − g, so the
// gravity/thrust offset is the affine term c = −g e_z (with the input reference T = g).
// The printed discrete eq. 10 has dimensional slips (dt²/(2g) where g·dt²/2 belongs); the
// MPC model here is discretized exactly by ZOH from these continuous equations instead.
//
// Disturbance offsets (sec. IV-B): un-modelled internal and external effects act as offsets
// (φ̃, θ̃, T̃) on the commands. The plant applies command + offset, in dynamics() and in the
// inner loop alike: φ̇ = (k (φ_cmd + φ̃) − φ)/τ, T_applied = T_cmd + T̃. The offsets are known to
// the MPC (they come from the disturbance estimator): its operating input is
// u_op = [−φ̃, −θ̃, g − T̃] and the affine term c = f(0, u_op) − B u_op carries them
// (c_z = T̃ − g, c_φ = k φ̃/τ, c_θ = k θ̃/τ), so the MPC compensates them exactly.
//
// Simulation plant (inner attitude loop). Sim state xs = [x, y, z, vx, vy, vz, φ, θ, ψ, p, q, r]
// (ZYX Euler angles, body rates ω = [p, q, r]); its first 8 entries are the MPC state. Actuator
// a = [τ_φ, τ_θ, τ_ψ, T]: body torques [N m] and mass-normalized thrust [m/s^2], T saturated to
// [thrust_min, thrust_max]. Rigid body with J = diag(J_xx, J_yy, J_zz):
//   p̈ = T R(ψ, θ, φ) e3 − g e3 + F_ext/m,   J ω̇ = τ − ω × J ω,
//   φ̇ = p + (q sinφ + r cosφ) tanθ,   θ̇ = q cosφ − r sinφ,   ψ̇ = (q sinφ + r cosφ)/cosθ.
// Attitude PD every 2.5 ms with the command held:
//   τ = J (K_p e − K_d ω) + ω × J ω,   e = [k (φ_cmd + φ̃) − φ, k (θ_cmd + θ̃) − θ, 0 − ψ],
// so ω̇ = K_p e − K_d ω exactly and, near hover (ω ≈ Euler rates), each axis is
//   φ̈ + K_d φ̇ + K_p φ = K_p k φ_cmd.
// Gains. K_p = 100 s⁻² is the authors' P gain; it puts the natural frequency at ω_n = √K_p =
// 10 rad/s = 1/τ. A second-order loop cannot reproduce the first-order response of eq. 8-9 (its
// step response starts with zero slope instead of k/τ), so K_d is chosen to match the settling
// time: the first-order 2% settling time is τ ln 50 = 3.91 τ = 0.391 s; the second-order step
// response with ω_n = 1/τ settles to 2% in 3.91 τ at ζ = 0.82 (ζ = 1: 5.83 τ; ζ = 0.5: 8.1 τ;
// ζ = 0.82 also keeps the overshoot at 1.1%). K_d = 2 ζ ω_n = 16.4 s⁻¹. (Matching the first
// moment ∫(1 − y) dt = K_d/K_p = τ instead would give ζ = 0.5, 16% overshoot.)
#include <cmath>
#include <limits>

#include "mpc/common/error.hpp"
#include "mpc/model/robot_model.hpp"

namespace mpc {
namespace {

constexpr const char* kScript = "authors' public drone simulation script (linear_mpc)";
constexpr const char* kInertia =
    "assumed (the paper gives none): point masses 4 x 0.5 kg at 0.35 m (X frame) plus a 3 kg 0.3 x 0.3 x 0.15 m "
    "body, for the 5 kg vehicle";

struct QuadParams {
  double m, g, k, tau, fx, fy, fz;
  double phi_off, theta_off, thrust_off;  ///< [rad], [rad], [m/s^2]
  Eigen::Vector3d J;                      ///< [kg m^2] principal inertias
  double kp, kd, period;                  ///< [1/s^2], [1/s], [s]
  double thrust_min, thrust_max;          ///< [m/s^2]
  explicit QuadParams(const ModelParameters& p)
      : m(p.get("mass")),
        g(p.get("gravity")),
        k(p.get("attitude_gain")),
        tau(p.get("attitude_time_constant")),
        fx(p.get("external_force_x")),
        fy(p.get("external_force_y")),
        fz(p.get("external_force_z")),
        phi_off(p.get("roll_offset")),
        theta_off(p.get("pitch_offset")),
        thrust_off(p.get("thrust_offset")),
        J(p.get("inertia_xx"), p.get("inertia_yy"), p.get("inertia_zz")),
        kp(p.get("attitude_kp")),
        kd(p.get("attitude_kd")),
        period(p.get("attitude_loop_period")),
        thrust_min(p.get("thrust_min")),
        thrust_max(p.get("thrust_max")) {}
};

class QuadrotorPlant final : public Plant {
 public:
  explicit QuadrotorPlant(const QuadParams& p) : p_(p) {
    if (p_.m <= 0 || p_.g <= 0 || p_.tau <= 0 || p_.k <= 0)
      throw InputError("model.parameters", "quadrotor mass, gravity, attitude gain and time constant must be > 0");
    if (!(p_.J.minCoeff() > 0)) throw InputError("model.parameters", "quadrotor inertias must be > 0");
    if (!(p_.kp > 0) || !(p_.kd >= 0))
      throw InputError("model.parameters", "quadrotor attitude_kp must be > 0 and attitude_kd >= 0");
    if (!(p_.period > 0)) throw InputError("model.parameters.attitude_loop_period", "must be > 0");
    if (!(p_.thrust_min < p_.thrust_max)) throw InputError("model.parameters", "thrust_min must be < thrust_max");
  }
  int nx() const override { return 8; }
  int nu() const override { return 3; }

  void dynamics(double, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                Eigen::Ref<Eigen::VectorXd> xdot) const override {
    const double phi = x(6), th = x(7), T = u(2) + p_.thrust_off;
    xdot.head<3>() = x.segment<3>(3);
    xdot(3) = T * std::sin(th) * std::cos(phi) + p_.fx / p_.m;
    xdot(4) = -T * std::sin(phi) + p_.fy / p_.m;
    xdot(5) = T * std::cos(th) * std::cos(phi) - p_.g + p_.fz / p_.m;
    xdot(6) = (p_.k * (u(0) + p_.phi_off) - phi) / p_.tau;
    xdot(7) = (p_.k * (u(1) + p_.theta_off) - th) / p_.tau;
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
    // Affine part at the operating point (x_op = 0, u_op = [−φ̃, −θ̃, g − T̃]): f(x_op, u_op) − B u_op.
    cm.c(3) = p_.fx / p_.m;
    cm.c(4) = p_.fy / p_.m;
    cm.c(5) = -p_.g + p_.thrust_off + p_.fz / p_.m;
    cm.c(6) = p_.k * p_.phi_off / p_.tau;
    cm.c(7) = p_.k * p_.theta_off / p_.tau;
    return cm;
  }
  /// Hover input with the known offsets compensated: the plant applies u_op + offsets = [0, 0, g].
  Eigen::VectorXd operating_input() const override {
    return Eigen::Vector3d(-p_.phi_off, -p_.theta_off, p_.g - p_.thrust_off);
  }
  /// Hover is a rest point unless a constant external force acts.
  bool operating_point_is_equilibrium() const override { return p_.fx == 0 && p_.fy == 0 && p_.fz == 0; }

  // ---- Simulation plant: rigid body with the attitude PD loop (see the file comment) ----
  int sim_nx() const override { return 12; }
  int actuator_nu() const override { return 4; }
  double inner_period() const override { return p_.period; }
  void inner_control(double, const Eigen::Ref<const Eigen::VectorXd>& xs,
                     const Eigen::Ref<const Eigen::VectorXd>& command,
                     Eigen::Ref<Eigen::VectorXd> actuator) const override {
    const Eigen::Vector3d e(p_.k * (command(0) + p_.phi_off) - xs(6), p_.k * (command(1) + p_.theta_off) - xs(7),
                            -xs(8));
    const Eigen::Vector3d w = xs.segment<3>(9);
    const Eigen::Vector3d Jw = p_.J.cwiseProduct(w);
    actuator.head<3>() = p_.J.cwiseProduct(p_.kp * e - p_.kd * w) + w.cross(Jw);
    actuator(3) = command(2) + p_.thrust_off;
  }
  Eigen::VectorXd actuator_min() const override {
    constexpr double inf = std::numeric_limits<double>::infinity();
    return Eigen::Vector4d(-inf, -inf, -inf, p_.thrust_min);
  }
  Eigen::VectorXd actuator_max() const override {
    constexpr double inf = std::numeric_limits<double>::infinity();
    return Eigen::Vector4d(inf, inf, inf, p_.thrust_max);
  }
  void sim_dynamics(double, const Eigen::Ref<const Eigen::VectorXd>& xs, const Eigen::Ref<const Eigen::VectorXd>& a,
                    Eigen::Ref<Eigen::VectorXd> xsdot) const override {
    const double phi = xs(6), th = xs(7), psi = xs(8);
    const double sf = std::sin(phi), cf = std::cos(phi), st = std::sin(th), ct = std::cos(th);
    const double sp = std::sin(psi), cp = std::cos(psi);
    const double T = a(3);
    xsdot.head<3>() = xs.segment<3>(3);
    // R e3, third column of eq. 4.
    xsdot(3) = T * (cp * st * cf + sp * sf) + p_.fx / p_.m;
    xsdot(4) = T * (sp * st * cf - cp * sf) + p_.fy / p_.m;
    xsdot(5) = T * ct * cf - p_.g + p_.fz / p_.m;
    const double p = xs(9), q = xs(10), r = xs(11);
    const double qr = q * sf + r * cf;
    xsdot(6) = p + qr * st / ct;
    xsdot(7) = q * cf - r * sf;
    xsdot(8) = qr / ct;
    const Eigen::Vector3d w = xs.segment<3>(9);
    const Eigen::Vector3d Jw = p_.J.cwiseProduct(w);
    xsdot.segment<3>(9) = (a.head<3>() - w.cross(Jw)).cwiseQuotient(p_.J);
  }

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
        {"roll_offset", 0.0, "rad", "disturbance offset on the roll command (phi~, known to the MPC)",
         "scenario setting (disturbance estimator, paper sec. IV-B)"},
        {"pitch_offset", 0.0, "rad", "disturbance offset on the pitch command (theta~, known to the MPC)",
         "scenario setting (disturbance estimator, paper sec. IV-B)"},
        {"thrust_offset", 0.0, "m/s^2", "disturbance offset on the mass-normalized thrust (T~, known to the MPC)",
         "scenario setting (disturbance estimator, paper sec. IV-B)"},
        {"inertia_xx", 0.15, "kg m^2", "roll inertia J_xx (simulation plant)", kInertia},
        {"inertia_yy", 0.15, "kg m^2", "pitch inertia J_yy (simulation plant)", kInertia},
        {"inertia_zz", 0.29, "kg m^2", "yaw inertia J_zz (simulation plant)", kInertia},
        {"attitude_kp", 100.0, "1/s^2", "attitude PD proportional gain K_p (angular acceleration per rad)",
         "authors' public drone simulation script (P gain 100)"},
        {"attitude_kd", 16.4, "1/s",
         "attitude PD derivative gain K_d on the body rates (zeta = 0.82 at K_p = 100: 2% settling 0.39 s = tau ln 50)",
         "derived in models/quadrotor.cpp to match the settling time of eq. 8-9"},
        {"attitude_loop_period", 0.0025, "s", "period of the discrete attitude loop (400 Hz)", kScript},
        {"thrust_min", 0.0, "m/s^2", "actuator saturation: least mass-normalized thrust (rotors cannot push down)",
         "physical limit"},
        {"thrust_max", 19.62, "m/s^2", "actuator saturation: largest mass-normalized thrust (2 g)",
         "assumed thrust-to-weight ratio 2 (the paper gives none)"},
    });
  }
  std::unique_ptr<Plant> make_plant(const ModelParameters& p) const override {
    return std::make_unique<QuadrotorPlant>(QuadParams(p));
  }
};

}  // namespace

void register_model_quadrotor(ModelRegistry& r) { r.add(std::make_unique<QuadrotorModel>()); }

}  // namespace mpc
