#pragma once
// Robot models: an immutable description (names, units, parameters with sources) and a
// Plant instance built from concrete parameter values, which evaluates the continuous
// dynamics x' = f(x, u, t) and linearizes them about the model's operating point.
// One file per robot in models/, registered by name (models/<name>.cpp defines
// register_model_<name>(ModelRegistry&); the index calling them is generated).
#include <Eigen/Dense>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "mpc/model/linear_model.hpp"

namespace mpc {

struct Parameter {
  std::string name;  ///< key used in sessions (model.parameters.<name>)
  double value = 0.0;
  std::string unit;  ///< SI unit, "" for dimensionless
  std::string description;
  std::string source;  ///< where the value comes from
};

class ModelParameters {
 public:
  ModelParameters() = default;
  explicit ModelParameters(std::vector<Parameter> items) : items_(std::move(items)) {}
  /// Throws InputError("model.parameters.<name>") for an unknown name.
  double get(std::string_view name) const;
  /// Throws InputError("model.parameters.<name>") for an unknown name or non-finite value.
  void set(std::string_view name, double value);
  const std::vector<Parameter>& items() const { return items_; }

 private:
  std::vector<Parameter> items_;
};

/// A model instantiated with parameter values. dynamics() allocates nothing.
class Plant {
 public:
  virtual ~Plant() = default;
  virtual int nx() const = 0;
  virtual int nu() const = 0;
  /// Continuous dynamics x' = f(x, u, t).
  virtual void dynamics(double t, const Eigen::Ref<const Eigen::VectorXd>& x,
                        const Eigen::Ref<const Eigen::VectorXd>& u, Eigen::Ref<Eigen::VectorXd> xdot) const = 0;
  /// Analytic linearization about the operating point (x_op, u_op): x' ≈ A x + B u + c.
  virtual ContinuousModel linearize() const = 0;
  virtual Eigen::VectorXd operating_state() const { return Eigen::VectorXd::Zero(nx()); }
  virtual Eigen::VectorXd operating_input() const { return Eigen::VectorXd::Zero(nu()); }
  /// False when the operating point is a nominal motion rather than a rest point (a moving
  /// differential drive): f(x_op, u_op) ≠ 0 and linearize() carries it in c.
  virtual bool operating_point_is_equilibrium() const { return true; }
  /// Models given in discrete time (a user's A, B sampled at some dt): the MPC plans on this
  /// model as it is and the simulator steps it; such a plant has no continuous dynamics
  /// (dynamics() writes NaN). nullptr for continuous-time models, the usual case.
  virtual const LinearModel* discrete_model() const { return nullptr; }

  // ---- Simulation structure (the defaults describe a plain plant) -------------------------
  // The nonlinear simulation integrates sim_dynamics() on a simulation state xs of sim_nx()
  // entries whose first nx() entries are the MPC's state (the controller and the estimator see
  // those; the rest are states the MPC does not model, e.g. the quadrotor's body rates).
  //
  // Hierarchical plants (inner_period() > 0: the ballbot's balancing controller, the quadrotor's
  // attitude loop) run inner_control() every inner_period() seconds with the MPC's command held
  // (zero-order hold) and its actuator output held until the next inner update; the actuator is
  // saturated to [actuator_min, actuator_max]. dynamics() stays the model the MPC was derived from
  // (with the inner loop as an ideal continuous closed loop), used when simulation.inner_loop is
  // false and by linearize_numeric.

  /// Simulation state dimension ≥ nx().
  virtual int sim_nx() const { return nx(); }
  /// Actuator dimension (input of sim_dynamics).
  virtual int actuator_nu() const { return nu(); }
  /// [s] period of the inner loop; 0 = none (the MPC's input drives the actuators directly).
  virtual double inner_period() const { return 0.0; }
  /// Full simulation state from an MPC state (the extra entries start at their rest value).
  virtual void sim_state(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> xs) const {
    xs.setZero();
    xs.head(nx()) = x;
  }
  /// Inner loop law: actuator command from the simulation state and the held MPC command
  /// (before saturation). No allocation. Default: the command is the actuator input.
  virtual void inner_control(double t, const Eigen::Ref<const Eigen::VectorXd>& xs,
                             const Eigen::Ref<const Eigen::VectorXd>& command,
                             Eigen::Ref<Eigen::VectorXd> actuator) const {
    (void)t;
    (void)xs;
    actuator = command;
  }
  /// Actuator saturation (actuator_nu() each; ±infinity = none).
  virtual Eigen::VectorXd actuator_min() const {
    return Eigen::VectorXd::Constant(actuator_nu(), -std::numeric_limits<double>::infinity());
  }
  virtual Eigen::VectorXd actuator_max() const {
    return Eigen::VectorXd::Constant(actuator_nu(), std::numeric_limits<double>::infinity());
  }
  /// xs' = f_sim(xs, actuator, t). No allocation. Default: dynamics() (sim state = MPC state).
  virtual void sim_dynamics(double t, const Eigen::Ref<const Eigen::VectorXd>& xs,
                            const Eigen::Ref<const Eigen::VectorXd>& actuator,
                            Eigen::Ref<Eigen::VectorXd> xsdot) const {
    dynamics(t, xs, actuator, xsdot);
  }

  /// Derived signals recorded in the trace beside the states (the Tumbller's motor voltage).
  virtual std::vector<std::string> output_names() const { return {}; }
  virtual std::vector<std::string> output_units() const { return {}; }
  /// out: output_names().size() values at (xs, actuator). No allocation.
  virtual void outputs(double t, const Eigen::Ref<const Eigen::VectorXd>& xs,
                       const Eigen::Ref<const Eigen::VectorXd>& actuator, Eigen::Ref<Eigen::VectorXd> out) const {
    (void)t;
    (void)xs;
    (void)actuator;
    (void)out;
  }

  /// Independent subsystems of the MPC model (state and input indices of each; together a
  /// partition of both): A and B have no coupling between them, and Q, R, QN are expected block
  /// diagonal along them. controller.decoupled runs one MPC per subsystem. Empty = not decoupled.
  struct Subsystem {
    std::string name;         ///< "x plane"
    std::vector<int> states;  ///< indices into the MPC state
    std::vector<int> inputs;  ///< indices into the MPC input
  };
  virtual std::vector<Subsystem> subsystems() const { return {}; }
};

/// Central finite-difference Jacobians of plant.dynamics at (x, u): for checking linearize().
ContinuousModel linearize_numeric(const Plant& plant, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                                  double h = 1e-6);

class RobotModel {
 public:
  virtual ~RobotModel() = default;
  std::string name;   ///< registry key ("tumbller")
  std::string title;  ///< human name ("Tumbller self-balancing robot")
  std::string description;
  std::vector<std::string> state_names, state_units;  ///< nx each
  std::vector<std::string> input_names, input_units;  ///< nu each
  std::string default_session;                        ///< file in sessions/ ("tumbller_sine.yaml")
  /// How the model was given: "builtin" (compiled in, models/), "linear" (matrices in a session)
  /// or "nonlinear" (equations in a session).
  std::string kind = "builtin";
  /// How the MPC discretizes the continuous linearization: zoh | euler | tustin | foh (unused
  /// for discrete-time models).
  std::string discretization = "zoh";
  int nx() const { return static_cast<int>(state_names.size()); }
  int nu() const { return static_cast<int>(input_names.size()); }
  virtual ModelParameters default_parameters() const = 0;
  virtual std::unique_ptr<Plant> make_plant(const ModelParameters& p) const = 0;
};

class ModelRegistry {
 public:
  void add(std::unique_ptr<RobotModel> model);
  /// nullptr if unknown.
  const RobotModel* find(std::string_view name) const;
  /// Throws InputError(where, "unknown model 'x'; known: a, b").
  const RobotModel& get(std::string_view name, const std::string& where = "model.name") const;
  std::vector<std::string> names() const;

 private:
  std::vector<std::unique_ptr<RobotModel>> models_;
};

}  // namespace mpc
