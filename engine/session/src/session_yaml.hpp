#pragma once
// What the session sources share (private to the session room): the keys of the session
// format, key paths and numbers as the file spells them, and the reader's entry point on a
// YAML tree.
//   session_text.cpp      names, key paths, numbers and text values
//   session_values.cpp    YAML values -> numbers, names, lists, matrices (errors name the key)
//   session_read.cpp      YAML tree -> Session (types, sizes, unknown keys), error positions
//   session_model.cpp     the model section: a shipped robot, or a linear/nonlinear model
//   session_validate.cpp  validate_session (values and sizes against the model)
//   session_write.cpp     Session -> canonical YAML text
//   session_keys.cpp      values by key path (mpc/session/session_keys.hpp)
#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "mpc/session/session.hpp"

namespace mpc {

class RobotModel;

namespace session_yaml {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

// The keys of each mapping of the session format, in the order the file writes them.
inline const std::vector<std::string> kTopKeys = {"version",    "name",      "description", "model",
                                                  "controller", "reference", "estimator",   "simulation"};
inline const std::vector<std::string> kModelKeys = {"kind", "name", "parameters"};
inline const std::vector<std::string> kModelKinds = {"builtin", "linear", "nonlinear"};
inline const std::vector<std::string> kLinearModelKeys = {
    "kind", "name", "time", "discretization", "dt", "file", "states", "inputs", "outputs", "A", "B",
    "c",    "C",    "D",    "operating_point"};
inline const std::vector<std::string> kNonlinearModelKeys = {
    "kind", "name", "states", "inputs", "parameters", "dynamics", "outputs", "operating_point", "discretization"};
inline const std::vector<std::string> kOperatingPointKeys = {"state", "input", "trim"};
inline const std::vector<std::string> kTrimKeys = {"inputs", "states"};
inline const std::vector<std::string> kDiscretizations = {"zoh", "euler", "tustin", "foh"};
inline const std::vector<std::string> kControllerKeys = {"dt",     "horizon", "Q",        "QN",       "R",
                                                         "bounds", "solver",  "fallback", "decoupled"};
inline const std::vector<std::string> kFallbackKeys = {"kind", "gain"};
inline const std::vector<std::string> kFallbackKinds = {"hold", "pd"};
inline const std::vector<std::string> kBoundsKeys = {"state_min", "state_max", "input_min", "input_max"};
inline const std::vector<std::string> kSolverKeys = {"name", "settings"};
/// The reference's own keys; every other key of `reference:` is a parameter of its kind.
inline const std::vector<std::string> kReferenceFixedKeys = {"kind", "state", "states", "file", "base", "inputs"};
inline const std::vector<std::string> kEstimatorKeys = {"kind",          "measured",         "measurement_noise",
                                                        "process_noise", "initial_std",      "initial_error",
                                                        "horizon",       "gate_probability", "log"};
inline const std::vector<std::string> kLogKeys = {"time", "measurement", "input"};
inline const std::vector<std::string> kSimulationKeys = {"duration", "plant",      "initial_state", "seed",
                                                         "substeps", "inner_loop", "disturbance"};
inline const std::vector<std::string> kDisturbanceKeys = {"input_offset", "input_std", "state_std"};
inline const std::vector<std::string> kPlants = {"linear", "nonlinear"};

// ---- Names, key paths, numbers and text values (session_text.cpp) ----------------------

std::string join(const std::vector<std::string>& items, const char* sep = ", ");
/// "controller" + "Q" -> "controller.Q" ("" + "name" -> "name").
std::string child_path(const std::string& parent, const std::string& key);
/// "controller.Q" + 1 -> "controller.Q[1]".
std::string index_path(const std::string& parent, std::size_t i);
/// Shortest text that reads back to the same double (plain decimals from 1e-5 to 1e16,
/// scientific notation outside); infinities and NaN in YAML spelling.
std::string format_number(double v);
/// A text value as a plain scalar when that reads back unchanged, else double-quoted.
std::string format_string(const std::string& s);
/// "[1, 0.5, .inf]": numbers as format_number writes them, in a flow list.
std::string format_list(const std::vector<double>& v);
/// "[x, \"a b\"]": text values as format_string writes them, in a flow list.
std::string format_names(const std::vector<std::string>& v);
/// Strict YAML number: decimal or scientific notation, .inf/-.inf/.nan (any YAML case).
bool parse_double(const std::string& text, double& out);
/// Strict decimal integer (an optional sign and digits).
bool parse_integer(const std::string& text, long long& out);
/// "4 entries (one per state: x, x_dot, theta, theta_dot)"
std::string entries_hint(std::size_t n, const std::vector<std::string>& names, const std::string& what);
/// entries_hint + " or a 4x4 matrix"
std::string weight_hint(std::size_t n, const std::vector<std::string>& names, const std::string& what);
/// The model's parameter names (the keys of model.parameters).
std::vector<std::string> parameter_names(const RobotModel& robot);
/// The states the estimator measures (all of them when `measured` is empty).
std::vector<std::string> measured_names(const EstimatorConfig& e, const RobotModel& robot);
/// A solver setting's value as the file writes it (a number, an integer, true or false).
std::string format_setting(const SettingInfo& info);

// ---- Reading (session_read.cpp) --------------------------------------------------------

/// A key in a mapping; null values count as absent.
bool present(const YAML::Node& node);
/// How a node looks, for "got ..." in messages.
std::string describe(const YAML::Node& node);
/// The YAML tree of a session text (session_syntax.cpp); throws InputError(source) for a text
/// past RunLimits::max_session_bytes or not UTF-8, a syntax error (with line and column: a
/// quote never closed at the line it opens on, nesting past the parser's depth), an empty text
/// or a text that is not a mapping.
YAML::Node load_session_tree(const std::string& yaml_text, const std::string& source);
/// The session a YAML mapping describes, read and validated; throws InputError naming the
/// key path, without a position in the text.
Session read_session_tree(const YAML::Node& root, const std::string& source_dir = "");

// ---- Values of the YAML tree (session_values.cpp) --------------------------------------

/// Throws for duplicate keys, keys that are not plain names and (if `allowed` is not empty)
/// keys not in `allowed`.
void check_keys(const YAML::Node& map, const std::string& path, const std::vector<std::string>& allowed);
YAML::Node require_map(const YAML::Node& node, const std::string& path, const std::string& hint);
/// map[key], or InputError("path.key", "missing; expected <hint>").
YAML::Node required(const YAML::Node& map, const std::string& key, const std::string& path, const std::string& hint);
double to_double(const YAML::Node& node, const std::string& path);
long long to_integer(const YAML::Node& node, const std::string& path);
int to_int(const YAML::Node& node, const std::string& path);
bool to_bool(const YAML::Node& node, const std::string& path);
std::string to_string(const YAML::Node& node, const std::string& path);
/// A list of one number per name (±.inf allowed; NaN is rejected later by validation).
std::vector<double> to_vector(const YAML::Node& node, const std::string& path, const std::vector<std::string>& names,
                              const std::string& what);
/// `map[key]` read as a list of one number per name, when the key is present.
void read_list(const YAML::Node& map, const char* key, const std::string& path, std::vector<double>& out,
               const std::vector<std::string>& names, const char* what);
/// A weight: a diagonal list of n numbers or a full matrix written as n rows of n.
Eigen::MatrixXd to_weight(const YAML::Node& node, const std::string& path, const std::vector<std::string>& names,
                          const std::string& what);
/// A list of text values (names).
std::vector<std::string> to_names(const YAML::Node& node, const std::string& path, const std::string& hint);
/// A rows x cols matrix written as `rows` lists of `cols` numbers (a gain: one row per input).
Eigen::MatrixXd to_matrix(const YAML::Node& node, const std::string& path, const std::vector<std::string>& row_names,
                          const std::string& row_what, const std::vector<std::string>& col_names,
                          const std::string& col_what);

// ---- The model section (session_model.cpp) ---------------------------------------------

/// Reads `model:` into s (model, model_kind, parameters, the user model specs; matrix files
/// resolve against s.source_dir) and returns the model the rest of the file is read against.
std::shared_ptr<const RobotModel> read_model_section(const YAML::Node& root, Session& s);
/// Writes `model:` as read_model_section reads it back.
void write_model_section(std::ostringstream& out, const Session& s);

// ---- Validation (session_validate.cpp) -------------------------------------------------

/// Every name of estimator.measured is a state of the model, listed once.
void check_measured(const std::vector<std::string>& measured, const RobotModel& robot);

// ---- Writing (session_write.cpp) -------------------------------------------------------

/// Canonical text; with `every_key` also the optional keys that are at their defaults
/// (controller.fallback.kind, controller.decoupled, estimator.horizon, ...). Both read back
/// to an equal Session.
std::string write_session(const Session& s, bool every_key);

}  // namespace session_yaml
}  // namespace mpc
