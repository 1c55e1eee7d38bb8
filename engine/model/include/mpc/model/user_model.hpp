#pragma once
// Models written by users in a session file rather than compiled in: linear models given as
// matrices (continuous or discrete time) and nonlinear models given as equations. Each becomes
// a RobotModel like the shipped robots (names, units, parameters, a Plant), so everything
// downstream (the MPC, the simulator, the estimators, the exports) treats them alike.
//
// The specs hold values only: reading files (Matrix Market, CSV, .mat) and resolving paths is
// the session reader's job. make_*_model checks sizes and values and throws InputError naming
// the session key ("model.B: expected 3 rows (one per state), got 2").
#include <Eigen/Dense>
#include <memory>
#include <string>
#include <vector>

#include "mpc/model/robot_model.hpp"

namespace mpc {

/// A state, input or output: its name and its unit ("" = dimensionless or not given).
struct SignalInfo {
  std::string name;
  std::string unit;
  bool operator==(const SignalInfo&) const = default;
};

/// Where a model matrix came from, so a session writes it back the way it was given.
struct MatrixSource {
  enum class Origin { absent, inline_rows, file, mat_file };
  Origin origin = Origin::absent;
  Eigen::MatrixXd value;  ///< the values (read from the file when origin is file or mat_file)
  std::string file;       ///< origin file: the path as written (relative to the session file)
  bool given() const { return origin != Origin::absent; }
};

/// The operating point (x_op, u_op): a linear model's input reference; a nonlinear model is
/// linearized there. Empty vectors are zeros.
struct OperatingPointSpec {
  std::vector<double> state;
  std::vector<double> input;
  /// Nonlinear models: inputs solved for (Newton on exact Jacobians) so that the derivatives of
  /// `trim_states` vanish at (x_op, u_op); empty = u_op as given.
  std::vector<std::string> trim_inputs;
  std::vector<std::string> trim_states;  ///< empty with trim_inputs = every state
};

/// `model: {kind: linear, ...}`: x' = A x + B u + c (time continuous) or
/// x[k+1] = A x[k] + B u[k] + c (time discrete), outputs y = C x + D u.
struct LinearModelSpec {
  bool discrete = false;               ///< model.time: continuous | discrete
  std::string discretization = "zoh";  ///< continuous models: zoh | euler | tustin | foh
  double dt = 0.0;                     ///< discrete models: the sample time of A and B [s] (0 = not given)
  std::string file;                    ///< a .mat file the matrices came from ("" = none)
  MatrixSource A, B, c, C, D;
  std::vector<SignalInfo> states, inputs, outputs;  ///< empty = x0, x1, ... / u0, ... / y0, ...
  OperatingPointSpec operating_point;
};

/// One output of a nonlinear model: y = g(x, u, p).
struct OutputEquation {
  SignalInfo signal;
  std::string equation;
};

/// `model: {kind: nonlinear, ...}`: x' = f(x, u, p) written as one equation per state.
struct NonlinearModelSpec {
  std::vector<SignalInfo> states, inputs;
  std::vector<Parameter> parameters;  ///< name, value, unit, description
  std::vector<std::string> dynamics;  ///< the right-hand side of each state's derivative, in state order
  std::vector<OutputEquation> outputs;
  OperatingPointSpec operating_point;
  std::string discretization = "zoh";
};

/// The RobotModel of a linear spec; `name` labels it (reports, exports). Throws InputError
/// ("model.A", "model.B", ...) for wrong sizes, non-finite values or unknown names.
std::shared_ptr<const RobotModel> make_linear_model(const LinearModelSpec& spec, const std::string& name);

/// The RobotModel of a nonlinear spec: the equations are compiled once here (syntax errors and
/// unknown symbols are InputErrors naming "model.dynamics.<state>" and the column); make_plant
/// linearizes at the operating point with exact Jacobians and refuses a non-finite or
/// input-free linearization naming the entry.
std::shared_ptr<const RobotModel> make_nonlinear_model(const NonlinearModelSpec& spec, const std::string& name);

/// Names "x0", "x1", ... for a count, or the given names.
std::vector<std::string> signal_names(const std::vector<SignalInfo>& signals);
std::vector<std::string> signal_units(const std::vector<SignalInfo>& signals);

}  // namespace mpc
