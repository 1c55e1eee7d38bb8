// Planar ballbot (CMU ballbot, paper sec. IV-C) with its inner balancing loop closed.
//
// Open-loop model (paper eq. 12-16, Table I): a rigid body (cylinder) on a rigid ball, no slip,
// motion in one vertical plane. Generalized coordinates q = [θ, φ]: θ the ball angle measured
// from the body [rad], φ the body lean from the vertical [rad]. The paper's text writes
// q = [φ, θ], but its M, C, G and the input [τ; 0] only fit q = [θ, φ] (ball angle first):
//   ball rotation ψ = θ + φ, ball centre x_b = r ψ, body COM (x_b + l sin φ, r + l cos φ),
//   T = ½ α ψ̇² + β cos φ ψ̇ φ̇ + ½ γ φ̇²,  V = m_body g l cos φ,
//   α = I_ball + (m_ball + m_body) r²,  β = m_body r l,  γ = I_body + m_body l²,
// and with ψ̇ = θ̇ + φ̇ the Euler-Lagrange equations are
//   M(q) q̈ + C(q, q̇) + G(q) + D(q̇) = [τ; 0]                                      (eq. 12)
//   M = [α, α + β cos φ; α + β cos φ, α + γ + 2β cos φ]                              (eq. 13)
//   C = [−β sin φ φ̇²; −β sin φ φ̇²]                                                   (eq. 14)
//   G = [0; −β g sin φ / r]                                                           (eq. 15)
//   D = [D_c sgn(θ̇) + D_v θ̇; 0]                                                      (eq. 16)
// The motor torque τ acts between ball and body, so its virtual work is τ δψ − τ δφ = τ δθ:
// it is the generalized force on θ only. The paper drops D; here D_c and D_v are parameters
// that default to 0 (Table I lists D_c = 4.39 N m, D_v = 0.17 N m s/rad).
// The paper (and this model's state) takes the ball position as r θ; with θ measured from the
// body the ball centre is at r (θ + φ), which differs by r φ and agrees whenever the body is
// upright (at rest and at constant speed).
//
// State x = [theta, phi, theta_dot, phi_dot]. Linearized about upright rest (eq. 18-19):
//   q̈ ≈ M₀⁻¹ ([τ − D_v θ̇; (β g / r) φ]),  M₀ = M(0);
// the Coulomb term is not differentiable at θ̇ = 0 and is left out of the linearization.
//
// Inner balancing loop (eq. 20-21). The balancing controller τ = K (û − x), saturated at
// ±torque_limit, takes the setpoints û = [θ_sp, φ_sp, θ̇_sp, φ̇_sp] from the MPC. K is designed
// here by continuous LQR on (A_bb, B_bb) with the weights given as parameters (the paper's
// gains are not printed): the CARE is solved by the matrix sign function of the Hamiltonian
// (its stable invariant subspace gives S) and polished by Newton-Kleinman steps.
// The Plant of this file is the ballbot with that loop closed: its input is û, its
// linearization the closed-loop model A_cl = A_bb − B_bb K, B_cl = B_bb K that the MPC plans on.
//
// Rates. On the robot the inner loop runs at 500 Hz and holds each 100 Hz MPC command for 5
// inner steps. dynamics() is the ideal continuous loop (the model the MPC is derived from). The
// simulation structure of the Plant is the real hierarchy: sim_dynamics() is the open-loop
// eq. 12-16 with the torque as actuator, inner_control() the balancing law τ = K (û − x) run
// every inner_period (2 ms) with the MPC's û held, the torque saturated at ±torque_limit.
//
// Hardware variant (paper sec. VIII-B, Fig. 21; parameter hardware_variant = 1, inner loop
// only): only φ_mpc is passed on (select_lean_command), scaled by K_mpc = 0.5
// (scale_mpc_command) and low-pass filtered (low_pass_step, eq. 49) at the inner-loop rate with
// β = 1 − exp(−2π f_c h). The hardware balancing controller consumes lean and ball-velocity
// commands only, so its setpoints are [θ (no ball-position feedback), φ', θ̇ = 0, φ̇ = 0]. The
// filter's memory is a fifth simulation state (sim_nx = 5) driven through a second actuator
// entry (the filter input), so inner_control() stays a pure function of (xs, û); see Plane.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "ballbot_planar.hpp"
#include "mpc/common/error.hpp"
#include "mpc/linalg/riccati_equations.hpp"
#include "mpc/model/robot_model.hpp"

namespace mpc {
namespace ballbot {

namespace {
constexpr const char* kTable = "paper Table I";
constexpr const char* kDesign = "balancing-loop design choice (models/ballbot.cpp)";
constexpr const char* kHardware = "paper sec. VIII-B";
}  // namespace

Params params_from(const ModelParameters& p) {
  Params b;
  b.l = p.get("com_height");
  b.r = p.get("ball_radius");
  b.m_ball = p.get("ball_mass");
  b.I_ball = p.get("ball_inertia");
  b.m_body = p.get("body_mass");
  b.I_body = p.get("body_inertia");
  b.D_c = p.get("coulomb_friction");
  b.D_v = p.get("viscous_friction");
  b.g = p.get("gravity");
  b.torque_limit = p.get("torque_limit");
  b.lqr_q = Eigen::Vector4d(p.get("lqr_q_theta"), p.get("lqr_q_phi"), p.get("lqr_q_theta_dot"), p.get("lqr_q_phi_dot"));
  b.lqr_r = p.get("lqr_r");
  b.inner_period = p.get("balancing_period");
  const double hw = p.get("hardware_variant");
  if (hw != 0.0 && hw != 1.0) throw InputError("model.parameters.hardware_variant", "must be 0 or 1");
  b.hardware_variant = hw == 1.0;
  b.k_mpc = p.get("k_mpc");
  b.lowpass_cutoff_hz = p.get("lowpass_cutoff_hz");
  return b;
}

std::vector<Parameter> default_parameter_list() {
  const Params d;
  return {
      {"com_height", d.l, "m", "body COM height above the ball centre (l)", kTable},
      {"ball_radius", d.r, "m", "ball radius (r)", kTable},
      {"ball_mass", d.m_ball, "kg", "ball mass", kTable},
      {"ball_inertia", d.I_ball, "kg m^2", "ball inertia", kTable},
      {"body_mass", d.m_body, "kg", "body mass", kTable},
      {"body_inertia", d.I_body, "kg m^2", "body inertia about its COM", kTable},
      {"coulomb_friction", d.D_c, "N m",
       "Coulomb friction torque D_c (eq. 16; Table I: 4.39, dropped in the paper's model; not linearized)",
       "off by default as in the paper; Table I value 4.39"},
      {"viscous_friction", d.D_v, "N m s/rad",
       "viscous friction D_v (eq. 16; Table I: 0.17, dropped in the paper's model)",
       "off by default as in the paper; Table I value 0.17"},
      {"gravity", d.g, "m/s^2", "gravitational acceleration", "standard value"},
      {"torque_limit", d.torque_limit, "N m", "saturation of the ball-body motor torque", kDesign},
      {"lqr_q_theta", d.lqr_q(0), "1/rad^2", "balancing LQR weight on theta - theta_sp", kDesign},
      {"lqr_q_phi", d.lqr_q(1), "1/rad^2", "balancing LQR weight on phi - phi_sp", kDesign},
      {"lqr_q_theta_dot", d.lqr_q(2), "s^2/rad^2", "balancing LQR weight on theta_dot - theta_dot_sp", kDesign},
      {"lqr_q_phi_dot", d.lqr_q(3), "s^2/rad^2", "balancing LQR weight on phi_dot - phi_dot_sp", kDesign},
      {"lqr_r", d.lqr_r, "1/(N m)^2", "balancing LQR weight on the torque", kDesign},
      {"balancing_period", d.inner_period, "s",
       "period of the discrete balancing loop in the simulation (500 Hz; MPC command held between updates)",
       "paper sec. VIII-B (balancing controller at 500 Hz)"},
      {"hardware_variant", 0.0, "",
       "1: hardware command path (selector passes phi_sp only, gain k_mpc, eq. 49 low pass); 0: full setpoints",
       kHardware},
      {"k_mpc", d.k_mpc, "", "hardware path: gain K_mpc on the MPC's lean command", "paper sec. VIII-B (K_mpc = 0.5)"},
      {"lowpass_cutoff_hz", d.lowpass_cutoff_hz, "Hz",
       "hardware path: cutoff f_c of the eq. 49 low pass, beta = 1 - exp(-2 pi f_c balancing_period); 0 = off",
       "assumed (the paper prints no beta)"},
  };
}

/// Inertia matrix M(q), eq. 13, q = [θ, φ].
Eigen::Matrix2d mass_matrix(const Params& p, double phi) {
  const double a = p.alpha(), b = p.beta() * std::cos(phi);
  Eigen::Matrix2d M;
  M << a, a + b, a + b, a + p.gamma() + 2 * b;
  return M;
}

/// Coriolis and centrifugal vector C(q, q̇), eq. 14.
Eigen::Vector2d coriolis(const Params& p, double phi, double phi_dot) {
  const double v = -p.beta() * std::sin(phi) * phi_dot * phi_dot;
  return {v, v};
}

/// Gravity vector G(q), eq. 15.
Eigen::Vector2d gravity_vector(const Params& p, double phi) { return {0.0, -p.beta() * p.g * std::sin(phi) / p.r}; }

/// Friction torques D(q̇), eq. 16.
Eigen::Vector2d friction(const Params& p, double theta_dot) {
  const double sgn = static_cast<double>((theta_dot > 0) - (theta_dot < 0));
  return {p.D_c * sgn + p.D_v * theta_dot, 0.0};
}

/// Open-loop dynamics ẋ = f(x, τ): q̈ = M(q)⁻¹ ([τ; 0] − C − G − D), eq. 12 / 17.
Eigen::Vector4d open_loop_dynamics(const Params& p, const Eigen::Vector4d& x, double tau) {
  const Eigen::Matrix2d M = mass_matrix(p, x(1));
  const Eigen::Vector2d rhs =
      Eigen::Vector2d(tau, 0.0) - coriolis(p, x(1), x(3)) - gravity_vector(p, x(1)) - friction(p, x(2));
  const double det = M(0, 0) * M(1, 1) - M(0, 1) * M(1, 0);
  Eigen::Vector4d xdot;
  xdot(0) = x(2);
  xdot(1) = x(3);
  xdot(2) = (M(1, 1) * rhs(0) - M(0, 1) * rhs(1)) / det;
  xdot(3) = (M(0, 0) * rhs(1) - M(1, 0) * rhs(0)) / det;
  return xdot;
}

/// Total mechanical energy T + V [J] (V = m_body g l cos φ); conserved when τ = 0 and D = 0.
double energy(const Params& p, const Eigen::Vector4d& x) {
  const Eigen::Vector2d qd = x.tail<2>();
  return 0.5 * qd.dot(mass_matrix(p, x(1)) * qd) + p.m_body * p.g * p.l * std::cos(x(1));
}

/// Open-loop linearization about upright rest, eq. 18-19: ẋ ≈ A_bb x + B_bb τ.
void open_loop_linearization(const Params& p, Eigen::Matrix4d& A, Eigen::Vector4d& B) {
  const Eigen::Matrix2d Minv = mass_matrix(p, 0.0).inverse();
  A.setZero();
  A(0, 2) = 1;
  A(1, 3) = 1;
  // q̈ = M₀⁻¹ [−D_v θ̇ + τ; (β g / r) φ]
  A.block<2, 1>(2, 1) = Minv.col(1) * (p.beta() * p.g / p.r);
  A.block<2, 1>(2, 2) = Minv.col(0) * (-p.D_v);
  B.setZero();
  B.tail<2>() = Minv.col(0);
}

/// LQR gain K = R⁻¹ B_bbᵀ S of the balancing loop for the parameters' weights.
Eigen::RowVector4d balancing_gain(const Params& p) {
  Eigen::Matrix4d A;
  Eigen::Vector4d B;
  open_loop_linearization(p, A, B);
  const Eigen::MatrixXd Q = p.lqr_q.asDiagonal();
  const Eigen::MatrixXd R = Eigen::MatrixXd::Constant(1, 1, p.lqr_r);
  const Eigen::MatrixXd S = solve_care(A, B, Q, R, "model.parameters");
  return (B.transpose() * S / p.lqr_r).eval();
}

// The same functions for a model parameter set (for tests and tools; the plant keeps Params).
Eigen::Matrix2d mass_matrix(const ModelParameters& p, double phi) { return mass_matrix(params_from(p), phi); }
Eigen::Vector2d coriolis(const ModelParameters& p, double phi, double phi_dot) {
  return coriolis(params_from(p), phi, phi_dot);
}
Eigen::Vector2d gravity_vector(const ModelParameters& p, double phi) { return gravity_vector(params_from(p), phi); }
Eigen::Vector2d friction(const ModelParameters& p, double theta_dot) { return friction(params_from(p), theta_dot); }
Eigen::Vector4d open_loop_dynamics(const ModelParameters& p, const Eigen::Vector4d& x, double tau) {
  return open_loop_dynamics(params_from(p), x, tau);
}
double energy(const ModelParameters& p, const Eigen::Vector4d& x) { return energy(params_from(p), x); }
void open_loop_linearization(const ModelParameters& p, Eigen::Matrix4d& A, Eigen::Vector4d& B) {
  open_loop_linearization(params_from(p), A, B);
}
Eigen::RowVector4d balancing_gain(const ModelParameters& p) { return balancing_gain(params_from(p)); }

/// Balancing controller τ = sat(K (û − x), ±torque_limit) [N m] (eq. 20-21): the one place the
/// loop law lives, for the continuous loop and the sampled inner loop alike.
double balancing_torque(const Eigen::RowVector4d& K, double torque_limit,
                        const Eigen::Ref<const Eigen::VectorXd>& u_hat, const Eigen::Ref<const Eigen::VectorXd>& x) {
  double tau = 0.0;
  for (int i = 0; i < 4; ++i) tau += K(i) * (u_hat(i) - x(i));
  return std::clamp(tau, -torque_limit, torque_limit);
}

// Hardware variant of the MPC → balancing-loop path (paper sec. VIII-B), used by Plane::inner.

/// Signal selector: only the body lean setpoint φ_mpc goes to the hardware balancing loop.
double select_lean_command(const Eigen::Ref<const Eigen::VectorXd>& u_hat) { return u_hat(1); }

/// Gain applied to the MPC command before the inner loop (hand-tuned on the robot: K_mpc = 0.5).
double scale_mpc_command(double phi_mpc, double gain) { return gain * phi_mpc; }

/// First-order low-pass, eq. 49: φ'[t] = β φ_raw[t] + (1 − β) φ'[t − 1], β in (0, 1]
/// (β = 1 passes the raw command; the paper does not print its β).
double low_pass_step(double beta, double raw, double previous) { return beta * raw + (1.0 - beta) * previous; }

Plane::Plane(const Params& p) : p_(p) {
  if (p_.l <= 0 || p_.r <= 0 || p_.m_ball <= 0 || p_.m_body <= 0 || p_.I_ball < 0 || p_.I_body < 0 || p_.g <= 0)
    throw InputError("model.parameters", "ballbot lengths, masses and gravity must be > 0, inertias >= 0");
  if (p_.D_c < 0 || p_.D_v < 0) throw InputError("model.parameters", "ballbot friction terms must be >= 0");
  if (!(p_.torque_limit > 0)) throw InputError("model.parameters.torque_limit", "must be > 0");
  if (p_.lqr_q.minCoeff() < 0) throw InputError("model.parameters", "LQR state weights must be >= 0");
  if (!(p_.lqr_r > 0)) throw InputError("model.parameters.lqr_r", "must be > 0");
  if (!(p_.inner_period > 0)) throw InputError("model.parameters.balancing_period", "must be > 0");
  if (!(p_.lowpass_cutoff_hz >= 0)) throw InputError("model.parameters.lowpass_cutoff_hz", "must be >= 0");
  open_loop_linearization(p_, A_bb_, B_bb_);
  K_ = balancing_gain(p_);
  if (p_.lowpass_cutoff_hz > 0) {
    omega_lp_ = 2.0 * std::numbers::pi * p_.lowpass_cutoff_hz;
    beta_lp_ = -std::expm1(-omega_lp_ * p_.inner_period);
  }
}

void Plane::closed_loop(const double* x, const double* u_hat, double* xdot) const {
  const Eigen::Map<const Eigen::Vector4d> xv(x), uv(u_hat);
  const double tau = balancing_torque(K_, p_.torque_limit, uv, xv);
  Eigen::Map<Eigen::Vector4d> out(xdot);
  out = open_loop_dynamics(p_, xv, tau);
}

void Plane::inner(const double* x, double filter_state, const double* u_hat, double* tau, double* filter_input) const {
  const Eigen::Map<const Eigen::Vector4d> xv(x), uv(u_hat);
  if (!p_.hardware_variant) {
    *tau = K_.dot(uv - xv);
    return;
  }
  const double raw = scale_mpc_command(select_lean_command(uv), p_.k_mpc);
  const double lean = low_pass_step(beta_lp_, raw, filter_state);
  const Eigen::Vector4d sp(xv(0), lean, 0.0, 0.0);
  *tau = K_.dot(sp - xv);
  *filter_input = raw;
}

void Plane::sim(const double* x, double filter_state, double tau, double filter_input, double* xdot,
                double* filter_dot) const {
  Eigen::Map<Eigen::Vector4d> out(xdot);
  out = open_loop_dynamics(p_, Eigen::Map<const Eigen::Vector4d>(x), tau);
  if (p_.hardware_variant) *filter_dot = omega_lp_ * (filter_input - filter_state);
}

namespace {

class BallbotPlant final : public Plant {
 public:
  explicit BallbotPlant(const Params& p) : plane_(p) {}
  int nx() const override { return 4; }
  int nu() const override { return 4; }

  /// Closed balancing loop: ẋ = f(x, sat(K (û − x))), û = u.
  void dynamics(double, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                Eigen::Ref<Eigen::VectorXd> xdot) const override {
    plane_.closed_loop(x.data(), u.data(), xdot.data());
  }

  /// Eq. 20-21: A_cl = A_bb − B_bb K, B_cl = B_bb K.
  ContinuousModel linearize() const override {
    ContinuousModel cm;
    cm.A = plane_.closed_loop_A();
    cm.B = plane_.closed_loop_B();
    cm.c = Eigen::VectorXd::Zero(4);
    cm.state_names = {"theta", "phi", "theta_dot", "phi_dot"};
    cm.input_names = {"theta_sp", "phi_sp", "theta_dot_sp", "phi_dot_sp"};
    return cm;
  }

  // Simulation structure: xs = [θ, φ, θ̇, φ̇] (+ filter state y in the hardware variant),
  // actuator = [τ] (+ filter input K_mpc φ_mpc).
  int sim_nx() const override { return 4 + plane_.filter_states(); }
  int actuator_nu() const override { return 1 + plane_.filter_states(); }
  double inner_period() const override { return plane_.params().inner_period; }
  void inner_control(double, const Eigen::Ref<const Eigen::VectorXd>& xs,
                     const Eigen::Ref<const Eigen::VectorXd>& command,
                     Eigen::Ref<Eigen::VectorXd> actuator) const override {
    const double y = plane_.filter_states() ? xs(4) : 0.0;
    double unused = 0.0;
    plane_.inner(xs.data(), y, command.data(), &actuator(0), plane_.filter_states() ? &actuator(1) : &unused);
  }
  Eigen::VectorXd actuator_min() const override { return bound(-1.0); }
  Eigen::VectorXd actuator_max() const override { return bound(1.0); }
  void sim_dynamics(double, const Eigen::Ref<const Eigen::VectorXd>& xs,
                    const Eigen::Ref<const Eigen::VectorXd>& actuator,
                    Eigen::Ref<Eigen::VectorXd> xsdot) const override {
    const bool f = plane_.filter_states() > 0;
    double unused = 0.0;
    plane_.sim(xs.data(), f ? xs(4) : 0.0, actuator(0), f ? actuator(1) : 0.0, xsdot.data(), f ? &xsdot(4) : &unused);
  }

  std::vector<std::string> output_names() const override { return {"ball_position"}; }
  std::vector<std::string> output_units() const override { return {"m"}; }
  /// Ball position r θ [m] (the paper's convention; the true ball centre is r (θ + φ)).
  void outputs(double, const Eigen::Ref<const Eigen::VectorXd>& xs, const Eigen::Ref<const Eigen::VectorXd>&,
               Eigen::Ref<Eigen::VectorXd> out) const override {
    out(0) = plane_.params().r * xs(0);
  }

 private:
  Eigen::VectorXd bound(double sign) const {
    Eigen::VectorXd b = Eigen::VectorXd::Constant(actuator_nu(), sign * std::numeric_limits<double>::infinity());
    b(0) = sign * plane_.params().torque_limit;
    return b;
  }
  Plane plane_;
};

class BallbotModel final : public RobotModel {
 public:
  BallbotModel() {
    name = "ballbot";
    title = "Planar ballbot with balancing loop";
    description =
        "Planar CMU ballbot (body on a ball, eq. 12-16) with an LQR balancing loop; the MPC sends the loop its "
        "setpoints [theta, phi, theta_dot, phi_dot]. The simulation runs the loop at 500 Hz on the open-loop "
        "model (torque limit 20 N m). Ball position = r * theta. Friction is off by default (paper Table I: "
        "Coulomb 4.39 N m, viscous 0.17 N m s/rad).";
    state_names = {"theta", "phi", "theta_dot", "phi_dot"};
    state_units = {"rad", "rad", "rad/s", "rad/s"};
    input_names = {"theta_sp", "phi_sp", "theta_dot_sp", "phi_dot_sp"};
    input_units = {"rad", "rad", "rad/s", "rad/s"};
    default_session = "ballbot_step.yaml";
  }
  ModelParameters default_parameters() const override { return ModelParameters(default_parameter_list()); }
  std::unique_ptr<Plant> make_plant(const ModelParameters& p) const override {
    return std::make_unique<BallbotPlant>(params_from(p));
  }
};

}  // namespace
}  // namespace ballbot

void register_model_ballbot(ModelRegistry& r) { r.add(std::make_unique<ballbot::BallbotModel>()); }

}  // namespace mpc
