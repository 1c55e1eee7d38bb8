#pragma once
// What a model and its tuning promise before a run (`mpcstudio-headless check`): the open-loop
// modes of the continuous linearization and of the sampled model, controllability of
// (A_d, B_d) and observability through the measured states, the sample time against the
// fastest mode, the unconstrained closed loop at the horizon, and whether the rest points the
// reference asks for fit in the bounds. Every finding carries a severity; nothing here runs the
// closed loop.
#include <Eigen/Dense>
#include <complex>
#include <limits>
#include <string>
#include <vector>

#include "mpc/model/linear_model.hpp"

namespace mpc {

struct Scenario;

enum class Severity { info, warning };
const char* to_string(Severity s);

struct ModelFinding {
  Severity severity = Severity::info;
  /// What it is about: "modes", "controllability", "observability", "sampling", "closed_loop",
  /// "steady_state".
  std::string topic;
  std::string message;  ///< one or two sentences, values in the model's units
};

/// An eigenvalue of A_d that no input moves (uncontrollable) or no measurement sees
/// (unobservable), and the states it lives on.
struct HiddenMode {
  std::complex<double> eigenvalue;  ///< of A_d
  bool stable = false;              ///< |λ| < 1: it decays by itself
  std::vector<std::string> states;  ///< the states with the largest entries of its eigenvector (at most 3)
};

/// A state or input that the reference's rest points push past a bound.
struct SteadyStateBoundIssue {
  std::string signal;  ///< state or input name
  bool input = false;
  bool above = false;  ///< past the upper bound (else below the lower one)
  double bound = 0.0;
  double first_time = 0.0;   ///< [s] first sample where the steady state needs it past the bound
  double first_value = 0.0;  ///< the steady-state value there
  double worst_time = 0.0;   ///< [s] the sample furthest past the bound
  double worst_value = 0.0;
  int samples = 0;  ///< samples past this bound
};

/// A tracked state whose reference is not a rest point: the closest steady state misses it.
struct SteadyStateMiss {
  std::string state;
  double first_time = 0.0;  ///< [s] first sample missed
  double reference = 0.0;   ///< the reference there
  double value = 0.0;       ///< the closest steady state's value there
  double max_miss = 0.0;    ///< largest |x_s − r| over the run
  int samples = 0;          ///< samples missed
  int held_samples = 0;     ///< of those, samples where the reference holds still (it should be a rest point)
};

struct ModelReport {
  std::string name;            ///< the session's name
  std::string model;           ///< the model's name
  std::string kind;            ///< builtin | linear | nonlinear
  std::string discretization;  ///< zoh | euler | tustin | foh, or "discrete" for a model given in discrete time
  int nx = 0, nu = 0, horizon = 0;
  double dt = 0.0;  ///< [s]
  std::vector<std::string> state_names, state_units, input_names, input_units;

  bool has_continuous = false;              ///< a continuous linearization exists (not a discrete-time model)
  Eigen::VectorXcd continuous_eigenvalues;  ///< nx, of A [1/s], paired with discrete_eigenvalues (empty without one)
  Eigen::VectorXcd discrete_eigenvalues;    ///< nx, of A_d
  std::vector<std::vector<std::string>> mode_states;  ///< nx, the states each mode lives on (at most 3)

  int controllability_rank = 0;  ///< of (A_d, B_d), out of nx
  std::vector<HiddenMode> uncontrollable;
  std::vector<std::string> measured;  ///< the measured states (every state without an estimator)
  int observability_rank = 0;         ///< of (A_d, C) with C selecting the measured states
  std::vector<HiddenMode> unobservable;

  double fastest_mode = 0.0;  ///< max |λ(A)| [1/s] (0 without a continuous model)
  std::vector<std::string> fastest_mode_states;
  double dt_fastest = 0.0;  ///< dt · fastest_mode
  /// ‖A_euler − A_zoh‖_F / ‖A_zoh‖_F at dt (NaN without a continuous model).
  double euler_zoh_difference = std::numeric_limits<double>::quiet_NaN();
  double unconstrained_radius = 0.0;  ///< spectral radius of the unconstrained receding-horizon loop at N

  int steady_state_samples = 0;      ///< reference samples checked (one per control step)
  bool steady_state_exists = true;   ///< (A_d − I) x + B_d u + c = 0 has a solution
  std::vector<std::string> tracked;  ///< the states the fit matches (Q's diagonal > 0)
  std::vector<SteadyStateBoundIssue> out_of_bounds;
  std::vector<SteadyStateMiss> misses;
  Eigen::VectorXd steady_input_min, steady_input_max;  ///< nu, the range of steady-state inputs over the samples

  std::vector<ModelFinding> findings;
  int warnings() const;
};

/// The report for a scenario's model, tuning and reference (see the file comment). Steady
/// states: for each control step's reference r(t), u_ref(t), the (x_s, u_s) with
/// x_s = A_d x_s + B_d u_s + c that matches the tracked states best (least squares weighted by
/// √Q_ii), and among those the one closest to r on the other states and to u_ref; a state or
/// input it needs outside the bounds is a warning naming the first time. Everything is in the
/// coordinates the MPC plans in (ξ under a first-order hold). Throws InputError for a reference
/// or estimator.measured the scenario cannot build.
ModelReport check_model(const Scenario& scenario);

/// Readable text: the modes table, ranks, sampling, closed loop, steady states and findings.
std::string model_report_text(const ModelReport& r);
/// JSON object with every field of the report.
std::string model_report_json(const ModelReport& r);

/// Dimension of the reachable subspace of (A, B): the rank of [B, AB, ..., A^{n−1} B], computed
/// by an orthogonal staircase on A − sI (s = trace(A)/n, so a sampled A near I keeps its
/// digits) with relative tolerance `tol`. Observability of (A, C) is controllability_rank(Aᵀ, Cᵀ).
int controllability_rank(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double tol = 1e-9);

}  // namespace mpc
