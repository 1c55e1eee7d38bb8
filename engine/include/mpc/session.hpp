#pragma once
// Session files (YAML): everything needed to reproduce a tuning run. See README "Session
// files" for the schema. Unknown keys, wrong sizes and bad values are InputErrors that name
// the key path ("controller.Q: expected 4 entries, got 3").
#include <Eigen/Dense>
#include <map>
#include <string>
#include <vector>

#include "mpc/reference.hpp"
#include "mpc/solver_factory.hpp"

namespace mpc {

inline constexpr int kSessionVersion = 1;

struct SimulationConfig {
  double duration = 10.0;              ///< [s] > 0
  std::string plant = "linear";        ///< "linear" (discrete model) | "nonlinear" (model dynamics, RK4)
  std::vector<double> initial_state;   ///< nx (empty = zeros)
  unsigned seed = 1;
};

struct EstimatorConfig {
  std::string kind = "none";  ///< "none": the controller sees the true state
};

struct ControllerConfig {
  double dt = 0.01;     ///< control period [s] > 0
  int horizon = 20;     ///< N ≥ 1
  Eigen::MatrixXd Q, QN, R;  ///< written as diagonal lists or full matrices (list of rows)
  std::vector<double> state_min, state_max;  ///< nx or empty (= unbounded); ±.inf allowed
  std::vector<double> input_min, input_max;  ///< nu or empty
  SolverConfig solver;
};

struct Session {
  int version = kSessionVersion;
  std::string name;
  std::string description;
  std::string model;                          ///< registry name (model.name)
  std::map<std::string, double> parameters;   ///< overrides (model.parameters)
  ControllerConfig controller;
  ReferenceConfig reference;
  EstimatorConfig estimator;
  SimulationConfig simulation;
};

/// Parse YAML text. `source` names the file in messages. Validates everything (including sizes
/// against the registered model); throws InputError naming the key path.
Session parse_session(const std::string& yaml_text, const std::string& source = "session");
Session load_session(const std::string& path);
/// Checks values and sizes against the model; throws InputError naming the key path.
void validate_session(const Session& s);
/// YAML text that parse_session reads back to an equal Session.
std::string session_to_yaml(const Session& s);
/// Writes atomically (temporary file + rename).
void save_session(const Session& s, const std::string& path);

}  // namespace mpc
