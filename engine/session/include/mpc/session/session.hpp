#pragma once
// Session files (YAML): everything needed to reproduce a tuning run. See README "Session
// files" for the schema. Unknown keys, wrong sizes and bad values are InputErrors that name
// the key path ("controller.Q: expected 4 entries, got 3").
//
// Errors (InputError):
//   - where() is the session key path: "controller.Q", "controller.R[0]",
//     "controller.bounds.state_min[1]", "model.parameters.cart_mass",
//     "controller.solver.settings.rho". Messages say what was expected and how to fix it.
//   - parse_session appends the file and position to the message:
//       controller.Q: expected 4 entries (one per state: ...) or a 4x4 matrix, got 3
//       (sessions/x.yaml, line 12, column 6)
//     load_session passes the path as `source`, so its messages name the file.
//   - Errors about the whole text (YAML syntax, empty file, not a mapping) have
//     where() = source and the line and column in the message.
//   - validate_session (for sessions built in code) throws the same errors without a position.
// Numbers: YAML's .inf, -.inf, .nan (any case) are read as ±infinity and NaN; NaN is always an
// error, infinities are allowed only in bounds. Integers (horizon, max_iter, seed, ...) must be
// written as decimal integers ("20", not "20.0" or "2e1").
// The reference kind and its parameters are checked by make_reference (build_scenario); here
// only reference.state (a state name), reference.base (nx) and finiteness are checked.
#include <Eigen/Dense>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "mpc/model/user_model.hpp"
#include "mpc/sim/config.hpp"
#include "mpc/sim/reference.hpp"
#include "mpc/solvers/solver_factory.hpp"

namespace mpc {

inline constexpr int kSessionVersion = 1;

/// What the controller applies when a solve fails or stops at a limit (session key
/// `controller.fallback`). The trace marks the step and the metrics count it.
struct FallbackConfig {
  std::string kind = "hold";  ///< "hold": previous plan shifted one step | "pd": u = u_ref − K (x̂ − r)
  Eigen::MatrixXd gain;       ///< pd: nu x nx baseline gain K (empty = the LQR gain of the MPC's A, B, Q, R)
};

struct ControllerConfig {
  double dt = 0.01;          ///< control period [s] > 0
  int horizon = 20;          ///< N ≥ 1
  Eigen::MatrixXd Q, QN, R;  ///< written as diagonal lists or full matrices (list of rows)
  /// `QN: dare`: the terminal weight is the stabilizing DARE solution X of the MPC's discrete
  /// model with Q and R (the unconstrained infinite-horizon cost to go), computed when the
  /// scenario is built; QN is then empty.
  bool QN_dare = false;
  std::vector<double> state_min, state_max;  ///< nx or empty (= unbounded); ±.inf allowed
  std::vector<double> input_min, input_max;  ///< nu or empty
  SolverConfig solver;
  FallbackConfig fallback;
  /// One MPC per decoupled subsystem the model declares (Plant::subsystems(); the 3D ballbot's x
  /// and y planes): several small QPs per control step instead of one large one.
  bool decoupled = false;
};

struct Session {
  int version = kSessionVersion;
  std::string name;
  std::string description;
  /// model.kind: "builtin" (a shipped robot, by name), "linear" (matrices) or "nonlinear"
  /// (equations), the last two written in the file (README "Your own robot").
  std::string model_kind = "builtin";
  std::string model;                         ///< model.name: the robot's registry name, or a user model's label
  std::map<std::string, double> parameters;  ///< overrides (model.parameters) of the model's parameter values
  LinearModelSpec linear_model;              ///< model.kind linear
  NonlinearModelSpec nonlinear_model;        ///< model.kind nonlinear (its parameters with their declared values)
  /// The linear or nonlinear model built from the spec when the file was read (session_model()
  /// builds it when this is empty). Not written to YAML; after editing a spec, reset it.
  std::shared_ptr<const RobotModel> user_model;
  ControllerConfig controller;
  ReferenceConfig reference;
  EstimatorConfig estimator;
  SimulationConfig simulation;
  /// Not written to YAML: the directory of the file the session was loaded from (load_session), against
  /// which relative paths (reference.file) resolve. "" = the working directory.
  std::string source_dir;
};

/// Parse YAML text. `source` names the file in messages; relative paths in it (model matrix
/// files, reference.file) resolve against `source_dir`. Validates everything (including sizes
/// against the model); throws InputError naming the key path.
Session parse_session(const std::string& yaml_text, const std::string& source = "session",
                      const std::string& source_dir = "");
/// The model a session runs: the shipped robot it names, or the linear/nonlinear model it
/// writes (s.user_model, or built from the spec). Throws InputError naming the model key.
std::shared_ptr<const RobotModel> session_model(const Session& s);
Session load_session(const std::string& path);
/// What a session text says about itself, for pickers that list files a full parse may refuse.
struct SessionLabel {
  std::string name;
  std::string model;  ///< model.name (or a bare `model: <name>`)
  std::string description;
};
/// The name, model and description of a session text, read without checking anything else.
/// Each is "" when absent or not a text value; all are "" when the text is not a YAML mapping.
/// Never throws for bad text.
SessionLabel read_session_label(const std::string& yaml_text);
/// Checks values and sizes against the model; throws InputError naming the key path.
void validate_session(const Session& s);
/// YAML text that parse_session reads back to an equal Session: the canonical layout, every
/// solver setting written, diagonal weights as lists, full matrices as rows, ±.inf in bounds,
/// numbers in their shortest exact form.
std::string session_to_yaml(const Session& s);
/// Writes atomically (temporary file + rename). Relative paths the session names (model matrix
/// files, reference CSV files) are rewritten to name the same files from the new file's folder.
void save_session(const Session& s, const std::string& path);

}  // namespace mpc
