#pragma once
// Linear(ized) models, their optional outputs and their discretization (zero-order hold, forward
// Euler, Tustin, first-order hold).
#include <Eigen/Dense>
#include <string>
#include <vector>

namespace mpc {

/// Continuous-time affine model  x' = A x + B u + c,  with optional outputs  y = C x + D u.
struct ContinuousModel {
  Eigen::MatrixXd A;                      ///< nx x nx
  Eigen::MatrixXd B;                      ///< nx x nu
  Eigen::VectorXd c;                      ///< nx (affine term; zero if empty)
  Eigen::MatrixXd C;                      ///< ny x nx (empty: no outputs)
  Eigen::MatrixXd D;                      ///< ny x nu (empty: zero, or no outputs when C is empty)
  std::vector<std::string> state_names;   ///< nx (optional)
  std::vector<std::string> input_names;   ///< nu (optional)
  std::vector<std::string> output_names;  ///< ny (optional)
  int nx() const { return static_cast<int>(A.rows()); }
  int nu() const { return static_cast<int>(B.cols()); }
  int ny() const { return static_cast<int>(C.rows()); }
};

/// Discrete-time affine model  x[k+1] = A x[k] + B u[k] + c,  y[k] = C x[k] + D u[k],  sample
/// time dt [s]. After a first-order hold the state is ξ (see discretize_foh and hold_offset).
struct LinearModel {
  Eigen::MatrixXd A;                      ///< nx x nx
  Eigen::MatrixXd B;                      ///< nx x nu
  Eigen::VectorXd c;                      ///< nx (always sized; zero when the model has no affine term)
  Eigen::MatrixXd C;                      ///< ny x nx (empty: no outputs)
  Eigen::MatrixXd D;                      ///< ny x nu (sized whenever C is; empty when there are no outputs)
  double dt = 0.0;                        ///< sample time [s]
  std::vector<std::string> state_names;   ///< nx
  std::vector<std::string> input_names;   ///< nu
  std::vector<std::string> output_names;  ///< ny
  /// nx x nu; empty except after a first-order hold, whose state ξ is not the physical state:
  /// x[k] = ξ[k] + hold_offset u[k] (hold_offset = Γ2, see discretize_foh).
  Eigen::MatrixXd hold_offset;
  int nx() const { return static_cast<int>(A.rows()); }
  int nu() const { return static_cast<int>(B.cols()); }
  int ny() const { return static_cast<int>(C.rows()); }
  /// Throws InputError naming the inconsistent field.
  void validate() const;
};

/// How a continuous model becomes a discrete one (session text: zoh, euler, tustin, foh).
enum class Discretization { zoh, euler, tustin, foh };

/// "zoh", "euler", "tustin" or "foh" (the session text).
const char* discretization_name(Discretization d);
/// The inverse of discretization_name; anything else is an InputError(where, ...) that lists the
/// valid names.
Discretization parse_discretization(const std::string& text, const std::string& where);

/// The continuous model discretized with `method` (one of the functions below).
LinearModel discretize(const ContinuousModel& m, double dt, Discretization method);

/// Zero-order-hold discretization, exact for piecewise-constant input:
///   expm([[A, B, c], [0, 0, 0]] * dt) = [[Ad, Bd, cd], [0, I, 0]];  C, D unchanged.
LinearModel discretize_zoh(const ContinuousModel& m, double dt);

/// Forward Euler: Ad = I + A dt, Bd = B dt, cd = c dt; C, D unchanged (for comparison and tests).
LinearModel discretize_euler(const ContinuousModel& m, double dt);

/// Tustin (trapezoidal rule on the state, the input held over the period), state unchanged:
///   Ad = (I − A dt/2)⁻¹ (I + A dt/2),  Bd = (I − A dt/2)⁻¹ B dt,  cd = (I − A dt/2)⁻¹ c dt;
///   C, D unchanged.
/// (Ad, Bd) are the bilinear map's: with the outputs C (I − A dt/2)⁻¹ and D + C (I − A dt/2)⁻¹ B
/// dt/2 the transfer function would be exactly Gc(s) at s = (2/dt)(z − 1)/(z + 1), which is what
/// MATLAB's c2d(sys, dt, 'tustin') returns, in another state coordinate (B scaled, C and D
/// modified). Keeping C and D, as here, keeps x the model's state; then
///   C (zI − Ad)⁻¹ Bd + D = 2/(z + 1) (Gc(s) − D) + D,
/// the bilinear transfer function with the extra factor 2/(z + 1) of holding u[k] instead of
/// averaging u[k] and u[k+1]. Throws InputError("controller.dt") when I − A dt/2 is singular
/// (A has an eigenvalue at 2/dt).
LinearModel discretize_tustin(const ContinuousModel& m, double dt);

/// First-order hold (triangle hold): the input is interpolated linearly between samples,
/// u(t) = u[k] + (u[k+1] − u[k]) (t − k dt)/dt. One matrix exponential of an augmented generator
///   expm([[A, B, 0], [0, 0, I/dt], [0, 0, 0]] dt) = [[Φ, Γ1, Γ2], [0, I, I], [0, 0, I]]
/// (Γ1 = ∫₀^dt e^{Aτ} dτ B,  Γ2 = ∫₀^dt e^{A(dt−s)} B s/dt ds) gives, for the physical state x,
///   x[k+1] = Φ x[k] + (Γ1 − Γ2) u[k] + Γ2 u[k+1] + cd,
/// which involves the next input. The returned model (MATLAB's c2d 'foh' convention) uses the
/// state ξ[k] = x[k] − Γ2 u[k] instead:
///   ξ[k+1] = Φ ξ[k] + (Γ1 + (Φ − I) Γ2) u[k] + cd,   y[k] = C ξ[k] + (D + C Γ2) u[k],
/// so A = Φ, B = Γ1 + (Φ − I) Γ2, D = D + C Γ2, and hold_offset = Γ2 (x = ξ + Γ2 u). The affine
/// term c is constant and discretizes as under zero-order hold (cd as in discretize_zoh).
/// A controller on this model plans on ξ: the measured x̂ is not its initial state (ξ[0] =
/// x̂ − Γ2 u[0] depends on the first input), and state bounds and references given for x apply
/// to ξ + Γ2 u. The hold is not causal: reaching x[k+1] needs u[k+1] over the period.
LinearModel discretize_foh(const ContinuousModel& m, double dt);

/// Matrix exponential (scaling and squaring with a Pade(13) approximant).
Eigen::MatrixXd expm(const Eigen::MatrixXd& M);

}  // namespace mpc
