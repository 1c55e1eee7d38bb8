#pragma once
// Shared pieces of the planar ballbot (models/ballbot.cpp, which documents the equations) for
// the planar model and the 3D model of two decoupled planes (models/ballbot3d.cpp).
// Definitions live in models/ballbot.cpp.
#include <Eigen/Dense>
#include <string>
#include <vector>

#include "mpc/model/robot_model.hpp"

namespace mpc::ballbot {

/// Physical parameters (Table I), the balancing-loop design and the inner-loop path of one plane.
struct Params {
  double l = 0.5;                               ///< body COM height above the ball centre [m]
  double r = 0.0762;                            ///< ball radius [m]
  double m_ball = 1.3;                          ///< [kg]
  double I_ball = 0.006;                        ///< [kg m^2]
  double m_body = 16.0;                         ///< [kg]
  double I_body = 3.0;                          ///< body inertia about its COM [kg m^2]
  double D_c = 0.0;                             ///< Coulomb friction torque [N m]
  double D_v = 0.0;                             ///< viscous friction [N m s/rad]
  double g = 9.81;                              ///< [m/s^2]
  double torque_limit = 20.0;                   ///< |τ| ≤ torque_limit [N m]
  Eigen::Vector4d lqr_q{1.0, 100.0, 1.0, 1.0};  ///< LQR state weights (diagonal)
  double lqr_r = 1.0;                           ///< LQR torque weight [1/(N m)^2]
  double inner_period = 0.002;                  ///< [s] balancing-loop period (500 Hz)
  bool hardware_variant = false;                ///< hardware command path (sec. VIII-B)
  double k_mpc = 0.5;                           ///< gain on φ_mpc in the hardware path
  double lowpass_cutoff_hz = 5.0;               ///< [Hz] eq. 49 low pass; 0 = off (β = 1)
  double alpha() const { return I_ball + (m_ball + m_body) * r * r; }
  double beta() const { return m_body * r * l; }
  double gamma() const { return I_body + m_body * l * l; }
};

/// Reads the parameter set of default_parameter_list(); throws InputError on bad values.
Params params_from(const ModelParameters& p);
/// The model parameters of one plane (names, values, units, descriptions, sources).
std::vector<Parameter> default_parameter_list();

Eigen::Matrix2d mass_matrix(const Params& p, double phi);                                   ///< eq. 13
Eigen::Vector2d coriolis(const Params& p, double phi, double phi_dot);                      ///< eq. 14
Eigen::Vector2d gravity_vector(const Params& p, double phi);                                ///< eq. 15
Eigen::Vector2d friction(const Params& p, double theta_dot);                                ///< eq. 16
Eigen::Vector4d open_loop_dynamics(const Params& p, const Eigen::Vector4d& x, double tau);  ///< eq. 12 / 17
void open_loop_linearization(const Params& p, Eigen::Matrix4d& A, Eigen::Vector4d& B);      ///< eq. 18-19
Eigen::RowVector4d balancing_gain(const Params& p);                                         ///< LQR K

double balancing_torque(const Eigen::RowVector4d& K, double torque_limit,
                        const Eigen::Ref<const Eigen::VectorXd>& u_hat, const Eigen::Ref<const Eigen::VectorXd>& x);
double select_lean_command(const Eigen::Ref<const Eigen::VectorXd>& u_hat);
double scale_mpc_command(double phi_mpc, double gain);
double low_pass_step(double beta, double raw, double previous);

/// One plane of the ballbot with its balancing loop: the continuous closed loop the MPC plans on
/// (eq. 20-21) and the sampled inner loop of the simulation (open-loop plant, torque actuator).
///
/// Simulation state of a plane: x = [θ, φ, θ̇, φ̇] and, in the hardware variant, the eq. 49
/// filter state y (the filtered lean command of the previous inner update). Actuator: the
/// torque τ and, in the hardware variant, the filter input r = K_mpc φ_mpc (see inner()).
class Plane {
 public:
  explicit Plane(const Params& p);
  const Params& params() const { return p_; }
  const Eigen::RowVector4d& gain() const { return K_; }
  Eigen::Matrix4d closed_loop_A() const { return A_bb_ - B_bb_ * K_; }  ///< eq. 21
  Eigen::Matrix4d closed_loop_B() const { return B_bb_ * K_; }          ///< eq. 21
  /// Filter coefficient β of eq. 49 at the inner-loop period: β = 1 − exp(−2π f_c h) (1 if off).
  double lowpass_beta() const { return beta_lp_; }
  int filter_states() const { return p_.hardware_variant ? 1 : 0; }

  /// Continuous closed loop ẋ = f(x, sat(K (û − x))) (the MPC's model, eq. 12 with eq. 20).
  void closed_loop(const double* x, const double* u_hat, double* xdot) const;
  /// Inner-loop law at one update, before saturation. Standard: τ = K (û − x). Hardware:
  /// φ' = β K_mpc φ_mpc + (1 − β) y (eq. 49 with the selector and gain), setpoints
  /// [θ, φ', 0, 0] (no ball-position feedback, zero rate setpoints), τ = K (û_hw − x);
  /// *filter_input = K_mpc φ_mpc.
  void inner(const double* x, double filter_state, const double* u_hat, double* tau, double* filter_input) const;
  /// Open-loop plant with the filter state: ẋ = f(x, τ), ẏ = 2π f_c (r − y). Over one inner
  /// period with r held this gives y ← β r + (1 − β) y, so at the next update y is the φ' just
  /// applied: eq. 49 exactly.
  void sim(const double* x, double filter_state, double tau, double filter_input, double* xdot,
           double* filter_dot) const;

 private:
  Params p_;
  Eigen::Matrix4d A_bb_;
  Eigen::Vector4d B_bb_;
  Eigen::RowVector4d K_;
  double beta_lp_ = 1.0;
  double omega_lp_ = 0.0;  ///< [rad/s] 2π f_c
};

}  // namespace mpc::ballbot
