#pragma once
// What the session sources share (private to the session room): the keys of the session
// format, key paths and numbers as the file spells them, and the reader's entry point on a
// YAML tree.
//   session_text.cpp      names, key paths, numbers and text values
//   session_read.cpp      YAML tree -> Session (types, sizes, unknown keys), error positions
//   session_validate.cpp  validate_session (values and sizes against the model)
//   session_write.cpp     Session -> canonical YAML text
//   session_keys.cpp      values by key path (mpc/session/session_keys.hpp)
#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <limits>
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
inline const std::vector<std::string> kModelKeys = {"name", "parameters"};
inline const std::vector<std::string> kControllerKeys = {"dt",     "horizon", "Q",        "QN",       "R",
                                                         "bounds", "solver",  "fallback", "decoupled"};
inline const std::vector<std::string> kFallbackKeys = {"kind", "gain"};
inline const std::vector<std::string> kFallbackKinds = {"hold", "pd"};
inline const std::vector<std::string> kBoundsKeys = {"state_min", "state_max", "input_min", "input_max"};
inline const std::vector<std::string> kSolverKeys = {"name", "settings"};
/// The reference's own keys; every other key of `reference:` is a parameter of its kind.
inline const std::vector<std::string> kReferenceFixedKeys = {"kind", "state", "states", "file", "base"};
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
/// The YAML tree of a session text; throws InputError(source) for a syntax error (with line
/// and column), an empty text or a text that is not a mapping.
YAML::Node load_session_tree(const std::string& yaml_text, const std::string& source);
/// The session a YAML mapping describes, read and validated; throws InputError naming the
/// key path, without a position in the text.
Session read_session_tree(const YAML::Node& root);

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
