#pragma once
// Robot models: an immutable description (names, units, parameters with sources) and a
// Plant instance built from concrete parameter values, which evaluates the continuous
// dynamics x' = f(x, u, t) and linearizes them about the model's operating point.
// One file per robot in models/, registered by name (models/<name>.cpp defines
// register_model_<name>(ModelRegistry&); the index calling them is generated).
#include <Eigen/Dense>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "mpc/linear_model.hpp"

namespace mpc {

struct Parameter {
  std::string name;         ///< key used in sessions (model.parameters.<name>)
  double value = 0.0;
  std::string unit;         ///< SI unit, "" for dimensionless
  std::string description;
  std::string source;       ///< where the value comes from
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
};

/// Central finite-difference Jacobians of plant.dynamics at (x, u): for checking linearize().
ContinuousModel linearize_numeric(const Plant& plant, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                                  double h = 1e-6);

class RobotModel {
 public:
  virtual ~RobotModel() = default;
  std::string name;         ///< registry key ("tumbller")
  std::string title;        ///< human name ("Tumbller self-balancing robot")
  std::string description;
  std::vector<std::string> state_names, state_units;  ///< nx each
  std::vector<std::string> input_names, input_units;  ///< nu each
  std::string default_session;  ///< file in sessions/ ("tumbller_sine.yaml")
  int nx() const { return static_cast<int>(state_names.size()); }
  int nu() const { return static_cast<int>(input_names.size()); }
  virtual ModelParameters default_parameters() const = 0;
  virtual std::unique_ptr<Plant> make_plant(const ModelParameters& p) const = 0;
};

class ModelRegistry {
 public:
  /// The registry with every model in models/ registered.
  static const ModelRegistry& builtin();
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
