#pragma once
// The closed-loop simulator: the MPC (or one per subsystem), the estimator in the loop, the
// linear or nonlinear plant with its inner loop at its own rate, disturbances and sensor noise.
#include <Eigen/Dense>
#include <atomic>
#include <functional>
#include <memory>
#include <vector>

#include "mpc/common/random.hpp"
#include "mpc/control/controller.hpp"
#include "mpc/model/integrator.hpp"
#include "mpc/sim/loop_estimator.hpp"
#include "mpc/sim/reference.hpp"
#include "mpc/sim/scenario.hpp"
#include "mpc/sim/trace.hpp"

namespace mpc {

/// The plant's decoupled subsystems (Plant::subsystems()) as the controller's index sets.
std::vector<SubsystemIndices> subsystem_indices(const Plant& plant);

/// v as a vector of n entries, or n copies of fill when v is empty (the caller checks sizes).
Eigen::VectorXd vector_or_fill(const std::vector<double>& v, int n, double fill);

/// Inner-loop updates per control period of a hierarchical plant (dt / Plant::inner_period(),
/// 0 when the plant has no inner loop). Throws InputError("controller.dt", "0.013 s is not a
/// multiple of the model's inner-loop period 0.002 s") unless dt is an integer multiple.
int inner_updates_per_period(const Plant& plant, double dt);

/// How a long run reports progress and is stopped early (the command line's progress line and
/// Ctrl+C). A stopped run keeps the steps done: run() returns the trace cut to them.
struct RunControl {
  const std::atomic<bool>* stop = nullptr;            ///< read after every step; set = end the run there
  std::function<void(int done, int total)> progress;  ///< called every progress_every steps (0 = never)
  int progress_every = 0;
};

/// Closed-loop simulation. Construction sizes everything; run() re-simulates the whole
/// horizon into a reused Trace without allocating.
///
/// One control period [t_k, t_k + dt), k = 0..steps−1:
///   1. sensing: with an estimator, y = x[measured] + v (v ~ N(0, noise_std²), seeded), then
///      predict(u_{k−1}) (k > 0) and update(y); the controller sees x̂ = estimate(). Without
///      one it sees the true MPC state.
///   2. control: the MPC (or one MPC per subsystem with controller.decoupled) gives u0; the
///      command u = clamp(u0, input bounds) is what the trace records as u.
///   3. disturbance: the plant receives u + input_offset + input_std ⊙ w (w ~ N(0, I), redrawn
///      every period).
///   4. plant: linear — x⁺ = A x + B u + c; nonlinear — RK4 on Plant::sim_dynamics over the
///      simulation state (simulation.substeps steps per period), the actuator = clamp(u,
///      actuator bounds); a hierarchical plant with simulation.inner_loop runs inner_control
///      every inner period with u held, its saturated output held until the next update, and
///      ceil(substeps / updates) RK4 steps per inner period; with inner_loop false the ideal
///      continuous inner loop Plant::dynamics is integrated instead.
///   5. process noise: x += state_std ⊙ w.
/// Disturbance and sensor noise come from two GaussianRng streams seeded from
/// simulation.seed, so a run is reproducible bit for bit and adding a sensor does not change
/// the disturbance realisation. Each run() restarts both streams, the estimator and the plan;
/// the QP solver keeps its warm start (and ADMM its adapted rho), so a second run() of the same
/// Simulator matches a fresh one only to the solver's tolerance (exactly for exact solvers).
class Simulator {
 public:
  /// Throws InputError naming the key path (controller.dt for an inner period that does not
  /// divide it, controller.decoupled, estimator.*).
  explicit Simulator(const Scenario& scenario);
  const Trace& run();
  /// The same run, stopped after the step at which control.stop becomes true (the trace then
  /// holds the steps done; the next run() simulates the whole duration again).
  const Trace& run(const RunControl& control);
  /// Control steps of a whole run (simulation.duration / controller.dt).
  int planned_steps() const { return planned_steps_; }
  const Trace& trace() const { return trace_; }
  const Scenario& scenario() const { return scenario_; }
  /// The MPC on the full problem (its builder is the QP a step solves; with controller.decoupled
  /// the run steps decoupled() instead and this one is not stepped).
  const MpcController& controller() const { return controller_; }
  const DecoupledController* decoupled() const { return decoupled_.get(); }
  const LoopEstimator& estimator() const { return estimator_; }
  int inner_updates() const { return inner_updates_; }  ///< per control period (0 = none or not simulated)

 private:
  // One run: start_run(), then per control period k at t = k dt the steps below, in order.
  void start_run();                   // generators reseeded, controller and estimator reset, x_ = x0
  bool sense_and_estimate(int k);     // y_ (sensor noise), predict/update: x_hat_; true if y_ was dropped
  const StepInfo& control(double t);  // reference window, MPC step, u_ saturated to the input bounds
  void disturb_input();               // u_dist_ = u_ + input offset + input noise
  void record(int k, double t, const StepInfo& info, bool dropped);  // trace column k
  void advance_plant(double t);                             // x_ (and xs_) over [t, t + dt) with u_dist_; out_ at t
  void add_process_noise();                                 // state noise on x_ (and xs_)
  void integrate_mpc_state(double t, double h, int steps);  // RK4 of Plant::dynamics on x_ (input u_dist_)
  void integrate_sim_state(double t, double h, int steps);  // RK4 of Plant::sim_dynamics on xs_ (input act_)
  void saturate_actuator();

  Scenario scenario_;
  MpcController controller_;
  std::unique_ptr<DecoupledController> decoupled_;
  std::unique_ptr<Reference> reference_;
  LoopEstimator estimator_;
  Trace trace_;
  Eigen::MatrixXd x_ref_win_, u_ref_win_;
  Eigen::VectorXd x_, x_next_, u_, u_dist_, x_hat_, y_;
  Eigen::VectorXd xs_, act_, act_min_, act_max_, out_;
  Rk4 rk4_{0};  ///< sized for the integrated state (sim_nx with a simulation state, else nx)
  Eigen::VectorXd input_offset_, input_std_, state_std_;  ///< nu, nu, nx (zeros = none)
  GaussianRng disturbance_rng_{1}, sensor_rng_{2};
  bool nonlinear_ = false, use_sim_state_ = false, has_input_noise_ = false, has_state_noise_ = false;
  int inner_updates_ = 0;  ///< inner-loop updates per control period (0 = none)
  int planned_steps_ = 0;
  int rk_steps_ = 10;  ///< RK4 steps per control period, or per inner period with an inner loop
};

}  // namespace mpc
